"""Calibration micro -> macro: bond strength, particle friction and stiffness scale of the
Numba DEM found by virtual biaxial tests (docs/calibration.md).

The unknowns are the contact-bond strength S = NBS = SBS (N), the particle friction μp
and the particle normal stiffness kn (ks / kn kept as given; the walls' stiffnesses are
scaled with kn). The specimen is packed and consolidated with the starting micro
parameters (`geoslope_dem.biaxial.specimens`) and kept, so that every iteration bonds the
same contact network (re-consolidating at every trial makes the macro values chaotic:
a 1e-4 change of kn moved φ by 4°). With ``reconsolidate``, once the targets are met
and kn or μp differ by more than 10 % from those of the consolidation, the specimen is
consolidated again with them and the iteration goes on (on the paper case this does not
settle: each new consolidation moves c, φ, E by 10–25 %, docs/calibration.md). Each
iteration runs `geoslope_dem.biaxial.biaxial` on the specimen and takes a Newton step
on log scales, from x = ln (kn, S, μp) to y = ln (E, t_ref, tan φ), with
t_ref = c cos φ + s_ref sin φ the envelope's strength at s_ref = 1.5 × the mean σ3 (near
the middle of the tested stresses: unlike c, it does not trade off against φ).
The Jacobian is fitted to all iterations so far by ridge regression towards `PRIOR`
(E ∝ kn^0.9, t_ref ∝ S^0.6 μp^0.3, tan φ ∝ μp^1.2, measured on the paper's micro
parameters). The first step is capped at a factor 4 per unknown, later ones at 1.5. It
stops once the peak c, φ and E are all within `tolerance` (relative) of the targets, φ
within max(tolerance × φ, `phi_tolerance`) degrees, and fails with a clear error after
`max_iterations` (``on_miss = "fail"``) or returns the iterate closest to the targets,
marked ``met = False`` and logged as a warning (``"closest"``). The rolling friction μ_r,
if any, follows μp at the run's ratio μ_r / μp (`with_micro`): disks need it above
φ ≈ 22° (docs/calibration.md).

Results are cached as JSON under `cache_dir` (default ``$XDG_CACHE_HOME/geoslope/
calibration`` or ``~/.cache/geoslope/calibration``), named by the SHA-256 of the micro
parameters, lab settings and targets; the file is written under a temporary name and
renamed, so a study pays for its calibration once.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import geoslope
from geoslope_dem.lab.biaxial import Biaxial, biaxial, specimens
from geoslope_dem.slope import SlopeRun, build_slope

if TYPE_CHECKING:
    from geoslope_dem.params import CalibrationParams

log = logging.getLogger("geoslope")

CACHE_VERSION = 3
"""Bump when the lab tests or the iteration change, so old cache files are not reused."""

PRIOR = np.array([[0.9, 0.0, 0.0], [0.0, 0.6, 0.3], [0.0, 0.0, 1.2]])
"""Prior Jacobian d ln (E, t_ref, tan φ) / d ln (kn, S, μp)."""
RIDGE = 0.02
CURVE_POINTS = 500
"""At most this many records of each test's curves are kept (every k-th)."""
"""Weight of `PRIOR` against the iterations in the fitted Jacobian (ln units squared)."""


@dataclass(frozen=True)
class LabSettings:
    """Specimen and iteration settings of the calibration.

    pressures : confining pressures σ3 (Pa). width, height : specimen (m). seed : packing.
    inertial_number, max_strain : biaxial loading (see `geoslope_dem.lab.biaxial`).
    tolerance : relative tolerance on c, φ (degrees) and E. phi_tolerance : φ passes
        within max(tolerance φ, phi_tolerance) (degrees). max_iterations : cap.
    reconsolidate : once the targets are met, consolidate the specimen again with the
        found kn, μp if they differ by > 10 % from the consolidation's, and go on.
    on_miss : after max_iterations without meeting the targets, "fail" (ValueError) or
        "closest" (the iterate of smallest `_misfit`, ``met = False``).
    """

    pressures: tuple[float, ...]
    width: float
    height: float
    seed: int = 1
    inertial_number: float = 1e-4
    max_strain: float = 0.05
    tolerance: float = 0.05
    phi_tolerance: float = 0.5
    max_iterations: int = 12
    reconsolidate: bool = False
    on_miss: str = "fail"


