# Accuracy suite, calibration part (CALIBRATION): the paper's case (docs/validation.md).
# H = 6 m, β = 60°, φ = 15°, c/(γH) = 0.18; run by benchmarks/accuracy_suite.py
# (docs/validation.md, "Accuracy suite"); alone:  geoslope run configs/accuracy/paper-case.yaml
# Scene, source, graph, surfaces and sequences are those of configs/paper-case.yaml (a test
# checks that they agree); only the references differ.
# Theory and LEM on this scene: log-spiral upper bound 1.360; Bishop 1.327 (centre (3.66, 9.00),
# r 6.01), rigorous ≈ 1.335 (docs/validation.md); the paper: graph 1.55, FEM strength reduction
# 1.47, DEM strength reduction ≈ 1.39.
title: "calibration: paper-case (H 6 m, 60°, c 20 kPa, φ 15°)"
seed: 1

scene:
  height: 6.0
  angle: 60.0
  toe: [4.0, 3.0]
  width: 16.0
  base: 0.0
  material: {unit_weight: 18.5e3, cohesion: 20.0e3, friction_angle: 15.0, young: 20.0e6, poisson: 0.2}

source:
  plugin: numba-dem
  rmin: 0.05
  rmax: 0.1
  density: 2170.0
  kn: 2.0e7
  ks: 0.4e7
  friction: 0.1
  calibrate: true        # kn, μp and NBS = SBS from virtual biaxial tests (docs/calibration.md)

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [2.0, 8.0, 0.2], y: [9.0, 13.0, 0.2]}
  radii: {through_toe: true, extra: 10, step: 0.25}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: spencer}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/accuracy/paper-case, figures: true, dpi: 150}
