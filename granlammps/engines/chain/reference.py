"""The NumPy reference of the chain engine: force evaluation (the loops: :mod:`.reference_loops`).

Overlap of contact c (beads c, c+1): delta_c = u_c - u_{c+1} + delta0_c [m]
(precompression > 0, gap < 0); Hertz force k delta^{3/2} [N] for delta > 0.
Optional second-neighbour contacts (i, i+2) have their own stiffness and
reference overlap.  Ends are free; a precompressed chain is held by a
constant end load (the static contact force) pushing bead 0 towards +x and
bead N-1 towards -x, so that the reference state is an equilibrium.
Under the exact-geometry law (``system.law == "exact"``,
:mod:`granlammps.engines.chain.geometry`) d holds the overlaps
D - sqrt(ell^2 + (h - du)^2) (clipped at 0) and f the axial forces.

The compiled loops of :mod:`granlammps.engines.chain.kernels` do the same
arithmetic in the same order; both must agree bit for bit.
"""
from __future__ import annotations

import numpy as np

from granlammps.engines.chain.system import ChainSystem


class Forces:
    """Force evaluation with preallocated work arrays (hot path of the reference loops)."""

    def __init__(self, system: ChainSystem):
        self.s = system
        B, N = system.shape
        self.inv_m = 1.0 / system.masses
        self.acc = np.empty((B, N))
        self.d = np.empty((B, N - 1))
        self.f = np.empty((B, N - 1))
        if system.k2 is not None:
            self.d2 = np.empty((B, N - 2))
            self.f2 = np.empty((B, N - 2))

    def __call__(self, u: np.ndarray) -> np.ndarray:
        """Acceleration [m/s^2] at displacement u [m]; contact forces [N] left in self.f (, self.f2)."""
        if self.s.ell is not None:
            return self._exact(u)
        s, acc, d, f = self.s, self.acc, self.d, self.f
        np.subtract(u[:, :-1], u[:, 1:], out=d)
        d += s.delta0
        np.maximum(d, 0.0, out=d)
        np.sqrt(d, out=f)
        f *= d
        f *= s.k
        acc[:, 0] = -f[:, 0]
        np.subtract(f[:, :-1], f[:, 1:], out=acc[:, 1:-1])
        acc[:, -1] = f[:, -1]
        if s.k2 is not None:
            d2, f2 = self.d2, self.f2
            np.subtract(u[:, :-2], u[:, 2:], out=d2)
            d2 += s.delta0_2
            np.maximum(d2, 0.0, out=d2)
            np.sqrt(d2, out=f2)
            f2 *= d2
            f2 *= s.k2
            acc[:, 2:] += f2
            acc[:, :-2] -= f2
        acc[:, 0] += s.end_load
        acc[:, -1] -= s.end_load
        acc *= self.inv_m
        return acc

    def _exact(self, u: np.ndarray) -> np.ndarray:
        """:meth:`__call__` under the exact-geometry law (the arithmetic of ``kernels_base.exact_force``)."""
        from granlammps.engines.chain.geometry import axial_force_into

        s, acc, f = self.s, self.acc, self.f
        axial_force_into(u[:, :-1] - u[:, 1:], s.k, s.ell, s.h, s.D, self.d, f)
        acc[:, 0] = -f[:, 0]
        np.subtract(f[:, :-1], f[:, 1:], out=acc[:, 1:-1])
        acc[:, -1] = f[:, -1]
        if s.k2 is not None:
            axial_force_into(u[:, :-2] - u[:, 2:], s.k2, s.ell2, s.h2, s.D2, self.d2, self.f2)
            acc[:, 2:] += self.f2
            acc[:, :-2] -= self.f2
        acc[:, 0] += s.end_load  # 0 under this law; kept so that both paths do the same operations
        acc[:, -1] -= s.end_load
        acc *= self.inv_m
        return acc

    def potential(self, u: np.ndarray) -> np.ndarray:
        """Potential energy [J] per chain (B,), after a call at the same u: (2/5) sum k delta^{5/2}
        (Hertz: 0.4 f delta; exact law: 0.4 k delta^{5/2}, f being the axial part there) plus the end load's."""
        s = self.s
        if s.ell is not None:
            pe = 0.4 * np.sum(s.k * self.d * self.d * np.sqrt(self.d), axis=1)
            if s.k2 is not None:
                pe += 0.4 * np.sum(s.k2 * self.d2 * self.d2 * np.sqrt(self.d2), axis=1)
            return pe
        pe = 0.4 * np.sum(self.f * self.d, axis=1)
        if s.k2 is not None:
            pe += 0.4 * np.sum(self.f2 * self.d2, axis=1)
        pe += s.end_load * (u[:, -1] - u[:, 0])
        return pe

    def total_compressive(self) -> np.ndarray:
        """Total compressive force per bead (2.3) [N], (B, N), after a call."""
        B, N = self.s.shape
        tot = np.zeros((B, N))
        tot[:, :-1] += self.f
        tot[:, 1:] += self.f
        if self.s.k2 is not None:
            tot[:, :-2] += self.f2
            tot[:, 2:] += self.f2
        return tot


class CompiledForces(Forces):
    """:class:`Forces` whose evaluation runs compiled (same arrays, bit-identical values)."""

    def __init__(self, system: ChainSystem):
        super().__init__(system)
        B, N = system.shape
        self.has2 = system.k2 is not None
        if not self.has2:
            self.k2 = self.d02 = self.d2 = self.f2 = np.zeros((B, 1))
        else:
            self.k2, self.d02 = system.k2, system.delta0_2
        self.law = system.law_arrays()

    def __call__(self, u: np.ndarray) -> np.ndarray:
        from granlammps.engines.chain import kernels

        s = self.s
        kernels.forces_batch(u, s.k, s.delta0, self.has2, self.k2, self.d02, s.end_load, self.inv_m, self.law,
                             self.d, self.f, self.d2, self.f2, self.acc)
        return self.acc