@dataclass(frozen=True)
class Calibration:
    """A calibrated micro parameter set and the macro values its biaxial tests gave.

    kn, ks (N/m), friction (μp), rolling_friction (μ_r), bond (N, NBS = SBS): found. cohesion (Pa),
    friction_angle (deg), young (Pa), poisson: peak macro values reached;
    residual_cohesion (Pa), residual_friction_angle (deg). targets: c (Pa), φ (deg), E (Pa).
    history: one dict per iteration (micro and macro). curves: per test k, arrays
    ``strain_k``, ``sigma1_k``, ``sigma3_k`` (Pa), ``volumetric_k``, compression > 0
    (at most `CURVE_POINTS` records each).
    seconds: wall time of the DEM work. key: cache key. met: the targets were met within
    the tolerances (False: the closest iterate, ``on_miss = "closest"``).
    """

    kn: float
    ks: float
    friction: float
    rolling_friction: float
    bond: float
    cohesion: float
    friction_angle: float
    young: float
    poisson: float
    residual_cohesion: float
    residual_friction_angle: float
    confining: list[float]
    n_particles: int
    targets: dict
    history: list[dict]
    curves: dict
    seconds: float
    key: str
    met: bool = True

    def to_json(self) -> dict:
        """JSON-able dict (curves as lists), as cached."""
        d = dataclasses.asdict(self)
        d["curves"] = {k: np.asarray(v).tolist() for k, v in self.curves.items()}
        return d

    @classmethod
    def from_json(cls, d: dict) -> Calibration:
        """Inverse of `to_json`."""
        d = dict(d)
        d["curves"] = {k: np.asarray(v, float) for k, v in d["curves"].items()}
        return cls(**d)


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/geoslope/calibration``, else ``~/.cache/geoslope/calibration``."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "geoslope" / "calibration"


