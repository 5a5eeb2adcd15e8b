"""Command line: geoslope run | sweep | chart | plan | validate | plugins | show."""

from __future__ import annotations

import argparse
import json
import logging
import math
import signal
import sys
import threading
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["main", "build_parser"]

DESCRIPTION = """\
Stability of cohesive granular slopes from the particle scale up.

  geoslope validate STUDY.yaml    check a study (and every file it names), run nothing
  geoslope run STUDY.yaml -o DIR  run it: DIR/results.h5 and figures
  geoslope sweep STUDY.yaml -o DIR  run its sweep's cases on Dask: DIR/summary.csv
  geoslope chart STUDY.yaml -o DIR  every method timed and scored: DIR/speed_accuracy.png
  geoslope plan STUDY.yaml        the plan of resolution: auto at target_error, run nothing
  geoslope show DIR/results.h5    summarise a results (or state) file
  geoslope plugins                list the installed plugins by role
  geoslope plugins --params NAME  a plugin's parameters and the fields it reads and writes

Progress goes to stderr: bars on a terminal, timestamped lines otherwise (-q: none).
"""


def _load(args):
    from geoslope.study.config import load_study

    return load_study(args.study, args.set or [])


def _output(args, study) -> tuple[Path, tuple | str]:
    """The output folder (-o, else outputs.dir) and how errors name it."""
    if args.output:
        return args.output, f"-o {args.output}"
    return study.config.outputs.dir, ("outputs", "dir")


def _fs(value: float, why: str) -> str:
    return f"{value:.3f}" if math.isfinite(value) else f"n/a ({why})"


def cmd_validate(args) -> int:
    from geoslope.study.checks import preflight

    study = _load(args)
    preflight(study, *_output(args, study))
    roles = [("source", study.source), ("graph", study.graph), ("surfaces", study.surfaces)]
    print(f"{args.study}: OK")
    for role, p in roles:
        print(f"  {role:10s} {p.name if p else '(none)'}")
    for v in study.variants:
        print(f"  variant {v.name!r}: weights {v.weights.name}, softening {v.softening.name}, "
              f"criterion {v.criterion.name}")
    for r in study.references:
        print(f"  reference  {r.name}")
    return 0


def cmd_run(args) -> int:
    from geoslope.io.folder import OutputFolder
    from geoslope.io.output import summary_table, write_staged
    from geoslope.runtime.progress import note
    from geoslope.study.checks import preflight
    from geoslope.study.run import run_study

    study = _load(args)
    if study.config.seeds is not None or study.config.sweep is not None:
        return cmd_sweep(args)  # an ensemble or a sweep runs through the same executor
    if study.source is None and not study.references:
        print(f"{args.study}: nothing to do: the study has neither a source nor references",
              file=sys.stderr)
        return 2
    outdir, outdir_key = _output(args, study)
    plan = None
    if study.config.resolution == "auto":
        from geoslope.study.planner import format_plan, make_plan

        plan = make_plan(study, outdir, outdir_key)
        print(format_plan(plan), flush=True)
        study, surfaces = plan.study, plan.surfaces
    else:
        surfaces = preflight(study, outdir, outdir_key)
    if args.output:  # config_resolved records the folder the results went to
        cfg = study.config
        study.config = cfg.model_copy(update={"outputs": cfg.outputs.model_copy(
            update={"dir": Path(args.output)})})
    keep = study.input_files() | {Path(args.study)}
    with OutputFolder(outdir, args.study, keep) as folder:  # locked; earlier outputs kept
        note(f"outputs go to {outdir}")
        res = run_study(study, checkpoint=folder.staging / "state.h5" if study.source else None,
                        surfaces=surfaces, search=plan.search if plan else None, warm_up=True)
        if plan is not None:
            res.plan = plan.record()
        written = folder.commit(write_staged(res, folder.staging))
    print(summary_table(res))
    if len(res.variants) > 1:
        from geoslope.analysis.comparison import compare, format_table

        print("\nvariants:\n" + format_table(compare(res.variants)))
    print("wrote: " + ", ".join(str(p) for p in written))
    return 0


