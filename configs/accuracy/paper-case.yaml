# Accuracy suite, calibration part (CALIBRATION):
# the paper's case (docs/validation.md); scene and source as in
# configs/paper-case.yaml (a test checks it). Log-spiral upper bound 1.360; Bishop
# 1.327 (centre (3.66, 9.00), r 6.01), rigorous ≈ 1.335; the paper: graph 1.55,
# FEM 1.47, DEM ≈ 1.39.
# Written by python benchmarks/accuracy_suite.py --write-configs from
# benchmarks/accuracy_template.yaml: edit those, not this file.
# Alone:  geoslope run configs/accuracy/paper-case.yaml
title: 'calibration: paper-case (H 6 m, 60°, c 20 kPa, φ 15°)'
seed: 1
scene:
  height: 6.0
  angle: 60.0
  toe: [4.0, 3.0]
  width: 16.0
  base: 0.0
  material: {unit_weight: 18500.0, cohesion: 20000.0, friction_angle: 15.0, young: 20000000.0, poisson: 0.2}
source: {plugin: numba-dem, density: 2170.0, calibrate: true, rmin: 0.05, rmax: 0.1}
graph: {plugin: void-cells}
surfaces: {plugin: circular}
sequences: {band: 3.0}
references:
- {plugin: bishop}
- {plugin: spencer}
- {plugin: log-spiral}
- {plugin: dem-strength-reduction}
outputs: {figures: true, dpi: 150, dir: results/accuracy/paper-case}
