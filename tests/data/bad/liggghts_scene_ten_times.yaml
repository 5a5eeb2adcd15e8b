seed: 1
scene: {height: 6.0, angle: 60.0, toe: [5.0, 3.0], width: 15.0}
source:
  plugin: liggghts
  atoms: files/atoms.dump
  pairs: files/pairs.dump
  script: files/in.slope
surfaces:
  plugin: circular
  centers: {x: [2.0, 10.0, 1.0], y: [9.0, 16.0, 1.0]}
  radii: {through_toe: true, extra: 3, step: 0.5}
# ---- what is wrong, and what the error must say ----
# a scene ten times the packing
# expect: atoms.dump: the packing spans
# expect: times; give the scene of the packing
