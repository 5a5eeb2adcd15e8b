# Known case (issue 29, item 3): a purely cohesive (φ = 0) vertical cut, docs/validation.md
# "Known cases", "A purely cohesive cut". The material: the paper case's calibration at
# 8f9941d (kn, μp, S) with radii and bonds × λ = 8/3 (H / r̄ = 20), settled and trimmed with
# μp = 0.2029 (a frictionless packing does not settle), bonded, then made frictionless
# (layers: μp = μ_r = 0), so that only the bonds carry shear. Its c is measured by biaxial
# tests of the same material at the cut's own confinement, 0.05–1.5 × γH/2
# (benchmarks/known_cases.py, `cohesive_strength`): seed 1 gives (σ1 − σ3) / 2 = 18.3–31.7
# kPa, mean 25.0 kPa (each specimen bonded at its σ3: not flat, φ 10° ± 0.8°);
# scene.material.cohesion is that mean (for the LEM references and the plausibility
# checks). Known FS: Ns c / (γ H), Ns = 3.83 (vertical cut, φ = 0: the circle / log-spiral
# upper bound, Taylor 1948, Chen 1975); strength reduction (bonds / F) and gravity
# increase (γ × F) would give the same F for a φ = 0 material.
title: "known: cohesive-cut-90 (H 4 m, 90°, φ = 0 bonded disks)"
seed: 1

scene:
  height: 4.0
  angle: 90
  toe: [2.0, 1.1]
  width: 12.0
  base: 0.0
  material: {unit_weight: 18.5e3, cohesion: 25.0e3, friction_angle: 0.0, young: 15.0e6,
             poisson: 0.2}

source: {plugin: numba-dem, rmin: 0.133333, rmax: 0.266667, density: 2170,
         kn: 9.98644e+07, ks: 1.99729e+07, wall_kn: 9.98644e+07, wall_ks: 1.99729e+07,
         friction: 0.202909, rolling_friction: 0,
         bond_rule: given, nbs: 31496.2, sbs: 31496.2,
         layers: {soil: {friction: 0.0, rolling_friction: 0.0}}}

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

outputs: {dir: results/known/cohesive-cut-90, figures: false}
