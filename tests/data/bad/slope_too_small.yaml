seed: 1
scene: {height: 0.2, angle: 60.0, toe: [1.5, 1.0], width: 9.0}
source: {plugin: numba-dem, rmin: 0.05, rmax: 0.05}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [1.2, 2.0, 0.2]}
  radii: {through_toe: true, extra: 4, step: 0.1}
# ---- what is wrong, and what the error must say ----
# a 0.2 m slope of 0.05 m disks
# expect: line 2: scene.height
# expect: too small for particles
