"""Sweeps on Dask: cases from seeds × values × variants, resumable, a failed case recorded
without stopping the others, one packing shared by the cases that differ after the source."""

from __future__ import annotations

import json
import types
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

import geoslope
import geoslope.roles.registry
from geoslope.study.config import StudyError
from geoslope.study.sweep import (
    dask_client,
    ensemble_table,
    held_out_scores,
    load_sweep,
    plan_sweep,
    run_sweep,
)

from ..small_study import SMALL, small_study

BASE = small_study("references: [{plugin: bishop}]\noutputs: {dir: out, figures: false}\n",
                   title="small sweep")
# four cases; the last refuses to run (its trial surfaces exceed its limit) in the worker;
# on the same circles (no circle search: each case's search would end on its own circles)
SWEEP = BASE + """\
search: false
sweep:
  variants:
    none: {softening: {plugin: none}}
    half-angle: {softening: {plugin: half-angle}}
    residual: {softening: {plugin: residual-ratio, ratio: 0.5}}
    too-many: {limits.surfaces: 10}
"""


@pytest.fixture(scope="module")
def client():
    """An in-process cluster of two workers, shut down after the module."""
    with dask_client(workers=2, processes=False) as c:
        yield c


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "sweep.yaml"
    path.write_text(text)
    return path


def test_failed_case_recorded_finished_cases_skipped(tmp_path, client):
    study = write(tmp_path, SWEEP)
    out = tmp_path / "out"
    first = run_sweep(study, out, client=client)
    assert (first.ran, first.skipped) == (4, 0)
    table = first.summary
    assert list(table["variant"]) == ["none", "half-angle", "residual", "too-many"]
    assert list(table["status"]) == ["ok", "ok", "ok", "failed"]
    [failed] = first.failed
    assert failed["keys"] == {"variant": "too-many"} and "limits.surfaces" in failed["error"]
    ok = table[table["status"] == "ok"]
    assert np.all(np.isfinite(ok["fs"])) and np.all(np.isfinite(ok["fs_bishop"]))
    assert ok["fs_bishop"].nunique() == 1  # the reference does not depend on the softening
    assert ok.loc[ok["variant"] == "half-angle", "fs"].item() <= \
        ok.loc[ok["variant"] == "none", "fs"].item()  # softening lowers the FS
    assert {"time_s", "time_reduction_s", "time_reference_bishop_s"} <= set(table.columns)
    for rel in ok["results"]:
        assert geoslope.load_results(out / rel).fs_min == pytest.approx(
            ok.loc[ok["results"] == rel, "fs"].item())
    stamps = {rel: (out / rel).stat().st_mtime_ns for rel in ok["results"]}

    again = run_sweep(study, out, client=client)
    assert (again.ran, again.skipped) == (1, 3)  # only the failed case runs again
    assert {rel: (out / rel).stat().st_mtime_ns for rel in ok["results"]} == stamps
    assert len(again.summary) == 4 and [f["keys"]["variant"] for f in again.failed] == \
        ["too-many"]
    back = load_sweep(out)
    assert list(back["case"]) == list(table["case"])
    assert np.allclose(back["fs"], table["fs"], equal_nan=True)
    record = json.loads((out / "cases" / failed["id"] / "case.json").read_text())
    assert record["status"] == "failed" and record["error"] == failed["error"]


class ToySourceParams(geoslope.PluginParams):
    log: str
    fail: bool = False
    force_step: float = 0.0
    """contact forces × (1 + force_step × (seed − 1))"""


class ToySource(geoslope.ParticleSource):
    """Reads the committed packing and notes every call: a stand-in for a DEM run."""

    name = "toy-packing"
    description = "test source"
    Params = ToySourceParams
    writes = ("velocity", "fixed", "fn", "fs", "bonded", "nbs", "sbs", "walls.segments",
              "walls.force")  # what the saved packing holds

    def load(self, scene, seed):
        with open(self.params.log, "a") as f:
            f.write(f"{seed}\n")
        if self.params.fail:
            raise RuntimeError("the DEM blew up")
        state = geoslope.ParticleState.load(SMALL)
        scale = 1.0 + self.params.force_step * (seed - 1)
        state.fn, state.fs = state.fn * scale, state.fs * scale
        return state


