seed: 1
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}
source: {plugin: state-file, path: ../slope_small.h5}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.01], y: [3.0, 5.5, 0.01]}
  radii: {through_toe: true, extra: 6, step: 0.3}
# ---- what is wrong, and what the error must say ----
# ran for minutes with no warning
# expect: line 4: surfaces
# expect: 441,007 trial surfaces
# expect: limits.surfaces = 50,000
