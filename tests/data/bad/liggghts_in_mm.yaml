seed: 1
scene: {height: 0.6, angle: 60.0, toe: [0.5, 0.3], width: 1.5}
source:
  plugin: liggghts
  atoms: files/atoms_in_mm.dump
  pairs: files/pairs.dump
  script: files/in.slope
surfaces:
  plugin: circular
  centers: {x: [0.2, 1.0, 0.1], y: [0.9, 1.6, 0.1]}
  radii: {through_toe: true, extra: 3, step: 0.05}
# ---- what is wrong, and what the error must say ----
# dumps written in mm: 1000 times the scene
# expect: atoms_in_mm.dump
# expect: in mm?
