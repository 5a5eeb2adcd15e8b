seed: 1
scene: &scene {height: 2.0, angle: 60.0, toe: [1.5, 1.0], width: 9.0, again: *scene}
source: {plugin: state-file, path: ../slope_small.h5}
# ---- what is wrong, and what the error must say ----
# an anchor whose node refers to itself: a recursive structure (was a RecursionError)
# expect: line 2
# expect: the alias *scene refers to its own anchor &scene
