"""Peaks read between samples: Hermite interpolation of the chain's state between two peak samples.

A running peak taken as the largest sample converges only as (k dt)^2 (k the
sampling interval in steps).  Here, at every sample, the state (u, v and the
acceleration a) is kept for the last three samples; where the sampled quantity
has a local maximum at the middle sample, its maximum over the two intervals
around it is found on the Hermite interpolant built from what the integrator
already has at both interval ends:

* a contact's overlap delta (c, c + o): quintic from delta, delta' and delta''
  (differences of u, v and a of its two beads) -> error O(H^6);
  force k delta_+^{3/2}; under the exact-geometry law the relative displacement du
  is interpolated so and the force is the law's axial force of it (kernels_base);
* the total compressive force on a bead (2.3): the sum of its contacts' forces,
  each from its own interpolated overlap;
* a bead's kinetic energy m v^2 / 2: cubic in v from v and v' = a -> O(H^4).

The maximum is found on a grid of 9 points per interval and refined by golden-section
search around the best one (to ~1e-9 of the interval).  Only local maxima that reach
half the running peak are refined, so the cost is a few evaluations per bead and peak.
These functions are shared by the compiled loop and the NumPy reference (called per
chain from Python there), so both paths give identical peaks.  Units: SI (N, J, s).
"""
from __future__ import annotations

import math

from granlammps.engines.chain.kernels_base import NO_RC, exact_force, njit

#: kinds of refined peak: total force on a bead, kinetic energy of a bead, force of a contact (c, c+1), (c, c+2)
TOTAL, KE, CONTACT, CONTACT2 = 0, 1, 2, 3
_GRID = 8
_GOLDEN = 40
_INVPHI = 0.6180339887498949


@njit(cache=True, nogil=True, **NO_RC)
def quintic(y0, p0, q0, y1, p1, q1, H, t):
    """The quintic Hermite interpolant on [0, H] at t*H, from values y, first p and second q derivatives at both ends."""
    t2 = t * t
    t3 = t2 * t
    t4 = t3 * t
    t5 = t4 * t
    h0 = 1.0 - 10.0 * t3 + 15.0 * t4 - 6.0 * t5
    h1 = t - 6.0 * t3 + 8.0 * t4 - 3.0 * t5
    h2 = 0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5
    g0 = 10.0 * t3 - 15.0 * t4 + 6.0 * t5
    g1 = -4.0 * t3 + 7.0 * t4 - 3.0 * t5
    g2 = 0.5 * t3 - t4 + 0.5 * t5
    return y0 * h0 + H * p0 * h1 + H * H * q0 * h2 + y1 * g0 + H * p1 * g1 + H * H * q1 * g2


@njit(cache=True, nogil=True, **NO_RC)
def cubic(y0, p0, y1, p1, H, t):
    """The cubic Hermite interpolant on [0, H] at t*H, from values and first derivatives at both ends."""
    t2 = t * t
    t3 = t2 * t
    return (2.0 * t3 - 3.0 * t2 + 1.0) * y0 + (t3 - 2.0 * t2 + t) * H * p0 + (3.0 * t2 - 2.0 * t3) * y1 \
        + (t3 - t2) * H * p1


@njit(cache=True, nogil=True, **NO_RC)
def _contact_force(c, o, P, t, s0, s1, H, ru, rv, ra):
    """Force [N] of contact (c, c + o) at fraction t of the interval between ring slots s0 and s1
    (Hertz law: from the interpolated overlap; exact law: the axial force of the interpolated du)."""
    if P[7]:
        return _exact_contact_force(c, o, P, t, s0, s1, H, ru, rv, ra)
    k, d0, k2, d02 = P[0], P[1], P[3], P[4]
    kc, d0c = (k[c], d0[c]) if o == 1 else (k2[c], d02[c])
    d = quintic(ru[s0, c] - ru[s0, c + o] + d0c, rv[s0, c] - rv[s0, c + o], ra[s0, c] - ra[s0, c + o],
                ru[s1, c] - ru[s1, c + o] + d0c, rv[s1, c] - rv[s1, c + o], ra[s1, c] - ra[s1, c + o], H, t)
    return math.sqrt(d) * d * kc if d > 0.0 else 0.0


