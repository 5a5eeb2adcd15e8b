# The one template of the accuracy suite (docs/validation.md, "Accuracy suite"): every study of
# configs/accuracy/ is this file with only its title, scene, particle radii (H / r̄ = 80) and
# output folder changed, written by  python benchmarks/accuracy_suite.py --write-configs
# (tests/study/test_accuracy_suite.py checks it). No per-slope kn, μp, μ_r, bond friction,
# on_miss or circle grid: the calibration starts from the table of earlier calibrations
# (docs/calibration.md, "Starting point") and the circular plugin places the circles.
seed: 1
source:
  plugin: numba-dem
  density: 2170.0        # the bulk unit weight is matched to the scene's (match_unit_weight)
  calibrate: true        # kn, μp, NBS = SBS from virtual biaxial tests; start, μ_r / μp and bond
                         # friction from the table of earlier calibrations (docs/calibration.md)
graph: {plugin: void-cells}
surfaces: {plugin: circular}
sequences: {band: 3.0}
references:
  - {plugin: bishop}
  - {plugin: spencer}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}
outputs: {figures: true, dpi: 150}
