"""Named graph-method presets: the weights, softening, criterion and reduction mode that
make one method, so a study (or a variant) can say ``method: paper`` and compare.

- ``mohr-coulomb`` (the default): the packing's contact forces against the macro
  Mohr–Coulomb strength of each contact's share of the surface, yielded runs keeping
  their capacity (docs/method.md §"Mohr–Coulomb weights");
- ``paper``: the paper's method read literally (docs/method.md §3):
  E2 from the DEM bond strengths, impact factor 2, progressive load passing,
  broken-fraction 0.9;
- ``paper-fixed-point``: the same weights and criterion with the order-independent
  fixed-point load passing (geoslope's default before the Mohr–Coulomb weights).

A section the study gives explicitly wins: with the preset's plugin it is merged over
the preset's parameters, with another plugin it replaces the preset's section.
"""

from __future__ import annotations

import copy
from typing import Any

__all__ = ["METHODS", "DEFAULT_METHOD", "METHOD_SECTIONS", "with_method"]

METHODS: dict[str, dict[str, dict[str, Any]]] = {
    "mohr-coulomb": {
        "weights": {"plugin": "mohr-coulomb"},
        "softening": {"plugin": "none"},
        "criterion": {"plugin": "moment-balance"},
        "reduction": {"mode": "fixed-point"},
    },
    "paper": {
        "weights": {"plugin": "paper", "impact_factor": 2.0, "friction": "macro"},
        "softening": {"plugin": "none"},
        "criterion": {"plugin": "broken-fraction", "threshold": 0.9},
        "reduction": {"mode": "progressive"},
    },
    "paper-fixed-point": {
        "weights": {"plugin": "paper", "impact_factor": 2.0, "friction": "macro"},
        "softening": {"plugin": "none"},
        "criterion": {"plugin": "broken-fraction", "threshold": 0.9},
        "reduction": {"mode": "fixed-point"},
    },
}
"""Preset name -> study sections it fills."""

DEFAULT_METHOD = "mohr-coulomb"
"""The method of a study that names none (docs/validation.md, "Accuracy suite")."""

METHOD_SECTIONS = ("weights", "softening", "criterion", "reduction")


def with_method(sections: dict[str, Any], method: str) -> dict[str, Any]:
    """``sections`` (a study or variant mapping) with the preset ``method`` filled in.

    Raises KeyError naming the choices for an unknown method. Sections that are not
    mappings are left as given for the schema to report.
    """
    if method not in METHODS:
        raise KeyError(f"unknown method {method!r}; choices: {', '.join(METHODS)}")
    out = dict(sections)
    for name, preset in METHODS[method].items():
        given = out.get(name)
        if given is None:
            out[name] = copy.deepcopy(preset)
        elif isinstance(given, dict) and given.get("plugin", preset.get("plugin")) == \
                preset.get("plugin"):
            out[name] = {**copy.deepcopy(preset), **given}
    return out
