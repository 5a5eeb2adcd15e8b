"""Scenes of the verification cases (docs/lem-verification.md gives sources and referee FS)."""

from __future__ import annotations

import numpy as np

import geoslope

M, L = geoslope.Material, geoslope.Layer


def simple_slope(height: float, run: float, material: geoslope.Material, base_depth: float,
                 toe=(30.0, 20.0), facing: int = -1) -> geoslope.Scene:
    """Homogeneous slope (rise `height`, horizontal run `run`), flat ground 2-3 H either side,
    base `base_depth` below the toe (m)."""
    tx, ty = toe
    if facing == -1:
        ground = np.array([(tx - 2 * height - run, ty), (tx, ty), (tx + run, ty + height),
                           (tx + run + 3 * height, ty + height)])
        crest = (tx + run, ty + height)
    else:
        ground = np.array([(tx - run - 3 * height, ty + height), (tx - run, ty + height),
                           (tx, ty), (tx + 2 * height + run, ty)])
        crest = (tx - run, ty + height)
    return geoslope.Scene(ground=ground, base=ty - base_depth, layers=[L(material, ground)],
                          facing=facing, toe=np.array(toe), crest=np.array(crest))


def acads_1a() -> geoslope.Scene:
    """ACADS EX1(a): 10 m high 2H:1V slope, c' 3 kPa, φ' 19.6°, γ 20 kN/m³; referee 1.00."""
    return simple_slope(10.0, 20.0, M(20e3, 3e3, 19.6), 10.0)


def griffiths_lane_1() -> geoslope.Scene:
    """Griffiths & Lane (1999) example 1: 2:1, H 10 m, c'/γH 0.05, φ' 20°, D = 1; FS 1.38."""
    return simple_slope(10.0, 20.0, M(20e3, 0.05 * 20e3 * 10, 20.0), 1e-3)


def griffiths_lane_2() -> geoslope.Scene:
    """Griffiths & Lane (1999) example 2, uniform: 2:1, H 10 m, φu 0, cu/γH 0.25, D = 2;
    Taylor's chart FS 1.47."""
    return simple_slope(10.0, 20.0, M(20e3, 0.25 * 20e3 * 10, 0.0), 10.0)


FT, PSF, PCF = 0.3048, 47.880259, 157.087464  # ft, lbf/ft², lbf/ft³ in m, Pa, N/m³


def fredlund_krahn(water: bool = False) -> tuple[geoslope.Scene, geoslope.CircularSurface]:
    """Fredlund & Krahn (1977) example, cases 1 (dry) and 5 (piezometric line), in SI.

    2:1 slope 40 ft high facing +x: crest (60, 60) ft, toe (140, 20) ft, base y = 0;
    c' 600 psf, φ' 20°, γ 120 pcf, γw 62.4 pcf; piezometric line (0, 40)-(140, 20)-(180, 20) ft.
    Returns the scene and the paper's circle, centre (120, 90) ft, R = 80 ft.
    """
    ground = np.array([(0, 60.0), (60, 60), (140, 20), (180, 20)]) * FT
    wt = np.array([(0, 40.0), (140, 20), (180, 20)]) * FT if water else None
    scene = geoslope.Scene(ground=ground, base=0.0, layers=[L(M(120 * PCF, 600 * PSF, 20.0),
                                                              ground)],
                           facing=1, toe=np.array((140, 20.0)) * FT,
                           crest=np.array((60, 60.0)) * FT, water_table=wt,
                           gamma_water=62.4 * PCF)
    return scene, geoslope.CircularSurface((120 * FT, 90 * FT), 80 * FT, facing=1)


def layered_water() -> tuple[geoslope.Scene, list[np.ndarray]]:
    """Three layers and a phreatic line (for the xslope comparison), plus xslope's lines."""
    ground = np.array([(0, 20.0), (30, 20), (50, 30), (80, 30)])
    clay = np.array([(0, 20.0), (30, 20), (38, 24), (80, 24)])
    sand = np.array([(0, 17.0), (80, 17)])
    scene = geoslope.Scene(
        ground=ground, base=5.0, toe=np.array((30.0, 20)), crest=np.array((50.0, 30)),
        layers=[L(M(19e3, 10e3, 28), ground, "fill"), L(M(18e3, 15e3, 18), clay, "clay"),
                L(M(20e3, 25e3, 30), sand, "sand")],
        water_table=np.array([(0, 19.0), (30, 19), (50, 25), (80, 26)]))
    return scene, [np.array([(38, 24.0), (50, 30), (80, 30)]), clay, sand]


