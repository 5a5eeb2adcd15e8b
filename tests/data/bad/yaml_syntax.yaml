seed: 1
scene: {height: 2.0
source: {plugin: state-file, path: ../slope_small.h5}
# ---- what is wrong, and what the error must say ----
# an unclosed flow mapping
# expect: line
# expect: YAML syntax error
