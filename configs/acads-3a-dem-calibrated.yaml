# ACADS 3(a) on a calibrated DEM packing: configs/acads-3a-dem.yaml (same scene, radii,
# graph, search and references; see there) with the soil's bonds, particle friction and
# stiffness found by virtual biaxial tests (`calibrate: true`, docs/calibration.md) so that
# the packing's peak c, φ and E are the soil's (28.5 kPa, 20°, the scene's 20 MPa) instead
# of the factor rule's 3 c ℓ (docs/validation.md, "Weak seam: ACADS 3(a) on a DEM packing";
# benchmarks/weak_seam.py --config configs/acads-3a-dem-calibrated.yaml). The seam (c = 0)
# is not calibrated: no bonds and its own μp 0.035, μ_r 0 from `layers` (φ ≈ 10°, as in
# configs/acads-3a-dem.yaml). bond_friction tan 20° as there (part of the calibrated
# micro parameters). Starting point kn 1.19e8 N/m, μp = μ_r 0.05: the calibration's own
# result from the factor-rule study's start (kn 1e8, μp = μ_r 0.3), which missed after 12
# iterations (c 29.5 kPa, φ 21.2°) on a specimen consolidated at μp 0.3, far looser than
# the slope packed at its μp 0.05; from this start the specimen is consolidated at about
# the slope's μp and the calibration meets its targets in 3 iterations (cached in
# ~/.cache/geoslope/calibration; ≈ 4 min on 2 cores the first time).
# One packing's graph-path FS is partly that packing's; run it as an ensemble for the
# held-out estimate (docs/sweeps.md, "Held-out packings"):
#   geoslope run configs/acads-3a-dem-calibrated.yaml --set seeds=5
title: "ACADS 3(a) on a calibrated DEM packing"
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
  kn: 1.19e8
  ks: 2.38e7
  wall_kn: 1.0e8
  wall_ks: 2.0e7
  friction: 0.05
  rolling_friction: 0.05
  calibrate: true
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
