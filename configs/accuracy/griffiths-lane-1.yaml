# Accuracy suite, validation part (VALIDATION):
# Griffiths & Lane (1999) example 1 (2:1, c'/γH 0.05, φ' 20°): FS 1.38 from Bishop &
# Morgenstern's charts, FE 1.4 (docs/lem-verification.md, case 2); here on a foundation.
# Log-spiral upper bound 1.368; Bishop 1.369 (centre (10.13, 27.76), r 23.02);
# Spencer 1.366.
# Written by python benchmarks/accuracy_suite.py --write-configs from
# benchmarks/accuracy_template.yaml: edit those, not this file.
# Alone:  geoslope run configs/accuracy/griffiths-lane-1.yaml
title: 'validation: griffiths-lane-1 (H 10 m, 26.57°, c 10 kPa, φ 20°)'
seed: 1
scene:
  height: 10
  angle: 26.5651
  toe: [6.7, 5]
  width: 40.9
  base: 0.0
  material: {unit_weight: 20000.0, cohesion: 10000.0, friction_angle: 20, young: 20000000.0, poisson: 0.2}
source: {plugin: numba-dem, density: 2170.0, calibrate: true, rmin: 0.0833, rmax: 0.1667}
graph: {plugin: void-cells}
surfaces: {plugin: circular}
sequences: {band: 3.0}
references:
- {plugin: bishop}
- {plugin: spencer}
- {plugin: log-spiral}
- {plugin: dem-strength-reduction}
outputs: {figures: true, dpi: 150, dir: results/accuracy/griffiths-lane-1}
