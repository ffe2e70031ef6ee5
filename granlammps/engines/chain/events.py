"""Contact-event refinement: steps in which a contact opens or closes are redone with substeps that land on it.

The Hertz force k delta_+^{3/2} has a singular second derivative where a contact
closes or opens, so a fixed step containing such an event makes an error of
order h^{5/2} there, and every scheme falls below its order.  Here each step is
taken once; if some contact's state (delta > 0 or not) differs between its start
and its end, the step is redone from its start: the crossing times are located
on the cubic Hermite interpolant of each such overlap (delta, delta' at both
ends of the trial step, bisection to ~1e-15 of the step), and the step is cut
there into intervals.  An interval whose closed side touches a crossing (after a
closing, before an opening) is covered by ``GRADE_M`` substeps graded
towards it as a power law, sizes L ((j/M)^g - ((j-1)/M)^g) with g = ``GRADE_G``;
others by one substep.  The first step after the impact is graded this way too
(contact 0 closes at t = 0).  Steps with more than ``cap`` crossings are not
redone (a coarse step in a chattering region cannot trigger thousands of substeps);
their number is reported.  Under the exact-geometry law (kernels_base) the state is
that of its overlap D - sqrt(ell^2 + (h - du)^2) (with ell = 0 the Hertz overlap du).
Units: the step h [s]; overlaps [m].
"""
from __future__ import annotations

from granlammps.engines.chain.hermite import cubic
from granlammps.engines.chain.kernels_base import accel, exact_overlap, njit
from granlammps.engines.chain.schemes import step

#: substeps per graded interval and their grading exponent (on a 60-bead ordered chain, M = 8 or g = 3
#: changed the peak-force errors by < 10 %: what error is left lies outside the redone steps)
GRADE_M, GRADE_G = 4, 2.0
#: most crossings a step may have and still be redone
CAP = 4
#: an overlap change in one step below this fraction of (step x largest initial speed) is no event
TOL_REL = 1e-9
#: stats counters: steps redone, substeps taken, steps over the cap
REDONE, SUBSTEPS, CAPPED = 0, 1, 2


@njit(cache=True, nogil=True)
def _crossing(d_s, p_s, d_e, p_e):
    """Fraction of the step where the cubic Hermite overlap (d, d' = p times the step) changes state."""
    lo, hi = 0.0, 1.0
    closed_lo = d_s > 0.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if (cubic(d_s, p_s, d_e, p_e, 1.0, mid) > 0.0) == closed_lo:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit(cache=True, nogil=True)
def _scan(o, d0, save, ub, vb, h, th, kind, count, cap, tol):
    """Add the crossings of the contacts (c, c + o) with reference overlaps d0 to (th, kind); new count.
    Crossings whose overlap changes by less than ``tol`` [m] in the step are ignored (see ``refined_step``)."""
    n = ub.shape[0]
    u0, v0 = save[0], save[1]
    for c in range(n - o):
        d_s = u0[c] - u0[c + o] + d0[c]
        d_e = ub[c] - ub[c + o] + d0[c]
        if (d_s > 0.0) != (d_e > 0.0) and abs(d_e - d_s) > tol:
            if count < cap:
                th[count] = _crossing(d_s, h * (v0[c] - v0[c + o]), d_e, h * (vb[c] - vb[c + o]))
                kind[count] = 1 if d_e > 0.0 else -1
            count += 1
    return count


@njit(cache=True, nogil=True)
def _scan_exact(o, ell, hc, D, save, ub, vb, h, th, kind, count, cap, tol):
    """:func:`_scan` under the exact-geometry law: the state is delta > 0, delta = D - sqrt(ell^2 + (hc - du)^2)
    (kernels_base.exact_overlap), located on the cubic Hermite of delta with delta' = (a / r) du'."""
    n = ub.shape[0]
    u0, v0 = save[0], save[1]
    for c in range(n - o):
        d_s, g_s = exact_overlap(u0[c] - u0[c + o], ell[c], hc[c], D[c])
        d_e, g_e = exact_overlap(ub[c] - ub[c + o], ell[c], hc[c], D[c])
        if (d_s > 0.0) != (d_e > 0.0) and abs(d_e - d_s) > tol:
            if count < cap:
                th[count] = _crossing(d_s, h * g_s * (v0[c] - v0[c + o]), d_e, h * g_e * (vb[c] - vb[c + o]))
                kind[count] = 1 if d_e > 0.0 else -1
            count += 1
    return count


