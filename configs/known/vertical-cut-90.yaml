# Known case (issue 29, item 3): a cohesive vertical cut. Taylor's φ = 0 chart (γ H_cr / c =
# 3.83 for a vertical cut, 1 / 0.191 at 60°) is not reached here: the calibration refuses a
# φ = 0 target (bonded disks sheared with μp = 0 do give φ ≈ 0 at the peak, docs/
# validation.md "Known cases"). The closest right thing: a calibrated material of low φ
# cut vertically, and
# the known FS of that c, φ: the log-spiral upper bound (Chen 1975, geoslope_lem.logspiral,
# tests/lem/test_theory.py) for the c, φ its calibration reached; benchmarks/known_cases.py
# computes it (1.269 for c 19.83 kPa, φ 14.87°). The material is the paper case's
# (configs/paper-case.yaml, calibration cached: c 19.83 kPa, φ 14.87°, E 19.57 MPa); the
# φ = 5° material of configs/accuracy/steep-cohesive-75.yaml was not calibrated in time.
# Micro parameters: that calibration's (geoslope_dem.lab.calibration.with_micro), radii and
# bonds × λ = 8/3 (H / r̄ = 20 here): a 2D disk packing scaled by λ with bonds ∝ λ has the
# same c, φ, E (docs/calibration.md, "Graded packings"). γH = 74 kPa: the calibration's σ3
# (14–83 kPa) cover this cut's stresses.
title: "known: vertical-cut-90 (H 4 m, 90°, the paper case's calibrated material)"
seed: 1

scene:
  height: 4.0
  angle: 90
  toe: [2.0, 1.1]
  width: 12.0
  base: 0.0
  material: {unit_weight: 18.5e3, cohesion: 20.0e3, friction_angle: 15.0, young: 20.0e6,
             poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.133333, rmax: 0.266667, density: 2170,
         kn: 9.98644e+07, ks: 1.99729e+07, wall_kn: 9.98644e+07, wall_ks: 1.99729e+07,
         friction: 0.202909, rolling_friction: 0,
         bond_rule: given, nbs: 31496.2, sbs: 31496.2}

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [-2.0, 4.0, 0.5], y: [6.0, 10.0, 0.5]}
  radii: {range: [3.0, 9.0, 0.5]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction}
  - {plugin: dem-gravity-increase}

outputs: {dir: results/known/vertical-cut-90, figures: false}
