"""Parameters of the numba-dem plugins (strict pydantic models, `geoslope.PluginParams`): the
`numba-dem` source's `DemParams` with its `CalibrationParams`, `LayerParams` and
`GradingParams`, and the DEM reference methods' `ReductionParams`.

Importing this module imports no numba: the settings objects the params make (`Physics`,
`SlopeRun`) are imported from the engine when first asked for.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from pydantic import AliasChoices, Field, model_validator

import geoslope

if TYPE_CHECKING:
    from geoslope_dem.engine.model import Physics
    from geoslope_dem.lab.strength_map import StrengthMap
    from geoslope_dem.reference.reduction import Reduction
    from geoslope_dem.slope import SlopeRun


class CalibrationParams(geoslope.PluginParams):
    """Virtual biaxial calibration of kn, μp and NBS = SBS (docs/calibration.md)."""

    pressures: list[float] = Field(
        [0.25, 0.5, 1.0, 1.5], min_length=3, description="confining pressures σ3 as "
        "multiples of the scene's γH/2 (at least 3)")
    width: float = Field(30.0, gt=0, description="specimen width in rmax")
    height: float = Field(2.0, gt=0, description="specimen height over width")
    seed: int = Field(1, description="seed of the (first) specimen packing")
    specimens: int = Field(
        1, ge=1, description="specimens (seeds seed, seed + 1, ...) each iterate is tested "
        "on; their mean is calibrated, τ judged with the standard error of the mean")
    inertial_number: float = Field(1e-4, gt=0, le=1e-2,
                                   description="loading rate of each test as inertial number")
    max_strain: float = Field(0.05, gt=0, lt=0.5, description="axial strain of each test")
    tolerance: float = Field(
        0.05, gt=0, lt=1, description="relative tolerance on E and on the peak strength "
        "τ = c + σ tan φ at strength_at (or τ's standard error of fit if larger)")
    strength_at: list[float] = Field(
        [0.1, 0.25, 0.5, 1.0, 1.5], min_length=1, description="normal stresses σ, as "
        "multiples of the scene's γH/2, at which the peak strength is judged: the slope's "
        "range, crest and face to toe (docs/calibration.md, 'Tolerance')")
    phi_tolerance: float = Field(
        0.5, ge=0, description="the reported φ misfit's tolerance, max(tolerance φ, this) "
        "degrees (reported, not judged: the strength is)")
    max_iterations: int = Field(12, gt=0, description="iteration cap")
    on_miss: Literal["fail", "closest"] = Field(
        "fail", description="targets not met after max_iterations: 'fail' stops the study; "
        "'closest' builds the slope with the iterate closest to them, marked met = false")
    reconsolidate: bool = Field(
        False, description="once met, consolidate the specimen again with the found kn, μp "
        "if they moved > 10 % and iterate on (does not settle on the paper case)")
    prepared: Literal["isotropic", "at-rest"] = Field(
        "isotropic", description="how each specimen reaches σ3: 'isotropic', or 'at-rest' "
        "along the slope's stress path (oedometer to σyy = σ3 / unloaded_ratio, bonded, σxx "
        "brought to σ3, sheared; E from isotropic specimens): docs/calibration.md, 'At rest'")
    unloaded_ratio: float = Field(
        0.7, gt=0, le=1, description="prepared at-rest: σ3 / σyy once the face has unloaded "
        "(0.25–0.7 measured behind a settled face)")
    cache_dir: str | None = Field(
        None, description="cache folder; None: $XDG_CACHE_HOME or ~/.cache, /geoslope/"
        "calibration")

    @model_validator(mode="after")
    def _check(self) -> CalibrationParams:
        for name in ("pressures", "strength_at"):
            if not all(p > 0 for p in getattr(self, name)):
                raise ValueError(f"{name}: every multiple must be > 0, got "
                                 f"{getattr(self, name)}")
        return self


class LayerParams(geoslope.PluginParams):
    """Micro parameters of one soil layer of the scene, where they differ from the source's
    (docs/method.md §1, "Layers"); left out: the source's."""

    friction: float | None = Field(None, ge=0, description="particle friction μp")
    rolling_friction: float | None = Field(None, ge=0, description="rolling friction μ_r")
    bond_factor: float | None = Field(
        None, gt=0, description="bond_rule 'cohesion': strength = bond_factor · c_layer · "
        "thickness · ℓ")


