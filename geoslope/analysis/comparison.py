"""The variants of a study compared with its baseline, the first variant (docs/results-format.md,
"Comparison of the variants").

Per variant: its critical FS and the surfaces tied at it; the surfaces that slid, and against
the baseline those that fell, rose, newly slid or no longer slid, with the mean and extreme
ΔFS over the surfaces that slid in both; the void vertices per FS class of the paper's map.
FS are compared exactly: the bisection puts every FS on the same grid of trial factors, so two
FS that differ differ by at least about the reduction tolerance.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from geoslope.method.fs_map import FS_CLASSES

__all__ = ["VariantArrays", "tied_critical", "compare", "format_table", "write_csv",
           "swept_parameters", "from_results", "class_columns"]

class _Variant(Protocol):
    name: str
    fs: np.ndarray
    status: np.ndarray
    vertex_fs: np.ndarray
    settings: dict


@dataclass(frozen=True)
class VariantArrays:
    """What the comparison needs of a variant, e.g. read back from a results file.

    fs, status : (S,) per trial surface (`geoslope.model.status.Status`); vertex_fs : (V,), +inf
    where no sequence through the vertex slid, NaN where none passes; settings : the
    variant's plugins and parameters.
    """

    name: str
    fs: np.ndarray
    status: np.ndarray
    vertex_fs: np.ndarray
    settings: dict


def from_results(results) -> list[VariantArrays]:
    """The variants of a `geoslope.Results` in study order (as written; first = baseline)."""
    given = json.loads(results.attrs.get("config_resolved", "{}")).get("variants") or []
    order = [v["name"] for v in given if v.get("name") in results.variants]
    order += [n for n in results.variants if n not in order]
    out = []
    for name in order:
        v = results.variants[name]
        out.append(VariantArrays(name, np.asarray(v["fs"]), np.asarray(v["status"]),
                                 np.asarray(v["vertex_fs"]), json.loads(v.get("settings", "{}"))))
    return out


def _slid(v: _Variant) -> np.ndarray:
    return np.isin(v.status, (0, 3))


def tied_critical(v: _Variant) -> np.ndarray:
    """Indices of every surface at the variant's critical FS (more than one: a tie)."""
    slid = _slid(v)
    if not np.any(slid):
        return np.zeros(0, np.int64)
    fs_min = np.min(v.fs[slid])
    return np.flatnonzero(slid & (v.fs == fs_min))


def _class_edges() -> np.ndarray:
    """Lower edges of the FS classes of the paper's map (`geoslope.method.fs_map.FS_CLASSES`)."""
    return FS_CLASSES[:-1]


def class_columns() -> list[str]:
    """Column names of the vertex counts per FS class, and of vertices with no FS."""
    edges = _class_edges()
    names = [f"v_fs<{edges[1]:g}"]
    names += [f"v_fs{lo:g}-{hi:g}" for lo, hi in zip(edges[1:-1], edges[2:], strict=True)]
    return names + [f"v_fs>{edges[-1]:g}", "v_no_fs"]


def _class_counts(vertex_fs: np.ndarray) -> list[int]:
    finite = np.isfinite(vertex_fs)
    edges = _class_edges()
    which = np.searchsorted(edges[1:], vertex_fs[finite], side="right")
    counts = np.bincount(which, minlength=len(edges))
    return [int(c) for c in counts] + [int((~finite).sum())]


def compare(variants: list[_Variant]) -> list[dict[str, Any]]:
    """One row per variant, against ``variants[0]``; the keys are the columns of
    ``variants.csv`` (docs/results-format.md)."""
    if not variants:
        return []
    base = variants[0]
    base_slid, base_tied = _slid(base), set(tied_critical(base).tolist())
    rows = []
    for v in variants:
        slid, tie = _slid(v), tied_critical(v)
        both = slid & base_slid
        dfs = v.fs[both] - base.fs[both]
        row: dict[str, Any] = {
            "variant": v.name,
            "fs_min": float(v.fs[tie[0]]) if len(tie) else float("nan"),
            "tied": len(tie),
            "critical_surfaces": " ".join(str(k) for k in tie),
            "shares_critical": bool(base_tied & set(tie.tolist())),
            "slid": int(slid.sum()),
            "fell": int((dfs < 0).sum()),
            "rose": int((dfs > 0).sum()),
            "unchanged": int((dfs == 0).sum()),
            "newly_slid": int((slid & ~base_slid).sum()),
            "no_longer_slid": int((base_slid & ~slid).sum()),
            "dfs_mean": float(dfs.mean()) if len(dfs) else float("nan"),
            "dfs_min": float(dfs.min()) if len(dfs) else float("nan"),
            "dfs_max": float(dfs.max()) if len(dfs) else float("nan"),
        }
        row.update(zip(class_columns(), _class_counts(v.vertex_fs), strict=True))
        rows.append(row)
    return rows


