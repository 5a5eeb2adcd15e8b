# ACADS 3(a) on a DEM packing: the graph-native noncircular search (`graph-path`) on a thin
# weak seam with a published FS (docs/validation.md, "Weak seam: ACADS 3(a) on a DEM
# packing"; benchmarks/weak_seam.py). Scene of configs/acads-3a-weak-seam.yaml (2H:1V,
# 12.25 m high, soil c′ 28.5 kPa, φ′ 20°, over a 0.5 m seam c′ 0, φ′ 10° at y 26.5–27 m;
# referee FS 1.24–1.27, best circle ≈ 1.50), truncated to where the mechanism runs: x 30–80
# (toe at 43, crest at 67.5), base y = 24 (2.5 m under the seam). ≈ 5,500 disks.
# The graph method takes c and tanφ from the layer at each contact (docs/method.md §5b), so
# the packing only has to carry the stresses the material can: bonds by the factor rule
# (3 c ℓ) with bond_friction = tan 20° (a bond's shear strength grows with compression as
# the soil's does; 1.0 lets the soil carry stresses above its strength, and the search finds
# them), the seam unbonded (c = 0) with μp 0.035, μ_r 0 (the unbonded packing's φ ≈ 10° by
# biaxial tests at σ3 50–200 kPa: μp 0.03 → 7.3° / 9.7°, 0.04 → 11.8° / 10.6°, seeds 3 / 5). The seam is
# 1.7 mean diameters thick (warned about). Not under configs/cases/: failing_methods.py
# compares each case there with Bishop's circle; here the reference is the published
# noncircular FS.
title: "ACADS 3(a) on a DEM packing"
seed: 1

scene:
  height: 12.25
  angle: 26.565051177
  toe: [43.0, 27.75]
  width: 80.0
  base: 24.0
  ground: [[30.0, 27.75], [43.0, 27.75], [67.5, 40.0], [80.0, 40.0]]
  material: {unit_weight: 18.84e3, cohesion: 28500, friction_angle: 20}
  weak_layer:
    thickness: 0.5
    elevation: 27.0
    dip: 0
    material: {unit_weight: 18.84e3, cohesion: 0, friction_angle: 10}
  water_table: [[30.0, 26.5], [80.0, 26.5]]

source:
  plugin: numba-dem
  rmin: 0.1
  rmax: 0.2
  kn: 1.0e8
  ks: 2.0e7
  wall_kn: 1.0e8
  wall_ks: 2.0e7
  friction: 0.3
  rolling_friction: 0.3
  calibrate: true
  calibration: {on_miss: closest}
  bond_friction: 0.364
  layers: {seam: {friction: 0.035, rolling_friction: 0.0}}

graph: {plugin: void-cells}

surfaces: {plugin: graph-path}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: spencer, noncircular: true}
  - {plugin: morgenstern-price, noncircular: true}

outputs: {dir: results/acads-3a-dem-calibrated, figures: true}
