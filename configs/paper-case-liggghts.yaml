# The paper case (configs/paper-case.yaml) with the packing made by LIGGGHTS on MPI ranks:
# the same scene, graph, surfaces and method, compared with limit equilibrium (docs/liggghts.md,
# "Parity with numba-dem").  Run:  geoslope run configs/paper-case-liggghts.yaml
# (`--set source.plugin=liggghts-run` on configs/paper-case.yaml alone is refused:
#  "source.calibrate: unknown key": liggghts-run has no virtual-lab calibration)
title: "Paper case: H = 6 m, 60°, c = 20 kPa, φ = 15°"
seed: 1

scene:
  height: 6.0            # m
  angle: 60.0            # degrees
  toe: [4.0, 3.0]        # m; the slope faces -x
  width: 16.0            # m; domain x in [0, 16]
  base: 0.0              # m; foundation down to y = 0
  material: {unit_weight: 18.5e3, cohesion: 20.0e3, friction_angle: 15.0, young: 20.0e6, poisson: 0.2}

source:
  plugin: liggghts-run   # the one key that differs from configs/paper-case.yaml's source:
                         # LIGGGHTS writes, settles and cuts the packing (docs/liggghts.md);
                         # bonds by the cohesion rule at import (LIGGGHTS-PUBLIC has none)
  rmin: 0.05
  rmax: 0.1
  density: 2170.0
  ranks: 2               # mpirun -np 2; default: the thread budget

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [2.0, 8.0, 0.2], y: [9.0, 13.0, 0.2]}   # [min, max, step] (m)
  radii: {through_toe: true, extra: 10, step: 0.25}     # the toe circle and 10 larger ones

sequences: {band: 3.0}

# The graph method: Mohr–Coulomb weights on the packing's contact forces (docs/method.md §5);
# `method: paper` is the paper's method read literally, for comparison.
method: mohr-coulomb
reduction: {start: 0.5, step: 0.01, stop: 5.0, tolerance: 0.001}

references:
  - {plugin: bishop}
  - {plugin: janbu}
  - {plugin: spencer}
# (the DEM references rerun numba-dem on the packing: they belong to configs/paper-case.yaml)

# overlay: the reference drawn dashed with the graph's critical circle (the paper's Janbu)
outputs: {dir: results/paper-case-liggghts, figures: true, dpi: 150, overlay: janbu}
