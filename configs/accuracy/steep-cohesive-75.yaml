# Accuracy suite, validation part (VALIDATION): steep, strongly cohesive, almost frictionless.
# H = 8 m, β = 75°, φ = 5°, c/(γH) = 0.25; run by benchmarks/accuracy_suite.py
# (docs/validation.md, "Accuracy suite"); alone:  geoslope run configs/accuracy/steep-cohesive-75.yaml
# Theory and LEM on this scene (geoslope_lem, 50 slices, own search): log-spiral upper bound
# (Chen 1975 toe mechanism, strength reduced by F as Michalowski 2002) 1.254; Bishop 1.248
# (centre (3.50, 15.17), r 11.86); Spencer 1.262; Bishop's minimum over this grid 1.250.
# Particles: radii rmin-rmax = (2/3-4/3)·r̄, H/r̄ = 80 (paper case 80; r̄ larger where the
# domain would need more than ≈ 5,000); density 2229 kg/m³ = 2170 · γ / 18.5 kN/m³ as in the paper case.
# Grid: centres H/24 apart within ±0.4 H of the LEM critical centre (not below the crest),
# radii H/20 apart within ±0.25 H of its radius; ≈ 1832 circles cut the slope.
title: "validation: steep-cohesive-75 (H 8 m, 75°, c 38 kPa, φ 5°)"
seed: 1

scene:
  height: 8
  angle: 75
  toe: [7.5, 4]
  width: 21
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 38e3, friction_angle: 5, young: 20.0e6, poisson: 0.2}

source:
  plugin: numba-dem
  rmin: 0.0667
  rmax: 0.1333
  density: 2229.0
  kn: 2.0e7
  ks: 0.4e7
  friction: 0.1
  calibrate: true        # kn, μp and NBS = SBS from virtual biaxial tests (docs/calibration.md)
  calibration: {on_miss: closest}   # a miss is flagged (met: false), not fatal

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [0.3, 6.7, 0.333], y: [12.77, 18.37, 0.333]}
  radii: {range: [9.86, 13.86, 0.4]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: spencer}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/accuracy/steep-cohesive-75, figures: true, dpi: 150}