class GradingParams(geoslope.PluginParams):
    """A graded packing (`geoslope.RadiusField`, docs/method.md §1 "Graded packings"): the
    source's rmin–rmax inside `fine_region`, radii × `coarse_factor` in the far field."""

    fine_region: list[tuple[float, float]] = Field(
        ..., min_length=3, validation_alias=AliasChoices("fine_region", "band"),
        description="closed polygon [[x, y], ...] (m) where the particles are fine (the "
        "source's rmin–rmax): where the candidate critical surfaces run; also read as `band` "
        "(its former name)")
    coarse_factor: float = Field(2.0, ge=1.0, le=4.0,
                                 description="far-field radii over the fine ones")
    transition: float = Field(
        4.0, gt=0, description="width of the smooth rise from fine to coarse outside the "
        "fine region, in fine mean diameters (rmin + rmax)")

    @model_validator(mode="after")
    def _check(self) -> GradingParams:
        self.field(1.0)  # a fine region with no area is refused here, naming the key
        return self

    def field(self, diameter: float) -> geoslope.RadiusField:
        """The radius field, `diameter` (m) the fine mean diameter."""
        return geoslope.RadiusField(np.array(self.fine_region, float), self.coarse_factor,
                                    self.transition * diameter)


class DemParams(geoslope.PluginParams):
    """Micro parameters (the paper's, docs/validation.md) and run control of the Numba DEM."""

    rmin: float = Field(0.05, gt=0, description="smallest radius (m)")
    rmax: float = Field(0.1, gt=0, description="largest radius (m); radii uniform in [rmin, rmax]")
    density: float = Field(2170.0, gt=0, description="particle density (kg/m³)")
    kn: float = Field(2e7, gt=0, description="particle normal stiffness (N/m); contacts in series")
    ks: float = Field(0.4e7, gt=0, description="particle shear stiffness (N/m)")
    friction: float = Field(0.1, ge=0, description="particle friction coefficient μp")
    damping: float = Field(0.7, ge=0, lt=1, description="local non-viscous damping")
    porosity: float = Field(0.18, gt=0, lt=1, description="target porosity of the expansion")
    overfill: float = Field(
        0.1, ge=0, lt=1, description="pack up to ground + overfill·(ground − base), settle, "
        "then trim back to the ground (covers the settlement under gravity)")
    wall_kn: float = Field(2e7, gt=0, description="wall normal stiffness (N/m)")
    wall_ks: float = Field(0.4e7, gt=0, description="wall shear stiffness (N/m)")
    wall_friction: float = Field(0.1, ge=0, description="particle-wall friction coefficient")
    bond_rule: Literal["cohesion", "given", "none"] = Field(
        "cohesion", description="NBS = SBS = c·thickness·ℓ ('cohesion'), nbs/sbs ('given'), none")
    bond_factor: float = Field(
        1.0, gt=0, description="bond_rule 'cohesion': strength = bond_factor · c · thickness · ℓ")
    bond_friction: float = Field(
        0.0, ge=0, description="bond shear strength = SBS + bond_friction · max(fn, 0); "
        "0 = plain PFC contact bond")
    rolling_friction: float = Field(
        0.0, ge=0, description="rolling resistance μ_r of particle pairs: moment ≤ μ_r R̄ Fn, "
        "R̄ = r_i r_j / (r_i + r_j); 0 = none (docs/calibration.md, Rolling resistance)")
    match_unit_weight: bool = Field(
        True, description="scale the settled packing's masses so its bulk unit weight is the "
        "scene's (per layer); false: the masses follow `density` alone")
    nbs: float = Field(0.0, ge=0, description="normal bond strength (N) for bond_rule 'given'")
    sbs: float = Field(0.0, ge=0, description="shear bond strength (N) for bond_rule 'given'")
    tolerance: float = Field(1e-4, gt=0, description="final mean unbalanced-force ratio")
    settle_tolerance: float = Field(1e-3, gt=0, description="ratio ending the gravity settling")
    max_steps: int = Field(200_000, gt=0, description="step cap of each stage")
    dt_safety: float = Field(0.3, gt=0, description="dt = dt_safety · sqrt(m_min / k_max)")
    calibrate: bool = Field(
        False, description="find kn (ks/kn kept), friction and NBS = SBS by virtual biaxial "
        "tests so that the packing's c, φ, E match the scene's material, started (with "
        "rolling_friction / friction and bond_friction) from the shipped table of earlier "
        "calibrations; kn, friction, rolling_friction, bond_friction given explicitly win")
    calibration: CalibrationParams = Field(default_factory=CalibrationParams,
                                           description="settings of `calibrate`")
    layers: dict[str, LayerParams] = Field(
        default_factory=dict, description="scene layer name -> its own friction, "
        "rolling_friction, bond_factor (bonds and friction per layer, docs/method.md §1); "
        "every layer's bonds follow its own c by the bond rule. With calibrate: true only "
        "the friction and rolling_friction of layers with c = 0, which it does not "
        "calibrate (docs/calibration.md, \"Layers\")")
    grading: GradingParams | None = Field(
        None, description="graded packing: fine radii (rmin–rmax) in grading.fine_region, "
        "coarse_factor × them in the far field; bonds scale with the size (docs/method.md "
        "§1); null: one radius range everywhere")
    stress_state: Literal["at-rest", "limit"] = Field(
        "at-rest", description="the contact forces the packing is handed on with: 'at-rest', "
        "as settled; 'limit', relaxed to equilibrium at strength / limit_factor and reported "
        "at full strength with the settled bonds (geoslope_dem.reference.limit_state; "
        "docs/method.md §1, \"Stress state\")")
    limit_factor: float | None = Field(
        None, gt=0, description="stress_state 'limit': the factor F the strengths are "
        "divided by; None: the last stable trial of the DEM strength reduction (the "
        "defaults of dem-strength-reduction)")
    threads: int | None = Field(
        None, gt=0, exclude=True, description="threads of the DEM kernels (packing and "
        "calibration); None: all cores. Results do not depend on it, so it is left out of "
        "the resolved config (docs/method.md §1)")

    @model_validator(mode="after")
    def _check(self) -> DemParams:
        if self.rmax < self.rmin:
            raise ValueError(f"rmax ({self.rmax}) must be >= rmin ({self.rmin})")
        clash = {"bond_rule", "bond_factor", "nbs", "sbs"} & self.model_fields_set
        if self.calibrate and clash:
            raise ValueError(f"calibrate: true finds the bond strengths itself; remove "
                             f"{', '.join(sorted(clash))}")
        if self.calibrate:
            for name, lay in self.layers.items():
                if lay.bond_factor is not None:
                    raise ValueError(f"layers.{name}.bond_factor: calibrate: true finds the "
                                     "bond strengths itself (a c = 0 layer has none); "
                                     "remove it")
        if self.layers and self.bond_rule != "cohesion" and any(
                lay.bond_factor is not None for lay in self.layers.values()):
            raise ValueError("layers: bond_factor needs bond_rule 'cohesion'")
        if self.limit_factor is not None and self.stress_state != "limit":
            raise ValueError("limit_factor: only read with stress_state: limit; remove it or "
                             "set stress_state: limit")
        if self.bond_rule == "given" and (self.nbs <= 0 or self.sbs <= 0):
            raise ValueError("bond_rule 'given' needs nbs > 0 and sbs > 0 (N)")
        return self

    def physics(self) -> Physics:
        from geoslope_dem.engine.model import Physics

        return Physics(kn=self.kn, ks=self.ks, friction=self.friction, wall_kn=self.wall_kn,
                       wall_ks=self.wall_ks, wall_friction=self.wall_friction,
                       damping=self.damping, dt_safety=self.dt_safety, density=self.density,
                       bond_friction=self.bond_friction, rolling_friction=self.rolling_friction)

    def run(self, scene: geoslope.Scene | None = None) -> SlopeRun:
        """The run settings; with `scene`, its layers' own micro parameters (`layers`)."""
        from geoslope_dem.slope import LayerMicro, SlopeRun

        layers = () if scene is None or not self.layers else tuple(
            LayerMicro(**self.layers[lay.name].model_dump()) if lay.name in self.layers
            else LayerMicro() for lay in scene.layers)
        return SlopeRun(rmin=self.rmin, rmax=self.rmax, porosity=self.porosity, layers=layers,
                        overfill=self.overfill,
                        physics=self.physics(), bond_rule=self.bond_rule,
                        bond_factor=self.bond_factor, nbs=self.nbs,
                        sbs=self.sbs, tolerance=self.tolerance,
                        match_unit_weight=self.match_unit_weight,
                        settle_tolerance=self.settle_tolerance, max_steps=self.max_steps,
                        grading=None if self.grading is None
                        else self.grading.field(self.rmin + self.rmax))


