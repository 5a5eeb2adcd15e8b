seed: 1
scene: {height: 0.6, angle: 60.0, toe: [0.5, 0.3], width: 1.5}
source:
  plugin: liggghts
  atoms: files/atoms_far_outside.dump
  pairs: files/pairs.dump
  script: files/in.slope
surfaces:
  plugin: circular
  centers: {x: [0.2, 1.0, 0.1], y: [0.9, 1.6, 0.1]}
  radii: {through_toe: true, extra: 3, step: 0.05}
# ---- what is wrong, and what the error must say ----
# 40 particles 100 m right of the 1.5 m domain
# expect: atoms_far_outside.dump: 40 particle(s) lie outside the scene's domain