def cmd_sweep(args) -> int:
    """Run the cases of a sweep (or an ensemble, ``seeds: N``) on Dask; print the summary."""
    import importlib.util

    import pandas as pd

    from geoslope.study.sweep import run_sweep

    outdir, _ = _output(args, _load(args))
    res = run_sweep(args.study, outdir, args.set or [], getattr(args, "scheduler", None),
                    getattr(args, "workers", None))
    table = res.summary
    cols = [c for c in table.columns if c not in ("case", "error", "results")
            and not (c.startswith("time_") and c != "time_s")]
    with pd.option_context("display.width", 200, "display.max_columns", 40,
                           "display.float_format", "{:.3f}".format):
        print(table[cols].to_string(index=False))
        ens = next((pd.read_csv(p) for p in res.written if p.name == "ensemble.csv"), None)
        if ens is not None:
            shown = ens[[c for c in ens.columns if not c.startswith("fs")
                         and c != "seeds"]].copy()
            for col in (c.removesuffix("_mean") for c in ens.columns if c.endswith("_mean")):
                shown[col] = [f"{m:.3f} ± {sd:.3f}" for m, sd in
                              zip(ens[f"{col}_mean"], ens[f"{col}_sd"], strict=True)]
            print("\nover seeds (mean ± sd):")
            print(shown.to_string(index=False))
    print(f"\n{len(table)} cases: {res.ran} run, {res.skipped} skipped (finished before), "
          f"{len(res.failed)} failed; {res.wall_time:.1f} s")
    for r in res.failed:
        print(f"  failed {r['id']} {r['keys']}: {r['error'].splitlines()[0]}")
    if importlib.util.find_spec("pyarrow") is None:
        print("summary as CSV only (install pyarrow for Parquet)")
    print("wrote: " + ", ".join(str(p) for p in res.written))
    return 1 if res.failed else 0


def cmd_plan(args) -> int:
    """Print the plan of a study at its target_error (`geoslope.study.planner`); run nothing."""
    from geoslope.study.planner import format_plan, make_plan

    study = _load(args)
    print(format_plan(make_plan(study)))
    return 0


def _size(text: str) -> float | str:
    """A particle size of --sizes: H / r̄, or 'study'."""
    from geoslope.study.chart import STUDY_SIZE

    if text == STUDY_SIZE:
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected H / r̄ (a number) or {STUDY_SIZE!r}, got "
                                         f"{text!r}") from None


def cmd_chart(args) -> int:
    """Time and score every method of a study; write DIR/speed_accuracy.{csv,png}."""
    from dataclasses import replace

    from geoslope.study import chart as sa
    from geoslope.study.checks import output_dir_problem

    options = sa.QUICK if args.quick else sa.ChartOptions()
    given = {k: tuple(v) if isinstance(v, list) else v for k, v in (
        ("seeds", args.seeds), ("sizes", args.sizes), ("dem_sizes", args.dem_sizes),
        ("densities", args.densities), ("lem_grids", args.lem_grids),
        ("reference_grid", args.reference_grid), ("reference", args.reference))
        if v is not None}
    options = replace(options, **given)
    options.check()
    study = _load(args)
    outdir = args.output or study.config.outputs.dir
    if problem := output_dir_problem(outdir, study.path):
        raise ValueError(f"-o {outdir}: cannot write the chart: {problem}")
    chart = sa.speed_accuracy(args.study, args.set or [], options)
    print(sa.format_table(chart))
    written = sa.write_chart(chart, outdir, study.config.outputs.dpi)
    print("wrote: " + ", ".join(str(p) for p in written))
    return 0


_BOUNDS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<=", "min_length": "len >=",
           "max_length": "len <="}


def _type_name(annotation) -> str:
    name = getattr(annotation, "__name__", None)
    return (name if name and not getattr(annotation, "__args__", None)
            else str(annotation).replace("typing.", ""))


def _not_loaded(reg, name: str) -> str:
    """Why ``--params NAME`` has no plugin `name`: the class was refused (and why), or a
    plugin module failed to import (its error: it may be the one that defines `name`), or
    it is not installed (the choices)."""
    refused = [why for (_, n), why in reg.rejected.items() if n == name]
    if refused:
        return f"plugin {name!r} was not loaded: " + "; ".join(refused)
    known = sorted({n for role in reg.index for n in reg.index[role]})
    broken = [e for e in reg.errors if e.error not in reg.rejected.values()]
    head = f"no plugin named {name!r}"
    if any(e.entry_point == name for e in broken):
        head = f"the plugin module {name!r} failed to load"
    if broken:
        head += ("; plugin modules that failed to load (one of them may define it): "
                 + "; ".join(f"{e.entry_point} ({e.module}): {e.error}" for e in broken))
    return f"{head}; installed: {', '.join(known)}"


