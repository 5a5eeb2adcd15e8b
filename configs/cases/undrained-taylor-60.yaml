# φ = 0 (undrained): Taylor's (1937) chart, β = 60° (toe circle), stability number
# c / (γ H F) = 0.191, so F = 20e3 / (0.191 · 19e3 · 5) = 1.102. The log-spiral bound at φ → 0
# is the circle of Chen (1975), 1 / 5.247 (geoslope_lem.logspiral).
# Run by benchmarks/failing_methods.py (docs/validation.md, "Where methods fail").
title: "case: undrained-taylor-60"
seed: 1

scene:
  height: 5.0
  angle: 60
  toe: [8.0, 3.0]
  width: 21.9
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 20000, friction_angle: 0, young: 20.0e6, poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.083, rmax: 0.167, density: 2229.0, bond_rule: cohesion, bond_factor: 3.0}

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [6.27, 10.27, 0.417], y: [8.20, 12.15, 0.417]}
  radii: {range: [5.90, 8.40, 0.50]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: janbu}
  - {plugin: spencer}
  - {plugin: morgenstern-price}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/cases/undrained-taylor-60, figures: false}
