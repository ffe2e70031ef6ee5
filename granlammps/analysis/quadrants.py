"""The point-impact packing folded into its four quadrants, and the boundary flag (SPEC.md §3).

The square packing with intruders is centred on the central intruder (origin); the
four struck big spheres sit one per quadrant, so the four quadrants of one run are four
samples of the same field.  :func:`quadrants` pairs the spheres of one kind across the
quadrants by their folded position (|x|, |y|); spheres on an axis (x = 0 or y = 0,
only intruders) belong to no quadrant and are left out.

Boundary rule (issue 10 item 1): the outermost ring of big spheres is the boundary.  The
wave has reached the boundary at ``boundary_time`` = the earliest peak-force time among
the ring spheres whose peak force is at least ``REACHED`` (1 %) of the largest ring peak
of that run (a Hertzian front has compact support: a sphere it never reached has
F_m = 0).  Sites the reflection may have influenced (:func:`influence_time`,
:func:`unaffected`): a reflection leaves ring sphere j at its peak time t_j and travels at
most at c = max_j |r_j| / t_j (the fastest mean speed from the centre to the ring, which
includes the strong, fast near field: an upper bound for the weaker reflected wave), so it
cannot reach site s before t_s = min_j (t_j + |r_s - r_j| / c); a site whose peak time is
later than t_s is excluded from fits, and so are the ring spheres themselves (fewer
contacts).  Nor do sites the run did not see through: not reached (F_m below ``REACHED`` of the
sample's largest F_m; spheres ahead of the front keep ~1e-15 N round-off forces) or peaking in the
last ``END_MARGIN`` (5 %) of the run, whose pulse may not have passed (:func:`settled`).  The
cruder rule "peak later than ``boundary_time``" would discard, on the
quick 40 x 40 packing, every diagonal site past the 11th although the reflections from the
ring reach them only after their peak.  SI units.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granlammps.errors import require

#: quadrant q -> signs (sx, sy) of x and y; folded position (sx x, sy y)
SIGNS = ((1, 1), (-1, 1), (-1, -1), (1, -1))
#: a site's peak counts only if it came before the last END_MARGIN of the run (its pulse has passed)
END_MARGIN = 0.05
#: a boundary sphere counts as reached when its peak force is >= this fraction of the largest ring peak
REACHED = 0.01


@dataclass(frozen=True)
class Quadrants:
    """Sites of one sphere kind folded into the first quadrant.

    index (4, M): sphere index of folded site m in quadrant q (SIGNS order);
    xy (M, 2) [m]: folded coordinates (x, y > 0), sites sorted by (x, y).
    """

    index: np.ndarray
    xy: np.ndarray

    @property
    def r(self) -> np.ndarray:
        """Distance of each site from the centre [m]."""
        return np.hypot(self.xy[:, 0], self.xy[:, 1])

    def samples(self, values: np.ndarray) -> np.ndarray:
        """Per-sphere ``values`` (B, N) (or (N,)) -> (4 B, M): sample 4 b + q is quadrant q of run b."""
        v = np.atleast_2d(np.asarray(values))
        return v[:, self.index].reshape(-1, self.index.shape[1])


def quadrants(positions: np.ndarray, kinds: np.ndarray, kind: int = 0) -> Quadrants:
    """Fold the spheres of ``kind`` (0 = big, 1 = intruder) of a packing centred on the origin."""
    p = np.asarray(positions, float)[:, :2]
    sel = np.asarray(kinds) == kind
    scale = np.max(np.abs(p[sel])) if sel.any() else 1.0
    tol = 1e-9 * scale
    index, xy = [], None
    for sx, sy in SIGNS:
        q = np.flatnonzero(sel & (sx * p[:, 0] > tol) & (sy * p[:, 1] > tol))
        f = np.column_stack([sx * p[q, 0], sy * p[q, 1]])
        key = np.round(f / (1e3 * tol)).astype(np.int64)
        order = np.lexsort((key[:, 1], key[:, 0]))
        index.append(q[order])
        if xy is None:
            xy, ref = f[order], key[order]
        else:
            require(len(order) == len(ref) and np.array_equal(key[order], ref), "packing",
                    "fourfold symmetric about the origin (the point-impact packing)")
    return Quadrants(np.array(index), xy)


def boundary_ring(positions: np.ndarray, kinds: np.ndarray, kind: int = 0) -> np.ndarray:
    """Mask (N,) of the outermost ring of spheres of ``kind``: |x| or |y| at its largest value."""
    p = np.abs(np.asarray(positions, float)[:, :2])
    sel = np.asarray(kinds) == kind
    edge = p[sel].max(axis=0)
    tol = 1e-9 * edge.max()
    return sel & ((p[:, 0] >= edge[0] - tol) | (p[:, 1] >= edge[1] - tol))


def boundary_time(peak_force: np.ndarray, peak_time: np.ndarray, ring: np.ndarray,
                  reached: float = REACHED) -> np.ndarray:
    """Per run (B,): the time [s] the wave reached the boundary (module rule); inf if it never did.

    peak_force, peak_time (B, N) [N, s]; ring (N,) mask of the boundary spheres."""
    F = np.atleast_2d(peak_force)[:, ring]
    T = np.atleast_2d(peak_time)[:, ring]
    hit = (F > 0) & (F >= reached * F.max(axis=1, keepdims=True))
    return np.where(hit, T, np.inf).min(axis=1)


def influence_time(positions: np.ndarray, peak_force: np.ndarray, peak_time: np.ndarray, ring: np.ndarray,
                   reached: float = REACHED) -> np.ndarray:
    """(B, N): earliest time [s] a reflection from the ring can reach each sphere (module rule); -inf on
    the ring itself (always excluded), inf where the wave never reached the ring."""
    p = np.asarray(positions, float)[:, :2]
    F = np.atleast_2d(peak_force)
    T = np.atleast_2d(peak_time)
    j = np.flatnonzero(ring)
    out = np.full(F.shape, np.inf)
    for b in range(F.shape[0]):
        Fj = F[b, j]
        hit = j[(Fj > 0) & (Fj >= reached * Fj.max())]
        if len(hit) == 0:
            continue
        c = np.max(np.hypot(p[hit, 0], p[hit, 1]) / T[b, hit])
        for k in hit:
            np.minimum(out[b], T[b, k] + np.hypot(p[:, 0] - p[k, 0], p[:, 1] - p[k, 1]) / c, out=out[b])
    out[:, ring] = -np.inf
    return out


def unaffected(peak_time_samples: np.ndarray, influence_samples: np.ndarray) -> np.ndarray:
    """(S, M) mask: sites whose peak came no later than the reflection could reach them (both (S, M),
    e.g. :meth:`Quadrants.samples` of the peak times and of :func:`influence_time`)."""
    return np.asarray(peak_time_samples) <= np.asarray(influence_samples)


def settled(peak_force_samples: np.ndarray, peak_time_samples: np.ndarray, duration: float,
            margin: float = END_MARGIN, reached: float = REACHED) -> np.ndarray:
    """(S, M) mask: sites reached (F_m >= ``reached`` x the sample's largest F_m: the spheres ahead of
    the front keep round-off forces ~1e-15 N from t = 0) whose peak came before the last ``margin``
    of the run (``duration`` [s])."""
    F = np.asarray(peak_force_samples, float)
    big = F >= reached * F.max(axis=1, keepdims=True)
    return big & (np.asarray(peak_time_samples) <= (1 - margin) * duration)


def mean_stderr(samples: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Mean over ``axis`` and its standard error std (ddof 1) / sqrt(n) (0 for one sample)."""
    s = np.asarray(samples, float)
    n = s.shape[axis]
    sd = s.std(axis=axis, ddof=1) if n > 1 else np.zeros_like(s.mean(axis=axis))
    return s.mean(axis=axis), sd / np.sqrt(n)


def quadrant_asymmetry(samples: np.ndarray) -> float:
    """max over sites and quadrants of |F_q - mean_q F| / mean_q F for the four samples (4, M) of one run."""
    s = np.asarray(samples, float)
    m = s.mean(axis=0)
    keep = m > 0
    return float(np.max(np.abs(s[:, keep] - m[keep]) / m[keep]))
