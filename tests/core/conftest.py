"""A real third-party plugin, installed the way pip would: a package plus its dist-info."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

TOY_PLUGIN = '''
"""A third-party geoslope plugin: a fixed-circle generator and a toy reference method."""
import numpy as np
from pydantic import Field

import geoslope


class FixedCircleParams(geoslope.PluginParams):
    center: tuple[float, float] = (4.0, 9.4)
    radius: float = Field(6.4, gt=0, description="m")


class FixedCircle(geoslope.SurfaceGenerator):
    name = "toy-circle"
    description = "One circle given in the config (toy)"
    Params = FixedCircleParams

    def generate(self, scene, state):
        return [geoslope.CircularSurface(self.params.center, self.params.radius, scene.facing)]


class ChordParams(geoslope.PluginParams):
    scale: float = Field(1.0, gt=0)


class ChordRatio(geoslope.ReferenceMethod):
    """FS = scale * radius / chord (toy, for tests only)."""

    name = "toy-chord"
    description = "Toy reference: radius over chord length"
    Params = ChordParams

    def evaluate(self, scene, surfaces, state, seed):
        fs = []
        for s in surfaces:
            ends = s.ground_crossings(scene)
            fs.append(self.params.scale * s.radius / np.hypot(*(ends[1] - ends[0])))
        fs = np.array(fs)
        return geoslope.ReferenceResult(fs=fs, flags=np.zeros(len(fs), int),
                                        fs_min=float(fs.min()), critical=surfaces[int(fs.argmin())])


@geoslope.hookimpl
def register_surface_generators():
    return [FixedCircle]


@geoslope.hookimpl
def register_reference_methods():
    return [ChordRatio]
'''


def make_distribution(root: Path, dist: str, module: str, source: str, entry: str) -> None:
    """Write `module.py` and `dist-1.0.dist-info/` (METADATA, entry_points.txt) under root."""
    (root / f"{module}.py").write_text(source)
    info = root / f"{dist}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[geoslope]\n{entry} = {module}\n")
    (info / "RECORD").write_text("")


def install_package(project: Path, site: Path) -> None:
    """Install a one-module project (pyproject.toml + its .py files) into `site` the way pip
    lays it out: the modules, and a dist-info with the METADATA and entry points the
    project's pyproject.toml declares."""
    import shutil
    import tomllib

    meta = tomllib.loads((project / "pyproject.toml").read_text())["project"]
    for module in project.glob("*.py"):
        shutil.copy(module, site / module.name)
    info = site / f"{meta['name'].replace('-', '_')}-{meta['version']}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {meta['name']}\n"
                                   f"Version: {meta['version']}\n")
    lines = [f"[{group}]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items())
             for group, eps in meta.get("entry-points", {}).items()]
    (info / "entry_points.txt").write_text("\n".join(lines))
    (info / "RECORD").write_text("")


@pytest.fixture
def third_party(tmp_path: Path) -> Path:
    """A folder on which a toy plugin and a plugin that fails to import are 'installed'."""
    site = tmp_path / "site"
    site.mkdir()
    make_distribution(site, "geoslope_toy", "geoslope_toy", textwrap.dedent(TOY_PLUGIN), "toy")
    make_distribution(site, "geoslope_broken", "geoslope_broken",
                      "raise RuntimeError('this plugin is broken on purpose')\n", "broken")
    return site


def run_cli(args: list[str], site: Path | None = None, cwd: Path | None = None):
    env = dict(os.environ)
    if site is not None:
        env["PYTHONPATH"] = str(site) + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-m", "geoslope.cli", *args], capture_output=True,
                          text=True, env=env, cwd=cwd, timeout=300)