def planar_wedge(water: bool = True) -> tuple[geoslope.Scene, geoslope.PolylineSurface, float]:
    """A 1:1, 10 m slope cut by a plane through the toe at 30°, dry or with a water table;
    returns the scene, the plane and the rigid-block FS (Culmann) with the exact pore force."""
    mat = M(20e3, 10e3, 25.0)
    ground = np.array([(0, 0.0), (20, 0), (30, 10), (60, 10)])
    wt = np.array([(0, 0.0), (20, 0), (30, 8), (60, 8)]) if water else None
    scene = geoslope.Scene(ground=ground, base=-10.0, layers=[L(mat, ground)],
                           toe=np.array((20.0, 0)), crest=np.array((30.0, 10)), water_table=wt)
    theta = np.radians(30.0)
    x_top = 20 + 10 / np.tan(theta)  # where the plane meets the crest
    plane = geoslope.PolylineSurface(np.array([(10.0, 0), (20, 0), (x_top, 10),
                                               (x_top + 5, 10 + 5 * np.tan(theta))]))
    # weight: triangle toe - crest edge - plane top
    area = 0.5 * abs((30 - 20) * (10 - 0) - (x_top - 20) * (10 - 0))
    w = mat.unit_weight * area
    length = 10 / np.sin(theta)
    u_force = 0.0
    if water:
        s = np.linspace(0, 1, 20001)
        x = 20 + s * (x_top - 20)
        y = s * 10
        u = scene.gamma_water * np.clip(np.interp(x, wt[:, 0], wt[:, 1]) - y, 0, None)
        u_force = np.trapezoid(u, s) * length
    fs = ((mat.cohesion * length + (w * np.cos(theta) - u_force) * mat.tan_phi)
          / (w * np.sin(theta)))
    return scene, plane, float(fs)


def thin_weak_layer(ground, base: float, soil: geoslope.Material, weak: geoslope.Material,
                    elevation: float, thickness: float, dip: float = 0.0,
                    water_table=None, toe=None, crest=None, facing: int = -1
                    ) -> geoslope.Scene:
    """A slope of ``soil`` crossed by a straight weak seam of ``weak`` spanning the domain,
    with the conventions of the study's ``scene.weak_layer``
    (`geoslope.study.config.WeakLayerConfig`):
    its top at y = ``elevation`` at the toe's x, ``thickness`` m normal to it, ``dip`` degrees
    (> 0: descending toward the face, in the direction the mass slides). Three layers, top to
    bottom (`geoslope.Scene.layers`): soil (top = the ground), seam (top = the seam's top),
    soil (top = the seam's bottom). ``toe``/``crest`` default to the ends of the steepest
    ground segment."""
    ground = np.asarray(ground, float)
    if thickness <= 0:
        raise ValueError(f"thickness: expected > 0 m, got {thickness}")
    if toe is None or crest is None:
        k = int(np.argmax(np.abs(np.diff(ground[:, 1]) / np.diff(ground[:, 0]))))
        lo, hi = sorted((ground[k], ground[k + 1]), key=lambda p: p[1])
        toe, crest = lo if toe is None else toe, hi if crest is None else crest
    x = ground[[0, -1], 0]
    top = np.column_stack([x, elevation - facing * np.tan(np.radians(dip)) * (x - toe[0])])
    bottom = top - np.array([0.0, thickness / np.cos(np.radians(dip))])
    if np.any(bottom[:, 1] <= base):
        raise ValueError(f"elevation, thickness, dip: the seam must lie above the base "
                         f"y = {base}")
    wt = None if water_table is None else np.asarray(water_table, float)
    return geoslope.Scene(ground=ground, base=base, facing=facing, toe=np.asarray(toe, float),
                          crest=np.asarray(crest, float), water_table=wt,
                          layers=[L(soil, ground, "soil"), L(weak, top, "seam"),
                                  L(soil, bottom, "soil below the seam")])


ACADS_3_SURFACE = np.array([(41.85, 27.75), (44.0, 26.5), (63.5, 27.0), (73.31, 40.0)])
"""ACADS 3(b)'s specified noncircular surface (Slide2 verification problem #8)."""


def acads_3a() -> geoslope.Scene:
    """ACADS 3(a) (Giam & Donald 1989; Slide2 verification problem #7, SLOPE/W §2.7): a
    2H:1V slope 12.25 m high over a 0.5 m weak seam (c′ 0, φ′ 10°) at y 26.5–27 m in soil
    of c′ 28.5 kPa, φ′ 20°, γ 18.84 kN/m³; phreatic line at the seam's base; base y = 20.
    Referee band of the noncircular critical FS 1.24–1.27 (docs/lem-verification.md)."""
    soil, weak = M(18.84e3, 28.5e3, 20.0), M(18.84e3, 0.0, 10.0)
    ground = [(20.0, 27.75), (43.0, 27.75), (67.5, 40.0), (84.0, 40.0)]
    return thin_weak_layer(ground, 20.0, soil, weak, elevation=27.0, thickness=0.5,
                           water_table=[(20.0, 26.5), (84.0, 26.5)])
