# So gentle and strong that it cannot fail by F = 5: the graph method must say "> 5.0", not a
# number; limit equilibrium finds its FS ≈ 6.3 (Bishop's own search) beyond the graph's F_max.
# Run by benchmarks/failing_methods.py (docs/validation.md, "Where methods fail").
title: "case: gentle-safe-15"
seed: 1

scene:
  height: 5.0
  angle: 15
  toe: [8.0, 3.0]
  width: 37.7
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 40000, friction_angle: 30, young: 20.0e6, poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.083, rmax: 0.167, density: 2229.0, bond_rule: cohesion, bond_factor: 3.0}

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [13.68, 17.68, 0.417], y: [15.30, 19.30, 0.417]}
  radii: {range: [15.93, 18.43, 0.50]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: janbu}
  - {plugin: spencer}
  - {plugin: log-spiral}

outputs: {dir: results/cases/gentle-safe-15, figures: false}
