"""Softening laws of any shape: the engine evaluates ``ratio(D)`` exactly, through one table.

The third-party package is the linear-ramp example of docs/plugin-authoring.md, installed from
its own pyproject.toml and found through its entry points.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from geoslope_criteria.plugin import BrokenFraction
from geoslope_softening.plugin import Exponential, ExponentialParams

import geoslope
from geoslope.method.strength_reduction import pack_weights, ratio_table, reduce_strength
from geoslope.roles.registry import PluginRegistry

from ..core.conftest import install_package

DOC = Path(__file__).resolve().parents[2] / "docs" / "plugin-authoring.md"
TOL = 0.001


def core(m: int) -> geoslope.EdgeWeights:
    """m unbonded edges that carry nothing, then [1, 4, 1] (E1) with the middle bond weak.

    In fixed-point mode the middle edge breaks at F = 1 (D = (m + 1) / (m + 3)) and passes
    4 - 3.2·ρ/F half to each neighbour, which break (impact 2) when 1 + 2·(2 - 1.6·ρ/F) > 8/F:
    FS = (8 + 3.2·ρ(D)) / 5, with ρ the law's ratio at that one broken fraction.
    """
    z = [0.0] * m
    return geoslope.EdgeWeights(e1=z + [1, 4, 1], e2_pre=z + [8, 4, 8],
                                e2_post=z + [0, 3.2, 0], e3=[True] * m + [False] * 3)


PRE_BROKEN = (0, 1, 3, 7)
DAMAGE = np.array([(m + 1) / (m + 3) for m in PRE_BROKEN])  # 1/3, 1/2, 2/3, 4/5


def closed_form_fs(ratio: np.ndarray) -> np.ndarray:
    return (8.0 + 3.2 * ratio) / 5.0


@pytest.fixture(scope="module")
def ramp_plugin(tmp_path_factory) -> type[geoslope.SofteningModel]:
    """The guide's linear-ramp package, installed into a site folder, loaded by entry point."""
    text = DOC.read_text()
    code = re.search(r"`geoslope_ramp.py`:\n\n```python\n(.*?)```", text, re.S)
    toml = re.search(r"`pyproject.toml`:\n\n```toml\n(.*?)```", text[code.end():], re.S)
    assert code and toml, "the linear-ramp example is missing from the guide"
    root = tmp_path_factory.mktemp("ramp")
    project, site = root / "geoslope-ramp", root / "site"
    project.mkdir()
    site.mkdir()
    (project / "geoslope_ramp.py").write_text(code.group(1))
    (project / "pyproject.toml").write_text(toml.group(1))
    install_package(project, site)
    mp = pytest.MonkeyPatch()
    mp.syspath_prepend(str(site))
    reg = PluginRegistry()
    assert reg.index["softening"]["linear-ramp"].package == "geoslope-ramp"
    yield reg.get("softening", "linear-ramp")
    mp.undo()


def ramp(cls, residual=0.2, span=1.0) -> geoslope.SofteningLaw:
    return cls(cls.Params(residual=residual, span=span)).law(0.27)


def test_the_table_is_the_exponential_closed_form():
    law = geoslope.SofteningLaw(peak=0.9, residual=0.3, decay=0.25)
    ptr = np.array([0, 1, 4, 11])
    table = ratio_table(law, ptr)
    expected = [0.3 + 0.6 * math.exp(-(k / n) / 0.25) for n in (1, 3, 7) for k in range(n + 1)]
    np.testing.assert_allclose(table, expected, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(ratio_table(geoslope.SofteningLaw(0.7, 0.7), ptr), 0.7)


def test_exponential_fs_is_the_closed_form():
    law = Exponential(ExponentialParams(residual=0.4, decay=0.3)).law(0.27)
    r = reduce_strength([core(m) for m in PRE_BROKEN], BrokenFraction(), law)
    rho = 0.4 + 0.6 * np.exp(-DAMAGE / 0.3)
    np.testing.assert_allclose(r.fs, closed_form_fs(rho), atol=TOL)


def test_third_party_linear_law_fs_is_its_closed_form(ramp_plugin):
    law = ramp(ramp_plugin)
    np.testing.assert_allclose(law.ratio(DAMAGE), 1.0 - 0.8 * DAMAGE, rtol=1e-15)
    r = reduce_strength([core(m) for m in PRE_BROKEN], BrokenFraction(), law)
    np.testing.assert_allclose(r.fs, closed_form_fs(1.0 - 0.8 * DAMAGE), atol=TOL)
    # the ramp's corner: residual 0.5 from D = 0.5 on
    r = reduce_strength([core(m) for m in PRE_BROKEN], BrokenFraction(),
                        ramp(ramp_plugin, residual=0.5, span=0.5))
    np.testing.assert_allclose(r.fs, closed_form_fs(np.maximum(0.5, 1.0 - DAMAGE)), atol=TOL)


def test_no_exponential_law_gives_the_linear_laws_fs(ramp_plugin):
    """Every law of the `exponential` plugin (peak 1, residual in (0, 1], decay > 0) on a
    grid misses the ramp's FS on these four sequences by more than 10 tolerances: a convex
    curve from (0, 1) cannot follow a straight line through four points (best fit on a fine
    grid: 0.030 in FS)."""
    residual, decay = np.meshgrid(np.linspace(0.02, 1.0, 50), np.geomspace(0.05, 20.0, 60))
    laws = [Exponential(ExponentialParams(residual=r, decay=d)).law(0.27)
            for r, d in zip(residual.ravel(), decay.ravel(), strict=True)]
    seqs = [core(m) for m in PRE_BROKEN]
    r = reduce_strength(seqs * len(laws), BrokenFraction(),
                        [law for law in laws for _ in seqs])
    exp_fs = r.fs.reshape(len(laws), len(seqs))
    lin_fs = reduce_strength(seqs, BrokenFraction(), ramp(ramp_plugin)).fs
    miss = np.max(np.abs(exp_fs - lin_fs), axis=1)
    assert miss.min() > 10 * TOL, miss.min()


@pytest.mark.parametrize("bad, message", [
    (lambda d: np.full(len(d), np.nan), r"must be finite and >= 0, got nan at D = 0"),
    (lambda d: -np.ones(len(d)), r"must be finite and >= 0, got -1.0"),
    (lambda d: 0.5, r"returned shape \(\) for damages of shape"),
    (lambda d: math.exp(-d), r"raised TypeError.*must take a NumPy array"),
])
def test_a_law_the_engine_cannot_evaluate_is_refused(bad, message):
    class Bad(geoslope.SofteningLaw):
        def ratio(self, damage):
            return bad(damage)

    with pytest.raises(ValueError, match=message):
        ratio_table(Bad(), pack_weights([core(1)])[-1])
