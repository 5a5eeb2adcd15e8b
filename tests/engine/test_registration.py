"""The engine's plugins are found through the entry points, with valid declarations."""

import pytest

from geoslope.roles.registry import get_registry
from geoslope.testing import check_plugin

EXPECTED = {
    "weights": ["paper"],
    "criterion": ["broken-fraction", "cut-through", "moment-balance"],
    "softening": ["exponential", "half-angle", "none", "residual-ratio"],
}


@pytest.mark.parametrize("role, names", EXPECTED.items())
def test_registered(role, names):
    reg = get_registry()
    assert set(names) <= set(reg.names(role))
    for name in names:
        cls = reg.get(role, name)
        check_plugin(cls)
        cls(cls.Params())  # defaults are valid
