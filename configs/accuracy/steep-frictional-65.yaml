# Accuracy suite, validation part (VALIDATION):
# steep, frictional and cohesive, c/(γH) = 0.1. Log-spiral upper bound 1.164; Bishop
# 1.146 (centre (4.92, 12.47), r 9.15); Spencer 1.192.
# Written by python benchmarks/accuracy_suite.py --write-configs from
# benchmarks/accuracy_template.yaml: edit those, not this file.
# Alone:  geoslope run configs/accuracy/steep-frictional-65.yaml
title: 'validation: steep-frictional-65 (H 8 m, 65°, c 15.2 kPa, φ 30°)'
seed: 1
scene:
  height: 8
  angle: 65
  toe: [8.4, 4]
  width: 23.5
  base: 0.0
  material: {unit_weight: 19000.0, cohesion: 15200.0, friction_angle: 30, young: 20000000.0, poisson: 0.2}
source: {plugin: numba-dem, density: 2170.0, calibrate: true, rmin: 0.0667, rmax: 0.1333}
graph: {plugin: void-cells}
surfaces: {plugin: circular}
sequences: {band: 3.0}
references:
- {plugin: bishop}
- {plugin: spencer}
- {plugin: log-spiral}
- {plugin: dem-strength-reduction}
outputs: {figures: true, dpi: 150, dir: results/accuracy/steep-frictional-65}
