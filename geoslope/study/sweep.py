"""Sweeps: one study expanded into cases, each a full study run, on a Dask cluster.

A study's ``sweep:`` section (or ``seeds: N``) expands it over seeds, value lists of
key paths (the ``--set`` paths) and named variants (sets of key paths); every
combination is a *case* (docs/sweeps.md). Each case is keyed by the hash of its
resolved config, so a re-run skips the cases already finished; a failed case is
recorded with its error and does not stop the others. Cases that differ only after
the source stage share one packing, computed once as its own task, saved with the
state-file machinery and read back through the ``state-file`` source.

Output folder::

    summary.csv, summary.parquet   one row a case (Parquet only if pyarrow is installed)
    ensemble.csv, ensemble.h5      when seeds are swept: FS mean ± sd, median map over seeds,
                                   each seed's critical surface on every seed's packing
    cases/<id>/                    a case: results.h5, figures, case.json (status, row)
    packings/<key>.h5              the shared packings
    sweep.json                     the study, the swept keys, the case ids
"""

from __future__ import annotations

import hashlib
import importlib.util
import itertools
import json
import logging
import os
import sys
import time
import traceback
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from geoslope.runtime import progress
from geoslope.study.config import Study, StudyError, load_study, parse_study, set_item

if TYPE_CHECKING:
    import pandas as pd
    from distributed import Client

__all__ = ["Case", "SweepPlan", "SweepResult", "plan_sweep", "run_sweep", "dask_client",
           "check_scheduler", "SCHEDULER_TIMEOUT",
           "load_sweep", "resolved_config", "ensemble_table", "ensemble_maps",
           "held_out_scores", "held_out_means"]

log = logging.getLogger("geoslope")

CASE_FILE = "case.json"
SUMMARY = "summary"
OWN_SOURCE = "state-file"
"""A source that only reads a file: cases using it need no shared packing."""
PACKING_SECONDS = "source_seconds"
"""Root attribute of a shared packing file: seconds its source stage took."""


def _yaml(value: Any) -> str:
    """`value` as a one-line YAML flow value, as the summary shows a swept value."""
    return yaml.safe_dump(value, default_flow_style=True, width=10**9).removesuffix(
        "\n...\n").strip()


def _digest(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:12]


def _plugin(p) -> dict | None:
    return None if p is None else {"plugin": p.name, **p.params.model_dump(mode="json")}


def resolved_config(study: Study) -> dict:
    """The config a run depends on, with every plugin's defaults filled in.

    Leaves out what does not change a result: the title, the output folder and the
    sweep/ensemble sections themselves.
    """
    cfg = study.config
    out = cfg.model_dump(mode="json", include={"seed", "scene", "sequences", "reduction",
                                               "limits", "outputs"})
    out["outputs"].pop("dir", None)
    out.update(source=_plugin(study.source), graph=_plugin(study.graph),
               surfaces=_plugin(study.surfaces),
               references=[_plugin(r) for r in study.references],
               variants=[{"name": v.name, "weights": _plugin(v.weights),
                          "softening": _plugin(v.softening), "criterion": _plugin(v.criterion),
                          "reduction": v.reduction.model_dump(mode="json")}
                         for v in study.variants])
    return out


@dataclass(frozen=True)
class Case:
    """One case of a sweep.

    id : hash of the resolved config (`resolved_config`).
    keys : swept key -> value (``seed``, key paths, ``variant``).
    overrides : the sweep's ``--set`` items (every case's).
    changes : key path -> value, what makes the case from the study (`Study.derive`).
    packing : key of the shared packing it reads, None if it runs its own source.
    """

    id: str
    keys: dict[str, Any]
    overrides: tuple[str, ...]
    changes: dict[str, Any]
    packing: str | None

    @property
    def set_items(self) -> list[str]:
        """The ``--set`` items that make the case from the study file, for display."""
        return [*self.overrides, *(set_item(k, v) for k, v in self.changes.items())]

    def study(self, text: str, path: Path, more: dict[str, Any] | None = None) -> Study:
        """The case's study from the study file's `text`, with `more` changes after its own."""
        return parse_study(text, path, self.overrides,
                           changes=[*self.changes.items(), *(more or {}).items()])


