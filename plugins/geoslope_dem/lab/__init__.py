"""The virtual laboratory: specimen boxes (`box`), the biaxial, direct-shear and oedometer
tests, their Mohr–Coulomb envelopes (`envelope`), and the calibration micro -> macro by
biaxial tests (`calibration`)."""
