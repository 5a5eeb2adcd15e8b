"""The contacts a sequence crosses, which both weight models of this family start from.

For each crossed contact: Fc, the force the bed particle exerts on the mass particle (the
state's force on j from i, `geoslope.contact_force_vectors`, when the mass particle is j;
its opposite when it is i), the surface frame S′, N′ and arm at the contact point
(``surface.frame``), and the sliding moment E1 = −(Fc · S′) · arm.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

import geoslope


def bed_on_mass_force(state: geoslope.ParticleState, contacts: np.ndarray,
                      mass_particle: np.ndarray) -> np.ndarray:
    """(K, 2) force (N) the bed particle exerts on the mass particle of each contact.

    Raises ValueError if a mass particle is not one of its contact's two particles.
    """
    n = state.normal[contacts]
    t = np.stack([-n[:, 1], n[:, 0]], axis=1)
    # = geoslope.contact_force_vectors(state)[contacts], on the crossed contacts only
    f_on_j = state.fn[contacts, None] * n + state.fs[contacts, None] * t
    is_j = state.j[contacts] == mass_particle
    is_i = state.i[contacts] == mass_particle
    bad = ~(is_i | is_j)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"sequence.mass_particle[{k}] = {int(mass_particle[k])} is not a "
                         f"particle of contact {int(contacts[k])}")
    return np.where(is_j[:, None], f_on_j, -f_on_j)


class CrossedContacts(NamedTuple):
    """The contacts a sequence crosses, in sequence order, with their sliding moment.

    contacts (K,) state indices; force (K, 2) N, the bed's force on the mass particle;
    points (K, 2) m; s_dir, n_out (K, 2) the surface frame S′, N′; arm (K,) m (1 for a
    polyline); e1 (K,) = −(force · S′) · arm, > 0 where the contact holds the mass back.
    """

    contacts: np.ndarray
    force: np.ndarray
    points: np.ndarray
    s_dir: np.ndarray
    n_out: np.ndarray
    arm: np.ndarray
    e1: np.ndarray


def crossed_contacts(state: geoslope.ParticleState, sequence: geoslope.EdgeSequence,
                     surface: geoslope.SlipSurface) -> CrossedContacts:
    """`CrossedContacts` of a valid sequence; ValueError for an invalid one or bad indices."""
    if not sequence.valid:
        raise ValueError(f"cannot weigh an invalid sequence ({sequence.reason})")
    c = sequence.contacts
    if len(c) and (c.min() < 0 or c.max() >= state.n_contacts):
        raise ValueError(f"sequence.contacts: index out of range [0, {state.n_contacts})")
    fc = bed_on_mass_force(state, c, sequence.mass_particle)
    points = state.point[c]
    s_dir, n_out, arm = surface.frame(points)
    e1 = -np.einsum("ij,ij->i", fc, s_dir) * arm
    return CrossedContacts(c, fc, points, s_dir, n_out, arm, e1)
