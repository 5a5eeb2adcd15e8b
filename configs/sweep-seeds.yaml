# The paper's case (configs/paper-case.yaml) over 8 DEM seeds × 4 softening laws: 32 cases,
# run as a sweep on Dask (docs/sweeps.md). The 4 cases of a seed differ only after the source
# stage, so each seed's packing is made once and shared through the state-file source.
# Method mohr-coulomb (docs/method.md §5): the softening law scales the friction of a
# yielded contact, not its residual cohesion (docs/softening.md).
#   geoslope sweep configs/sweep-seeds.yaml -o results/sweep-seeds        (workers = cores)
#   geoslope sweep configs/sweep-seeds.yaml --scheduler tcp://HOST:8786   (an existing cluster)
# Re-running skips the finished cases. summary.csv: one row a case; ensemble.csv: FS mean ± sd
# over the seeds, per softening law.
title: "Paper case over seeds and softening laws"
seed: 1

scene:
  height: 6.0
  angle: 60.0
  toe: [4.0, 3.0]
  width: 16.0
  base: 0.0
  material: {unit_weight: 18.5e3, cohesion: 20.0e3, friction_angle: 15.0, young: 20.0e6, poisson: 0.2}

source:
  plugin: numba-dem
  rmin: 0.05
  rmax: 0.1
  density: 2170.0
  kn: 2.0e7
  ks: 0.4e7
  friction: 0.1
  bond_rule: cohesion
  bond_factor: 3.0

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [2.0, 8.0, 0.2], y: [9.0, 13.0, 0.2]}
  radii: {through_toe: true, extra: 10, step: 0.25}

sequences: {band: 3.0}

method: mohr-coulomb
reduction: {start: 0.5, step: 0.01, stop: 5.0, tolerance: 0.001}

# the fast limit-equilibrium references (the paper's Janbu FS is 1.3); the DEM reference
# methods take a minute or more a case: run them with configs/paper-case.yaml
references:
  - {plugin: janbu}
  - {plugin: spencer}

outputs: {dir: results/sweep-seeds, figures: false}   # figures: true adds ~10 s a case

sweep:
  seeds: 8                       # seeds 1..8
  variants:
    none: {softening: {plugin: none}}
    half-angle: {softening: {plugin: half-angle}}
    residual-0.5: {softening: {plugin: residual-ratio, ratio: 0.5}}
    exponential: {softening: {plugin: exponential, residual: 0.5, decay: 0.3}}
