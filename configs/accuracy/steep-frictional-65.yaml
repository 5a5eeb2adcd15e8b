# Accuracy suite, validation part (VALIDATION): steep, frictional and cohesive.
# H = 8 m, β = 65°, φ = 30°, c/(γH) = 0.1; run by benchmarks/accuracy_suite.py
# (docs/validation.md, "Accuracy suite"); alone:  geoslope run configs/accuracy/steep-frictional-65.yaml
# Theory and LEM on this scene (geoslope_lem, 50 slices, own search): log-spiral upper bound
# (Chen 1975 toe mechanism, strength reduced by F as Michalowski 2002) 1.164; Bishop 1.146
# (centre (4.92, 12.47), r 9.15); Spencer 1.192; Bishop's minimum over this grid 1.148.
# Particles: radii rmin-rmax = (2/3-4/3)·r̄, H/r̄ = 80 (paper case 80; r̄ larger where the
# domain would need more than ≈ 5,000); density 2229 kg/m³ = 2170 · γ / 18.5 kN/m³ as in the paper case.
# Grid: centres H/24 apart within ±0.4 H of the LEM critical centre (not below the crest),
# radii H/20 apart within ±0.25 H of its radius; ≈ 1422 circles cut the slope.
title: "validation: steep-frictional-65 (H 8 m, 65°, c 15.2 kPa, φ 30°)"
seed: 1

scene:
  height: 8
  angle: 65
  toe: [8.4, 4]
  width: 23.5
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 15.2e3, friction_angle: 30, young: 20.0e6, poisson: 0.2}

source:
  plugin: numba-dem
  rmin: 0.0669
  rmax: 0.1337
  density: 2229.0
  kn: 1.0e8
  ks: 2.0e7
  friction: 0.45
  rolling_friction: 0.45   # φ = 30°: disks without rolling resistance top out at φ ≈ 22–27°;
                          # the calibration keeps μ_r / μp (docs/calibration.md)
  calibrate: true        # kn, μp and NBS = SBS from virtual biaxial tests (docs/calibration.md)
  calibration: {on_miss: closest}   # a miss is flagged (met: false), not fatal
  bond_friction: 1.0     # bond shear strength SBS + 1.0·Fn: plain contact bonds break in
                         # shear under this slope's confinement (83 % did, φ 35°)

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [1.72, 8.12, 0.333], y: [12.0, 15.67, 0.333]}
  radii: {range: [7.15, 11.15, 0.4]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: spencer}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/accuracy/steep-frictional-65, figures: true, dpi: 150}
