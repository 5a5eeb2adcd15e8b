# Accuracy suite, validation part (VALIDATION):
# gentle, nearly cohesionless, high friction, c/(γH) = 0.02. Log-spiral upper bound
# 1.609; Bishop 1.611 (centre (6.65, 25.14), r 21.24); Spencer 1.609.
# Written by python benchmarks/accuracy_suite.py --write-configs from
# benchmarks/accuracy_template.yaml: edit those, not this file.
# Alone:  geoslope run configs/accuracy/gentle-frictional-30.yaml
title: 'validation: gentle-frictional-30 (H 8 m, 30°, c 3.04 kPa, φ 35°)'
seed: 1
scene:
  height: 8
  angle: 30
  toe: [8.7, 4]
  width: 33.9
  base: 0.0
  material: {unit_weight: 19000.0, cohesion: 3040.0, friction_angle: 35, young: 20000000.0, poisson: 0.2}
source: {plugin: numba-dem, density: 2170.0, calibrate: true, rmin: 0.0667, rmax: 0.1333}
graph: {plugin: void-cells}
surfaces: {plugin: circular}
sequences: {band: 3.0}
references:
- {plugin: bishop}
- {plugin: spencer}
- {plugin: log-spiral}
- {plugin: dem-strength-reduction}
outputs: {figures: true, dpi: 150, dir: results/accuracy/gentle-frictional-30}
