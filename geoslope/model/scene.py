"""The slope being analysed: ground surface, domain, soil layers, water.

Coordinates in m, x to the right, y up. The default is the paper's slope
(docs/validation.md): 6 m high at 60°, facing -x, toe at (4, 3), domain x in [0, 16],
foundation down to y = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from pydantic import ConfigDict, Field
from pydantic.dataclasses import dataclass as settings_dataclass

__all__ = ["Material", "Layer", "Scene", "slope_scene"]


@settings_dataclass(frozen=True, config=ConfigDict(extra="forbid", allow_inf_nan=False))
class Material:
    """Macro soil parameters, validated on construction (a study's ``material`` sections).

    unit_weight in N/m³, cohesion in Pa, friction_angle in degrees,
    young in Pa, poisson dimensionless.
    """

    unit_weight: float = Field(18.5e3, gt=0, description="N/m³")
    cohesion: float = Field(20e3, ge=0, description="Pa")
    friction_angle: float = Field(15.0, ge=0, lt=90, description="degrees")
    young: float = Field(20e6, gt=0, description="Pa")
    poisson: float = Field(0.2, ge=0, lt=0.5)

    @property
    def tan_phi(self) -> float:
        return float(np.tan(np.radians(self.friction_angle)))


@dataclass(frozen=True)
class Layer:
    """A soil layer: the region below `top` (a polyline, x increasing) and above lower layers."""

    material: Material
    top: np.ndarray
    name: str = "layer"


@dataclass
class Scene:
    """Geometry and soil of a 2D slope.

    Attributes
    ----------
    ground : (P, 2) float
        Ground surface polyline, x strictly increasing, spanning the domain (m).
    base : float
        y of the base of the domain (m).
    layers : list of Layer
        Top to bottom; the first layer's top is the ground. Every point below the
        ground belongs to the lowest layer whose top lies above it.
    facing : int
        -1 if the slope faces -x (the mass slides toward -x), +1 otherwise.
    toe, crest : (2,) float
        Toe and crest edge of the slope face (m).
    water_table : (Q, 2) float or None
        Phreatic line; pore pressure below it is ``gamma_w * depth`` (hydrostatic).
    tension_crack_depth : float
        Depth of a vertical tension crack at the top of every slip surface (m), 0 for none.
    tension_crack_water : float
        Fraction of the crack's depth filled with water, 0 (dry) to 1 (full): the water
        pushes on the sliding mass's crest-side end (`crack_thrust`).
    tension_crack_steps : int
        K: the crack's depth is not known in advance (Baker 1981), `tension_crack_depth` is
        the deepest it opens; every surface is scored at the depths `crack_depths` (steps
        of H / K up to it, and it) and keeps the least FS. 0: only the given depth.
    gamma_water : float
        Unit weight of water (N/m³).
    """

    ground: np.ndarray
    base: float
    layers: list[Layer]
    facing: int = -1
    toe: np.ndarray = field(default_factory=lambda: np.array([4.0, 3.0]))
    crest: np.ndarray = field(default_factory=lambda: np.array([7.4641, 9.0]))
    water_table: np.ndarray | None = None
    tension_crack_depth: float = 0.0
    tension_crack_water: float = 0.0
    tension_crack_steps: int = 8
    gamma_water: float = 9.81e3

    def __post_init__(self) -> None:
        self.ground = np.asarray(self.ground, np.float64).reshape(-1, 2)
        if len(self.ground) < 2 or np.any(np.diff(self.ground[:, 0]) <= 0):
            raise ValueError("scene.ground: expected >= 2 points with x strictly increasing")
        if not np.all(self.ground[:, 1] > self.base):
            raise ValueError("scene.base: must lie below every ground point")
        if self.facing not in (-1, 1):
            raise ValueError("scene.facing: expected -1 or +1")
        if not self.layers:
            raise ValueError("scene.layers: at least one layer is required")
        if not 0.0 <= self.tension_crack_water <= 1.0:
            raise ValueError("scene.tension_crack_water: expected the filled fraction of the "
                             f"crack's depth, 0 to 1, got {self.tension_crack_water}")
        if self.tension_crack_water > 0 and not self.tension_crack_depth > 0:
            raise ValueError("scene.tension_crack_water: a crack of depth 0 holds no water; "
                             "give scene.tension_crack_depth > 0 m or leave the water out")
        if not isinstance(self.tension_crack_steps, int | np.integer) or \
                self.tension_crack_steps < 0:
            raise ValueError("scene.tension_crack_steps: expected an integer >= 0, got "
                             f"{self.tension_crack_steps!r}")
        self.toe = np.asarray(self.toe, np.float64)
        self.crest = np.asarray(self.crest, np.float64)

    @property
    def xmin(self) -> float:
        return float(self.ground[0, 0])

    @property
    def xmax(self) -> float:
        return float(self.ground[-1, 0])

    @property
    def height(self) -> float:
        return float(abs(self.crest[1] - self.toe[1]))

    @property
    def crack_water_depth(self) -> float:
        """Depth z_w of the water in the tension crack (m): the filled fraction × its depth."""
        return float(self.tension_crack_water * self.tension_crack_depth)

    def crack_depths(self) -> np.ndarray:
        """(D,) the crack depths (m) every surface is scored at, ascending: k·H/K for
        k = 0, 1, … up to `tension_crack_depth` d, and d (K = `tension_crack_steps`; [d]
        for K = 0, [0] without a crack). The steps do not depend on d, so a deeper crack's
        depths hold a shallower one's wherever that one lies on the steps: its least FS
        cannot be higher (docs/validation.md, "Plausibility")."""
        d, k = self.tension_crack_depth, self.tension_crack_steps
        if d <= 0 or k == 0:
            return np.array([d])
        step = self.height / k
        grid = np.arange(int(np.floor(d / step + 1e-9)) + 1) * step  # d on a step: that step
        return grid if d - grid[-1] <= 1e-9 * step else np.r_[grid, d]

    @staticmethod
    def least_depth(fs: np.ndarray) -> np.ndarray:
        """(S,) int: for FS (D, S) of S surfaces at the D `crack_depths`, the index of each
        surface's least finite FS (the shallowest of equals; 0 where none is finite)."""
        return np.argmin(np.where(np.isfinite(fs), fs, np.inf), axis=0)

    def with_crack(self, depth: float) -> Scene:
        """This scene with its tension crack `depth` (m) deep, filled to the same fraction
        (dry at 0), scored at that depth alone."""
        water = self.tension_crack_water if depth > 0 else 0.0
        return replace(self, tension_crack_depth=float(depth), tension_crack_water=water,
                       tension_crack_steps=0)

    @property
    def crack_thrust(self) -> float:
        """Hydrostatic thrust of the crack's water, P_w = γ_w z_w² / 2 (N per m of
        thickness): horizontal, on the crest-side end face of the sliding mass, toward the
        facing side (driving), acting z_w / 3 above the crack's foot."""
        return 0.5 * self.gamma_water * self.crack_water_depth ** 2

    @property
    def material(self) -> Material:
        """The material of the first (top) layer: the homogeneous slope's soil."""
        return self.layers[0].material

    def ground_y(self, x: np.ndarray | float) -> np.ndarray:
        """Ground elevation at x (m), linear between the polyline's points."""
        return np.interp(x, self.ground[:, 0], self.ground[:, 1])

    def polygon(self) -> np.ndarray:
        """Closed soil outline (ground, then the base back), (P+2, 2), counter-clockwise."""
        g = self.ground
        return np.vstack([[g[0, 0], self.base], [g[-1, 0], self.base], g[::-1]])

    def below_ground(self, xy: np.ndarray) -> np.ndarray:
        """(K,) bool: the points lie inside the domain and below the ground surface."""
        xy = np.atleast_2d(xy)
        x, y = xy[:, 0], xy[:, 1]
        return (x >= self.xmin) & (x <= self.xmax) & (y >= self.base) & (y <= self.ground_y(x))

    def packing_problems(self, xy: np.ndarray, radius: np.ndarray) -> list[str]:
        """What keeps a packing of disks (centres (N, 2) m, radii (N,) m) from being this
        scene's (empty: none): a centre not finite, centres outside the domain by more than
        the 0.1 H margin, or an extent not within a factor 3 of the domain's (a length unit:
        a packing in mm is 1000 times the scene)."""
        xy, radius = np.asarray(xy, float).reshape(-1, 2), np.asarray(radius, float)
        bad = np.flatnonzero(~np.all(np.isfinite(xy), axis=1))
        if bad.size:
            x, y = xy[bad[0]]
            return [f"particle {bad[0]} (of {len(xy)}): centre ({x:.4g}, {y:.4g}) m is not "
                    f"finite ({bad.size} such)"]
        if not len(xy):
            return []
        top, margin = float(self.ground[:, 1].max()), 0.1 * self.height
        out = ((xy[:, 0] < self.xmin - margin) | (xy[:, 0] > self.xmax + margin)
               | (xy[:, 1] < self.base - margin) | (xy[:, 1] > top + margin))
        problems = []
        if out.any():
            k = int(np.flatnonzero(out)[0])
            problems.append(f"{int(out.sum())} particle(s) lie outside the scene's domain "
                            f"(x {self.xmin:g} to {self.xmax:g} m, y {self.base:g} to {top:g} "
                            f"m, 0.1 H margin), the first, particle {k}, at ({xy[k, 0]:.4g}, "
                            f"{xy[k, 1]:.4g}) m")
        r = float(radius.max())
        extent = np.array([np.ptp(xy[:, 0]), np.ptp(xy[:, 1])]) + 2 * r
        domain = np.array([self.xmax - self.xmin, top - self.base])
        ratio = extent / domain
        if np.any(ratio > 3) or np.any(ratio < 1 / 3):
            k = int(np.argmax(np.abs(np.log(ratio))))
            unit = (" (in mm? mm dumps are 1000 times the scene)" if 300 < ratio[k] < 3000
                    else "")
            problems.append(f"the packing spans {extent[k]:.4g} m in {'xy'[k]}, the scene's "
                            f"domain {domain[k]:.4g} m: {ratio[k]:.3g} times{unit}; give the "
                            "scene of the packing, in m")
        return problems

    def pore_pressure(self, xy: np.ndarray) -> np.ndarray:
        """(K,) pore pressure (Pa) at the points (K, 2): ``gamma_water`` times their depth
        below the water table (hydrostatic), 0 above it or without one."""
        xy = np.atleast_2d(xy)
        if self.water_table is None:
            return np.zeros(len(xy))
        head = np.interp(xy[:, 0], self.water_table[:, 0], self.water_table[:, 1])
        return self.gamma_water * np.maximum(head - xy[:, 1], 0.0)

    def layer_index(self, xy: np.ndarray) -> np.ndarray:
        """(K,) int: index of the layer each point lies in (the lowest whose top is above it)."""
        xy = np.atleast_2d(xy)
        idx = np.zeros(len(xy), np.int64)
        for k, layer in enumerate(self.layers):
            top = np.interp(xy[:, 0], layer.top[:, 0], layer.top[:, 1])
            idx[xy[:, 1] <= top] = k
        return idx


VERTICAL_RUN = 1e-4
"""Smallest horizontal run of a slope face, per m of height (`slope_scene`)."""


def slope_scene(height: float = 6.0, angle: float = 60.0, toe: tuple[float, float] = (4.0, 3.0),
                width: float = 16.0, base: float = 0.0, facing: int = -1,
                material: Material | None = None, **kw) -> Scene:
    """A simple slope: flat ground at the toe, a straight face, a flat crest.

    Parameters
    ----------
    height : slope height (m), > 0.
    angle : slope angle from horizontal (degrees), in (0, 90]; a face steeper than
        atan(1 / `VERTICAL_RUN`) (89.994°) is built at that angle.
    toe : toe point (m).
    width : domain width (m); the domain is x in [0, width].
    base : y of the base (m).
    facing : -1 for a slope facing -x (the paper's), +1 for facing +x.
    material : the homogeneous soil (default: the paper's).
    """
    tx, ty = toe
    # the ground's x must increase strictly: a vertical face gets a run of 1e-4 H (89.994°)
    run = max(height / np.tan(np.radians(angle)), VERTICAL_RUN * height)
    if facing == -1:
        crest = (tx + run, ty + height)
        ground = [(0.0, ty), (tx, ty), crest, (width, ty + height)]
    else:
        crest = (tx - run, ty + height)
        ground = [(0.0, ty + height), crest, (tx, ty), (width, ty)]
    ground = np.asarray(ground)
    ground = ground[np.r_[True, np.diff(ground[:, 0]) > 1e-12]]
    mat = material or Material()
    return Scene(ground=ground, base=base, layers=[Layer(mat, ground.copy(), "soil")],
                 facing=facing, toe=np.array(toe, float), crest=np.array(crest, float), **kw)
