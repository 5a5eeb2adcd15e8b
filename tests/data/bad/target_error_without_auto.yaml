seed: 1
target_error: 0.02
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}
source: {plugin: state-file, path: ../slope_small.h5}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [3.0, 5.5, 0.5]}
  radii: {through_toe: true, extra: 4, step: 0.3}
# ---- what is wrong, and what the error must say ----
# target_error has no effect with resolution: full
# expect: target_error
# expect: resolution: auto
