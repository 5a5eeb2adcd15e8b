seed: 1
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}
source: {plugin: state-file, path: ../slope_small.h5}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [0.1, 0.6, 0.1]}
  radii: {through_toe: true, extra: 4, step: 0.3}
# ---- what is wrong, and what the error must say ----
# every circle centre below the ground (failed after 11 s of DEM)
# expect: line 4: surfaces
# expect: all 36 centres lie below the ground
