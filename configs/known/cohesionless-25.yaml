# Known case (issue 29, item 3): a cohesionless slope, FS = tan φ / tan β (planar failure
# along the face, the infinite slope's). No bonds; μp = μ_r = 0.5 so that the disks stand
# at 25° (docs/calibration.md, "Rolling resistance"). The known FS uses the φ that biaxial
# tests of these same unbonded micro parameters measure at the slope's stresses (secant,
# c = 0; the friction map's specimens), not scene.material's φ: benchmarks/known_cases.py
# measures it (docs/validation.md, "Known cases"). scene.material.friction_angle (35°) is
# only what the slice methods use. H / r̄ = 20 as written (r̄ = 0.2 m); H / r̄ 20 is too
# coarse for the DEM references (docs/validation.md): compare H / r̄ 30 and 40
# (benchmarks/known_cases.py --sizes 30 40).
title: "known: cohesionless-25 (H 4 m, 25°, c 0, unbonded disks μp = μ_r = 0.5)"
seed: 1

scene:
  height: 4.0
  angle: 25
  toe: [3.0, 1.1]
  width: 16.6
  base: 0.0
  material: {unit_weight: 19e3, cohesion: 0, friction_angle: 35, young: 20.0e6, poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.13333, rmax: 0.26667, density: 2229.0, bond_rule: none,
         friction: 0.5, rolling_friction: 0.5}

graph: {plugin: void-cells}

surfaces:
  plugin: circular
  centers: {x: [2.0, 12.0, 1.0], y: [8.0, 20.0, 1.0]}
  radii: {range: [5.0, 18.0, 1.0]}

sequences: {band: 3.0}

references:
  - {plugin: log-spiral}
  - {plugin: dem-strength-reduction, transit_times: 24}   # docs/validation.md "Known cases"
  - {plugin: dem-gravity-increase, transit_times: 24}

outputs: {dir: results/known/cohesionless-25, figures: false}