@njit(cache=True, nogil=True)
def _substeps(scheme, fsal, ub, vb, acc, hs, P, f, f2, w):
    """One substep of size hs [s] (acc = a(ub) on entry; for the next substep on return)."""
    step(scheme, ub, vb, acc, hs, P, f, f2, w)
    if not fsal:
        accel(ub, P, f, f2, acc)


@njit(cache=True, nogil=True)
def _graded(scheme, fsal, ub, vb, acc, L, left, P, f, f2, w, M, g):
    """Cover a length L [s] by M substeps graded towards its left (else its right) end."""
    for j in range(1, M + 1):
        jj = j if left else M + 1 - j
        hs = L * ((jj / M) ** g - ((jj - 1) / M) ** g)
        _substeps(scheme, fsal, ub, vb, acc, hs, P, f, f2, w)


@njit(cache=True, nogil=True)
def _interval(scheme, fsal, ub, vb, acc, L, left, right, P, f, f2, w, M, g):
    """Cover an interval of length L [s], graded towards its left and/or right end; returns substeps taken.
    (Not recursive: numba's cache mishandles recursive functions.)"""
    if left and right:
        _graded(scheme, fsal, ub, vb, acc, 0.5 * L, True, P, f, f2, w, M, g)
        _graded(scheme, fsal, ub, vb, acc, 0.5 * L, False, P, f, f2, w, M, g)
        return 2 * M
    if left or right:
        _graded(scheme, fsal, ub, vb, acc, L, left, P, f, f2, w, M, g)
        return M
    _substeps(scheme, fsal, ub, vb, acc, L, P, f, f2, w)
    return 1


@njit(cache=True, nogil=True)
def refined_step(scheme, fsal, ub, vb, acc, h, P, f, f2, w, save, th, kind, cap, M, g, tol, stats):
    """One step of size h [s] with contact-event refinement (acc = a(ub) in; for FSAL schemes a of the
    new state out).  save: (3, n) work; th, kind: (cap,) work; stats: counters (REDONE, SUBSTEPS, CAPPED).
    tol [m]: crossings whose overlap changes by less in the step are not events (ahead of a pulse the
    overlaps are ~1e-30 m and flip sign with round-off; their forces are nil)."""
    d0, has2, d02 = P[1], P[2], P[4]
    n = ub.shape[0]
    for i in range(n):
        save[0, i] = ub[i]
        save[1, i] = vb[i]
        save[2, i] = acc[i]
    step(scheme, ub, vb, acc, h, P, f, f2, w)
    if P[7]:  # exact-geometry law (None for Hertz: folded away at compile time, kernels_base)
        G = P[8]
        count = _scan_exact(1, G[0], G[1], G[2], save, ub, vb, h, th, kind, 0, cap, tol)
        if has2:
            count = _scan_exact(2, G[3], G[4], G[5], save, ub, vb, h, th, kind, count, cap, tol)
    else:
        count = _scan(1, d0, save, ub, vb, h, th, kind, 0, cap, tol)
        if has2:
            count = _scan(2, d02, save, ub, vb, h, th, kind, count, cap, tol)
    if count == 0:
        return
    if count > cap:
        stats[CAPPED] += 1
        return
    for i in range(n):
        ub[i] = save[0, i]
        vb[i] = save[1, i]
        acc[i] = save[2, i]
    # insertion sort of the (few) crossings
    for a in range(1, count):
        x, kx = th[a], kind[a]
        b = a - 1
        while b >= 0 and th[b] > x:
            th[b + 1], kind[b + 1] = th[b], kind[b]
            b -= 1
        th[b + 1], kind[b + 1] = x, kx
    start, left, taken = 0.0, False, 0
    for a in range(count + 1):
        end = th[a] if a < count else 1.0
        right = a < count and kind[a] < 0
        if end - start > 1e-12:
            taken += _interval(scheme, fsal, ub, vb, acc, (end - start) * h, left, right, P, f, f2, w, M, g)
            left = False
        if a < count:
            left = left or kind[a] > 0
            start = max(start, end)
    stats[REDONE] += 1
    stats[SUBSTEPS] += taken