@pytest.fixture
def toy_registry(monkeypatch):
    reg = geoslope.roles.registry.PluginRegistry()
    mod = types.ModuleType("toy_packing")
    mod.register_particle_sources = geoslope.hookimpl(lambda: [ToySource])
    reg.register(mod, "toy-packing")
    monkeypatch.setattr(geoslope.roles.registry, "_REGISTRY", reg)
    return reg


def test_cases_share_the_packing_of_their_seed(tmp_path, client, toy_registry):
    calls = tmp_path / "calls.txt"
    text = BASE.replace(f"{{plugin: state-file, path: {SMALL}}}",
                        f"{{plugin: toy-packing, log: {calls}}}") + """\
sweep:
  seeds: [3, 4]
  variants:
    none: {softening: {plugin: none}}
    half-angle: {softening: {plugin: half-angle}}
"""
    res = run_sweep(write(tmp_path, text), tmp_path / "out", client=client)
    assert list(res.summary["status"]) == ["ok"] * 4, res.failed
    assert sorted(calls.read_text().split()) == ["3", "4"]  # one source run per seed
    packings = {json.loads((tmp_path / "out" / r).with_name("case.json").read_text())["packing"]
                for r in res.summary["results"]}
    assert len(packings) == 2 and all(Path(p).is_file() for p in packings)
    assert (res.summary["time_packing_s"] > 0).all()
    ens = (tmp_path / "out" / "ensemble.csv").read_text().splitlines()
    assert ens[0].startswith("variant,n_seeds,fs_mean,fs_sd") and len(ens) == 3
    with h5py.File(tmp_path / "out" / "ensemble.h5") as h5:  # median map over the seeds
        for k, variant in enumerate(["none", "half-angle"]):
            g = h5[f"ensemble_{k}"]
            assert json.loads(g.attrs["keys"]) == {"variant": variant}
            fs = res.summary.loc[res.summary["variant"] == variant, "fs"]
            assert np.nanmin(g["fs_median"][()]) == pytest.approx(fs.iloc[0])
            assert g["n_seeds"][()].max() == 2


def test_each_seeds_critical_surface_is_scored_on_every_seeds_packing(tmp_path, client,
                                                                      toy_registry):
    # the toy packings' contact forces grow with the seed, × 1, 1.25, 1.5: a surface's
    # Mohr–Coulomb FS, Σ max(c ℓ + λ tanφ Fn′, 0) / (λ Σ E1), can only fall as λ grows
    import pandas as pd

    text = BASE.replace(f"{{plugin: state-file, path: {SMALL}}}",
                        f"{{plugin: toy-packing, log: {tmp_path / 'calls.txt'}, "
                        "force_step: 0.25}") + "sweep: {seeds: [1, 2, 3]}\n"
    res = run_sweep(write(tmp_path, text), tmp_path / "out", client=client)
    assert list(res.summary["status"]) == ["ok"] * 3, res.failed
    with h5py.File(tmp_path / "out" / "ensemble.h5") as h5:
        fs, seeds = h5["ensemble_0/held_out_fs"][()], h5["ensemble_0/held_out_seeds"][()]
    assert list(seeds) == [1, 2, 3]
    # on its own packing a critical surface has its case's FS
    assert np.allclose(np.diag(fs), res.summary["fs"], rtol=0, atol=1e-12)
    tolerance = 1e-3  # the reduction's bisection
    assert np.all(np.diff(fs, axis=1) <= 2 * tolerance)
    assert np.all(fs[:, -1] < fs[:, 0] - 0.01)
    held_out = (fs.sum(axis=1) - np.diag(fs)) / 2
    best = int(np.argmin(held_out))
    ens = pd.read_csv(tmp_path / "out" / "ensemble.csv").iloc[0]
    assert ens["held_out_surface_seed"] == seeds[best]
    assert ens["fs_held_out_mean"] == pytest.approx(held_out[best])
    assert ens["fs_held_out_own"] == pytest.approx(fs[best, best])
    assert ens["fs_held_out_sd"] == pytest.approx(np.delete(fs[best], best).std(ddof=1))
    # a packing that cannot be read back costs the held-out scores, not the cases' tables
    (tmp_path / "out" / res.summary["results"].iloc[1]).write_bytes(b"not HDF5")
    plan = plan_sweep(tmp_path / "sweep.yaml")
    assert held_out_scores(plan, res.summary, tmp_path / "out") == [None]
    assert ensemble_table(res.summary, [None]).columns.tolist() == \
        ensemble_table(res.summary).columns.tolist()