class ReductionParams(geoslope.PluginParams):
    """The factor F at which the DEM slope slides (`geoslope_dem.reference.reduction`)."""

    reduce: Literal["auto", "macro", "micro"] = Field(
        "micro", description="dem-strength-reduction: what trial F reduces. 'macro': the "
        "packing's c / F and atan(tan φ / F), E kept, by micro parameters from a strength "
        "map built on the packing's calibration (a calibrated packing), or, on an unbonded "
        "packing of given micro parameters, μp and μ_r scaled by its friction map "
        "(geoslope_dem.lab.friction_map); 'micro': NBS, SBS and the material's friction "
        "coefficients divided by F (the walls keep theirs); 'auto': macro for a packing of "
        "one calibrated material that records its calibration_inputs, else micro "
        "(docs/validation.md, \"Where the DEM itself fails\"; micro is the default while "
        "a map costs several calibrations a material; one ships for "
        "configs/paper-case-at-rest.yaml)")
    map_factors: list[float] = Field(
        [1.0, 1.25, 1.5, 1.75, 2.0, 2.5], min_length=2, description="reduce macro: the "
        "factors F at which the strength map is calibrated (> 0, including 1); trials run "
        "between its smallest and its largest reachable one")
    friction_scales: list[float] = Field(
        [1.0, 0.7, 0.5, 0.4, 0.3, 0.2, 0.1], min_length=2, description="reduce "
        "macro of an unbonded packing of given micro parameters: the scales s of μp and μ_r "
        "at which its friction map φ(s) is measured (> 0, including 1; "
        "geoslope_dem.lab.friction_map)")
    map_confinement: list[float] = Field(
        [0.1, 0.25, 0.5, 1.0, 1.5], min_length=2, description="reduce macro of an unbonded "
        "packing: the friction map's confining pressures σ3, × γH/2 of the scene (> 0)")
    map_seeds: list[int] = Field(
        [1, 2, 3], min_length=1, description="reduce macro of an unbonded packing: the "
        "specimen seeds whose friction maps φ(s) are averaged (distinct; one 360-disk "
        "specimen scatters by ±2°, docs/calibration.md \"Friction map\")")
    criterion: Literal["displacement", "ratio", "energy", "displacement-or-ratio"] = Field(
        "displacement-or-ratio", description="when a trial has slid "
        "(geoslope_dem.reference.criteria): mean displacement above the toe > "
        "slide_displacement, ratio >= tolerance at the trial's end, kinetic energy not decaying "
        "after the restart transient, or either of the first two")
    start: float = Field(1.0, gt=0, description="first trial factor F")
    step: float = Field(0.25, gt=0, description="bracketing step of F")
    max_factor: float = Field(4.0, gt=0, description="largest F tried")
    precision: float = Field(0.01, gt=0, description="bisection stops at this bracket width")
    steps: int | None = Field(
        None, gt=0, description="DEM steps per trial, fixed; None: `transit_times` of them")
    transit_times: float = Field(
        40.0, gt=0, description="trial length in transit times √(H / g) / dt of the scene's "
        "height H and the restart's time step dt (unless `steps` is given), so that a finer "
        "packing runs the same physical time (geoslope_dem.reference.reduction.trial_steps). "
        "40: trials that come to rest took up to 24 on the known cases and 27 on the suite's "
        "slopes; shorter trials call creep that arrests a slide (docs/validation.md, \"Trial "
        "length\"). The paper case's 40 are 275,000 steps; a trial ends sooner at rest or "
        "once slid")
    slide_displacement: float = Field(
        0.1, gt=0, description="slid when the mean displacement above the toe exceeds (m)")
    tolerance: float = Field(1e-4, gt=0, description="stands when the ratio falls below")
    stop_when_slid: bool = Field(
        True, description="end a trial once its mean displacement passes "
        "slide_displacement (it has slid: same verdict, fewer steps); the failure surface "
        "comes from that trial run on to its full length either way")
    friction: float | None = Field(
        None, ge=0, description="particle and wall friction μ of the restart; None: the "
        "state's provenance (numba-dem records it; a layered packing's particles keep "
        "their own), else 0.1")
    kn: float | None = Field(None, gt=0, description="particle normal stiffness (N/m); None: "
                             "from the state's provenance, else 2e7")
    ks: float | None = Field(None, gt=0, description="particle shear stiffness (N/m); None: "
                             "from the state's provenance, else 0.4e7")
    rolling_friction: float | None = Field(
        None, ge=0, description="rolling resistance μ_r of the restart; None: from the "
        "state's provenance, else 0")
    damping: float = Field(0.7, ge=0, lt=1, description="local damping")
    dt_safety: float = Field(0.3, gt=0, description="time-step safety factor")
    surface_steps: int = Field(
        20_000, ge=0, description="the slid trial of smallest F runs on this many more "
        "steps, so the sliding mass moves clear of the bed, before its failure surface is "
        "read; 0: read it from the trial as it ran")

    @model_validator(mode="after")
    def _check_map(self) -> ReductionParams:
        if self.steps is not None and "transit_times" in self.model_fields_set:
            raise ValueError("give steps (a fixed trial length) or transit_times, not both")
        if 1.0 not in self.map_factors or min(self.map_factors) <= 0.0:
            raise ValueError(f"map_factors: expected factors > 0 including 1, got "
                             f"{self.map_factors}")
        if 1.0 not in self.friction_scales or min(self.friction_scales) <= 0.0:
            raise ValueError(f"friction_scales: expected scales > 0 including 1, got "
                             f"{self.friction_scales}")
        if min(self.map_confinement) <= 0.0:
            raise ValueError(f"map_confinement: expected factors of γH/2 > 0, got "
                             f"{self.map_confinement}")
        if len(set(self.map_seeds)) != len(self.map_seeds):
            raise ValueError(f"map_seeds: expected distinct specimen seeds, got "
                             f"{self.map_seeds}")
        return self

    def physics(self, provenance: dict) -> Physics:
        """Micro parameters: given here, else those recorded by the source, else the defaults."""
        from geoslope_dem.engine.model import Physics

        def pick(name: str, default: float) -> float:
            value = getattr(self, name)
            return float(provenance.get(name, default) if value is None else value)

        kn, ks, mu = pick("kn", 2e7), pick("ks", 0.4e7), pick("friction", 0.1)
        return Physics(kn=kn, ks=ks, friction=mu, wall_kn=kn, wall_ks=ks, wall_friction=mu,
                       damping=self.damping, dt_safety=self.dt_safety,
                       rolling_friction=pick("rolling_friction", 0.0))

    def reduction(self, mode: str, state: geoslope.ParticleState, scene: geoslope.Scene,
                  strength_map: StrengthMap | None = None) -> Reduction:
        """One trial's settings of `mode` ("strength", "gravity" or "tilt") on `state` in
        `scene`; `strength_map`: reduce the macro strength by it (None: the micro strengths).
        Its length: `steps`, else `transit_times` transit times (`trial_steps`) of the
        restart at full strength and gravity."""
        from geoslope_dem.reference.reduction import Reduction, trial_steps

        physics = self.physics(state.provenance)
        steps = self.steps if self.steps is not None else trial_steps(
            float(state.mass.min()), physics, scene.height, float(np.hypot(*state.gravity)),
            self.transit_times)
        dx, dy = scene.crest - scene.toe
        return Reduction(mode=mode, physics=physics, steps=steps,
                         slide_displacement=self.slide_displacement, tolerance=self.tolerance,
                         toe_level=float(scene.toe[1]), stop_when_slid=self.stop_when_slid,
                         criterion=self.criterion, strength_map=strength_map,
                         face_angle=float(np.degrees(np.arctan2(abs(dy), abs(dx)))),
                         downslope=-1.0 if dx > 0 else 1.0)
