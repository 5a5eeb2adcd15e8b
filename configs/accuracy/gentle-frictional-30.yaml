# Accuracy suite, validation part (VALIDATION): gentle, nearly cohesionless, high friction.
# H = 8 m, β = 30°, φ = 35°, c/(γH) = 0.02; run by benchmarks/accuracy_suite.py
# (docs/validation.md, "Accuracy suite"); alone:  geoslope run configs/accuracy/gentle-frictional-30.yaml
# Theory and LEM on this scene (geoslope_lem, 50 slices, own search): log-spiral upper bound
# (Chen 1975 toe mechanism, strength reduced by F as Michalowski 2002) 1.609; Bishop 1.611
# (centre (6.65, 25.14), r 21.24); Spencer 1.609; Bishop's minimum over this grid 1.617.
# Particles: radii rmin-rmax = (2/3-4/3)·r̄, H/r̄ = 67 (paper case 80; r̄ larger where the
# domain would need more than ≈ 5,000); density 2229 kg/m³ = 2170 · γ / 18.5 kN/m³ as in the paper case.
# Grid: centres H/24 apart within ±0.4 H of the LEM critical centre (not below the crest),
# radii H/20 apart within ±0.25 H of its radius; ≈ 1709 circles cut the slope.
title: "validation: gentle-frictional-30 (H 8 m, 30°, c 3.04 kPa, φ 35°)"
seed: 1

scene:
  height: 8
  angle: 30
  toe: [8.7, 4]
  width: 33.9
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 3.04e3, friction_angle: 35, young: 20.0e6, poisson: 0.2}

source:
  plugin: numba-dem
  rmin: 0.0794
  rmax: 0.1588
  density: 2229.0
  kn: 1.0e8
  ks: 2.0e7
  friction: 0.65
  rolling_friction: 0.65   # φ = 35°: disks without rolling resistance top out at φ ≈ 22–27°;
                          # the calibration keeps μ_r / μp (docs/calibration.md)
  calibrate: true        # kn, μp and NBS = SBS from virtual biaxial tests (docs/calibration.md)
  calibration: {on_miss: closest}   # a miss is flagged (met: false), not fatal
  bond_friction: 1.0     # bond shear strength SBS + 1.0·Fn: plain contact bonds break in
                         # shear under this slope's confinement (83 % did, φ 35°)

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [3.45, 9.85, 0.333], y: [22.74, 28.34, 0.333]}
  radii: {range: [19.24, 23.24, 0.4]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: spencer}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/accuracy/gentle-frictional-30, figures: true, dpi: 150}
