"""Edge sequences: the chain of dual edges that stands for a trial slip surface."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["EdgeSequence", "EdgeWeights"]


@dataclass
class EdgeSequence:
    """The dual path of one trial surface, ordered from the crest side to the toe side.

    Attributes
    ----------
    vertices : (K+1,) int64
        Void-graph vertices along the path; the first and last are the outside (0).
    edges : (K,) int64
        Dual edges crossed, in order.
    contacts : (K,) int64
        The state's contact index of each crossed edge.
    mass_particle : (K,) int64
        For each crossed contact, the particle on the sliding-mass side.
    in_mass : (N,) bool
        Particles of the sliding mass (flood fill across uncrossed contacts).
    valid : bool
        False when the surface could not be represented (reason says why); an
        invalid sequence is never scored.
    reason : str
        Why the sequence is invalid ("" when valid).
    crossings : (2, 2) float or None
        The surface's ground crossings [crest side, toe side] (m) the path search started
        from (`SlipSurface.ground_crossings`), so weight models need not find them again;
        None when not recorded.
    """

    vertices: np.ndarray
    edges: np.ndarray
    contacts: np.ndarray
    mass_particle: np.ndarray
    in_mass: np.ndarray
    valid: bool = True
    reason: str = ""
    crossings: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.vertices = np.asarray(self.vertices, np.int64)
        self.edges = np.asarray(self.edges, np.int64)
        self.contacts = np.asarray(self.contacts, np.int64)
        self.mass_particle = np.asarray(self.mass_particle, np.int64)
        self.in_mass = np.asarray(self.in_mass, bool)
        k = len(self.edges)
        if len(self.contacts) != k or len(self.mass_particle) != k:
            raise ValueError("edges, contacts, mass_particle must have the same length")
        if self.valid and len(self.vertices) != k + 1:
            raise ValueError("vertices: expected len(edges) + 1 vertices")

    @classmethod
    def invalid(cls, reason: str, n_particles: int = 0) -> EdgeSequence:
        e = np.zeros(0, np.int64)
        return cls(e, e, e, e, np.zeros(n_particles, bool), valid=False, reason=reason)

    def __len__(self) -> int:
        return len(self.edges)


@dataclass
class EdgeWeights:
    """Weights of the edges of one sequence (docs/method.md §5), same order as the sequence.

    Moments in N·m per `thickness` for circles, forces in N for polylines.

    Attributes
    ----------
    e1 : (K,) float
        Sliding moment E1, positive when the contact holds the mass back.
    e2_pre : (K,) float
        Anti-sliding moment while the bond is intact, >= 0.
    e2_post : (K,) float
        Anti-sliding moment once the bond is broken that the softening law scales (the
        friction, at its peak), >= 0.
    e3 : (K,) bool
        Initially broken (unbonded contacts start broken).
    tension : (K,) bool
        The contact is in tension (fn < 0).
    e2_fixed : (K,) float
        Anti-sliding moment once broken that softening leaves alone (a residual
        cohesion), >= 0; zeros when not given. A broken edge's capacity at F is
        ``(e2_fixed + ratio · e2_post) / F``.
    """

    e1: np.ndarray
    e2_pre: np.ndarray
    e2_post: np.ndarray
    e3: np.ndarray
    tension: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    e2_fixed: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        self.e1 = np.asarray(self.e1, np.float64)
        k = len(self.e1)
        self.e2_pre = np.asarray(self.e2_pre, np.float64)
        self.e2_post = np.asarray(self.e2_post, np.float64)
        self.e3 = np.asarray(self.e3, bool)
        self.tension = (np.zeros(k, bool) if len(self.tension) == 0 and k
                        else np.asarray(self.tension, bool))
        self.e2_fixed = (np.zeros(k) if len(self.e2_fixed) == 0 and k
                         else np.asarray(self.e2_fixed, np.float64))
        for name in ("e2_pre", "e2_post", "e3", "tension", "e2_fixed"):
            if getattr(self, name).shape != (k,):
                raise ValueError(f"EdgeWeights.{name}: expected shape ({k},)")
