# c = 0: the critical surface is the face itself, FS = tanφ / tanβ = 1.502 (infinite slope).
# Circles approach it from above as they flatten; a packing scores only surfaces deeper than a
# few particles. No bonds; particle and rolling friction 0.5 so that the disks stand at 25°.
# Run by benchmarks/failing_methods.py (docs/validation.md, "Where methods fail").
title: "case: cohesionless-infinite-25"
seed: 1

scene:
  height: 5.0
  angle: 25
  toe: [8.0, 3.0]
  width: 29.7
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 0, friction_angle: 35, young: 20.0e6, poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.083, rmax: 0.167, density: 2229.0, bond_rule: none, friction: 0.5, rolling_friction: 0.5}

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [0.0, 12.0, 1.0], y: [12.0, 30.0, 1.0]}
  radii: {range: [10.0, 26.0, 1.0]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: janbu}
  - {plugin: spencer}
  - {plugin: morgenstern-price}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/cases/cohesionless-infinite-25, figures: false}