@dataclass
class SweepPlan:
    """A sweep expanded: the study text, its cases, the packings they share."""

    path: Path
    text: str
    cases: list[Case]
    packings: dict[str, Case] = field(default_factory=dict)
    """packing key -> a case that needs it (its study fixes the source stage)"""

    @property
    def swept(self) -> list[str]:
        """The swept keys, in case order."""
        return list(self.cases[0].keys) if self.cases else []


def _axes(study: Study) -> list[list[tuple[str, Any, dict[str, Any]]]]:
    """Per swept axis, its points as (key, value shown in the summary, changes)."""
    cfg = study.config
    sweep = cfg.sweep
    seeds = cfg.seeds if sweep is None or sweep.seeds is None else sweep.seeds
    axes = []
    if seeds is not None:
        seeds = list(range(cfg.seed, cfg.seed + seeds)) if isinstance(seeds, int) else seeds
        axes.append([("seed", s, {"seed": s}) for s in seeds])
    if sweep is not None:
        for key, values in sweep.values.items():
            axes.append([(key, v if isinstance(v, int | float | str | bool) else _yaml(v),
                          {key: v}) for v in values])
        if sweep.variants:
            axes.append([("variant", name, dict(sets)) for name, sets in sweep.variants.items()])
    return axes


def plan_sweep(path: str | Path, overrides: list[str] = ()) -> SweepPlan:
    """Expand the study at `path` into cases, validating every case before any work.

    Raises `StudyError` for a study without ``sweep`` or ``seeds``, or a case that does
    not validate (the message names the case's changes as ``--set`` items).
    """
    path = Path(path)
    base = load_study(path, list(overrides))
    axes = _axes(base)
    if not axes:
        raise StudyError(str(path), [("sweep", "nothing to sweep: give a sweep section "
                                      "(seeds, values, variants) or seeds: N")])
    cases: list[Case] = []
    packings: dict[str, Case] = {}
    for point in itertools.product(*axes):
        changes = {**{k: v for _, _, sets in point for k, v in sets.items()},
                   "sweep": None, "seeds": None}
        study = base.derive(changes)
        packing = None
        if study.source is not None and study.source.name != OWN_SOURCE:
            cfg = study.config
            packing = _digest({"scene": cfg.scene.model_dump(mode="json"), "seed": cfg.seed,
                               "source": _plugin(study.source)})
        case = Case(_digest(resolved_config(study)), {k: v for k, v, _ in point},
                    tuple(overrides), changes, packing)
        if packing is not None:
            packings.setdefault(packing, case)
        cases.append(case)
    ids = [c.id for c in cases]
    if len(set(ids)) != len(ids):
        same = [c.keys for c in cases if ids.count(c.id) > 1]
        raise StudyError(str(path), [("sweep", f"cases with the same config: {same[:4]}; "
                                      "a swept value changes nothing")])
    return SweepPlan(path, base.text, cases, packings)


def make_packing(text: str, path: Path, case: Case, dest: Path) -> Path:
    """Run the source stage of `case` and save the packing to `dest` (atomically)."""
    from geoslope.io.results import atomic_h5
    from geoslope.model.state import write_state
    from geoslope.study.checks import preflight

    progress.configure("quiet")
    study = case.study(text, path)
    preflight(study)
    t0 = time.perf_counter()
    state = study.source.load(study.scene, study.config.seed)
    dest.parent.mkdir(parents=True, exist_ok=True)
    with atomic_h5(dest) as h5:
        write_state(h5, state)
        h5.attrs[PACKING_SECONDS] = time.perf_counter() - t0
    return dest


def _packing_seconds(path: Path) -> float:
    import h5py

    try:
        with h5py.File(path, "r") as h5:
            return float(h5.attrs.get(PACKING_SECONDS, np.nan))
    except OSError:
        return float("nan")


