"""What every compiled loop of the chain engine shares: numba's ``njit`` (or a stand-in) and the force laws.

``P``, the parameters of one chain, is the tuple (k, d0, has2, k2, d02, load, inv_m, exact, G):
Hertz constants [N/m^1.5] and reference overlaps [m] of the contacts (c, c+1) and,
if ``has2``, (c, c+2); the end load [N]; the inverse masses [1/kg]; then the law:
``exact`` None is the Hertz law k <delta>^{3/2} of delta = u_c - u_{c+s} + d0 (G is a
(6, 1) dummy, never read); ``exact`` True the exact-geometry law of a layer chain
(:func:`exact_force`; k is then the layer pair's summed Hertz constant n_k, d0 unused, and
the rows of G (6, N-1) [m] are ell, h, D, the lateral offset, axial spacing and contact
distance of the contacts (c, c+1), then ell2, h2, D2, those of (c, c+2) (first N-2
entries)).  Build it with :meth:`granlammps.engines.chain.system.ChainSystem.params`.

Why None and one array G: None is a type of its own, so numba compiles the Hertz law's
kernels with the exact branch folded away, and one (6, N-1) array passes through the
schemes' nested calls as cheaply as the old 7-tuple.  Measured per call, 500 beads,
best of 5 (one session): accel with a run-time False 0.70-0.74 us against 0.61 us
before; a verlet step through step -> step_verlet -> accel with six separate law arrays
1.20 us, with G 1.04 us, before 1.04 us.
"""
from __future__ import annotations

import math

try:  # numba is a dependency; the guard keeps the NumPy reference usable without it
    from numba import njit

    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only where numba is missing
    AVAILABLE = False

    def njit(*args, **kwargs):
        def wrap(f):
            return f

        return wrap(args[0]) if args and callable(args[0]) else wrap


@njit(cache=True, nogil=True)
def exact_overlap(du, ell, h, D):
    """(delta, a / r) of a layer contact at relative displacement du = u_c - u_{c+s} [m]:
    a = h - du, r = sqrt(ell^2 + a^2), delta = D - r [m] (not clipped), a / r the contact's cosine to the axis."""
    a = h - du
    r = math.sqrt(ell * ell + a * a)
    return D - r, a / r


@njit(cache=True, nogil=True)
def exact_force(du, nk, ell, h, D):
    """Axial force [N] of a layer contact, nk <delta>^{3/2} (h - du) / sqrt(ell^2 + (h - du)^2)
    (:mod:`granlammps.engines.chain.geometry`; its NumPy twin there does the same operations)."""
    a = h - du
    r = math.sqrt(ell * ell + a * a)
    d = D - r
    d = d if d > 0.0 else 0.0
    return math.sqrt(d) * d * nk * (a / r)


@njit(cache=True, nogil=True)
def accel(us, P, f, f2, acc):
    """acc = a(us) [m/s^2] for one chain; contact forces [N] left in f (and f2).  Mirrors ``reference.Forces``."""
    if P[7]:
        _accel_exact(us, P, f, f2, acc)
        return
    k, d0, has2, k2, d02 = P[0], P[1], P[2], P[3], P[4]
    n = us.shape[0]
    for c in range(n - 1):
        d = us[c] - us[c + 1] + d0[c]
        d = d if d > 0.0 else 0.0
        f[c] = math.sqrt(d) * d * k[c]
    if has2:
        for c in range(n - 2):
            d = us[c] - us[c + 2] + d02[c]
            d = d if d > 0.0 else 0.0
            f2[c] = math.sqrt(d) * d * k2[c]
    _assemble(P, f, f2, acc)


@njit(cache=True, nogil=True)
def _assemble(P, f, f2, acc):
    """acc [m/s^2] from the contact forces f (and f2) [N], the end load and the masses of P."""
    has2, load, inv_m = P[2], P[5], P[6]
    n = acc.shape[0]
    acc[0] = -f[0]
    for i in range(1, n - 1):
        acc[i] = f[i - 1] - f[i]
    acc[n - 1] = f[n - 2]
    if has2:
        for c in range(n - 2):
            acc[c + 2] += f2[c]
        for c in range(n - 2):
            acc[c] -= f2[c]
    acc[0] += load
    acc[n - 1] -= load
    for i in range(n):
        acc[i] *= inv_m[i]


@njit(cache=True, nogil=True)
def _accel_exact(us, P, f, f2, acc):
    """:func:`accel` under the exact-geometry law (same assembly of the forces into acc)."""
    k, has2, k2 = P[0], P[2], P[3]
    G = P[8]
    ell, h, D, ell2, h2, D2 = G[0], G[1], G[2], G[3], G[4], G[5]
    n = us.shape[0]
    for c in range(n - 1):
        f[c] = exact_force(us[c] - us[c + 1], k[c], ell[c], h[c], D[c])
    if has2:
        for c in range(n - 2):
            f2[c] = exact_force(us[c] - us[c + 2], k2[c], ell2[c], h2[c], D2[c])
    _assemble(P, f, f2, acc)