def test_a_failed_packing_fails_its_cases_only(tmp_path, client, toy_registry):
    """An error outside a case (here its packing task; a dead worker alike) is recorded."""
    calls = tmp_path / "calls.txt"
    text = BASE.replace(f"{{plugin: state-file, path: {SMALL}}}",
                        f"{{plugin: toy-packing, log: {calls}}}") + """\
sweep:
  variants:
    good: {softening: {plugin: none}}
    bad: {source.fail: true}
"""
    res = run_sweep(write(tmp_path, text), tmp_path / "out", client=client)
    assert list(res.summary["status"]) == ["ok", "failed"]
    assert res.failed[0]["error"] == "RuntimeError: the DEM blew up"
    assert res.summary["error"].iloc[1] == "RuntimeError: the DEM blew up"


def test_plan_expands_and_validates_before_any_work(tmp_path):
    plan = plan_sweep(write(tmp_path, BASE + "sweep: {seeds: 3, values: "
                                      "{reduction.step: [0.01, 0.02]}}\n"))
    assert [c.keys for c in plan.cases][:2] == [{"seed": 10037, "reduction.step": 0.01},
                                                {"seed": 10037, "reduction.step": 0.02}]
    assert len(plan.cases) == 6 and len({c.id for c in plan.cases}) == 6
    assert plan.packings == {}  # the state-file source reads its file: nothing to share
    case = plan.cases[1]  # its values typed, shown as --set items
    assert case.changes == {"seed": 10037, "reduction.step": 0.02, "sweep": None, "seeds": None}
    assert case.set_items == ["seed=10037", "reduction.step=0.02", "sweep=null", "seeds=null"]
    study = case.study(plan.text, plan.path)
    assert study.config.reduction.step == 0.02 and study.config.sweep is None
    same = plan_sweep(write(tmp_path, BASE + "seeds: 3\n"))
    assert [c.keys["seed"] for c in same.cases] == [10037, 10038, 10039]
    assert [c.id for c in same.cases] == [c.id for c in plan.cases[::2]]  # hash of the config
    for bad, says in ((BASE, "nothing to sweep"),
                      (BASE + "seeds: 2\nsweep: {seeds: 2}\n", "given twice"),
                      (BASE + "sweep: {values: {seed: [1, 2]}}\n", "sweep.seeds"),
                      (BASE + "sweep: {values: {reduction.step: [-1]}}\n",
                       "--set reduction.step=-1"),
                      (BASE + "sweep: {values: {reduction.step: [0.01, 0.010]}}\n",
                       "cases with the same config")):
        with pytest.raises(StudyError, match=says.replace(".", r"\.")):
            plan_sweep(write(tmp_path, bad))


def test_sweep_seeds_is_the_paper_case_over_8_seeds_and_4_laws():
    configs = Path(__file__).resolve().parents[2] / "configs"
    plan = plan_sweep(configs / "sweep-seeds.yaml")
    assert len(plan.cases) == 32 and len(plan.packings) == 8  # one packing a seed
    assert {c.keys["seed"] for c in plan.cases} == set(range(1, 9))
    assert len({c.keys["variant"] for c in plan.cases}) == 4
    sweep = yaml.safe_load((configs / "sweep-seeds.yaml").read_text())
    paper = yaml.safe_load((configs / "paper-case.yaml").read_text())
    for key in ("seed", "scene", "graph", "surfaces", "sequences", "method", "reduction"):
        assert sweep[key] == paper[key], key
    assert sweep["source"]["plugin"] == paper["source"]["plugin"]  # its settings may differ


def test_run_of_an_ensemble_goes_through_the_sweep(tmp_path, client, monkeypatch, capsys):
    import geoslope.study.sweep
    from geoslope.cli import main

    real = geoslope.study.sweep.run_sweep
    monkeypatch.setattr(geoslope.study.sweep, "run_sweep", lambda *a, **kw: real(*a, client=client))
    study = write(tmp_path, BASE + "seeds: 2\n")
    assert main(["run", str(study), "-q"]) == 0
    out = capsys.readouterr().out
    assert "over seeds (mean ± sd):" in out and "2 cases: 2 run, 0 skipped" in out
    assert (tmp_path / "out" / "summary.csv").is_file()  # outputs.dir, relative to the study
