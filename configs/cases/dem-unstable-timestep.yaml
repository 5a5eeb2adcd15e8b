# A DEM time step 8 × too large (dt_safety 2.4, stable below ≈ 0.5 for these contacts): the
# packing cannot reach equilibrium. The source must fail or flag the slope with the setting
# named and what it measured, the packing saved; no method may score it.
# Run by benchmarks/failing_methods.py (docs/validation.md, "Where methods fail").
title: "case: dem-unstable-timestep"
seed: 1

scene:
  height: 5.0
  angle: 80
  toe: [8.0, 3.0]
  width: 19.9
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 28000, friction_angle: 5, young: 20.0e6, poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.083, rmax: 0.167, density: 2229.0, bond_rule: cohesion, bond_factor: 3.0, dt_safety: 2.4}

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [4.29, 8.29, 0.417], y: [8.20, 11.15, 0.417]}
  radii: {range: [5.13, 7.63, 0.50]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: janbu}
  - {plugin: spencer}
  - {plugin: morgenstern-price}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/cases/dem-unstable-timestep, figures: false}
