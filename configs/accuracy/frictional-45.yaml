# Accuracy suite, calibration part (CALIBRATION):
# a mid-range frictional-cohesive slope, c/(γH) = 0.08. Log-spiral upper bound 1.287;
# Bishop 1.285 (centre (5.56, 16.85), r 12.96); Spencer 1.281.
# Written by python benchmarks/accuracy_suite.py --write-configs from
# benchmarks/accuracy_template.yaml: edit those, not this file.
# Alone:  geoslope run configs/accuracy/frictional-45.yaml
title: 'calibration: frictional-45 (H 8 m, 45°, c 12.16 kPa, φ 25°)'
seed: 1
scene:
  height: 8
  angle: 45
  toe: [7.2, 4]
  width: 26.6
  base: 0.0
  material: {unit_weight: 19000.0, cohesion: 12160.0, friction_angle: 25, young: 20000000.0, poisson: 0.2}
source: {plugin: numba-dem, density: 2170.0, calibrate: true, rmin: 0.0667, rmax: 0.1333}
graph: {plugin: void-cells}
surfaces: {plugin: circular}
sequences: {band: 3.0}
references:
- {plugin: bishop}
- {plugin: spencer}
- {plugin: log-spiral}
- {plugin: dem-strength-reduction}
outputs: {figures: true, dpi: 150, dir: results/accuracy/frictional-45}
