"""Compiled (numba) RK4 kernel for the chain solver: the fast path of :func:`granlammps.engines.chain.solver.rk4`.

The pure-NumPy code in :mod:`granlammps.engines.chain.solver` is the reference; this module
does the same arithmetic, operation for operation and in the same order, in
one compiled loop over chains and steps (no Python per step, no temporaries),
so that both paths give bit-identical results (tests/test_chain_speed_paths.py).

Why it is faster: a NumPy RK4 step is ~40 array operations, each a Python
call and a pass through memory; for a 1000-bead chain the per-call overhead
(~1 us) costs as much as the arithmetic.  Here a step is four fused passes
over one chain that stays in L1/L2 cache, and the contact loop vectorises.

Running peaks (peak force, peak kinetic energy) are updated inside the loop
from the first RK4 stage (the force at the start of the step), exactly as
``_Recorder._peaks`` would; everything sampled every ``Observables.every``
steps is still recorded by ``_Recorder`` between calls.
"""
from __future__ import annotations

import math

import numpy as np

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
def _accel(us, k, d0, has2, k2, d02, load, inv_m, f, f2, acc):
    """acc = a(us) for one chain; contact forces left in f (and f2).  Mirrors ``_Forces.__call__``."""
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


@njit(cache=True, nogil=True)
def _peaks(step, dt, f, has2, f2, v, m, do_force, peak_f, peak_t, do_ke, peak_ke, tot):
    """Running peaks at ``step`` from the forces f (f2) at the start of the step (mirrors ``_Recorder._peaks``)."""
    n = v.shape[0]
    if do_force:
        for i in range(n):
            tot[i] = 0.0
        for c in range(n - 1):
            tot[c] += f[c]
        for c in range(n - 1):
            tot[c + 1] += f[c]
        if has2:
            for c in range(n - 2):
                tot[c] += f2[c]
            for c in range(n - 2):
                tot[c + 2] += f2[c]
        for i in range(n):
            if tot[i] > peak_f[i]:
                peak_f[i] = tot[i]
                peak_t[i] = step * dt
    if do_ke:
        for i in range(n):
            e = 0.5 * m[i] * v[i] * v[i]
            if e > peak_ke[i]:
                peak_ke[i] = e


@njit(cache=True, nogil=True)
def rk4_steps(u, v, m, inv_m, k, d0, has2, k2, d02, load, dt, first_step, n_steps, peak_every,
              do_force, peak_f, peak_t, do_ke, peak_ke):
    """Advance every chain of the batch (rows of u, v) by ``n_steps`` RK4 steps, in place.

    Step ``first_step`` is assumed already observed by the caller; running
    peaks are updated at the later steps that are multiples of ``peak_every``.
    """
    B, n = u.shape
    h, h2, h6 = dt, 0.5 * dt, dt / 6.0
    # Work arrays: us, vs the current stage's state; sv = v2 + v3 and sa = a2 + a3
    # accumulated as NumPy's  v + 2.0 * (v2 + v3) + v4  evaluates them (same rounding).
    a1 = np.empty(n)
    a = np.empty(n)
    us = np.empty(n)
    vs = np.empty(n)
    sv = np.empty(n)
    sa = np.empty(n)
    f = np.empty(max(n - 1, 1))
    f2 = np.empty(max(n - 2, 1))
    tot = np.empty(n)
    for b in range(B):
        ub, vb = u[b], v[b]
        kb, d0b, k2b, d02b, imb = k[b], d0[b], k2[b], d02[b], inv_m[b]
        lb = load[b]
        for j in range(n_steps):
            step = first_step + j
            _accel(ub, kb, d0b, has2, k2b, d02b, lb, imb, f, f2, a1)
            if j > 0 and (do_force or do_ke) and step % peak_every == 0:
                _peaks(step, dt, f, has2, f2, vb, m[b], do_force, peak_f[b], peak_t[b], do_ke, peak_ke[b], tot)
            for i in range(n):  # stage 2 state: u2, v2
                us[i] = ub[i] + h2 * vb[i]
                vs[i] = vb[i] + h2 * a1[i]
                sv[i] = vs[i]
            _accel(us, kb, d0b, has2, k2b, d02b, lb, imb, f, f2, a)
            for i in range(n):  # stage 3 state: u3 = u + h2 v2, v3 = v + h2 a2
                us[i] = ub[i] + h2 * vs[i]
                vs[i] = vb[i] + h2 * a[i]
                sv[i] += vs[i]
                sa[i] = a[i]
            _accel(us, kb, d0b, has2, k2b, d02b, lb, imb, f, f2, a)
            for i in range(n):  # stage 4 state: u4 = u + h v3, v4 = v + h a3
                us[i] = ub[i] + h * vs[i]
                vs[i] = vb[i] + h * a[i]
                sa[i] += a[i]
            _accel(us, kb, d0b, has2, k2b, d02b, lb, imb, f, f2, a)
            for i in range(n):
                ub[i] += h6 * (vb[i] + 2.0 * sv[i] + vs[i])
                vb[i] += h6 * (a1[i] + 2.0 * sa[i] + a[i])


@njit(cache=True, nogil=True)
def forces_batch(u, k, d0, has2, k2, d02, load, inv_m, d, f, d2, f2, acc):
    """``_Forces.__call__`` for the whole batch: overlaps d (d2), forces f (f2) and acc, same arithmetic."""
    B, n = u.shape
    for b in range(B):
        ub, db, fb = u[b], d[b], f[b]
        for c in range(n - 1):
            x = ub[c] - ub[c + 1] + d0[b, c]
            x = x if x > 0.0 else 0.0
            db[c] = x
            fb[c] = math.sqrt(x) * x * k[b, c]
        if has2:
            for c in range(n - 2):
                x = ub[c] - ub[c + 2] + d02[b, c]
                x = x if x > 0.0 else 0.0
                d2[b, c] = x
        _accel(ub, k[b], d0[b], has2, k2[b], d02[b], load[b], inv_m[b], fb, f2[b], acc[b])


@njit(cache=True, nogil=True)
def verlet_steps(u, v, a, m, inv_m, k, d0, has2, k2, d02, load, dt, first_step, n_steps, peak_every,
                 do_force, peak_f, peak_t, do_ke, peak_ke):
    """``n_steps`` velocity-Verlet steps in place (mirrors ``integrators._verlet_numpy``); a holds a(u) in and out."""
    B, n = u.shape
    h2 = 0.5 * dt
    f = np.zeros(max(n - 1, 1))
    f2 = np.zeros(max(n - 2, 1))
    tot = np.empty(n)
    for b in range(B):
        ub, vb, ab = u[b], v[b], a[b]
        kb, d0b, k2b, d02b, imb = k[b], d0[b], k2[b], d02[b], inv_m[b]
        lb = load[b]
        for j in range(n_steps):
            step = first_step + j
            if j > 0 and (do_force or do_ke) and step % peak_every == 0:  # f, f2 hold the forces at u_step
                _peaks(step, dt, f, has2, f2, vb, m[b], do_force, peak_f[b], peak_t[b], do_ke, peak_ke[b], tot)
            for i in range(n):
                vb[i] += h2 * ab[i]
                ub[i] += dt * vb[i]
            _accel(ub, kb, d0b, has2, k2b, d02b, lb, imb, f, f2, ab)
            for i in range(n):
                vb[i] += h2 * ab[i]
