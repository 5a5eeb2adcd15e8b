# The paper's case (docs/validation.md): a 6 m, 60° cohesive slope of ≈5,000 bonded disks,
# built and settled by the Numba DEM, analysed by the graph method, compared with
# limit equilibrium.  Run:  geoslope run configs/paper-case.yaml -o results/paper-case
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
  plugin: numba-dem      # radius expansion, settle, bond, remove face walls, cycle to equilibrium
  rmin: 0.05
  rmax: 0.1
  density: 2170.0
  calibrate: true        # kn (ks/kn = 0.2 kept), μp and NBS = SBS from virtual biaxial tests so
                         # that the packing's c, φ, E are the material's within 5 %, started from
                         # the table of earlier calibrations (docs/calibration.md; shipped with
                         # the plugin, else cached). The factor rule instead: calibrate: false,
                         # bond_rule: cohesion, bond_factor: 3.0 (kn 2e7, ks 0.4e7, friction 0.1)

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
  - {plugin: dem-strength-reduction}    # the paper: slides at 72 % strength (FS ≈ 1.39)
  - {plugin: dem-gravity-increase}

# overlay: the reference drawn dashed with the graph's critical circle (the paper's Janbu)
outputs: {dir: results/paper-case, figures: true, dpi: 150, overlay: janbu}
