"""One contract, checked for every installed plugin (Landlab style)."""

from __future__ import annotations

import pytest

from geoslope.roles.base import ROLES
from geoslope.roles.registry import get_registry
from geoslope.testing import check_plugin

REG = get_registry()
ALL = [(role, name) for role in ROLES for name in REG.names(role)]


def test_builtin_families_all_load():
    assert not REG.errors, [f"{e.entry_point}: {e.error}" for e in REG.errors]
    expected = {"source": {"numba-dem", "liggghts", "state-file"}, "graph": {"void-cells"},
                "surfaces": {"circular"}, "weights": {"paper"},
                "softening": {"none", "half-angle", "residual-ratio", "exponential"},
                "criterion": {"broken-fraction", "cut-through", "moment-balance"},
                "references": {"bishop", "janbu", "spencer", "morgenstern-price", "ordinary",
                               "dem-strength-reduction", "dem-gravity-increase"}}
    for role, names in expected.items():
        assert names <= set(REG.names(role)), (role, names - set(REG.names(role)))


@pytest.mark.parametrize("role,name", ALL)
def test_plugin_keeps_the_contract(role, name):
    cls = REG.get(role, name)
    assert issubclass(cls, ROLES[role])
    check_plugin(cls)
