# A packing computed by LIGGGHTS, imported and analysed like the Numba DEM's (docs/liggghts.md).
# The dumps in configs/liggghts/ come from
#   cd configs/liggghts && stdbuf -o0 liggghts -in slope.in \
#     -var W 8 -var tx 2 -var ty 1.5 -var H 3 -var angle 45 -var maxchunks 60
#   gzip -9 atoms.dump pairs.dump
# (about 1060 disks, r = 0.05-0.1 m); the scene below is the slope that script built.
seed: 1
title: LIGGGHTS import - 3 m slope at 45 degrees
scene:
  height: 3.0
  angle: 45.0
  toe: [2.0, 1.5]
  width: 8.0
  # the packing's own bulk unit weight (sum of m g over the soil area: 16.37 kN/m3, not the
  # default 18.5): Bishop must carry the load the contact forces carry (docs/liggghts.md §3)
  material: {cohesion: 5000.0, unit_weight: 16.37e3}   # c / (gamma H) = 0.10
source:
  plugin: liggghts
  atoms: liggghts/atoms.dump.gz
  pairs: liggghts/pairs.dump.gz
  script: liggghts/slope.in     # units si, fix gravity, the pair/gran/local keywords
  bonds: cohesion               # NBS = SBS = c * thickness * l (docs/method.md §1)
graph: {plugin: void-cells}
surfaces:
  plugin: circular
  centers: {x: [0.5, 5.0, 0.5], y: [4.0, 8.0, 0.5]}
  radii: {through_toe: true, extra: 4, step: 0.5}
method: mohr-coulomb            # the default method (docs/method.md §5), as everywhere
references: [{plugin: bishop}]  # limit equilibrium on the same scene, for comparison
outputs: {dir: results/liggghts-import}
