# Accuracy suite, validation part (VALIDATION): Griffiths & Lane (1999) example 1 (2:1, c'/γH 0.05, φ' 20°): FS 1.38 from Bishop & Morgenstern's charts, FE 1.4 (docs/lem-verification.md, case 2); here on a foundation.
# H = 10 m, β = 26.57°, φ = 20°, c/(γH) = 0.05; run by benchmarks/accuracy_suite.py
# (docs/validation.md, "Accuracy suite"); alone:  geoslope run configs/accuracy/griffiths-lane-1.yaml
# Theory and LEM on this scene (geoslope_lem, 50 slices, own search): log-spiral upper bound
# (Chen 1975 toe mechanism, strength reduced by F as Michalowski 2002) 1.368; Bishop 1.369
# (centre (10.13, 27.76), r 23.02); Spencer 1.366; Bishop's minimum over this grid 1.370.
# Particles: radii rmin-rmax = (2/3-4/3)·r̄, H/r̄ = 67 (paper case 80; r̄ larger where the
# domain would need more than ≈ 5,000); density 2346 kg/m³ = 2170 · γ / 18.5 kN/m³ as in the paper case.
# Grid: centres H/24 apart within ±0.4 H of the LEM critical centre (not below the crest),
# radii H/20 apart within ±0.25 H of its radius; ≈ 2685 circles cut the slope.
title: "validation: griffiths-lane-1 (H 10 m, 26.57°, c 10 kPa, φ 20°)"
seed: 1

scene:
  height: 10
  angle: 26.5651
  toe: [6.7, 5]
  width: 40.9
  base: 0.0
  material: {unit_weight: 20e3, cohesion: 10e3, friction_angle: 20, young: 20.0e6, poisson: 0.2}

source:
  plugin: numba-dem
  rmin: 0.0999
  rmax: 0.1999
  density: 2346.0
  kn: 1.0e8
  ks: 2.0e7
  friction: 0.2
  rolling_friction: 0.2   # φ = 20°: disks without rolling resistance top out at φ ≈ 22–27°;
                          # the calibration keeps μ_r / μp (docs/calibration.md)
  calibrate: true        # kn, μp and NBS = SBS from virtual biaxial tests (docs/calibration.md)
  calibration: {on_miss: closest}   # a miss is flagged (met: false), not fatal

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [6.13, 14.13, 0.417], y: [24.76, 31.76, 0.417]}
  radii: {range: [20.52, 25.52, 0.5]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: spencer}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}

outputs: {dir: results/accuracy/griffiths-lane-1, figures: true, dpi: 150}
