"""What a study run gives: the result of each variant and of the whole run.

Shapes: S trial surfaces, V void vertices.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from geoslope.model.edge_sequence import EdgeSequence
from geoslope.model.slip_surface import SlipSurface
from geoslope.model.state import ParticleState
from geoslope.model.status import Status, fs_label, fs_status, slid
from geoslope.model.void_graph import VoidGraph

if TYPE_CHECKING:
    from geoslope.roles.base import ReferenceResult
    from geoslope.study.config import Study

__all__ = ["VariantResult", "StudyResult", "NO_VALID_SURFACE", "invalid_reasons"]


@dataclass
class VariantResult:
    """Outcome of one analysis setting on the shared sequences.

    fs : (S,) FS per surface; NaN for `Status.NOT_SLID` and `Status.INVALID`, F_0 (an
        upper bound) for `Status.SLID_AT_START`.
    status : (S,) int, `geoslope.model.status.Status` codes.
    vertex_fs : (V,) minimum FS of the sequences through each vertex, NaN where none slid.
    crack_depth : (S,) the tension crack's depth (m) each surface's FS is at, the least
        over the scene's `Scene.crack_depths` (0 without a crack; None: not recorded).
    """

    name: str
    fs: np.ndarray
    status: np.ndarray
    vertex_fs: np.ndarray
    broken_fraction: np.ndarray
    settings: dict
    crack_depth: np.ndarray | None = None

    @classmethod
    def joined(cls, parts: list[VariantResult]) -> VariantResult:
        """One variant's result on consecutive surface subsets, each scored by `parts` (in
        order): surfaces concatenated, the vertex map their minimum."""
        return cls(parts[0].name, np.concatenate([p.fs for p in parts]),
                   np.concatenate([p.status for p in parts]),
                   np.fmin.reduce([p.vertex_fs for p in parts]),
                   np.concatenate([p.broken_fraction for p in parts]), parts[0].settings,
                   None if any(p.crack_depth is None for p in parts)
                   else np.concatenate([p.crack_depth for p in parts]))

    @property
    def slid(self) -> np.ndarray:
        """(S,) bool: the surface slid below F_max (`Status.SLID` or `SLID_AT_START`)."""
        return slid(self.status)

    @property
    def critical(self) -> int | None:
        """Index of the surface with the smallest FS, None if none slid."""
        if not np.any(self.slid):
            return None
        return int(np.nanargmin(np.where(self.slid, self.fs, np.nan)))

    @property
    def fs_min(self) -> float:
        c = self.critical
        return float("nan") if c is None else float(self.fs[c])

    def _critical_status(self) -> tuple[int | None, float, float]:
        c, red = self.critical, self.settings["reduction"]
        return (None if c is None else int(self.status[c])), red["start"], red["stop"]

    @property
    def scored(self) -> int:
        """Number of surfaces with a valid edge sequence (status not `Status.INVALID`)."""
        return int(np.count_nonzero(self.status != Status.INVALID))

    def fs_status(self) -> str:
        """How `fs_min` stands: ``slid``, ``<= F_0``, ``> F_max`` (`geoslope.model.status`) or
        ``no valid surface`` when no surface could be scored."""
        if not self.scored:
            return NO_VALID_SURFACE
        return fs_status(*self._critical_status())

    def fs_label(self) -> str:
        """`fs_min` as shown: ``1.453``, ``<= 0.5``, ``> 5.0`` (`geoslope.model.status`) or ``no
        valid surface``."""
        if not self.scored:
            return NO_VALID_SURFACE
        return fs_label(self.fs_min, *self._critical_status())


NO_VALID_SURFACE = "no valid surface"
"""The graph FS where no trial surface has a valid edge sequence: not "> F_max"."""


def invalid_reasons(sequences: list[EdgeSequence]) -> dict[str, int]:
    """Why sequences are invalid: reason -> count, most frequent first."""
    counts: dict[str, int] = {}
    for q in sequences:
        if not q.valid:
            counts[q.reason] = counts.get(q.reason, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: -kv[1]))


@dataclass
class StudyResult:
    study: Study
    state: ParticleState | None
    graph: VoidGraph | None
    surfaces: list[SlipSurface]
    sequences: list[EdgeSequence]
    variants: list[VariantResult]
    references: dict[str, ReferenceResult]
    timings: dict[str, float] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    plan: dict | None = None
    """The plan of a ``resolution: auto`` run (`geoslope.study.planner.Plan.record`), else None."""
    searched: np.ndarray | None = None
    """(S,) bool: the surface was found by the circle search (`geoslope.study.circle_search`),
    not given by the generator; None: no search ran."""