def plugin_params(name: str) -> str:
    """What ``geoslope plugins --params NAME`` prints: each plugin called `name` with its
    parameters (type, default, range, description with units) and the fields it reads and
    writes (`geoslope.FIELDS`). ValueError naming the choices for an unknown name."""
    from geoslope.model.fields import FIELDS
    from geoslope.roles.registry import get_registry

    reg = get_registry()
    infos = [reg.index[role][name] for role in reg.index if name in reg.index[role]]
    if not infos:
        raise ValueError(_not_loaded(reg, name))
    out = []
    for info in infos:
        cls = info.cls
        out.append(f"{info.role} plugin {name!r} ({info.package} {info.version}, "
                   f"{cls.__module__}.{cls.__qualname__}): {info.description}")
        out.append(f"\nparameters (study section {info.role}, plugin: {name}):")
        fields = cls.Params.model_fields
        if not fields:
            out.append("  (none)")
        for key, f in fields.items():
            default = "required" if f.is_required() else f"default {f.get_default()!r}"
            bounds = " ".join(f"{op} {getattr(m, k)}" for m in f.metadata
                              for k, op in _BOUNDS.items() if hasattr(m, k))
            out.append(f"  {key}: {_type_name(f.annotation)}, {default}"
                       + (f", {bounds}" if bounds else ""))
            if f.description:
                out.append(f"      {f.description}")
        for title, names in (("reads", cls.reads), ("writes", cls.writes)):
            out.append(f"\n{title}:" + ("" if names else " (nothing)"))
            for n in names:
                fi = FIELDS[n]
                out.append(f"  {n:18s} {fi.location:9s} [{fi.units}] {fi.shape} {fi.dtype}: "
                           f"{fi.doc}")
        if getattr(cls, "needs_state", False):
            out.append("\nneeds_state: the packing (a study with a particle source)")
        if getattr(cls, "needs_analysis", False):
            out.append("\nneeds_analysis: searches on the packing, its void graph and the "
                       "study's weight model (geoslope.SearchContext)")
        out.append("")
    return "\n".join(out).rstrip()


def cmd_plugins(args) -> int:
    import geoslope
    from geoslope.model.slip_surface import package_of
    from geoslope.roles.base import ROLES
    from geoslope.roles.registry import get_registry

    if args.params:
        print(plugin_params(args.params))
        return 0
    reg = get_registry()
    print(f"geoslope {geoslope.__version__}")
    for role in ROLES:
        infos = reg.index[role]
        print(f"\n{role}:")
        if not infos:
            print("  (none installed)")
        for name in sorted(infos):
            i = infos[name]
            print(f"  {name:24s} {i.package + ' ' + i.version:28s} {i.description}")
    print("\nsurface kinds:")
    for kind, cls in sorted(geoslope.surface_kinds().items()):
        print(f"  {kind:24s} {package_of(cls.__module__):28s} {cls.__module__}.{cls.__qualname__}")
        made = [n for n, i in sorted(reg.index["surfaces"].items()) if kind in (i.cls.kinds or ())]
        refused = [n for n, i in sorted(reg.index["references"].items())
                   if i.cls.kinds is not None and kind not in i.cls.kinds]
        print(f"  {'':24s} made by {', '.join(made) or '(no generator declares it)'}; "
              f"references that cannot take it: {', '.join(refused) or 'none'}")
    for w in reg.warnings:
        print(f"\nwarning: {w}")
    if reg.errors:
        print("\nplugins that failed to load (skipped):")
        for e in reg.errors:
            print(f"  {e.entry_point} ({e.module}): {e.error}")
    return 0


def _file_kind(path: Path) -> str:
    """'results' or 'state' for the files geoslope writes; ValueError naming `path` otherwise."""
    import h5py

    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    try:
        with h5py.File(path, "r") as h5:
            if "fs_min" in h5.attrs and "config" in h5.attrs:
                return "results"
            if all(g in h5 for g in ("state", "contacts", "walls")):
                return "state"
    except OSError as exc:
        raise ValueError(f"{path}: not a readable HDF5 file (truncated, or not written by "
                         f"geoslope): {exc}") from None
    raise ValueError(f"{path}: an HDF5 file, but neither a geoslope results file (root "
                     "attributes fs_min, config) nor a state file (groups state, contacts, "
                     "walls); see docs/results-format.md")


