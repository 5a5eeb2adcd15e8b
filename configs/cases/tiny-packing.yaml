# A tiny packing: the paper's slope scaled to H = 1.2 m with the paper's particles (radii
# 0.025–0.05 m), so the slope is 12 largest diameters high and a surface crosses only a few
# particles. The graph method must score what it can and count, by reason, what it cannot.
# Reference: Bishop 1.327 (own search; the paper's c / (γH) = 0.18, φ = 15°).
# Run by benchmarks/failing_methods.py (docs/validation.md, "Where methods fail").
title: "case: tiny-packing"
seed: 1

scene:
  height: 1.2
  angle: 60
  toe: [1.9, 0.6]
  width: 5.0
  base: 0.0
  material: {unit_weight: 18.5e3, cohesion: 4.0e3, friction_angle: 15, young: 20.0e6, poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.025, rmax: 0.05, density: 2170.0, bond_rule: cohesion, bond_factor: 3.0}

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [1.35, 2.31, 0.1], y: [1.90, 2.28, 0.1]}
  radii: {range: [0.90, 1.50, 0.12]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: janbu}
  - {plugin: spencer}
  - {plugin: morgenstern-price}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/cases/tiny-packing, figures: false}