@njit(cache=True, nogil=True, **NO_RC)
def _exact_contact_force(c, o, P, t, s0, s1, H, ru, rv, ra):
    """:func:`_contact_force` under the exact-geometry law: the axial force of the interpolated du."""
    k, k2, G = P[0], P[3], P[8]
    du = quintic(ru[s0, c] - ru[s0, c + o], rv[s0, c] - rv[s0, c + o], ra[s0, c] - ra[s0, c + o],
                 ru[s1, c] - ru[s1, c + o], rv[s1, c] - rv[s1, c + o], ra[s1, c] - ra[s1, c + o], H, t)
    if o == 1:
        return exact_force(du, k[c], G[0, c], G[1, c], G[2, c])
    return exact_force(du, k2[c], G[3, c], G[4, c], G[5, c])


@njit(cache=True, nogil=True, **NO_RC)
def value(what, i, t, s0, s1, H, ru, rv, ra, P, m):
    """The interpolated quantity ``what`` of bead or contact i at fraction t between slots s0 and s1."""
    has2 = P[2]
    n = ru.shape[1]
    if what == KE:
        v = cubic(rv[s0, i], ra[s0, i], rv[s1, i], ra[s1, i], H, t)
        return 0.5 * m[i] * v * v
    if what == CONTACT:
        return _contact_force(i, 1, P, t, s0, s1, H, ru, rv, ra)
    if what == CONTACT2:
        return _contact_force(i, 2, P, t, s0, s1, H, ru, rv, ra)
    total = 0.0
    if i >= 1:
        total += _contact_force(i - 1, 1, P, t, s0, s1, H, ru, rv, ra)
    if i <= n - 2:
        total += _contact_force(i, 1, P, t, s0, s1, H, ru, rv, ra)
    if has2:
        if i >= 2:
            total += _contact_force(i - 2, 2, P, t, s0, s1, H, ru, rv, ra)
        if i <= n - 3:
            total += _contact_force(i, 2, P, t, s0, s1, H, ru, rv, ra)
    return total


@njit(cache=True, nogil=True, **NO_RC)
def maximise(what, i, s0, s1, H, ru, rv, ra, P, m):
    """(max value, its fraction t in [0, 1]) of ``what`` over the interval between slots s0 and s1."""
    best, tb = -1.0, 0.0
    for j in range(_GRID + 1):
        t = j / _GRID
        x = value(what, i, t, s0, s1, H, ru, rv, ra, P, m)
        if x > best:
            best, tb = x, t
    lo, hi = max(tb - 1.0 / _GRID, 0.0), min(tb + 1.0 / _GRID, 1.0)
    a = hi - _INVPHI * (hi - lo)
    b = lo + _INVPHI * (hi - lo)
    fa = value(what, i, a, s0, s1, H, ru, rv, ra, P, m)
    fb = value(what, i, b, s0, s1, H, ru, rv, ra, P, m)
    for _ in range(_GOLDEN):
        if fa > fb:
            hi, b, fb = b, a, fa
            a = hi - _INVPHI * (hi - lo)
            fa = value(what, i, a, s0, s1, H, ru, rv, ra, P, m)
        else:
            lo, a, fa = a, b, fb
            b = lo + _INVPHI * (hi - lo)
            fb = value(what, i, b, s0, s1, H, ru, rv, ra, P, m)
    if fa > best:
        best, tb = fa, a
    if fb > best:
        best, tb = fb, b
    return best, tb


@njit(cache=True, nogil=True, **NO_RC)
def _refine(what, q, c, sp, sm, sc, rstep, dt, ru, rv, ra, P, m, peak, peak_t):
    """Refine a sampled local maximum at slot sm of bead or contact c over the intervals (sp, sm) and
    (sm, sc); raise its running peak peak[q] (and peak_t[q])."""
    for s0, s1 in ((sp, sm), (sm, sc)):
        H = (rstep[s1] - rstep[s0]) * dt
        x, t = maximise(what, c, s0, s1, H, ru, rv, ra, P, m)
        if x > peak[q]:
            peak[q] = x
            peak_t[q] = rstep[s0] * dt + t * H


