"""What every compiled loop of the chain engine shares: numba's ``njit`` (or a stand-in) and the force law.

``P``, the parameters of one chain, is the tuple (k, d0, has2, k2, d02, load, inv_m):
Hertz constants [N/m^1.5] and reference overlaps [m] of the contacts (c, c+1) and,
if ``has2``, (c, c+2); the end load [N]; the inverse masses [1/kg].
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
def accel(us, P, f, f2, acc):
    """acc = a(us) [m/s^2] for one chain; contact forces [N] left in f (and f2).  Mirrors ``reference.Forces``."""
    k, d0, has2, k2, d02, load, inv_m = P
    n = us.shape[0]
    for c in range(n - 1):
        d = us[c] - us[c + 1] + d0[c]
        d = d if d > 0.0 else 0.0
        f[c] = math.sqrt(d) * d * k[c]
    acc[0] = -f[0]
    for i in range(1, n - 1):
        acc[i] = f[i - 1] - f[i]
    acc[n - 1] = f[n - 2]
    if has2:
        for c in range(n - 2):
            d = us[c] - us[c + 2] + d02[c]
            d = d if d > 0.0 else 0.0
            f2[c] = math.sqrt(d) * d * k2[c]
        for c in range(n - 2):
            acc[c + 2] += f2[c]
        for c in range(n - 2):
            acc[c] -= f2[c]
    acc[0] += load
    acc[n - 1] -= load
    for i in range(n):
        acc[i] *= inv_m[i]
