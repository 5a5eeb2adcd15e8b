# Accuracy suite, calibration part (CALIBRATION): a mid-range frictional-cohesive slope.
# H = 8 m, β = 45°, φ = 25°, c/(γH) = 0.08; run by benchmarks/accuracy_suite.py
# (docs/validation.md, "Accuracy suite"); alone:  geoslope run configs/accuracy/frictional-45.yaml
# Theory and LEM on this scene (geoslope_lem, 50 slices, own search): log-spiral upper bound
# (Chen 1975 toe mechanism, strength reduced by F as Michalowski 2002) 1.287; Bishop 1.285
# (centre (5.56, 16.85), r 12.96); Spencer 1.281; Bishop's minimum over this grid 1.289.
# Particles: radii rmin-rmax = (2/3-4/3)·r̄, H/r̄ = 74 (paper case 80; r̄ larger where the
# domain would need more than ≈ 5,000); density 2229 kg/m³ = 2170 · γ / 18.5 kN/m³ as in the paper case.
# Grid: centres H/24 apart within ±0.4 H of the LEM critical centre (not below the crest),
# radii H/20 apart within ±0.25 H of its radius; ≈ 2162 circles cut the slope.
title: "calibration: frictional-45 (H 8 m, 45°, c 12.16 kPa, φ 25°)"
seed: 1

scene:
  height: 8
  angle: 45
  toe: [7.2, 4]
  width: 26.6
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 12.16e3, friction_angle: 25, young: 20.0e6, poisson: 0.2}

source:
  plugin: numba-dem
  rmin: 0.0717
  rmax: 0.1433
  density: 2229.0
  kn: 1.0e8
  ks: 2.0e7
  friction: 0.3
  rolling_friction: 0.3   # φ = 25°: disks without rolling resistance top out at φ ≈ 22–27°;
                          # the calibration keeps μ_r / μp (docs/calibration.md)
  calibrate: true        # kn, μp and NBS = SBS from virtual biaxial tests (docs/calibration.md)
  calibration: {on_miss: closest}   # a miss is flagged (met: false), not fatal

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [2.36, 8.76, 0.333], y: [14.45, 20.05, 0.333]}
  radii: {range: [10.96, 14.96, 0.4]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: spencer}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/accuracy/frictional-45, figures: true, dpi: 150}
