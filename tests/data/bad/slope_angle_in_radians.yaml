seed: 1
scene: {height: 2.0, angle: 1.047, toe: [1.5, 1.0], width: 9.0}
source: {plugin: state-file, path: ../slope_small.h5}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [3.0, 5.5, 0.5]}
  radii: {through_toe: true, extra: 4, step: 0.3}
# ---- what is wrong, and what the error must say ----
# the slope angle 60° given in radians
# expect: scene.angle
# expect: degrees expected