def cache_key(run: SlopeRun, lab: LabSettings, targets: dict) -> str:
    """SHA-256 of everything the calibration's result depends on."""
    # every particle parameter (the lab's walls are set by `lab.lab_physics`, not the run's)
    micro = {k: v for k, v in dataclasses.asdict(run.physics).items()
             if not k.startswith("wall_")}
    micro.update(rmin=run.rmin, rmax=run.rmax, porosity=run.porosity,
                 thickness=run.thickness, max_steps=run.max_steps)
    # on_miss changes what a miss does, not the iterations: a cached miss is refused later
    settings = {k: v for k, v in dataclasses.asdict(lab).items() if k != "on_miss"}
    blob = json.dumps({"version": CACHE_VERSION, "micro": micro,
                       "lab": settings, "targets": targets}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def _write_atomic(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".partial")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(data, f)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def with_micro(run: SlopeRun, kn: float, friction: float, bond: float) -> SlopeRun:
    """`run` with particle stiffnesses scaled to `kn` (ks / kn and the walls' stiffnesses
    scaled alike), particle friction `friction` (the rolling friction μ_r scaled alike,
    μ_r / μp kept as in `run`; μ_r unchanged if the run's μp is 0) and bonds NBS = SBS =
    `bond` (N)."""
    p = run.physics
    scale = kn / p.kn
    rolling = p.rolling_friction * friction / p.friction if p.friction > 0 \
        else p.rolling_friction
    physics = dataclasses.replace(p, kn=kn, ks=p.ks * scale, wall_kn=p.wall_kn * scale,
                                  wall_ks=p.wall_ks * scale, friction=friction,
                                  rolling_friction=rolling)
    return dataclasses.replace(run, physics=physics, bond_rule="given", nbs=bond, sbs=bond)


def _macro(young: float, cohesion: float, phi: float, s_ref: float) -> np.ndarray:
    """(E, t_ref, tan φ) from E (Pa), c (Pa), φ (deg) and s_ref (Pa)."""
    p = np.radians(phi)
    return np.array([young, cohesion * np.cos(p) + s_ref * np.sin(p), np.tan(p)])


def _jacobian(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """d y / d x fitted to the iterations (k, 3) by ridge regression towards `PRIOR`."""
    dx, dy = xs - xs.mean(axis=0), ys - ys.mean(axis=0)
    jt = np.linalg.solve(dx.T @ dx + RIDGE * np.eye(3), dx.T @ dy + RIDGE * PRIOR.T)
    return jt.T


def calibrate(run: SlopeRun, targets: dict, lab: LabSettings, cache_dir: Path | None = None,
              start_bond: float | None = None) -> Calibration:
    """Find kn, μp and S = NBS = SBS so that the biaxial peak c, φ and E of a `run` packing
    match ``targets = {"cohesion": Pa, "friction_angle": deg, "young": Pa}`` within
    ``lab.tolerance``; cached (see the module docstring). The run's kn, ks, friction are
    the starting point; the bond strength starts at `start_bond` (N), default 2.5 c d̄
    thickness (d̄ the mean diameter).
    """
    for name in ("cohesion", "friction_angle", "young"):
        if not targets.get(name, 0.0) > 0.0:
            raise ValueError(f"calibration target {name}: expected > 0, got {targets.get(name)}")
    key = cache_key(run, lab, targets)
    path = (default_cache_dir() if cache_dir is None else Path(cache_dir)) / f"{key}.json"
    if path.is_file():
        cached = Calibration.from_json(json.loads(path.read_text()))
        if not cached.met and lab.on_miss == "closest":
            log.warning("calibration: the cached calibration %s missed its targets; its "
                        "closest iterate is used (on_miss: closest): c %.4g Pa, φ %.3g°, E "
                        "%.4g Pa for targets c %g Pa, φ %g°, E %g Pa", path, cached.cohesion,
                        cached.friction_angle, cached.young, targets["cohesion"],
                        targets["friction_angle"], targets["young"])
        if cached.met or lab.on_miss == "closest":
            return cached
        raise ValueError(f"calibration: the cached calibration {path} missed its targets "
                         f"(c {cached.cohesion:.4g} Pa, φ {cached.friction_angle:.3g}°, E "
                         f"{cached.young:.4g} Pa); set calibration.on_miss: closest to use "
                         "it, or change the starting micro parameters")
    t0 = time.perf_counter()
    s_ref = 1.5 * float(np.mean(lab.pressures))
    goal = _macro(targets["young"], targets["cohesion"], targets["friction_angle"], s_ref)
    bond0 = 2.5 * targets["cohesion"] * (run.rmin + run.rmax) * run.thickness \
        if start_bond is None else start_bond
    x = np.log([run.physics.kn, bond0, max(run.physics.friction, 0.05)])
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    history: list[dict] = []
    packed_with = x.copy()  # (ln kn, ·, ln μp) the specimens were consolidated with
    consolidated = specimens(run, list(lab.pressures), lab.width, lab.height, lab.seed)
    best = None  # (misfit, kn, μp, S, biaxial result) of the closest iterate so far
    for _ in range(lab.max_iterations):
        kn, bond, mu = np.exp(x)
        res = biaxial(with_micro(run, kn, mu, bond), bond, bond, list(lab.pressures),
                      lab.width, lab.height, lab.seed, consolidated=consolidated,
                      inertial_number=lab.inertial_number, max_strain=lab.max_strain)
        history.append({"kn": kn, "bond": bond, "friction": mu,
                        "rolling_friction": with_micro(run, kn, mu, bond).physics.rolling_friction,
                        "young": res.young,
                        "cohesion": res.peak.cohesion,
                        "friction_angle": res.peak.friction_angle, "poisson": res.poisson,
                        "consolidated_kn": float(np.exp(packed_with[0])),
                        "consolidated_friction": float(np.exp(packed_with[2]))})
        score = _misfit(res, targets, lab)
        if best is None or score < best[0]:
            best = (score, kn, mu, bond, res)
        if score <= 1.0:
            moved = np.abs((x - packed_with)[[0, 2]]) > np.log(1.1)
            if not (lab.reconsolidate and moved.any()):
                result = _result(run, kn, mu, bond, res, targets, history,
                                 time.perf_counter() - t0, key)
                _write_atomic(path, result.to_json())
                return result
            # the contact network depends on kn and μp at consolidation: redo it with these
            packed_with = x.copy()
            consolidated = specimens(with_micro(run, kn, mu, bond), list(lab.pressures),
                                     lab.width, lab.height, lab.seed)
            xs, ys = [], []
            continue
        xs.append(x.copy())
        macro = _macro(res.young, res.peak.cohesion, res.peak.friction_angle, s_ref)
        ys.append(np.log(np.maximum(macro, 1e-3 * goal)))
        step = np.linalg.solve(_jacobian(np.array(xs), np.array(ys)), np.log(goal) - ys[-1])
        cap = np.log(4.0 if len(history) == 1 else 1.5)
        x = x + np.clip(step, -cap, cap)
    last = history[-1]
    if lab.on_miss == "closest":
        score, kn, mu, bond, res = best
        result = dataclasses.replace(
            _result(run, kn, mu, bond, res, targets, history, time.perf_counter() - t0, key),
            met=False)
        _write_atomic(path, result.to_json())
        log.warning("calibration missed its targets after %d iterations; the closest iterate "
                    "(misfit %.2f tolerances): c %.4g Pa, φ %.3g°, E %.4g Pa for targets c %g "
                    "Pa, φ %g°, E %g Pa", lab.max_iterations, score, result.cohesion,
                    result.friction_angle, result.young, targets["cohesion"],
                    targets["friction_angle"], targets["young"])
        return result
    raise ValueError(
        f"calibration: c, φ, E not all within tolerance = {lab.tolerance:g} (φ: "
        f"phi_tolerance = {lab.phi_tolerance:g}°) of the targets "
        f"(c {targets['cohesion']:g} Pa, φ {targets['friction_angle']:g}°, E "
        f"{targets['young']:g} Pa) after max_iterations = {lab.max_iterations}; last: c "
        f"{last['cohesion']:.4g} Pa, φ {last['friction_angle']:.3g}°, E {last['young']:.4g} "
        f"Pa at kn {last['kn']:.4g} N/m, μp {last['friction']:.3g}, NBS = SBS "
        f"{last['bond']:.4g} N")


def _misfit(res: Biaxial, targets: dict, lab: LabSettings) -> float:
    """Largest miss of the peak c, φ and E of `res`, in units of its tolerance (see
    `LabSettings`): <= 1 when all three meet the targets."""
    rel = np.abs(np.array([res.young / targets["young"],
                           res.peak.cohesion / targets["cohesion"]]) - 1.0) / lab.tolerance
    dphi = abs(res.peak.friction_angle - targets["friction_angle"]) / max(
        lab.tolerance * targets["friction_angle"], lab.phi_tolerance)
    return float(max(rel.max(), dphi))


def _result(run: SlopeRun, kn: float, mu: float, bond: float, res: Biaxial, targets: dict,
            history: list[dict], seconds: float, key: str) -> Calibration:
    curves = {}
    for k, t in enumerate(res.tests):
        every = max(1, -(-len(t.strain) // CURVE_POINTS))
        curves.update({f"strain_{k}": t.strain[::every], f"sigma1_{k}": t.sigma1[::every],
                       f"sigma3_{k}": t.sigma3[::every],
                       f"volumetric_{k}": t.volumetric[::every]})
    return Calibration(
        kn=float(kn), ks=float(run.physics.ks * kn / run.physics.kn), friction=float(mu),
        rolling_friction=float(with_micro(run, kn, mu, bond).physics.rolling_friction),
        bond=float(bond), cohesion=float(res.peak.cohesion),
        friction_angle=float(res.peak.friction_angle), young=res.young, poisson=res.poisson,
        residual_cohesion=float(res.residual.cohesion),
        residual_friction_angle=float(res.residual.friction_angle),
        confining=[t.confining for t in res.tests], n_particles=res.n_particles,
        targets=dict(targets), history=history, curves=curves, seconds=seconds, key=key)


def lab_settings(scene: geoslope.Scene, run: SlopeRun, params: CalibrationParams) -> LabSettings:
    """`LabSettings` of a scene from the source's `CalibrationParams`: σ3 = multiples of the
    scene's γH/2 (Pa), specimen width in rmax and height over width."""
    level = 0.5 * scene.material.unit_weight * scene.height
    width = params.width * run.rmax
    return LabSettings(pressures=tuple(m * level for m in params.pressures), width=width,
                       height=params.height * width, seed=params.seed,
                       inertial_number=params.inertial_number, max_strain=params.max_strain,
                       tolerance=params.tolerance, phi_tolerance=params.phi_tolerance,
                       max_iterations=params.max_iterations, on_miss=params.on_miss,
                       reconsolidate=params.reconsolidate)


def extra_group(cal: Calibration, lab: LabSettings) -> geoslope.ExtraGroup:
    """The ``/calibration`` group of the results file (docs/results-format.md)."""
    attrs = {"c": cal.cohesion, "phi": cal.friction_angle, "E": cal.young, "nu": cal.poisson,
             "c_residual": cal.residual_cohesion, "phi_residual": cal.residual_friction_angle,
             "target_c": cal.targets["cohesion"], "target_phi": cal.targets["friction_angle"],
             "target_E": cal.targets["young"], "tolerance": lab.tolerance,
             "phi_tolerance": lab.phi_tolerance, "rolling_friction": cal.rolling_friction,
             "met": cal.met,
             "kn": cal.kn, "ks": cal.ks, "friction": cal.friction, "nbs": cal.bond,
             "sbs": cal.bond, "n_particles": cal.n_particles, "iterations": len(cal.history),
             "history": cal.history, "seconds": cal.seconds, "key": cal.key,
             "specimen": [lab.width, lab.height], "seed": lab.seed,
             "inertial_number": lab.inertial_number}
    arrays = {"confining": np.asarray(cal.confining), **cal.curves}
    units = {k: "Pa" for k in arrays if k.startswith(("sigma", "confining"))}
    return geoslope.ExtraGroup(attrs=attrs, arrays=arrays, units=units)


def calibrated_slope(scene: geoslope.Scene, seed: int, run: SlopeRun,
                     params: CalibrationParams) -> geoslope.ParticleState:
    """`build_slope` with the micro parameters `calibrate` finds for the scene's material
    (`params`: the source's `CalibrationParams`). Provenance says ``bond_rule:
    calibrated`` and holds the calibration's summary; ``extras["calibration"]`` its group.

    Layers: each distinct material (c, φ, E) with c > 0 is calibrated on its own, from the
    same starting point and specimen (so each pays once, cached); its layer's bonds get its
    NBS = SBS and its particles its μp, μ_r. A layer with c = 0 gets no bonds and, not
    calibrated (a warning says so), the μp, μ_r of its `run.layers` entry where given, else
    the source's. The whole packing takes the kn, ks of the first calibrated layer:
    stiffness is one for all (docs/calibration.md, "Layers").
    """
    from geoslope_dem.slope import LayerMicro

    lab = lab_settings(scene, run, params)
    cache = None if params.cache_dir is None else Path(params.cache_dir)
    given = run.layers or (LayerMicro(),) * len(scene.layers)
    run = dataclasses.replace(run, layers=())  # the specimen has no layers
    found: dict[tuple, Calibration] = {}
    per_layer: list[Calibration | None] = []
    uncalibrated: list[LayerMicro] = []  # each layer's micro parameters if c = 0
    for layer, own in zip(scene.layers, given, strict=True):
        m = layer.material
        key = (m.cohesion, m.friction_angle, m.young)
        mu = run.physics.friction if own.friction is None else own.friction
        mur = run.physics.rolling_friction if own.rolling_friction is None \
            else own.rolling_friction
        uncalibrated.append(LayerMicro(bond=0.0, friction=mu, rolling_friction=mur))
        if m.cohesion <= 0.0 and len(scene.layers) > 1:
            log.warning("calibration: layer %r has c = 0: no bonds, and particle friction %g "
                        "and rolling friction %g (%s), not calibrated", layer.name, mu, mur,
                        "its layers entry" if own.friction is not None
                        or own.rolling_friction is not None else "the source's")
            per_layer.append(None)
            continue
        if key not in found:
            targets = {"cohesion": m.cohesion, "friction_angle": m.friction_angle,
                       "young": m.young}
            found[key] = calibrate(run, targets, lab, cache)
        per_layer.append(found[key])
    cal = next((c for c in per_layer if c is not None), None)
    if cal is None:
        raise ValueError("calibrate: every layer has c = 0; nothing to calibrate (use "
                         "bond_rule: none with the particle friction given)")
    for layer, c in zip(scene.layers, per_layer, strict=True):
        if c is not None and abs(c.kn / cal.kn - 1.0) > lab.tolerance:
            log.warning("calibration: layer %r calibrated kn = %.4g N/m, but the packing "
                        "uses the first calibrated layer's %.4g N/m for every particle; its "
                        "E is off by about that ratio (c, φ hardly depend on kn)", layer.name,
                        c.kn, cal.kn)
    slope = with_micro(run, cal.kn, cal.friction, cal.bond)
    if len(scene.layers) > 1:
        slope = dataclasses.replace(slope, layers=tuple(
            u if c is None else
            LayerMicro(bond=c.bond, friction=c.friction, rolling_friction=c.rolling_friction)
            for c, u in zip(per_layer, uncalibrated, strict=True)))
    state = build_slope(scene, seed, slope)
    group = extra_group(cal, lab)
    if len(scene.layers) > 1:
        group.attrs.update(layer_attrs(scene, per_layer, slope))
    state.provenance.update(
        bond_rule="calibrated", calibration={k: v for k, v in group.attrs.items()
                                             if k not in ("history",)})
    state.extras["calibration"] = group
    return state


def layer_attrs(scene: geoslope.Scene, per_layer: list[Calibration | None],
                run: SlopeRun) -> dict:
    """Per-layer attrs of ``/calibration`` (lists over the layers, top to bottom): names,
    calibrated (False: c = 0, no bonds, not calibrated), met, cache keys, the micro
    parameters found (`run`: the slope's run, whose `layers` hold each layer's friction)
    and the macro values reached (docs/results-format.md)."""

    def each(get, default):
        return [default if c is None else get(c) for c in per_layer]

    p = run.physics
    return {"layers": [lay.name for lay in scene.layers],
            "layer_calibrated": [c is not None for c in per_layer],
            "layer_met": each(lambda c: c.met, True),
            "layer_key": each(lambda c: c.key, ""),
            "layer_kn": each(lambda c: c.kn, p.kn), "layer_ks": each(lambda c: c.ks, p.ks),
            "layer_friction": [m.friction for m in run.layers],
            "layer_rolling_friction": [m.rolling_friction for m in run.layers],
            "layer_nbs": each(lambda c: c.bond, 0.0), "layer_sbs": each(lambda c: c.bond, 0.0),
            "layer_c": each(lambda c: c.cohesion, 0.0),
            "layer_phi": each(lambda c: c.friction_angle, None),
            "layer_E": each(lambda c: c.young, None),
            "layer_target_c": [lay.material.cohesion for lay in scene.layers],
            "layer_target_phi": [lay.material.friction_angle for lay in scene.layers],
            "layer_target_E": [lay.material.young for lay in scene.layers]}


def calibration_figure(group: geoslope.ExtraGroup, outdir: Path | str, dpi: int) -> Path:
    """``calibration.png``: stress–strain and volumetric curves of the biaxial tests, and
    their peak Mohr–Coulomb envelope against the target's. Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a, arr = group.attrs, group.arrays
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(15, 4.5))
    n = len(arr["confining"])
    for k in range(n):
        q = (arr[f"sigma1_{k}"] - arr[f"sigma3_{k}"]) / 1e3
        label = f"σ3 = {arr['confining'][k] / 1e3:.1f} kPa"
        ax1.plot(100 * arr[f"strain_{k}"], q, lw=1, label=label)
        ax2.plot(100 * arr[f"strain_{k}"], 100 * arr[f"volumetric_{k}"], lw=1, label=label)
        s3, s1 = arr[f"sigma3_{k}"], arr[f"sigma1_{k}"]
        kp = int(np.argmax(s1 - s3))
        centre, radius = 0.5 * (s1[kp] + s3[kp]) / 1e3, 0.5 * (s1[kp] - s3[kp]) / 1e3
        t = np.linspace(0, np.pi, 100)
        ax3.plot(centre + radius * np.cos(t), radius * np.sin(t), lw=1)
    ax1.set(xlabel="axial strain εa (%)", ylabel="deviator σ1 − σ3 (kPa)",
            title="biaxial tests (compression > 0)")
    ax2.set(xlabel="axial strain εa (%)", ylabel="volumetric strain εv (%)",
            title="volume change (dilation < 0)")
    ax1.legend(fontsize=8)
    top = ax3.get_xlim()[1]
    sig = np.linspace(0, top, 50)
    for c, phi, style, name in ((a["c"], a["phi"], "k-", "calibrated"),
                                (a["target_c"], a["target_phi"], "r--", "target")):
        ax3.plot(sig, c / 1e3 + sig * np.tan(np.radians(phi)), style,
                 label=f"{name}: c = {c / 1e3:.1f} kPa, φ = {phi:.1f}°")
    ax3.set(xlabel="σ (kPa)", ylabel="τ (kPa)", aspect="equal", xlim=(0, top), ylim=(0, None),
            title=f"peak envelope; E = {a['E'] / 1e6:.1f} MPa (target "
                  f"{a['target_E'] / 1e6:.1f}), ν = {a['nu']:.2f}")
    ax3.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    path = Path(outdir) / "calibration.png"
    tmp = path.with_name(path.name + ".partial.png")
    fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    os.replace(tmp, path)
    return path
