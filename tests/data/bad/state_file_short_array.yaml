seed: 1
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}
source: {plugin: state-file, path: files/state_short_radius.h5}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [3.0, 5.5, 0.5]}
  radii: {through_toe: true, extra: 4, step: 0.3}
# ---- what is wrong, and what the error must say ----
# radius 3 entries shorter than xy
# expect: line 3: source
# expect: state_short_radius.h5: not a valid state: radius: expected shape (1063,)
