seed: 1
scene: {height: 0.6, angle: 60.0, toe: [0.5, 0.3], width: 1.5}
source:
  plugin: liggghts
  atoms: files/atoms_zero_radius.dump
  pairs: files/pairs.dump
  script: files/in.slope
surfaces:
  plugin: circular
  centers: {x: [0.2, 1.0, 0.1], y: [0.9, 1.6, 0.1]}
  radii: {through_toe: true, extra: 3, step: 0.05}
# ---- what is wrong, and what the error must say ----
# a zero radius
# expect: atoms_zero_radius.dump: line 12: expected radius > 0
