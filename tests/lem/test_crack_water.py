"""The water in a tension crack: P_w = γ_w z_w² / 2 on the crest-side end of the mass, in
every slice method (geoslope_lem.kernels; docs/lem-verification.md, "Tension crack")."""

import numpy as np
import pytest
from geoslope_lem.methods import Solver, evaluate_surfaces, slice_table

import geoslope
from geoslope.study.config import StudyError, parse_study

GW = 9.81e3


def hoek_bray(facing: int, water: float, uplift: bool):
    """Hoek & Bray's plane failure (Rock Slope Engineering, 3rd ed. 1981, pp. 150-154): H 30 m,
    face 60°, plane 30° through the toe, a vertical crack in the crest 9 m behind the crest
    edge (so z = 14.80 m), γ 25.5 kN/m³, c 48 kPa, φ 30°. The scene, the plane and the
    crack's depth; with `uplift`, a water table from the toe to the crack's water level gives
    the plane their pore pressure U = γ_w z_w A / 2 (falling linearly to 0 at the toe)."""
    h, face, plane, behind = 30.0, 60.0, 30.0, 9.0
    reach = h / np.tan(np.radians(face)) + behind        # toe to crack, horizontally
    z = h - reach * np.tan(np.radians(plane))
    toe = (10.0, 5.0) if facing == -1 else (90.0, 5.0)
    back = -facing                                       # from the toe toward the crest
    top = (toe[0] + back * h / np.tan(np.radians(plane)), toe[1] + h)
    foot = (toe[0] + back * reach, toe[1] + h - z)
    table = None
    if uplift:
        table = np.array(sorted([toe, (foot[0], foot[1] + water * z)]))
    scene = geoslope.slope_scene(
        height=h, angle=face, toe=toe, width=100.0, facing=facing,
        material=geoslope.Material(unit_weight=25.5e3, cohesion=48e3, friction_angle=30.0),
        tension_crack_depth=z, tension_crack_water=water, gamma_water=GW, water_table=table,
        tension_crack_steps=0)   # their crack, of known depth: no search over shallower ones
    surface = geoslope.PolylineSurface(np.array(sorted([toe, top])), facing)
    return scene, surface, z


@pytest.mark.parametrize("facing", [-1, 1])
def test_hoek_and_bray_plane_failure_with_a_water_filled_crack(facing):
    """On a plane the force balance alone sets F, whatever the interslice forces: Janbu
    (f0 = 1 on a straight base), Spencer and M–P must give Hoek & Bray's wedge, 1.347
    drained and 0.794 with the crack full (their worked example, three figures; quoted
    with the same figures in the CREALP Mattercliff help, dev.crealp.ch/down/mattercliff)."""
    for water, uplift, published in ((0.0, False, 1.347), (1.0, True, 0.794)):
        scene, plane, _ = hoek_bray(facing, water, uplift)
        for method in ("janbu", "spencer", "morgenstern-price"):
            fs, _, _ = evaluate_surfaces(scene, [plane], Solver(method))
            assert fs[0] == pytest.approx(published, abs=6e-4), (method, water)


@pytest.mark.parametrize("water", [0.5, 1.0])
def test_plane_failure_without_uplift_matches_the_wedge_by_hand(water):
    """F = (c A + (W cos ψ − V sin ψ) tan φ) / (W sin ψ + V cos ψ), V = γ_w z_w² / 2."""
    scene, plane, z = hoek_bray(-1, water, uplift=False)
    h, psi, face = 30.0, np.radians(30.0), np.radians(60.0)
    area = (h - z) / np.sin(psi)
    weight = 0.5 * 25.5e3 * h ** 2 * ((1 - (z / h) ** 2) / np.tan(psi) - 1 / np.tan(face))
    v = 0.5 * GW * (water * z) ** 2
    wedge = ((48e3 * area + (weight * np.cos(psi) - v * np.sin(psi)) * np.tan(np.radians(30)))
             / (weight * np.sin(psi) + v * np.cos(psi)))
    assert slice_table(scene, plane)["crack_thrust"] == pytest.approx(v, rel=1e-12)
    for method in ("janbu", "spencer", "morgenstern-price"):
        fs, _, _ = evaluate_surfaces(scene, [plane], Solver(method, tolerance=1e-10))
        assert fs[0] == pytest.approx(wedge, rel=1e-6), method


def test_bishop_takes_the_thrust_moment_about_the_centre_growing_as_zw_squared():
    """φ = 0, a circle through the toe: F = c L R / (M_W + M_w) with L the arc from the toe to
    the crack's foot, so 1/F rises from the dry crack's by M_w / (c L R), M_w = P_w (y_O − y_q),
    y_q = z_w / 3 above the foot: by hand. Mirrored, the same F."""
    c, z = 40e3, 2.0
    centre, r = (4.5, 12.0), float(np.hypot(0.5, 9.0))     # through the toe (4, 3)
    foot = (centre[0] + np.sqrt(r ** 2 - (centre[1] - (9.0 - z)) ** 2), 9.0 - z)
    arc = r * (np.arctan2(foot[0] - centre[0], centre[1] - foot[1])
               - np.arctan2(4.0 - centre[0], centre[1] - 3.0))
    mat = geoslope.Material(cohesion=c, friction_angle=0.0)

    def fs(water, facing=-1):
        scene = geoslope.slope_scene(material=mat, tension_crack_depth=z, facing=facing,
                                     toe=(4.0, 3.0) if facing == -1 else (12.0, 3.0),
                                     tension_crack_water=water, gamma_water=GW,
                                     tension_crack_steps=0)   # this crack's depth alone
        x = centre[0] if facing == -1 else 16.0 - centre[0]
        circle = geoslope.CircularSurface((x, centre[1]), r, facing)
        out, _, _ = evaluate_surfaces(scene, [circle], Solver("bishop", tolerance=1e-12))
        return out[0]

    dry = fs(0.0)
    for water in (0.25, 0.5, 1.0):
        zw = water * z
        moment = 0.5 * GW * zw ** 2 * (centre[1] - (foot[1] + zw / 3))
        assert (1 / fs(water) - 1 / dry) * c * arc * r == pytest.approx(moment, rel=1e-3)
        assert fs(water, facing=1) == pytest.approx(fs(water), rel=1e-9)


def test_crack_water_is_refused_outside_0_1_or_without_a_crack():
    with pytest.raises(ValueError, match="tension_crack_water"):
        geoslope.slope_scene(tension_crack_depth=1.0, tension_crack_water=1.5)
    with pytest.raises(ValueError, match="tension_crack_water.*depth 0"):
        geoslope.slope_scene(tension_crack_water=0.5)
    for bad in ("tension_crack_water: 1.5", "tension_crack_water: 0.5"):
        with pytest.raises(StudyError, match="tension_crack_water"):
            parse_study(f"scene: {{{bad}}}\nsource: null\nreferences: [{{plugin: bishop}}]\n")
