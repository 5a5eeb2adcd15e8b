"""Numba 2D bonded-disk DEM: the `numba-dem` particle source and the DEM reference methods.

`engine` is the DEM, `slope` a slope's packing run on it, `lab` the virtual laboratory and
the calibration, `calibrated_slope` a slope of calibrated micro parameters, `reference`
the strength reduction / gravity increase and the failure surface; `params` holds the
plugins' parameters and `plugin` the plugin classes and hooks (the entry point).
"""
