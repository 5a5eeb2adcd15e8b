# The steep cohesive slope with the slice methods' iteration cap cut to 3: Spencer and
# Morgenstern–Price stop before their tolerance on most circles (flag no_convergence). Their
# FS there must be NaN with the count, never the last iterate.
# Run by benchmarks/failing_methods.py (docs/validation.md, "Where methods fail").
title: "case: lem-no-convergence"
seed: 1

scene:
  height: 5.0
  angle: 80
  toe: [8.0, 3.0]
  width: 19.9
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 28000, friction_angle: 5, young: 20.0e6, poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.083, rmax: 0.167, density: 2229.0, bond_rule: cohesion, bond_factor: 3.0}

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [4.29, 8.29, 0.417], y: [8.20, 11.15, 0.417]}
  radii: {range: [5.13, 7.63, 0.50]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: janbu}
  - {plugin: spencer, max_iterations: 3}
  - {plugin: morgenstern-price, max_iterations: 3}
  - {plugin: log-spiral}

outputs: {dir: results/cases/lem-no-convergence, figures: false}