@njit(cache=True, nogil=True, **NO_RC)
def _copy_row(src, dst):
    """dst[:] = src (one vectorised loop)."""
    for j in range(src.shape[0]):
        dst[j] = src[j]


@njit(cache=True, nogil=True, **NO_RC)
def _keep(step, ub, vb, ab, ring, rstep, count, do_pc, pc_idx, rpc, fsrc):
    """Put this sample's u, v, a (and the observed contacts' forces) in its ring slot; returns the number
    of samples before it (its slot is that % 3).  One copy loop a row: a loop storing to several arrays
    needs pairwise run-time overlap checks, and past LLVM's limit (8) it is not vectorised (the fused
    copy ran ~2x slower)."""
    c = count[0]
    s = c % 3
    _copy_row(ub, ring[0][s])
    _copy_row(vb, ring[1][s])
    _copy_row(ab, ring[2][s])
    rstep[s] = step
    if do_pc:
        for q in range(pc_idx.shape[0]):
            rpc[s, q] = fsrc[pc_idx[q]]
    count[0] = c + 1
    return c


@njit(cache=True, nogil=True, **NO_RC)
def sample(step, dt, ub, vb, ab, P, m, ring, rstep, count, rtot, tot, do_force, peak_f, peak_t,
           do_ke, peak_ke, ke_t, do_pc, pc_idx, pc_second, rpc, fsrc, peak_c, peak_ct):
    """Keep this peak sample of one chain in its ring of three and refine the local maxima at the previous one.

    ring: (3, 3, n) u, v, a of the last three samples; rstep (3,) their steps; count (1,) samples so far;
    rtot (3, n) the sampled total forces (tot: this sample's), rpc (3, npc) the sampled contact forces
    (from fsrc, the forces of the observed contacts' kind).  ke_t: scratch for the KE peak's time."""
    c = _keep(step, ub, vb, ab, ring, rstep, count, do_pc, pc_idx, rpc, fsrc)
    s = c % 3
    n = ub.shape[0]
    if do_force:
        _copy_row(tot, rtot[s])
    if c < 2:
        return
    sp, sm = (c - 2) % 3, (c - 1) % 3
    if do_force:
        _total_tests(n, sp, sm, s, rstep, dt, ring, rtot, P, m, peak_f, peak_t)
    _other_tests(n, sp, sm, s, rstep, dt, ring, P, m, do_ke, peak_ke, ke_t, do_pc, pc_idx, pc_second, rpc,
                 peak_c, peak_ct)


@njit(cache=True, nogil=True, **NO_RC)
def sample_total(step, dt, ub, vb, ab, f, P, m, ring, rstep, count, rtot, peak_f, peak_t,
                 do_ke, peak_ke, ke_t, do_pc, pc_idx, pc_second, rpc, fsrc, peak_c, peak_ct):
    """:func:`sample` of a chain without second neighbours (n >= 4) whose total forces have not been
    summed: the total force on each bead (``kernels_base.total_force``'s operations, from the contact
    forces f [N]), its running peak (``kernels._peaks``'s selects), its ring row and the local-maximum test
    in one pass (:func:`_total_pass`), and the refinements only at a sample where some bead has such a
    maximum.  The same values as ``total_force``, ``_peaks`` and :func:`sample` (bit for bit); ~1 cycle a
    bead less (those passes took ~4.7 cycles a bead, this one and the copies ~3.6, measured on 1000 beads)."""
    c = _keep(step, ub, vb, ab, ring, rstep, count, do_pc, pc_idx, rpc, fsrc)
    s = c % 3
    n = ub.shape[0]
    sp, sm = (c + 1) % 3, (c + 2) % 3  # (c - 2) % 3, (c - 1) % 3
    due = _total_pass(step * dt, f, rtot[sp], rtot[sm], rtot[s], peak_f, peak_t, n, c >= 2)
    if c < 2:
        return
    if due:
        _total_tests(n, sp, sm, s, rstep, dt, ring, rtot, P, m, peak_f, peak_t)
    _other_tests(n, sp, sm, s, rstep, dt, ring, P, m, do_ke, peak_ke, ke_t, do_pc, pc_idx, pc_second, rpc,
                 peak_c, peak_ct)


