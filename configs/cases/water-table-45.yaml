# A water table from the toe rising to 3 m above it under the crest: pore pressure γ_w × depth
# below it lowers the normal force in the slices (N′ = N − U) and in the graph method's
# weights (docs/method.md §5b); the DEM itself is dry, so the DEM reference says "not modelled".
# Reference: Bishop 1.317 (dry: 1.465); the log-spiral bound does not apply (water).
# Bonds twice the factor rule's (bond_factor 6) so that the packing stands at φ = 25° (the
# graph method weighs its forces with the scene's c and φ, not the packing's).
# Run by benchmarks/failing_methods.py (docs/validation.md, "Where methods fail").
title: "case: water-table-45"
seed: 1

scene:
  height: 5.0
  angle: 45
  toe: [8.0, 3.0]
  width: 24.0
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 10000, friction_angle: 25, young: 20.0e6, poisson: 0.2}
  water_table: [[0, 3.0], [8, 3.0], [14, 6.0], [24.0, 6.0]]

source: {plugin: numba-dem, rmin: 0.083, rmax: 0.167, density: 2229.0, bond_rule: cohesion, bond_factor: 6.0, friction: 0.3, rolling_friction: 0.3}

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [6.47, 10.47, 0.417], y: [8.20, 11.55, 0.417]}
  radii: {range: [5.31, 7.81, 0.50]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: janbu}
  - {plugin: spencer}
  - {plugin: morgenstern-price}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/cases/water-table-45, figures: false}
