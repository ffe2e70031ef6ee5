"""The exact-geometry contact law of a layer chain (normal planar impact on a periodic packing; issue 15), NumPy.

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
ell = 0 (h = D) delta = du and F = n_k <du>^{3/2}: the Hertz law, exactly (in
floating point to the rounding of h - (h - du), ~ulp(h)/du relative).  The
overlap is computed as D - r, as LAMMPS computes it from positions.
Reference state: just touching (no precompression), free ends.

The chain engine runs this law with ``law="exact"`` (:mod:`granlammps.engines.chain.system`);
its compiled form is :func:`granlammps.engines.chain.kernels_base.exact_force`, and
:func:`axial_force_into` (the NumPy reference's) does the same operations in the same
order, so that both paths agree bit for bit (tests/test_chain_speed_paths.py).
"""
from __future__ import annotations

import numpy as np


def overlap(du, ell, h, D):
    """delta(du) = D - sqrt(ell^2 + (h - du)^2) [m] (positive: compressed); du = u_c - u_{c+s}."""
    a = h - du
    return D - np.sqrt(ell * ell + a * a)


def axial_force(du, n_k, ell, h, D):
    """Axial force [N] of a layer contact: n_k <delta>^{3/2} (h - du) / sqrt(ell^2 + (h - du)^2)."""
    du = np.asarray(du, float)
    shape = np.broadcast_shapes(du.shape, np.shape(n_k), np.shape(ell), np.shape(h), np.shape(D))
    d, f = np.empty(shape), np.empty(shape)
    axial_force_into(du, n_k, ell, h, D, d, f)
    return f


def axial_force_into(du, n_k, ell, h, D, d, f) -> None:
    """Clipped overlaps <delta> into ``d`` [m] and axial forces into ``f`` [N] (the arithmetic of
    ``kernels_base.exact_force``: a = h - du, r = sqrt(ell ell + a a), d = max(D - r, 0), f = sqrt(d) d n_k (a / r))."""
    a = h - du
    r = np.sqrt(ell * ell + a * a)
    np.subtract(D, r, out=d)
    np.maximum(d, 0.0, out=d)
    np.sqrt(d, out=f)
    f *= d
    f *= n_k
    f *= a / r


def potential(du, n_k, ell, h, D):
    """Potential energy [J] of a layer contact: (2/5) n_k <delta>^{5/2} (its du-derivative is axial_force)."""
    d = np.maximum(overlap(du, ell, h, D), 0.0)
    return 0.4 * n_k * d * d * np.sqrt(d)
