"""Two runs of one scene side by side (LAMMPS against the chain engine, a packing against its
layer chain): how far apart their histories and their leading pulses are.  SI units."""
from __future__ import annotations

import numpy as np

from granlammps.analysis.wavefront import leading_peaks


def max_rel_diff(values, reference) -> float:
    """max |values - reference| / max |reference| over all entries of two equal-shape arrays."""
    values, reference = np.asarray(values), np.asarray(reference)
    return float(np.max(np.abs(values - reference)) / np.max(np.abs(reference)))


def pulse_diffs(time, v, v_ref, layers) -> tuple[float, float]:
    """(relative speed difference, max relative peak difference) of the leading pulse of velocity
    histories ``v`` against ``v_ref`` (T, n) [m/s] at ``layers`` (n,) (their indices = depths in layers).

    The velocity difference grows with depth because a small speed offset shifts the
    arrival times; these two numbers do not.  Layers used: from the third recorded one
    (the wave has formed) to the last whose pulse is complete (reference peak above half the
    largest from the third layer on, before 95 % of the run).  NaNs if fewer than two qualify.
    """
    t_v, p_v = leading_peaks(time, v)
    t_r, p_r = leading_peaks(time, v_ref)
    depth = np.asarray(layers, float)
    use = (np.arange(len(layers)) >= 2) & (p_r > 0.5 * p_r[2:].max()) & (t_r < 0.95 * np.asarray(time)[-1])
    if use.sum() < 2:
        return float("nan"), float("nan")
    s_v, s_r = np.polyfit(t_v[use], depth[use], 1)[0], np.polyfit(t_r[use], depth[use], 1)[0]
    return float(s_v / s_r - 1.0), float(np.max(np.abs(p_v[use] / p_r[use] - 1.0)))
