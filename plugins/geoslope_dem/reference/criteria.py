"""Failure criteria of a DEM strength-reduction trial, from its time series
(docs/validation.md, "Where the DEM itself fails").

A trial records every `RECORD_EVERY` steps (one row of its series): the step, the mean
displacement of the particles above the toe (m), the unbalanced-force ratio and the
kinetic energy, translational + rotational (J). Each criterion says whether it slid:

- ``displacement``: the mean displacement at its end exceeds `slide_displacement` (m);
- ``ratio``: the unbalanced-force ratio at its end has not come below `tolerance`;
- ``energy``: its kinetic energy rises, or does not decay, after the restart transient.
  The transient's peak is the first record whose energy the next one does not exceed
  (the restart sets the packing moving; damping then takes the energy out). The trial
  slid when a later record's energy exceeds that peak (the mass accelerates), or when,
  the records from the peak on split into four quarters, the last quarter's mean energy
  is not below the third's (it creeps at a steady rate; the first half holds the
  transient's decay). A trial whose
  energy never stops rising slid. Damped motion towards equilibrium loses energy; a mass
  that slides or creeps keeps or gains it. The comparison is of the trial with itself:
  no scale, no threshold;
- ``displacement-or-ratio``: either of the first two (the criterion used before).

A trial ended once it slid (`stop_when_slid`) is judged on the series it ran: its
energy is still rising when its displacement passes the threshold. A trial whose mass
falls and comes to rest within its steps is judged stood by the energy criterion alone:
compare criteria on trials of one length near the limit state. Over a ladder of trials,
`energy_jump` gives the factor at which the end energy jumps most, the energy jump at the
limit state read across trials.
"""

from __future__ import annotations

import numpy as np

__all__ = ["CRITERIA", "RECORD_EVERY", "bracket", "energy_jump", "energy_slid", "verdicts"]

CRITERIA = ("displacement", "ratio", "energy", "displacement-or-ratio")
RECORD_EVERY = 200
"""Steps between two records of a trial's series."""


def energy_slid(energy: np.ndarray) -> bool:
    """Energy criterion on the (K,) kinetic energies of a trial's records (see above)."""
    k = len(energy)
    falls = np.nonzero(np.diff(energy) <= 0.0)[0]
    if k == 0 or len(falls) == 0:
        return k > 1  # one record: nothing ran; else it never stopped rising
    peak = int(falls[0])
    q = max((k - peak) // 4, 1)
    rises = energy[peak + 1:].max() > energy[peak]
    return bool(rises or energy[k - q:].mean() >= energy[k - 2 * q:k - q].mean())


def verdicts(series: np.ndarray, slide_displacement: float, tolerance: float
             ) -> dict[str, bool]:
    """Each criterion's verdict on a trial: `series` (K, 4) of step, mean displacement (m),
    ratio, kinetic energy (J)."""
    by_disp = bool(series[-1, 1] > slide_displacement) if len(series) else False
    by_ratio = bool(series[-1, 2] >= tolerance) if len(series) else False
    return {"displacement": by_disp, "ratio": by_ratio, "energy": energy_slid(series[:, 3]),
            "displacement-or-ratio": by_disp or by_ratio}


def energy_jump(factors: np.ndarray, end_energy: np.ndarray) -> float:
    """Midpoint of the two neighbouring factors (sorted) between which ln of the trials'
    end kinetic energy (J, > 0) rises most: the limit state read as an energy jump
    across a ladder of trials. NaN with fewer than two trials."""
    if len(factors) < 2:
        return float("nan")
    order = np.argsort(factors)
    f, e = np.asarray(factors)[order], np.log(np.maximum(np.asarray(end_energy)[order], 1e-300))
    k = int(np.argmax(np.diff(e)))
    return float(0.5 * (f[k] + f[k + 1]))


def bracket(factors: np.ndarray, slid: np.ndarray) -> tuple[float, float]:
    """(stood, slid): the smallest factor of the trials (T,) that `slid` (T,) bool says slid,
    and the largest below it that stood (NaN where there is none): a criterion's bracket of F
    on trials another criterion chose."""
    f, s = np.asarray(factors, float), np.asarray(slid, bool)
    hi = float(f[s].min()) if s.any() else float("nan")
    below = f[~s & ~(f > hi)] if s.any() else f[~s]
    return (float(below.max()) if len(below) else float("nan")), hi
