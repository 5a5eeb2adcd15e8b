"""The virtual laboratory: specimen boxes (`box`), the biaxial, direct-shear and oedometer
tests, and the calibration micro -> macro by biaxial tests (`calibration`)."""
