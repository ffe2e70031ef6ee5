"""Leading pulse and global maximum of the force along a chain (SPEC.md §2, Fig. 2.1).

Works on force snapshots F (T, N) [N] (total compressive force per bead
(2.3) at T sample times), e.g. from :func:`total_force_history` of a
Result's ``u_history``.  Rules (stated, not by eye):

* front: the farthest bead whose force exceeds ``FRONT_FRACTION`` of the
  snapshot's global maximum;
* leading pulse: the largest force among the ``LEAD_WINDOW`` beads ending at
  the front (about two solitary-wave widths), its amplitude and bead;
* global maximum: the largest force in the snapshot, its amplitude and bead;
* transition: the first sample from which the global maximum stays outside
  the leading window for ``PERSIST`` consecutive samples (the pulse has
  fallen below the scatter behind it; later the faster, stronger scatter may
  catch up with the weak leading pulse again); its time and the leading
  pulse's bead then.  Only samples before the front first comes within
  ``END_BEADS`` of the far end count: a pulse reaching the free end is
  reflected and leaves the window, which is no change of regime (no transition
  found in that time: index -1, the reproductions report null);
* silent region: the beads directly behind the leading window whose force
  stays below ``SILENT_FRACTION`` of the leading amplitude (length in beads).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FRONT_FRACTION = 0.01
LEAD_WINDOW = 10
SILENT_FRACTION = 0.2
PERSIST = 10
END_BEADS = 2 * LEAD_WINDOW


def total_force_history(u_history: np.ndarray, k: np.ndarray, delta0: np.ndarray | float = 0.0) -> np.ndarray:
    """Total compressive force per bead (2.3) [N], (..., T, N), from displacements (..., T, N) [m]
    and contact stiffness k (..., N-1) [N/m^1.5]."""
    d0 = np.asarray(delta0, float)
    d = u_history[..., :-1] - u_history[..., 1:] + (d0[..., None, :] if d0.ndim else d0)
    d = np.maximum(d, 0.0)
    f = np.asarray(k)[..., None, :] * d * np.sqrt(d)
    tot = np.zeros(u_history.shape)
    tot[..., :-1] += f
    tot[..., 1:] += f
    return tot


@dataclass(frozen=True)
class PulseTrack:
    """Per sample (T,): leading-pulse bead and amplitude [N], global-max bead and amplitude [N],
    silent-region length [beads]; transition sample index (-1 if none) and its time [s]."""

    time: np.ndarray
    lead_bead: np.ndarray
    lead_force: np.ndarray
    max_bead: np.ndarray
    max_force: np.ndarray
    silent_beads: np.ndarray
    transition_index: int
    transition_time: float
    transition_bead: int


def track(time: np.ndarray, forces: np.ndarray) -> PulseTrack:
    """Apply the module's rules to force snapshots ``forces`` (T, N) [N] at ``time`` (T,) [s]."""
    F = np.asarray(forces, float)
    T, N = F.shape
    gmax = F.max(axis=1)
    gbead = F.argmax(axis=1)
    above = F > FRONT_FRACTION * np.maximum(gmax, 1e-300)[:, None]
    front = np.where(above.any(axis=1), N - 1 - np.argmax(above[:, ::-1], axis=1), 0)
    lead_b = np.zeros(T, int)
    lead_f = np.zeros(T)
    silent = np.zeros(T, int)
    inside = np.zeros(T, bool)
    for j in range(T):
        lo = max(0, front[j] - LEAD_WINDOW + 1)
        seg = F[j, lo : front[j] + 1]
        lead_b[j] = lo + int(np.argmax(seg))
        lead_f[j] = seg.max()
        inside[j] = lo <= gbead[j] <= front[j]
        behind = F[j, :lo][::-1]
        loud = np.flatnonzero(behind >= SILENT_FRACTION * lead_f[j])
        silent[j] = int(loud[0]) if len(loud) else lo
    before_end = np.cumsum(front >= N - 1 - END_BEADS) == 0
    out = ~inside & (gmax > 0) & before_end
    # first sample from which the maximum stays outside the leading window for PERSIST samples
    run = np.convolve(out.astype(int), np.ones(PERSIST, int), mode="valid") if T >= PERSIST else np.zeros(0)
    hits = np.flatnonzero(run == PERSIST)
    idx = int(hits[0]) if len(hits) else -1
    t_tr = float(time[idx]) if idx >= 0 else float("nan")
    b_tr = int(lead_b[idx]) if idx >= 0 else -1
    return PulseTrack(np.asarray(time), lead_b, lead_f, gbead, gmax, silent, idx, t_tr, b_tr)


#: second moment of the cos^4 pulse over its support width squared: int y^2 cos^4(pi y) / int cos^4(pi y), |y| <= 1/2
COS4_MOMENT = 1.0 / 12.0 - 5.0 / (8.0 * np.pi**2)


def strain_width(x: np.ndarray, strain: np.ndarray, threshold: float = 1e-4) -> float:
    """Support width of a cos^4 pulse from samples of its strain (same length unit as ``x``): the pulse's
    second moment about its centroid over :data:`COS4_MOMENT`.  The pulse: the samples on either side of
    the peak as long as the strain falls monotonically and stays above ``threshold`` x the peak (so that a
    trailing wave is not counted).  Exact for a cos^4 sampled finely; discrete sampling converges fast (the
    profile is smooth up to its third derivative)."""
    s = np.asarray(strain, float)
    c = int(np.argmax(s))
    keep = s > threshold * s[c]
    hi = c
    while hi + 1 < s.size and keep[hi + 1] and s[hi + 1] <= s[hi]:
        hi += 1
    lo = c
    while lo > 0 and keep[lo - 1] and s[lo - 1] <= s[lo]:
        lo -= 1
    xs, ss = np.asarray(x, float)[lo:hi + 1], s[lo:hi + 1]
    mean = np.sum(ss * xs) / np.sum(ss)
    return float(np.sqrt(np.sum(ss * (xs - mean) ** 2) / np.sum(ss) / COS4_MOMENT))
