# A vertical cut (the face is built at 89.994°, geoslope.slope_scene): the steepest slope there
# is. Reference: the log-spiral upper bound (Chen 1975, β = 90°: γ H_cr / c = 4.58 at φ = 10°).
# Run by benchmarks/failing_methods.py (docs/validation.md, "Where methods fail").
title: "case: vertical-cut-90"
seed: 1

scene:
  height: 5.0
  angle: 90
  toe: [8.0, 3.0]
  width: 19.0
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 30000, friction_angle: 10, young: 20.0e6, poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.083, rmax: 0.167, density: 2229.0, bond_rule: cohesion, bond_factor: 3.0}

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [3.80, 7.80, 0.417], y: [8.20, 10.36, 0.417]}
  radii: {range: [4.54, 7.04, 0.50]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: janbu}
  - {plugin: spencer}
  - {plugin: morgenstern-price}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/cases/vertical-cut-90, figures: false}