@njit(cache=True, nogil=True, **NO_RC)
def _total_pass(t, f, tp, tm, tc, peak_f, peak_t, n, ready):
    """tc = the total force on beads 0 ... n - 1 from the contact forces f [N] (``total_force``'s sums);
    their running peaks (peak_f [N], peak_t = t [s] where raised); returns whether some bead's middle sample
    tm is a local maximum that :func:`_total_tests` refines (``ready``: three samples exist).  One
    vectorised loop over the inner beads; the test is an OR of its truth values."""
    due = 0
    due |= _total_bead(0, 0.0 + f[0], t, tp, tm, tc, peak_f, peak_t)
    for i in range(1, n - 1):
        due |= _total_bead(i, (0.0 + f[i]) + f[i - 1], t, tp, tm, tc, peak_f, peak_t)
    due |= _total_bead(n - 1, 0.0 + f[n - 2], t, tp, tm, tc, peak_f, peak_t)
    return due != 0 and ready


@njit(cache=True, nogil=True, **NO_RC)
def _total_bead(i, x, t, tp, tm, tc, peak_f, peak_t):
    """Bead i of :func:`_total_pass`: x [N] its total force (the selects of ``kernels._peaks``)."""
    p = peak_f[i]
    up = x > p
    pn = x if up else p
    peak_f[i] = pn
    peak_t[i] = t if up else peak_t[i]
    tc[i] = x
    y = tm[i]
    return (y > tp[i]) & (y >= x) & (y >= 0.5 * pn)


@njit(cache=True, nogil=True, **NO_RC)
def _total_tests(n, sp, sm, s, rstep, dt, ring, rtot, P, m, peak_f, peak_t):
    """The local-maximum tests of the sampled total forces at slot sm, refining each (one branch per bead,
    & of the three comparisons, the same truth value as their ``and``; bead j's refinement changes only
    its own peak, so the order is kept)."""
    ru, rv, ra = ring[0], ring[1], ring[2]
    tp, tm, tc = rtot[sp], rtot[sm], rtot[s]
    for j in range(n):
        y = tm[j]
        if (y > tp[j]) & (y >= tc[j]) & (y >= 0.5 * peak_f[j]):
            _refine(TOTAL, j, j, sp, sm, s, rstep, dt, ru, rv, ra, P, m, peak_f, peak_t)


@njit(cache=True, nogil=True, **NO_RC)
def _other_tests(n, sp, sm, s, rstep, dt, ring, P, m, do_ke, peak_ke, ke_t, do_pc, pc_idx, pc_second, rpc,
                 peak_c, peak_ct):
    """The local-maximum tests and refinements of the kinetic energies and the chosen contacts' forces."""
    ru, rv, ra = ring[0], ring[1], ring[2]
    if do_ke:
        vp, vm, vc = rv[sp], rv[sm], rv[s]
        for j in range(n):
            e_p, e_m, e_c = vp[j] * vp[j], vm[j] * vm[j], vc[j] * vc[j]
            if (e_m > e_p) & (e_m >= e_c) & (0.5 * m[j] * e_m >= 0.5 * peak_ke[j]):
                _refine(KE, j, j, sp, sm, s, rstep, dt, ru, rv, ra, P, m, peak_ke, ke_t)
    if do_pc:
        what = CONTACT2 if pc_second else CONTACT
        for q in range(pc_idx.shape[0]):
            y = rpc[sm, q]
            if y > rpc[sp, q] and y >= rpc[s, q] and y >= 0.5 * peak_c[q]:
                _refine(what, q, pc_idx[q], sp, sm, s, rstep, dt, ru, rv, ra, P, m, peak_c, peak_ct)