def _row(res) -> dict[str, Any]:
    """A case's summary columns from its `StudyResult`."""
    row: dict[str, Any] = {}
    for k, v in enumerate(res.variants):
        suffix = "" if k == 0 else f"_graph_{v.name}"
        row[f"fs{suffix}"] = v.fs_min
        row[f"fs_status{suffix}"] = v.fs_status()
    for name, r in res.references.items():
        row[f"fs_{name}"] = r.fs_min
    for stage, t in res.timings.items():
        row[f"time_{stage.replace(':', '_')}_s"] = t
    return row


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(json.dumps(data, indent=1, default=str))
    os.replace(tmp, path)


def _record(case_dir: Path, case: Case, status: str, row: dict, error: str = "",
            packing: Path | None = None) -> dict:
    case_dir.mkdir(parents=True, exist_ok=True)
    record = {"id": case.id, "keys": case.keys, "overrides": case.set_items,
              "packing": str(packing or ""), "status": status, "error": error, "row": row}
    _write_json(case_dir / CASE_FILE, record)
    return record


def run_case(text: str, path: Path, case: Case, case_dir: Path,
             packing: Path | None = None) -> dict:
    """Run one case into `case_dir`; return its record (also written to ``case.json``).

    An error is caught and recorded (status ``failed``), never raised.
    """
    from geoslope.io.output import write_outputs
    from geoslope.study.checks import preflight
    from geoslope.study.run import run_study

    progress.configure("quiet")
    t0 = time.perf_counter()
    own = None if packing is None else {"source": {"plugin": OWN_SOURCE, "path": str(packing)}}
    try:
        study = case.study(text, path, own)
        surfaces = preflight(study, case_dir)
        res = run_study(study, surfaces=surfaces)
        write_outputs(res, case_dir)
    except Exception as exc:  # a failed case is recorded; the others go on
        log.debug("case %s failed:\n%s", case.id, traceback.format_exc())
        return _record(case_dir, case, "failed", {"time_s": time.perf_counter() - t0},
                       f"{type(exc).__name__}: {exc}", packing)
    row = {**_row(res), "time_s": time.perf_counter() - t0}
    return _record(case_dir, case, "ok", row, packing=packing)


def _finished(case_dir: Path) -> dict | None:
    """The record of a case finished by an earlier run, None if it must run."""
    try:
        record = json.loads((case_dir / CASE_FILE).read_text())
    except (OSError, ValueError):
        return None
    ok = record.get("status") == "ok" and (case_dir / "results.h5").is_file()
    return record if ok else None


SCHEDULER_TIMEOUT = 10.0
"""Seconds `check_scheduler` and the Dask client wait for a scheduler to answer."""


def check_scheduler(address: str, timeout: float = SCHEDULER_TIMEOUT) -> None:
    """ValueError naming `address` unless a Dask scheduler answers there (a TCP address:
    it opens with the 8-byte length of its handshake message, a small one), within
    `timeout` s. A Dask scheduler speaks first; an HTTP server or another service stays
    silent or sends something else. Other protocols (tls://, ucx://) are left to Dask."""
    import socket
    import struct

    scheme, _, rest = address.rpartition("://")
    if scheme not in ("", "tcp"):
        return
    host, _, port = rest.rpartition(":")
    try:
        with socket.create_connection((host.strip("[]") or "localhost", int(port)),
                                      timeout=timeout) as sock:
            head = b""
            while len(head) < 8:
                more = sock.recv(8 - len(head))
                if not more:
                    break
                head += more
    except ValueError:
        raise ValueError(f"--scheduler {address}: expected tcp://HOST:PORT") from None
    except TimeoutError:
        raise ValueError(f"--scheduler {address}: not a Dask scheduler (no handshake within "
                         f"{timeout:g} s)") from None
    except OSError as exc:
        raise ValueError(f"--scheduler {address}: cannot connect ({exc})") from None
    size = struct.unpack("<Q", head)[0] if len(head) == 8 else 0
    if not 0 < size < 1 << 20:
        raise ValueError(f"--scheduler {address}: not a Dask scheduler (its first bytes "
                         f"{head[:8]!r} are not a Dask handshake)")


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None,
                processes: bool = True) -> Iterator[Client]:
    """A Dask client: on the cluster at `scheduler`, else on a new `LocalCluster` of
    `workers` single-threaded workers (default: one a core), shut down on exit."""
    from distributed import Client, LocalCluster

    quiet = logging.getLogger("distributed")
    level = quiet.level
    if not log.isEnabledFor(logging.INFO):  # Dask's own INFO lines only with -v
        quiet.setLevel(logging.ERROR)
    try:
        if scheduler:
            check_scheduler(scheduler)
            with Client(scheduler, timeout=SCHEDULER_TIMEOUT) as client:
                yield client
            return
        n = workers or os.cpu_count() or 1
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                          dashboard_address=":0", silence_logs=logging.ERROR) as cluster, \
                Client(cluster) as client:
            yield client
    finally:
        quiet.setLevel(level)