def _number(value: float) -> float | None:
    """A float for JSON: None where it is not finite."""
    return float(value) if math.isfinite(value) else None


def state_summary(path: Path) -> dict:
    """What `geoslope show` reports of a state file, as plain data."""
    import geoslope

    s = geoslope.ParticleState.load(path)
    prov = s.provenance
    return {"file": str(path), "kind": "state", "particles": s.n_particles,
            "contacts": s.n_contacts, "bonded": int(s.bonded.sum()),
            "radius_range_m": [float(s.radius.min()), float(s.radius.max())],
            "walls": list(s.walls.names), "source": prov.get("source"), "seed": prov.get("seed"),
            "provenance": prov}


def _stored_surface(r, k: int) -> dict:
    """Surface `k` of results `r` as `show` reports it: its kind, params and summary line,
    and, where no installed plugin defines its kind, a note saying so (the stored kind and
    parameters are still shown)."""
    kind = r.surfaces["kind"][k].decode()
    params = r.surfaces["params"][k][:int(r.surfaces["n_params"][k])]
    out = {"kind": kind, "params": [float(x) for x in params]}
    try:
        out["line"] = r.surface(k).describe()
    except ValueError as exc:
        out["line"] = f"{kind} {[round(float(x), 3) for x in params]}"
        out["note"] = str(exc)
    return out


def results_summary(path: Path) -> dict:
    """What `geoslope show` reports of a results file, as plain data (NaN FS -> None + why)."""
    from geoslope.analysis.comparison import compare, from_results
    from geoslope.io.results import load_results

    r = load_results(path)
    a = r.attrs
    rows = compare(from_results(r))  # the variants in study order, first = baseline
    crit = int(a.get("critical_surface", -1))
    return {
        "file": str(path), "kind": "results", "title": a.get("title") or "",
        "fs": _number(float(a["fs_min"])), "fs_status": a.get("fs_min_status", "n/a"),
        "critical_surface": {key: v for key, v in _stored_surface(r, crit).items()
                             if key != "line"} if crit >= 0 and r.surfaces else None,
        "variants": {row["variant"]: _number(row["fs_min"]) for row in rows},
        "variant_critical": {row["variant"]: {
            "surfaces": [int(k) for k in row["critical_surfaces"].split()],
            "first": _stored_surface(r, int(row["critical_surfaces"].split()[0]))["line"]
            if row["tied"] else None} for row in rows},
        "comparison": [{k: _number(x) if isinstance(x, float) else x for k, x in row.items()}
                       for row in rows] if len(rows) > 1 else [],
        "references": {n: {"fs": _number(float(ref["fs_min"])), "notes": ref.get("notes") or ""}
                       for n, ref in r.references.items()},
        "counts": json.loads(a.get("counts", "{}")), "timings": dict(r.timings),
        "seed": a.get("seed"), "geoslope_version": a.get("geoslope_version")}


def _print_summary(d: dict) -> None:
    def fs(value, why):
        return _fs(math.nan if value is None else value, why)

    if d["kind"] == "state":
        lo, hi = d["radius_range_m"]
        print(f"{d['file']}: a packing (state file)")
        print(f"  particles {d['particles']}, contacts {d['contacts']}, bonded {d['bonded']}, "
              f"radii {lo:.4g}-{hi:.4g} m")
        print(f"  walls: {', '.join(d['walls']) or '(none)'}")
        print(f"  source {d['source'] or '?'}, seed {d['seed'] if d['seed'] is not None else '?'}")
        print(f"  analyse it with: source: {{plugin: state-file, path: {d['file']}}}")
        return
    print(f"{d['file']}: {d['title'] or '(untitled)'}")
    print(f"  FS (graph method): {fs(d['fs'], d['fs_status'])}")
    if d["critical_surface"]:
        c = d["critical_surface"]
        print(f"  critical surface: {c['kind']} {[round(x, 3) for x in c['params']]}"
              + (f" (not drawn: {c['note']})" if c.get("note") else ""))
    for name, value in d["variants"].items():
        crit = d["variant_critical"][name]
        tie = (f"; {len(crit['surfaces'])} surfaces tied at it: "
               + " ".join(map(str, crit["surfaces"][:12]))
               + (" ..." if len(crit["surfaces"]) > 12 else "") if len(crit["surfaces"]) > 1
               else "")
        print(f"  variant {name}: FS {fs(value, 'no surface slid')}"
              + (f", critical surface {crit['surfaces'][0]}: {crit['first']}{tie}"
                 if crit["surfaces"] else ""))
    if d["comparison"]:
        from geoslope.analysis.comparison import format_table

        print("  " + format_table(d["comparison"]).replace("\n", "\n  "))
    for name, ref in d["references"].items():
        print(f"  reference {name}: FS {fs(ref['fs'], ref['notes'] or 'none')}")
    if d["counts"]:
        print("  counts: " + ", ".join(f"{k} {v}" for k, v in d["counts"].items()))
    if d["timings"]:
        print("  timings: " + ", ".join(f"{k} {v:.1f} s" for k, v in d["timings"].items()))
    print(f"  seed {d['seed']}, geoslope {d['geoslope_version']}")


