# Accuracy suite, validation part (VALIDATION): moderate slope, low friction, cohesive.
# H = 8 m, β = 40°, φ = 10°, c/(γH) = 0.14; run by benchmarks/accuracy_suite.py
# (docs/validation.md, "Accuracy suite"); alone:  geoslope run configs/accuracy/low-friction-40.yaml
# Theory and LEM on this scene (geoslope_lem, 50 slices, own search): log-spiral upper bound
# (Chen 1975 toe mechanism, strength reduced by F as Michalowski 2002) 1.278; Bishop 1.270
# (centre (7.90, 15.35), r 11.62); Spencer 1.271; Bishop's minimum over this grid 1.273.
# Particles: radii rmin-rmax = (2/3-4/3)·r̄, H/r̄ = 74 (paper case 80; r̄ larger where the
# domain would need more than ≈ 5,000); density 2229 kg/m³ = 2170 · γ / 18.5 kN/m³ as in the paper case.
# Grid: centres H/24 apart within ±0.4 H of the LEM critical centre (not below the crest),
# radii H/20 apart within ±0.25 H of its radius; ≈ 3162 circles cut the slope.
title: "validation: low-friction-40 (H 8 m, 40°, c 21.28 kPa, φ 10°)"
seed: 1

scene:
  height: 8
  angle: 40
  toe: [5.4, 4]
  width: 26.3
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 21.28e3, friction_angle: 10, young: 20.0e6, poisson: 0.2}

source:
  plugin: numba-dem
  rmin: 0.0724
  rmax: 0.1448
  density: 2229.0
  kn: 2.0e7
  ks: 0.4e7
  friction: 0.1
  calibrate: true        # kn, μp and NBS = SBS from virtual biaxial tests (docs/calibration.md)
  calibration: {on_miss: closest}   # a miss is flagged (met: false), not fatal

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [4.7, 11.1, 0.333], y: [12.95, 18.55, 0.333]}
  radii: {range: [9.62, 13.62, 0.4]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: spencer}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/accuracy/low-friction-40, figures: true, dpi: 150}
