seed: 1
scene: {height: .nan, angle: 60.0, toe: [1.5, 1.0], width: 9.0}
source: {plugin: numba-dem, kn: .inf, rmaxx: 0.1}
surfaces:
  plugin: circular
  centers: {x: [0.5, 3.0, 0.5], y: [3.0, 5.5, 0.5]}
  radii: {through_toe: true, extra: 4, step: 0.3}
# ---- what is wrong, and what the error must say ----
# a core error and two plugin errors: all three reported at once
# expect: 3 error(s) in the study
# expect: line 2: scene.height: Input should be a finite number
# expect: line 3: source.kn: Input should be a finite number
# expect: line 3: source.rmaxx: unknown key; did you mean 'rmax'?
