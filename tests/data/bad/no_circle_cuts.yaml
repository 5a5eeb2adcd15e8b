seed: 1
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0}
source: {plugin: state-file, path: ../slope_small.h5}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [3.0, 5.5, 0.5]}
  radii: [0.05, 0.1]
# ---- what is wrong, and what the error must say ----
# circles too small to reach the ground
# expect: surfaces
# expect: no circle of the grid cuts the slope
