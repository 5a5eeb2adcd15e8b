# Known case (issue 29, item 3): a c–φ slope with a published FS found without slices:
# Griffiths & Lane (1999, Géotechnique 49(3)) example 1, 2:1 (26.57°), c'/(γH) = 0.05,
# φ' = 20°: finite-element strength reduction FS 1.40 (Bishop & Morgenstern's charts 1.38;
# the log-spiral upper bound 1.368; docs/lem-verification.md, case 2). H = 10 m, a 3 m
# foundation (the critical mechanism is a toe one). ACADS 1(a) (referee 1.00) is not used:
# at FS 1.00 its packing would have to stand at its limit once its face walls go.
# Micro parameters: calibrated at each particle size (calibrate: true, as the suite's
# configs/accuracy/griffiths-lane-1.yaml from the same start), so that `reduce: macro` of
# the DEM strength reduction can run on it; H / r̄ = 20 as written. Calibrated at H / r̄ 20
# on 23 Dec 2026: 3 iterations, 232 s of wall at load ~8 (c 10.3 kPa, φ 20.3°, E 19.7 MPa;
# cached). The trials run 24 transit times (docs/validation.md, "Known cases").
title: "known: griffiths-lane-1 (H 10 m, 26.57°, c 10 kPa, φ 20°)"
seed: 1

scene:
  height: 10
  angle: 26.5651
  toe: [4.0, 3.0]
  width: 34.0
  base: 0.0
  material: {unit_weight: 20e3, cohesion: 10e3, friction_angle: 20, young: 20.0e6, poisson: 0.2}

source:
  plugin: numba-dem
  rmin: 0.33333
  rmax: 0.66667
  density: 2346.0
  kn: 1.0e8
  ks: 2.0e7
  friction: 0.2
  rolling_friction: 0.2   # φ = 20°: the calibration keeps μ_r / μp (docs/calibration.md)
  calibrate: true
  calibration: {on_miss: closest}   # a miss is flagged (met: false), not fatal

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [6.0, 16.0, 1.0], y: [18.0, 30.0, 1.0]}
  radii: {range: [14.0, 28.0, 1.0]}

sequences: {band: 3.0}

references:
  - {plugin: bishop}
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction, transit_times: 24}   # docs/validation.md "Known cases"
  - {plugin: dem-gravity-increase, transit_times: 24}

outputs: {dir: results/known/griffiths-lane-1, figures: false}