def cmd_show(args) -> int:
    path = Path(args.results)
    d = state_summary(path) if _file_kind(path) == "state" else results_summary(path)
    if args.json:
        print(json.dumps(d, indent=2, default=str))
    else:
        _print_summary(d)
    return 0


def _verbosity(parser: argparse.ArgumentParser, default) -> None:
    """-v / -q, accepted before and after the subcommand."""
    g = parser.add_mutually_exclusive_group()
    g.add_argument("-v", "--verbose", action="store_true", default=default,
                   help="log every step of every stage")
    g.add_argument("-q", "--quiet", action="store_true", default=default,
                   help="no progress and no stage lines (warnings, errors and the result only)")


def build_parser() -> argparse.ArgumentParser:
    import geoslope

    p = argparse.ArgumentParser(prog="geoslope", description=DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"geoslope {geoslope.__version__}")
    _verbosity(p, False)
    sub = p.add_subparsers(dest="command", required=True)

    def command(name: str, helptext: str) -> argparse.ArgumentParser:
        s = sub.add_parser(name, help=helptext, description=helptext)
        _verbosity(s, argparse.SUPPRESS)  # after the subcommand: keep the value given before
        return s

    for name, helptext in (("run", "run a study"),
                           ("validate", "check a study and the files it names, run nothing")):
        s = command(name, helptext)
        s.add_argument("study", type=Path, help="study YAML file")
        s.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                       help="override a config value (repeatable), e.g. scene.height=5 or "
                            "references.0.plugin=bishop")
        s.add_argument("-o", "--output", type=Path,
                       help="output folder (default: outputs.dir, relative to the study); "
                            "the outputs an earlier run of this study wrote there are "
                            "replaced once the new ones are complete (docs/results-format.md)")
    s = command("sweep", "run a study's sweep (seeds, value lists, variants) on Dask")
    s.add_argument("study", type=Path, help="study YAML file with a sweep section or seeds: N")
    s.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                   help="override a config value of every case (repeatable)")
    s.add_argument("-o", "--output", type=Path,
                   help="sweep folder (default: outputs.dir); finished cases there are skipped")
    s.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on the Dask cluster at ADDRESS (default: a new LocalCluster)")
    s.add_argument("--workers", type=int, metavar="N",
                   help="workers of the LocalCluster (default: one a core)")
    s = command("chart", "time every method the study can run at several resolutions and "
                         "score it against the converged reference: speed against accuracy")
    s.add_argument("study", type=Path, help="study YAML file with a particle source")
    s.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                   help="override a config value of every run (repeatable)")
    s.add_argument("-o", "--output", type=Path,
                   help="folder of speed_accuracy.csv and .png (default: outputs.dir)")
    s.add_argument("--seeds", type=int, nargs="+", metavar="SEED",
                   help="DEM seeds of the graph and DEM rows (default 1 2 3)")
    s.add_argument("--sizes", type=_size, nargs="+", metavar="H/R",
                   help="graph method's particle sizes H / mean radius, or 'study' "
                        "(default 20 30 45 60 90 study)")
    s.add_argument("--dem-sizes", type=_size, nargs="+", metavar="H/R",
                   help="DEM references' particle sizes (default 30 45 study)")
    s.add_argument("--densities", type=float, nargs="+", metavar="FRACTION",
                   help="fractions of the trial surfaces scored at the study's own size "
                        "(default 1 0.3 0.1)")
    s.add_argument("--lem-grids", type=int, nargs="+", metavar="N",
                   help="searches of the limit-equilibrium methods: N × N centres × N radii "
                        "(default 5 10 15 25)")
    s.add_argument("--reference-grid", type=int, metavar="N",
                   help="the reference's search, N × N centres × N radii (default 40)")
    s.add_argument("--reference", metavar="METHOD",
                   help="the limit-equilibrium method whose finest search is the reference "
                        "(default bishop)")
    s.add_argument("--quick", action="store_true",
                   help="2 seeds, sizes 20 30 study, DEM at 20, densities 1 0.3, searches 5 15, "
                        "reference 25 (options given explicitly win)")
    s = command("plan", "plan the study at its target_error (resolution: auto): domain, "
                        "particle size, surface search, DEM run length, expected error and "
                        "time; runs no DEM")
    s.add_argument("study", type=Path, help="study YAML file with a particle source")
    s.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                   help="override a config value (repeatable), e.g. target_error=0.02")
    s = command("plugins", "list installed plugins by role")
    s.add_argument("--params", metavar="NAME",
                   help="print the plugin NAME's parameters (defaults, ranges, units) and the "
                        "fields it reads and writes")
    s = command("show", "summarise a results file (results.h5) or a state file (state.h5)")
    s.add_argument("results", type=Path, help="an HDF5 file written by geoslope")
    s.add_argument("--json", action="store_true",
                   help="print the summary as JSON (FS that are not numbers as null)")
    return p


class Interrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C) or SIGTERM (``timeout``, a batch scheduler) received."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _interrupted(signum: int, frame) -> None:
    # a second signal must not break the clean-up the first one starts
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    raise Interrupted(signum)


@contextmanager
def _signals() -> Iterator[None]:
    """SIGINT and SIGTERM raise `Interrupted` (so every ``finally`` runs: worker processes
    end, earlier outputs stay); SIGXFSZ is ignored so that a write past ``ulimit -f`` fails
    with EFBIG, reported, instead of killing the process. Main thread only."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    sigs = {signal.SIGINT: _interrupted, signal.SIGTERM: _interrupted,
            signal.SIGXFSZ: signal.SIG_IGN}
    before = {sig: signal.signal(sig, handler) for sig, handler in sigs.items()}
    try:
        yield
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)


def _set_misplaced(argv: list[str]) -> str | None:
    """What is wrong with where or how a ``--set`` is written on the command line: before
    the subcommand, or its value after a space instead of ``=``; None if nothing."""
    parser = build_parser()
    commands = next(a.choices for a in parser._actions
                    if isinstance(a, argparse._SubParsersAction))
    first = next((k for k, a in enumerate(argv) if a in commands), len(argv))
    for k, a in enumerate(argv):
        if a == "--set" or a.startswith("--set="):
            item = a.removeprefix("--set=") if a != "--set" else " ".join(argv[k + 1:k + 2])
            if k < first:
                cmd = argv[first] if first < len(argv) else "run"
                return (f"--set {item}: --set goes after the subcommand and the study: "
                        f"geoslope {cmd} STUDY.yaml --set {item}")
            rest = argv[k + 2:k + 3] if a == "--set" else []
            if "=" not in item and rest and not rest[0].startswith("-") \
                    and not rest[0].endswith((".yaml", ".yml")):
                return (f"--set {item} {rest[0]}: expected key.path=value, one word: "
                        f"--set {item}={rest[0]}")
    return None


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 1 failed, 2 bad study, 128 + the
    signal when interrupted: 130 Ctrl-C, 143 SIGTERM)."""
    from geoslope.runtime import progress
    from geoslope.study.config import StudyError

    argv = sys.argv[1:] if argv is None else list(argv)
    if problem := _set_misplaced(argv):
        print(f"geoslope: {problem}", file=sys.stderr)
        return 2
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s", force=True)
    progress.configure("quiet" if args.quiet else None)
    handler = {"run": cmd_run, "validate": cmd_validate, "plugins": cmd_plugins,
               "show": cmd_show, "sweep": cmd_sweep, "chart": cmd_chart,
               "plan": cmd_plan}[args.command]
    try:
        with _signals():
            return handler(args)
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        what = " ".join(["geoslope", args.command, *map(str, [getattr(args, "study", "")])])
        print(f"{what.strip()}: interrupted by {signal.Signals(signum).name}; its worker "
              "processes are stopped and the earlier outputs are untouched", file=sys.stderr)
        return 128 + signum
    except StudyError as exc:
        print(exc, file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        if args.verbose:  # the traceback, the plugin's own frames included
            traceback.print_exc()
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        progress.configure(None)


if __name__ == "__main__":
    sys.exit(main())
