"""The `liggghts` entry point: registers the `liggghts` importer (`importer`) and the
`liggghts-run` source that runs LIGGGHTS itself (`run`); docs/liggghts.md."""

from __future__ import annotations

import geoslope

__all__ = ["register_particle_sources"]


@geoslope.hookimpl
def register_particle_sources():
    from .importer import Liggghts
    from .run import LiggghtsRun

    return [Liggghts, LiggghtsRun]