class _CaseProgress:
    """One bar over cases (a line per finished case when stderr is a log)."""

    def __init__(self, total: int, mode: str) -> None:
        self.mode = mode
        self.total, self.done = total, 0
        self.bar = progress.progress_bar(total, "cases", "case") if mode == "bars" else None

    def update(self, record: dict) -> None:
        self.done += 1
        fs = record["row"].get("fs")
        what = (f"FS {fs:.3f}" if isinstance(fs, float) and np.isfinite(fs) else
                record["row"].get("fs_status", "no graph FS")) if record["status"] == "ok" \
            else f"failed: {record['error'].splitlines()[0][:200]}"
        keys = ", ".join(f"{k}={v}" for k, v in record["keys"].items())
        if self.bar is not None:
            self.bar.update()
            self.bar.set_postfix_str(f"{keys}: {what}"[:60])
        elif self.mode == "lines":
            print(f"[{time.strftime('%H:%M:%S')}]   case {self.done}/{self.total} {keys}: "
                  f"{what}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


@dataclass
class SweepResult:
    """What `run_sweep` did: the summary table and counts."""

    outdir: Path
    summary: pd.DataFrame
    ran: int
    skipped: int
    failed: list[dict]
    wall_time: float
    written: list[Path]


def _case_dir(outdir: Path, case: Case) -> Path:
    return outdir / "cases" / case.id


def _packing_path(outdir: Path, key: str) -> Path:
    return outdir / "packings" / f"{key}.h5"


def run_sweep(path: str | Path, outdir: str | Path, overrides: list[str] = (),
              scheduler: str | None = None, workers: int | None = None,
              processes: bool = True, client: Client | None = None) -> SweepResult:
    """Run every case of the sweep in the study at `path` into `outdir`.

    Cases run on `client` if given, else on the Dask cluster at `scheduler`, else on a
    new `LocalCluster` (`dask_client`). Finished cases (``cases/<id>/case.json`` says
    ok) are skipped; failed ones are run again. Writes the summary table.
    """
    t0 = time.perf_counter()
    plan = plan_sweep(path, overrides)
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    records: dict[str, dict] = {}
    todo = []
    for case in plan.cases:
        done = _finished(_case_dir(outdir, case))
        if done is not None:
            records[case.id] = done
        else:
            todo.append(case)
    progress.note(f"sweep: {len(plan.cases)} cases ({', '.join(plan.swept)}), "
                  f"{len(records)} already finished, {len(todo)} to run; "
                  f"{len({c.packing for c in todo} - {None})} packing(s) to share")
    if todo:
        bar = _CaseProgress(len(todo), progress.mode())  # before the cases are silenced
        with _quiet_cases(), (_use(client) if client is not None else
                                dask_client(scheduler, workers, processes)) as cl:
            _submit_all(cl, plan, todo, outdir, records, bar)
    failed = [r for r in records.values() if r["status"] != "ok"]
    summary = _summary(plan, records, outdir)
    written = _write_tables(summary, outdir, plan)
    return SweepResult(outdir, summary, len(todo), len(plan.cases) - len(todo), failed,
                       time.perf_counter() - t0, written)


@contextmanager
def _use(client: Client) -> Iterator[Client]:
    yield client


@contextmanager
def _quiet_cases() -> Iterator[None]:
    """Silence the cases' stage lines (workers may be threads of this process)."""
    before = progress.mode()
    progress.configure("quiet")
    try:
        yield
    finally:
        progress.configure(before)


def _submit_all(client: Client, plan: SweepPlan, todo: list[Case], outdir: Path,
                records: dict[str, dict], bar: _CaseProgress) -> None:
    from distributed import as_completed

    run = uuid.uuid4().hex[:8]  # task keys of this run: a re-run never gets a stale result
    packings: dict[str, Any] = {}
    for key in {c.packing for c in todo} - {None}:
        dest = _packing_path(outdir, key)
        packings[key] = dest if dest.is_file() else client.submit(
            make_packing, plan.text, plan.path, plan.packings[key], dest,
            key=f"packing-{key}-{run}", pure=False)
    futures = {client.submit(run_case, plan.text, plan.path, case, _case_dir(outdir, case),
                             packings.get(case.packing), key=f"case-{case.id}-{run}",
                             pure=False): case for case in todo}
    try:
        for future in as_completed(futures):
            case = futures[future]
            try:
                record = future.result()
            except Exception as exc:  # the packing failed, or the worker died
                record = _record(_case_dir(outdir, case), case, "failed", {},
                                 f"{type(exc).__name__}: {exc}")
            records[case.id] = record
            bar.update(record)
    finally:
        bar.close()
        client.cancel(list(futures))


def _summary(plan: SweepPlan, records: dict[str, dict], outdir: Path) -> pd.DataFrame:
    import pandas as pd

    rows = []
    for case in plan.cases:
        r = records[case.id]
        shared = {} if case.packing is None else {
            "time_packing_s": _packing_seconds(_packing_path(outdir, case.packing))}
        rows.append({"case": case.id, **case.keys, "status": r["status"], **r["row"],
                     **shared, "error": r["error"],
                     "results": str(_case_dir(Path(), case) / "results.h5")
                     if r["status"] == "ok" else ""})
    return pd.DataFrame(rows)


def ensemble_table(summary: pd.DataFrame,
                   held_out: list[dict[str, Any] | None] | None = None) -> pd.DataFrame | None:
    """FS over seeds, per combination of the other swept keys: n, mean, sd, min, max of
    the graph FS and every reference FS, and the per-seed values. With `held_out`
    (`held_out_scores`), the critical surface of least mean FS on the other seeds'
    packings: ``held_out_surface_seed`` (whose it is), ``fs_held_out_mean``, ``_sd`` (on
    those packings), ``fs_held_out_own`` (on its own). None without seeds."""
    import pandas as pd

    if "seed" not in summary:
        return None
    fs_cols = [c for c in summary.columns if c == "fs" or (c.startswith("fs_") and
                                                         not c.startswith("fs_status"))]
    rows = []
    for k, (keys, g) in enumerate(_seed_groups(summary)):
        row: dict[str, Any] = {**keys, "n_seeds": len(g)}
        for col in fs_cols:
            v = g[col].astype(float)
            row.update({f"{col}_mean": v.mean(), f"{col}_sd": v.std(ddof=1) if len(v) > 1
                        else float("nan"), f"{col}_min": v.min(), f"{col}_max": v.max()})
        row["seeds"] = " ".join(str(s) for s in g["seed"])
        row["fs_per_seed"] = " ".join(f"{x:.4f}" for x in g["fs"]) if "fs" in g else ""
        h = None if held_out is None else held_out[k]
        if h is not None and h["best"] >= 0:
            b = h["best"]
            others = np.delete(h["fs"][b], b)
            row.update(held_out_surface_seed=h["seeds"][b], fs_held_out_mean=h["held_out"][b],
                       fs_held_out_sd=others.std(ddof=1) if len(others) > 1 else float("nan"),
                       fs_held_out_own=h["fs"][b, b])
        rows.append(row)
    return pd.DataFrame(rows)


def _seed_groups(summary: pd.DataFrame) -> list[tuple[dict, pd.DataFrame]]:
    """The finished cases by combination of the swept keys other than the seed."""
    start = list(summary.columns).index("status")
    others = [k for k in summary.columns[1:start] if k != "seed"]
    ok = summary[summary["status"] == "ok"]
    if not others:
        return [({}, ok)]
    return [(dict(zip(others, key if isinstance(key, tuple) else (key,), strict=True)), g)
            for key, g in ok.groupby(others, sort=False, dropna=False)]


def held_out_scores(plan: SweepPlan, summary: pd.DataFrame,
                    outdir: Path) -> list[dict[str, Any] | None]:
    """Each seed's critical surface scored on every seed's packing, per combination of
    the other swept keys (docs/sweeps.md, "Held-out packings").

    A search on one packing finds the surface that packing's contact forces favour most;
    on the other seeds' packings the same surface shows what belongs to the slope. Each
    case's study is run again on the packing its results file holds, without references,
    on the group's critical surfaces (of its first variant). Returns, in `_seed_groups`
    order, one dict per group: ``seeds`` (n,); ``fs`` (n, n) graph FS, row a seed a's
    critical surface, column b on seed b's packing (NaN where its sequence is invalid or
    it did not slide); ``held_out`` (n,) each row's mean over the other seeds' packings
    (NaN unless it slid on all of them); ``best`` the row of least ``held_out`` (-1 if
    none). None for a group of fewer than 2 seeds whose critical surface is known.
    """
    from geoslope.io.results import load_results
    from geoslope.study.run import run_study

    cases = {c.id: c for c in plan.cases}
    out: list[dict[str, Any] | None] = []
    for keys, g in _seed_groups(summary):
        try:
            rows, surfaces = [], []
            for r in g.itertuples():
                res = load_results(outdir / r.results) if r.results else None
                if res is not None and int(res.attrs["critical_surface"]) >= 0:
                    rows.append(r)
                    surfaces.append(res.surface(int(res.attrs["critical_surface"])))
            if len(rows) < 2:
                out.append(None)
                continue
            fs = np.full((len(rows), len(rows)), np.nan)
            with progress.progress_bar(len(rows), "held-out packings", "packing") as bar, \
                    _quiet_cases():
                for b, r in enumerate(rows):
                    study = cases[r.case].study(plan.text, plan.path, {
                        "source": {"plugin": OWN_SOURCE, "path": str(outdir / r.results)},
                        "references": [], "search.enabled": False})  # these surfaces only
                    fs[:, b] = run_study(study, surfaces=surfaces).variants[0].fs
                    bar.update()
        except Exception as exc:  # the cases' own results stand without it
            log.warning("held-out packings %s: not scored (%s: %s)", keys or "",
                        type(exc).__name__, exc)
            out.append(None)
            continue
        held_out, best = held_out_means(fs)
        out.append({"seeds": np.array([r.seed for r in rows]), "fs": fs,
                    "held_out": held_out, "best": best})
    return out


def held_out_means(fs: np.ndarray) -> tuple[np.ndarray, int]:
    """(held_out (n,), best) of a held-out matrix `fs` (n, n), n >= 2 (row a: seed a's
    surface, column b: on seed b's packing): each row's mean over the other columns, NaN
    where one of them is NaN, and the row of least such mean (-1 if every row is NaN)."""
    n = len(fs)
    held_out = np.where(np.eye(n, dtype=bool), 0.0, fs).sum(axis=1) / (n - 1)
    best = int(np.nanargmin(held_out)) if np.isfinite(held_out).any() else -1
    return held_out, best


def ensemble_maps(summary: pd.DataFrame, outdir: Path,
                  held_out: list[dict[str, Any] | None] | None = None) -> Path | None:
    """``ensemble.h5``: per combination of the other swept keys, the median over seeds of
    the per-vertex FS map, on a common grid (each seed's packing has its own void cells),
    and the `held_out_scores` (``held_out_fs (n, n)``, ``held_out_seeds (n,)``).

    Grid spacing h = 2 × the mean particle radius; a grid point takes, from each seed, the
    FS of the nearest void cell within h (as in the map: inf where no surface through it
    slid, NaN where none passes). Groups
    ``ensemble_<k>`` hold ``x, y`` (m), ``fs_median (ny, nx)`` and ``n_seeds``, the seeds
    with a value there; attribute ``keys`` (JSON). None without seeds.
    """
    import h5py
    from scipy.spatial import cKDTree

    from geoslope.io.results import atomic_h5
    from geoslope.model.hdf5 import write_dataset

    if "seed" not in summary:
        return None
    dest = outdir / "ensemble.h5"
    with atomic_h5(dest) as out:
        for k, (keys, g) in enumerate(_seed_groups(summary)):
            h = None if held_out is None else held_out[k]
            if h is not None:
                e = out.require_group(f"ensemble_{k}")
                e.attrs["keys"] = json.dumps(keys, default=str)
                write_dataset(e, "held_out_fs", h["fs"])
                write_dataset(e, "held_out_seeds", h["seeds"])
            maps = []
            for rel in g["results"]:
                with h5py.File(outdir / rel, "r") as h5:
                    if "map" not in h5:
                        continue
                    maps.append((h5["graph/vertex_xy"][1:], h5["map/vertex_fs"][1:],
                                 float(np.mean(h5["state/radius"][()]))))
            if not maps:
                continue
            spacing = 2.0 * float(np.mean([r for _, _, r in maps]))
            xy = np.concatenate([m[0] for m in maps])
            x = np.arange(xy[:, 0].min(), xy[:, 0].max() + spacing, spacing)
            y = np.arange(xy[:, 1].min(), xy[:, 1].max() + spacing, spacing)
            grid = np.stack(np.meshgrid(x, y), axis=-1).reshape(-1, 2)
            values = np.full((len(maps), len(grid)), np.nan)
            for n, (vxy, vfs, _) in enumerate(maps):
                dist, idx = cKDTree(vxy).query(grid, distance_upper_bound=spacing)
                near = np.isfinite(dist)
                values[n, near] = vfs[idx[near]]
            count = (~np.isnan(values)).sum(0)
            median = np.full(len(grid), np.nan)
            some = count > 0
            median[some] = np.nanmedian(values[:, some], axis=0)
            e = out.require_group(f"ensemble_{k}")
            e.attrs["keys"] = json.dumps(keys, default=str)
            e.attrs["spacing"] = spacing
            write_dataset(e, "x", x, "m")
            write_dataset(e, "y", y, "m")
            write_dataset(e, "fs_median", median.reshape(len(y), len(x)))
            write_dataset(e, "n_seeds", count.reshape(len(y), len(x)))
    return dest


def _write_tables(summary: pd.DataFrame, outdir: Path, plan: SweepPlan) -> list[Path]:
    """summary.csv (and .parquet with pyarrow), ensemble.csv when seeds were swept."""
    written = []

    def put(name: str, write) -> None:
        dest = outdir / name
        tmp = dest.with_name(dest.name + ".partial")
        write(tmp)
        os.replace(tmp, dest)
        written.append(dest)

    put(f"{SUMMARY}.csv", lambda p: summary.to_csv(p, index=False))
    if importlib.util.find_spec("pyarrow") is not None:
        put(f"{SUMMARY}.parquet", lambda p: summary.to_parquet(p, index=False))
    held_out = held_out_scores(plan, summary, outdir) if "seed" in summary else None
    ens = ensemble_table(summary, held_out)
    if ens is not None:
        put("ensemble.csv", lambda p: ens.to_csv(p, index=False))
        maps = ensemble_maps(summary, outdir, held_out)
        if maps is not None:
            written.append(maps)
    _write_json(outdir / "sweep.json", {"study": str(plan.path), "swept": plan.swept,
                                        "cases": [c.id for c in plan.cases]})
    return written


def load_sweep(outdir: str | Path) -> pd.DataFrame:
    """A sweep's summary table (``summary.parquet`` if present, else ``summary.csv``)."""
    import pandas as pd

    outdir = Path(outdir)
    parquet, csv = outdir / f"{SUMMARY}.parquet", outdir / f"{SUMMARY}.csv"
    if parquet.is_file() and importlib.util.find_spec("pyarrow") is not None:
        return pd.read_parquet(parquet)
    if csv.is_file():
        return pd.read_csv(csv, keep_default_na=False, na_values=[""])
    raise ValueError(f"{outdir}: no {SUMMARY}.csv; is it the output folder of geoslope sweep?")
