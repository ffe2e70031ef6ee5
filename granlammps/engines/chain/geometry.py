"""The exact-geometry contact law of a layer chain (normal planar impact on a periodic packing; issue 15).

A layer contact c joins layers (beads) c and c + s (s = 1, or s = 2 for the
second-neighbour contacts) through sphere contacts of lateral offset ell,
axial spacing h and contact distance D (arrays per contact, built by
:func:`granlammps.build.exact_equivalents.exact_equivalent`; SI units or any
consistent units).  With the chain's sign convention (system.py: the overlap
of contact c grows with u_c - u_{c+1}) the relative displacement is
du = u_c - u_{c+s} (du > 0 compresses), and

    delta(du) = D - sqrt(ell^2 + (h - du)^2),
    F(du)     = n_k <delta>^{3/2} (h - du) / sqrt(ell^2 + (h - du)^2)   (axial force, pushes c+s away from c),
    V(du)     = (2/5) n_k <delta>^{5/2}                                  (dV/d(du) = F exactly),

n_k the summed Hertz constant of the layer pair's sphere contacts.  For
ell = 0 (h = D) delta = du and F = n_k <du>^{3/2}: today's law, exactly (in
floating point to the rounding of h - (h - du), ~ulp(h)/du relative).  The
overlap is computed as D - r, as LAMMPS computes it from positions.
Reference state: just touching (no precompression), free ends.

:func:`acceleration` (NumPy, batch (B, N)) and :func:`accel_exact` (numba,
one chain, in the style of ``kernels._accel``) do the same arithmetic in the
same order and agree bit for bit (tests/test_exact_equivalents.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

try:  # numba is a dependency; the guard keeps the NumPy functions usable without it (as kernels.py does)
    from numba import njit
except ImportError:  # pragma: no cover - exercised only where numba is missing
    def njit(*args, **kwargs):
        def wrap(f):
            return f

        return wrap(args[0]) if args and callable(args[0]) else wrap


@dataclass
class ExactLaw:
    """Per-contact arrays of the exact law for a batch of B chains of N beads.

    n_k, ell, h, D: (B, N-1) local contacts (c, c+1); n_k2, ell2, h2, D2: (B, N-2) second-neighbour
    contacts (c, c+2) or None; inv_m: (B, N) inverse masses.  Units: N/m^1.5, m, m, m, 1/kg (or any
    consistent set).  Rows without a contact have n_k = 0 and D = 0 (never in compression) and h > 0.
    """

    n_k: np.ndarray
    ell: np.ndarray
    h: np.ndarray
    D: np.ndarray
    inv_m: np.ndarray
    n_k2: np.ndarray | None = None
    ell2: np.ndarray | None = None
    h2: np.ndarray | None = None
    D2: np.ndarray | None = None

    def __post_init__(self):
        self.inv_m = np.atleast_2d(np.asarray(self.inv_m, float))
        B, N = self.inv_m.shape
        for name, size in (("n_k", N - 1), ("ell", N - 1), ("h", N - 1), ("D", N - 1)):
            setattr(self, name, np.broadcast_to(np.asarray(getattr(self, name), float), (B, size)).copy())
        if self.n_k2 is not None:
            for name in ("n_k2", "ell2", "h2", "D2"):
                setattr(self, name, np.broadcast_to(np.asarray(getattr(self, name), float), (B, N - 2)).copy())

    @classmethod
    def of(cls, eq) -> "ExactLaw":
        """The law of an :class:`granlammps.build.exact_equivalents.ExactEquivalent` (one chain, B = 1)."""
        loc, sec = eq.local, eq.nonlocal_
        second = {} if sec is None else {"n_k2": sec.n_k[None], "ell2": sec.ell[None], "h2": sec.h[None],
                                         "D2": sec.D[None]}
        return cls(n_k=loc.n_k[None], ell=loc.ell[None], h=loc.h[None], D=loc.D[None],
                   inv_m=1.0 / eq.masses[None], **second)

    @property
    def has2(self) -> bool:
        return self.n_k2 is not None

    def kernel_args(self, b: int = 0) -> tuple:
        """The array arguments of :func:`accel_exact` for chain ``b`` (placeholders when there is no (c, c+2))."""
        if self.has2:
            second = (True, self.n_k2[b], self.ell2[b], self.h2[b], self.D2[b])
        else:
            z = np.zeros(1)
            second = (False, z, z, np.ones(1), z)
        return (self.n_k[b], self.ell[b], self.h[b], self.D[b]) + second + (self.inv_m[b],)


def overlap(du, ell, h, D):
    """delta(du) = D - sqrt(ell^2 + (h - du)^2) [m] (positive: compressed); du = u_c - u_{c+s}."""
    a = h - du
    return D - np.sqrt(ell * ell + a * a)


def axial_force(du, n_k, ell, h, D):
    """Axial force [N] of a layer contact: n_k <delta>^{3/2} (h - du) / sqrt(ell^2 + (h - du)^2)."""
    a = h - du
    r = np.sqrt(ell * ell + a * a)
    d = np.maximum(D - r, 0.0)
    return np.sqrt(d) * d * n_k * (a / r)


def potential(du, n_k, ell, h, D):
    """Potential energy [J] of a layer contact: (2/5) n_k <delta>^{5/2} (its du-derivative is axial_force)."""
    d = np.maximum(overlap(du, ell, h, D), 0.0)
    return 0.4 * n_k * d * d * np.sqrt(d)


def forces(u: np.ndarray, law: ExactLaw) -> tuple[np.ndarray, np.ndarray | None]:
    """Axial forces (f (B, N-1), f2 (B, N-2) or None) [N] at displacements u (B, N) [m]."""
    f = axial_force(u[:, :-1] - u[:, 1:], law.n_k, law.ell, law.h, law.D)
    f2 = axial_force(u[:, :-2] - u[:, 2:], law.n_k2, law.ell2, law.h2, law.D2) if law.has2 else None
    return f, f2


def acceleration(u: np.ndarray, law: ExactLaw) -> np.ndarray:
    """Accelerations (B, N) [m/s^2] at displacements u (B, N) [m] (free ends), NumPy."""
    f, f2 = forces(u, law)
    acc = np.empty_like(u)
    acc[:, 0] = -f[:, 0]
    acc[:, 1:-1] = f[:, :-1] - f[:, 1:]
    acc[:, -1] = f[:, -1]
    if f2 is not None:
        acc[:, 2:] += f2
        acc[:, :-2] -= f2
    return acc * law.inv_m


def energy(u: np.ndarray, law: ExactLaw) -> np.ndarray:
    """Potential energy (B,) [J] of the chains at u (B, N)."""
    pe = potential(u[:, :-1] - u[:, 1:], law.n_k, law.ell, law.h, law.D).sum(axis=1)
    if law.has2:
        pe += potential(u[:, :-2] - u[:, 2:], law.n_k2, law.ell2, law.h2, law.D2).sum(axis=1)
    return pe


@njit(cache=True, nogil=True)
def _force(du, n_k, ell, h, D):
    """One contact's axial force, the arithmetic of :func:`axial_force`."""
    a = h - du
    r = math.sqrt(ell * ell + a * a)
    d = D - r
    d = d if d > 0.0 else 0.0
    return math.sqrt(d) * d * n_k * (a / r)


@njit(cache=True, nogil=True)
def accel_exact(us, n_k, ell, h, D, has2, n_k2, ell2, h2, D2, inv_m, f, f2, acc):
    """acc = a(us) for one chain under the exact law; axial forces left in f (and f2). Mirrors :func:`acceleration`."""
    n = us.shape[0]
    for c in range(n - 1):
        f[c] = _force(us[c] - us[c + 1], n_k[c], ell[c], h[c], D[c])
    acc[0] = -f[0]
    for i in range(1, n - 1):
        acc[i] = f[i - 1] - f[i]
    acc[n - 1] = f[n - 2]
    if has2:
        for c in range(n - 2):
            f2[c] = _force(us[c] - us[c + 2], n_k2[c], ell2[c], h2[c], D2[c])
        for c in range(n - 2):
            acc[c + 2] += f2[c]
        for c in range(n - 2):
            acc[c] -= f2[c]
    for i in range(n):
        acc[i] *= inv_m[i]
