"""Force along the 45 deg diagonal at chosen times and the silent region behind the leading pulse
(SPEC.md §3, Fig. 3.5).

Works on force maps (total compressive force (3.3) per sphere [N], e.g. a Result's
``force_snapshot`` (B, T, N)) folded into quadrants (:mod:`granlammps.analysis.quadrants`):
the big spheres on the diagonal x = y of each quadrant, ordered from the centre
(sphere k at distance (k + 1/2) sqrt2 2 R_b), give four profiles per run and time.
Rules of one profile F (K,) [N] (stated, not by eye; the chain rules of
:mod:`granlammps.analysis.pulses` adapted to a profile a few big spheres wide):

* front: the farthest sphere whose force exceeds ``FRONT_FRACTION`` (1 %) of the
  profile's maximum;
* leading pulse: the first local maximum met walking inward from the front (its sphere
  and force F_lead);
* pulse back: walking further inward, the spheres whose force stays >= ``SILENT_FRACTION``
  (20 %) of F_lead belong to the pulse;
* silent region: the consecutive big spheres directly behind the pulse back whose force
  is below ``SILENT_FRACTION`` of F_lead; its extent in big spheres (up to the centre
  if nothing louder comes behind).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FRONT_FRACTION = 0.01
SILENT_FRACTION = 0.2


def diagonal_sites(xy: np.ndarray) -> np.ndarray:
    """Columns of the folded sites ``xy`` (M, 2) [m] on the diagonal x = y, ordered from the centre."""
    xy = np.asarray(xy, float)
    tol = 1e-9 * np.abs(xy).max()
    on = np.flatnonzero(np.abs(xy[:, 0] - xy[:, 1]) <= tol)
    return on[np.argsort(xy[on, 0])]


def diagonal_profiles(force_maps: np.ndarray, index: np.ndarray, diagonal: np.ndarray) -> np.ndarray:
    """Force maps (B, T, N) [N] -> diagonal profiles (4 B, T, K): sample 4 b + q is quadrant q of run b.

    ``index`` (4, M): the sphere index of folded site m per quadrant (``Quadrants.index``);
    ``diagonal`` (K,): the diagonal's columns (:func:`diagonal_sites`)."""
    F = np.asarray(force_maps, float)
    cols = np.asarray(index)[:, diagonal]  # (4, K)
    prof = F[:, :, cols]  # (B, T, 4, K)
    return np.moveaxis(prof, 2, 1).reshape(-1, F.shape[1], cols.shape[1])


@dataclass(frozen=True)
class Silent:
    """One profile's front, leading pulse (sphere, force [N]), pulse back (innermost sphere of the pulse)
    and silent-region extent [big spheres] (module rules); front = -1 for an empty profile."""

    front: int
    lead: int
    lead_force: float
    back: int
    extent: int


def silent_region(profile: np.ndarray, front_fraction: float = FRONT_FRACTION,
                  silent_fraction: float = SILENT_FRACTION) -> Silent:
    """The module's rules applied to one diagonal profile F (K,) [N] (index 0 next to the centre)."""
    F = np.asarray(profile, float)
    if not F.size or F.max() <= 0:
        return Silent(-1, -1, 0.0, -1, 0)
    front = int(np.flatnonzero(F > front_fraction * F.max())[-1])
    lead = front
    while lead > 0 and F[lead - 1] >= F[lead]:
        lead -= 1
    loud = F >= silent_fraction * F[lead]
    back = lead
    while back > 0 and loud[back - 1]:
        back -= 1
    behind = loud[:back][::-1]  # from the sphere just behind the pulse inward
    extent = int(np.argmax(behind)) if behind.any() else back
    return Silent(front, lead, float(F[lead]), back, extent)


def silent_extents(profiles: np.ndarray) -> np.ndarray:
    """Silent-region extents [big spheres] of profiles (..., K) -> (...)."""
    P = np.asarray(profiles, float)
    flat = P.reshape(-1, P.shape[-1])
    return np.array([silent_region(p).extent for p in flat]).reshape(P.shape[:-1])