def format_table(rows: list[dict[str, Any]]) -> str:
    """The comparison as a plain-text table (FS with its tie count, counts, ΔFS, FS classes); a
    number given as None (JSON) is shown as missing."""
    if not rows:
        return ""
    rows = [{k: float("nan") if x is None else x for k, x in r.items()} for r in rows]
    classes = class_columns()
    head = ["variant", "FS (tied)", "slid", "fell", "rose", "new", "gone", "ΔFS mean",
            "ΔFS min", "ΔFS max", *(b.removeprefix("v_fs").removeprefix("v_") for b in classes)]
    body = []
    for r in rows:
        fs = "> F_max" if not np.isfinite(r["fs_min"]) else f"{r['fs_min']:.3f} ({r['tied']})"
        if r["tied"] and not r["shares_critical"]:
            fs += " *"
        body.append([r["variant"], fs, *(str(r[k]) for k in ("slid", "fell", "rose",
                                                             "newly_slid", "no_longer_slid")),
                     *("-" if not np.isfinite(r[k]) else f"{r[k]:+.3f}"
                       for k in ("dfs_mean", "dfs_min", "dfs_max")),
                     *(str(r[b]) for b in classes)])
    width = [max(len(x) for x in col) for col in zip(head, *body, strict=True)]
    fmt = [f"{{:{'<' if k == 0 else '>'}{w}}}" for k, w in enumerate(width)]
    lines = ["  ".join(f.format(x) for f, x in zip(fmt, row, strict=True)) for row in
             [head, *body]]
    lines.append(f"against the baseline {rows[0]['variant']!r}; FS (n): n surfaces tied at the "
                 "critical FS; * the critical surfaces differ from the baseline's; new / gone: "
                 "slid here and not in the baseline / the reverse; ΔFS over the surfaces that "
                 "slid in both; the last columns count the void vertices per FS class")
    return "\n".join(lines)


def write_csv(rows: list[dict[str, Any]], path: str | Path) -> Path:
    """Write the rows to `path` as CSV (via a temporary name, renamed when complete)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".partial")
    try:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _flat(settings: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in settings.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = value
    return out


def _key_path(flat_key: str) -> str:
    """``softening_params.ratio`` (a settings key) as the study's key path ``softening.ratio``."""
    head, _, rest = flat_key.partition(".")
    return f"{head.removesuffix('_params')}.{rest}" if rest else head


def swept_parameters(variants: list[_Variant]) -> list[tuple[str, list[int], list[float]]]:
    """Series of variants that differ in one numeric parameter only (at least 3 values).

    Returns (key path, variant indices, values) per series, values increasing.
    """
    flats = [_flat(v.settings) for v in variants]
    series = []
    keys = sorted({k for f in flats for k, x in f.items()
                   if isinstance(x, int | float) and not isinstance(x, bool)})
    for key in keys:
        groups: dict[str, list[int]] = {}
        for i, f in enumerate(flats):
            if key in f and isinstance(f[key], int | float) and not isinstance(f[key], bool):
                rest = json.dumps({k: x for k, x in f.items() if k != key}, sort_keys=True,
                                  default=str)
                groups.setdefault(rest, []).append(i)
        for members in groups.values():
            values = [float(flats[i][key]) for i in members]
            if len(set(values)) >= 3 and len(set(values)) == len(values):
                order = np.argsort(values)
                series.append((_key_path(key), [members[i] for i in order],
                               [values[i] for i in order]))
    return series
