"""Guarded plugin calls: what a study asks of its plugins, checked.

An exception in a plugin, or a value the core cannot use, becomes a ValueError that names the
plugin (`plugin_label`): role, name, package and version, module, study section.
"""

from __future__ import annotations

import numpy as np

from geoslope.model.edge_sequence import EdgeSequence, EdgeWeights
from geoslope.model.fields import undeclared_writes
from geoslope.model.slip_surface import SlipSurface
from geoslope.model.state import ParticleState
from geoslope.roles.base import ReferenceResult, SearchContext, SofteningLaw
from geoslope.roles.registry import get_registry

__all__ = ["plugin_label", "call_plugin", "returned", "check_writes", "generate", "evaluate",
           "weigh", "softening_law"]


def plugin_label(plugin, section: str | None = None) -> str:
    """How errors name a plugin: role, name, package and version, module, study section."""
    module = type(plugin).__module__
    info = get_registry().index.get(plugin.role, {}).get(plugin.name)
    package = (f"{info.package} {info.version}".removesuffix(" ?")
               if info is not None and info.cls is type(plugin) else module.split(".")[0])
    where = f", study section {section}" if section else ""
    return f"{plugin.role} plugin {plugin.name!r} (package {package}, module {module}{where})"


def call_plugin(plugin, section: str | None, call: str, *args, value_errors: bool = True):
    """``plugin.<call>(*args)``; an exception becomes a ValueError naming the plugin (one
    that is a ValueError, the plugin's own message on bad input, only if `value_errors`)."""
    try:
        return getattr(plugin, call)(*args)
    except ValueError as exc:
        if not value_errors:
            raise
        raise ValueError(f"{plugin_label(plugin, section)}: {call}(): {exc}") from exc
    except Exception as exc:
        raise ValueError(f"{plugin_label(plugin, section)}: {call}() raised "
                         f"{type(exc).__name__}: {exc}") from exc


def returned(plugin, section: str | None, call: str, value, expected: type):
    """`value` if it is an `expected`, else a ValueError naming the plugin, the call (such as
    ``load()``) and the type."""
    if not isinstance(value, expected):
        raise ValueError(f"{plugin_label(plugin, section)}: {call} returned "
                         f"{type(value).__name__}, expected geoslope.{expected.__name__}")
    return value


def check_writes(plugin, section: str, call: str, value) -> None:
    """Refuse what `plugin`'s `call` returned if it carries optional fields the plugin does
    not declare in ``writes`` (`geoslope.model.fields.undeclared_writes`: cheap, no copies)."""
    extra = undeclared_writes(plugin, value)
    if extra:
        raise ValueError(f"{plugin_label(plugin, section)}: {call}() returned field(s) "
                         f"{', '.join(extra)} that it does not declare; add them to "
                         f"{type(plugin).__name__}.writes (geoslope.FIELDS)")


def generate(plugin, scene, state, value_errors: bool = True,
             context: SearchContext | None = None) -> list[SlipSurface]:
    """``plugin.generate(scene, state)`` (``plugin.search(scene, context)`` for a generator
    with ``needs_analysis``), checked: a list of `SlipSurface`."""
    call, arg = ("search", context) if plugin.needs_analysis else ("generate", state)
    out = call_plugin(plugin, "surfaces", call, scene, arg, value_errors=value_errors)
    bad = ([type(out).__name__] if not isinstance(out, list | tuple) else
           [type(x).__name__ for x in out if not isinstance(x, SlipSurface)])
    if bad:
        raise ValueError(f"{plugin_label(plugin, 'surfaces')}: {call}() returned "
                         f"{bad[0]}, expected a list of geoslope.SlipSurface")
    return list(out)


def evaluate(ref, section: str, scene, surfaces: list[SlipSurface], state, seed: int
             ) -> ReferenceResult:
    """``ref.evaluate(...)``, checked: a `ReferenceResult` with fs, flags (S,), fs finite or
    NaN, fs_min not infinite."""
    r = returned(ref, section, "evaluate()", call_plugin(ref, section, "evaluate", scene,
                                                         surfaces, state, seed), ReferenceResult)
    n = len(surfaces)
    for name in ("fs", "flags"):
        shape = np.shape(getattr(r, name))
        if shape != (n,):
            raise ValueError(f"{plugin_label(ref, section)}: evaluate() returned {name} of "
                             f"shape {shape} for {n} surfaces, expected ({n},)")
    if np.any(np.isinf(np.asarray(r.fs, float))) or np.isinf(float(r.fs_min)):
        raise ValueError(f"{plugin_label(ref, section)}: evaluate() returned an infinite FS; "
                         "a surface without an answer is NaN (with a flag)")
    return r


def weigh(model, section: str, state: ParticleState, sequence: EdgeSequence,
          surface: SlipSurface, scene, k: int) -> EdgeWeights:
    """``model.weights(...)`` for surface k, checked: an `EdgeWeights` of the sequence's
    length (K,), its E1 and E2 finite."""
    call = f"weights() on surface {k}"
    w = returned(model, section, call,
                 call_plugin(model, section, "weights", state, sequence, surface, scene),
                 EdgeWeights)
    if len(w.e1) != len(sequence):
        raise ValueError(f"{plugin_label(model, section)}: {call} returned {len(w.e1)} edges "
                         f"for a sequence of {len(sequence)} (shape ({len(w.e1)},), expected "
                         f"({len(sequence)},))")
    for name in ("e1", "e2_pre", "e2_post", "e2_fixed"):
        bad = ~np.isfinite(getattr(w, name))
        if np.any(bad):
            raise ValueError(f"{plugin_label(model, section)}: {call} returned {name} with "
                             f"{int(bad.sum())} non-finite value(s) (first at edge "
                             f"{int(np.argmax(bad))})")
    return w


_PROBE_DAMAGE = np.unique(np.concatenate([np.linspace(0.0, 1.0, 1001),
                                          *(np.arange(n + 1) / n for n in range(1, 101))]))
"""Broken fractions a law is tried on before a run (the engine then tabulates every one)."""


def softening_law(model, section: str, tan_phi: float) -> SofteningLaw:
    """``model.law(tan_phi)``, checked: a `SofteningLaw` whose ``ratio(D)`` the engine can
    tabulate (vectorised, finite, >= 0 on D in [0, 1])."""
    from geoslope.method.strength_reduction import law_ratio  # imports Numba

    law = returned(model, section, "law()", call_plugin(model, section, "law", tan_phi),
                   SofteningLaw)
    try:
        law_ratio(law, _PROBE_DAMAGE)
    except ValueError as exc:
        raise ValueError(f"{plugin_label(model, section)}: law() returned a law the engine "
                         f"cannot evaluate: {str(exc).removeprefix('laws: ')}") from exc
    return law
