# Bonds a tenth of the factor rule's (bond_factor 0.3): the slope reaches equilibrium only
# after it has collapsed once its face walls go. The study must stop with the measured
# collapse (bonds broken, displacement) and the packing saved; the LEM still answers.
# Run by benchmarks/failing_methods.py (docs/validation.md, "Where methods fail").
title: "case: dem-collapse-weak-bonds"
seed: 1

scene:
  height: 5.0
  angle: 80
  toe: [8.0, 3.0]
  width: 19.9
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 28000, friction_angle: 5, young: 20.0e6, poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.083, rmax: 0.167, density: 2229.0, bond_rule: cohesion, bond_factor: 0.3}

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

outputs: {dir: results/cases/dem-collapse-weak-bonds, figures: false}
