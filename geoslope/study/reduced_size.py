"""A study at reduced size, for trying the machinery and for the test suite."""

from __future__ import annotations

import json

__all__ = ["reduced_overrides"]


def reduced_overrides(raw: dict, factor: float = 2.0) -> list[str]:
    """``--set`` items (`geoslope.study.config.apply_overrides`) that shrink the study `raw` (its
    parsed YAML): particle radii, circle-grid steps and radius steps × `factor` (about
    1/factor² of the particles and of the circles), and a DEM strength reduction bisected
    only to 0.05."""
    def scaled(rng: list[float]) -> str:
        return json.dumps([rng[0], rng[1], rng[2] * factor])

    out = []
    src = raw.get("source") or {}
    for key in ("rmin", "rmax"):
        if key in src:
            out.append(f"source.{key}={src[key] * factor!r}")
    surf = raw.get("surfaces") or {}
    for axis in ("x", "y"):
        if axis in surf.get("centers", {}):
            out.append(f"surfaces.centers.{axis}={scaled(surf['centers'][axis])}")
    radii = surf.get("radii")
    if isinstance(radii, dict) and "range" in radii:
        out.append(f"surfaces.radii.range={scaled(radii['range'])}")
    elif isinstance(radii, dict):
        out.append(f"surfaces.radii.step={radii.get('step', 0.25) * factor!r}")
        out.append(f"surfaces.radii.extra={max(1, int(radii.get('extra', 10) // factor))}")
    for k, ref in enumerate(raw.get("references") or []):
        if ref.get("plugin") == "dem-strength-reduction":
            out.append(f"references.{k}.precision=0.05")
    return out
