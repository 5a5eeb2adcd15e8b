- seed: 1
- scene: {}
# ---- what is wrong, and what the error must say ----
# a list instead of sections
# expect: expected a mapping of sections
