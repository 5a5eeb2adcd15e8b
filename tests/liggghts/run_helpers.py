"""A small scene and params for the `liggghts-run` tests (about 200 disks, H / r̄ = 15)."""

from __future__ import annotations

import os
from pathlib import Path

import geoslope
from geoslope.roles.registry import get_registry

SMALL_SCENE = dict(height=0.9, angle=45.0, toe=(1.0, 0.6), width=3.0)
SMALL_PARAMS = {"ranks": 2, "rmin": 0.04, "rmax": 0.08}


def small_scene() -> geoslope.Scene:
    return geoslope.slope_scene(**SMALL_SCENE, material=geoslope.Material(cohesion=2000.0))


def source(**params) -> geoslope.ParticleSource:
    """The `liggghts-run` source found by name, `params` over `SMALL_PARAMS`."""
    cls = get_registry().get("source", "liggghts-run")
    return cls(cls.Params.model_validate({**SMALL_PARAMS, **params}))


def processes_in(folder: Path) -> list[str]:
    """Command names of the live processes whose working folder is `folder`."""
    out = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            if Path(f"/proc/{pid}/cwd").resolve() == folder.resolve():
                status = Path(f"/proc/{pid}/stat").read_text().split()[2]
                if status != "Z":
                    out.append(Path(f"/proc/{pid}/comm").read_text().strip())
        except OSError:
            continue
    return out
