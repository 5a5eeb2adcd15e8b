# Accuracy suite, validation part (VALIDATION):
# steep, strongly cohesive, almost frictionless, c/(γH) = 0.25. Log-spiral upper bound
# 1.254; Bishop 1.248 (centre (3.50, 15.17), r 11.86); Spencer 1.262.
# Written by python benchmarks/accuracy_suite.py --write-configs from
# benchmarks/accuracy_template.yaml: edit those, not this file.
# Alone:  geoslope run configs/accuracy/steep-cohesive-75.yaml
title: 'validation: steep-cohesive-75 (H 8 m, 75°, c 38 kPa, φ 5°)'
seed: 1
scene:
  height: 8
  angle: 75
  toe: [7.5, 4]
  width: 21
  base: 0.0
  material: {unit_weight: 19000.0, cohesion: 38000.0, friction_angle: 5, young: 20000000.0, poisson: 0.2}
source: {plugin: numba-dem, density: 2170.0, calibrate: true, rmin: 0.0667, rmax: 0.1333}
graph: {plugin: void-cells}
surfaces: {plugin: circular}
sequences: {band: 3.0}
references:
- {plugin: bishop}
- {plugin: spencer}
- {plugin: log-spiral}
- {plugin: dem-strength-reduction}
outputs: {figures: true, dpi: 150, dir: results/accuracy/steep-cohesive-75}
