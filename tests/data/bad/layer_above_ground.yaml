seed: 1
scene: {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0, layers: [{top: [[0, 3.5], [9, 3.5]], material: {cohesion: 5000}}]}
source: {plugin: state-file, path: ../slope_small.h5}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [3.0, 5.5, 0.5]}
  radii: {through_toe: true, extra: 4, step: 0.3}
# ---- what is wrong, and what the error must say ----
# a layer boundary at y = 3.5, above the ground everywhere
# expect: scene.layers.0.top
# expect: above the ground
