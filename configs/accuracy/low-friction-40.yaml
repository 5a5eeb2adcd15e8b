# Accuracy suite, validation part (VALIDATION):
# moderate slope, low friction, cohesive, c/(γH) = 0.14. Log-spiral upper bound 1.278;
# Bishop 1.270 (centre (7.90, 15.35), r 11.62); Spencer 1.271.
# Written by python benchmarks/accuracy_suite.py --write-configs from
# benchmarks/accuracy_template.yaml: edit those, not this file.
# Alone:  geoslope run configs/accuracy/low-friction-40.yaml
title: 'validation: low-friction-40 (H 8 m, 40°, c 21.28 kPa, φ 10°)'
seed: 1
scene:
  height: 8
  angle: 40
  toe: [5.4, 4]
  width: 26.3
  base: 0.0
  material: {unit_weight: 19000.0, cohesion: 21280.0, friction_angle: 10, young: 20000000.0, poisson: 0.2}
source: {plugin: numba-dem, density: 2170.0, calibrate: true, rmin: 0.0667, rmax: 0.1333}
graph: {plugin: void-cells}
surfaces: {plugin: circular}
sequences: {band: 3.0}
references:
- {plugin: bishop}
- {plugin: spencer}
- {plugin: log-spiral}
- {plugin: dem-strength-reduction}
outputs: {figures: true, dpi: 150, dir: results/accuracy/low-friction-40}
