seed: 1
scene: {height: 2.0, angle: 60.0, toe: [1.5, 0.2], width: 9.0}
source: {plugin: numba-dem, rmin: 0.05, rmax: 0.1}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [2.2, 4.7, 0.5]}
  radii: {through_toe: true, extra: 4, step: 0.3}
# ---- what is wrong, and what the error must say ----
# no soil under the toe for the particles
# expect: scene.toe
# expect: soil below the toe
