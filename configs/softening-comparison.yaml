# The paper's §4.3.3 comparison: the same packing and graph analysed with the peak friction
# after a bond breaks (the paper's main case) and with φ → φ/2 (its "dilatation softening").
# The paper's critical band drops from 1.5–1.75 to 1.25–1.5; its Janbu FS is 1.3.
# Besides the figures it writes variants.csv (each variant against the first, `none`: critical
# FS and its tied surfaces, surfaces that fell / rose / newly slid, ΔFS, vertices per FS band),
# fs_difference.png and fs_vs_parameter.png (the residual-ratio series); a sweep of one law
# parameter alone reads  variants: {softening.ratio: [0.25, 0.5, 0.75, 1.0]}.
#   geoslope run configs/softening-comparison.yaml -o results/softening-comparison
title: "Softening comparison on the paper case"
seed: 1

scene:
  height: 6.0
  angle: 60.0
  toe: [4.0, 3.0]
  width: 16.0
  material: {unit_weight: 18.5e3, cohesion: 20.0e3, friction_angle: 15.0}

source: {plugin: numba-dem, bond_rule: cohesion, bond_factor: 3.0}

# the paper's weights (docs/method.md §5), whose post-break friction the laws soften
method: paper-fixed-point

surfaces:
  plugin: circular
  centers: {x: [2.0, 8.0, 0.2], y: [9.0, 13.0, 0.2]}
  radii: {through_toe: true, extra: 10, step: 0.25}

variants:
  - {name: none, softening: {plugin: none}}
  - {name: half-angle, softening: {plugin: half-angle}}
  - {name: residual-0.25, softening: {plugin: residual-ratio, ratio: 0.25}}
  - {name: residual-0.5, softening: {plugin: residual-ratio, ratio: 0.5}}
  - {name: residual-0.75, softening: {plugin: residual-ratio, ratio: 0.75}}
  - {name: exponential, softening: {plugin: exponential, residual: 0.5, decay: 0.3}}

references:
  - {plugin: janbu}
  - {plugin: bishop}

outputs: {dir: results/softening-comparison}
