"""Compiled (numba) loops of the chain engine: the fast path of :func:`granlammps.engines.chain.solver.integrate`.

The pure-NumPy loops in :mod:`granlammps.engines.chain.reference` are the
reference; this module does the same arithmetic, operation for operation and
in the same order, in one compiled loop over chains and steps (no Python per
step, no temporaries), so that both paths give bit-identical results
(tests/test_chain_speed_paths.py).

Why it is faster: a NumPy RK4 step is ~40 array operations, each a Python
call and a pass through memory; for a 1000-bead chain the per-call overhead
(~1 us) costs as much as the arithmetic.  Here a step is a few fused passes
over one chain that stays in L1/L2 cache, each vectorised: for a Hertz chain
without second neighbours a pass forms a stage's state, its contact forces and
(from the previous stage's forces) its accelerations (schemes.py), and the peak
sample sums, compares and stores the total forces in one pass (hermite.py), so
that the rest of the arithmetic runs under the square roots that bound it.
The steps between two history samples run in :func:`_advance`, compiled
without numba's reference counting; the histories are written between its calls.

Schemes: :mod:`~granlammps.engines.chain.schemes` (one step each); contact-event
refinement: :mod:`~granlammps.engines.chain.events`; peaks between samples:
:mod:`~granlammps.engines.chain.hermite`.

Recording inside the loop: at the start of each step (and, on the last
segment, after the final step) the kernel updates the running peaks (peak
force, peak kinetic energy, every ``peak_every`` steps) and writes the
copies of the state that the in-kernel observers ask for at that step —
velocities of chosen beads, forces of chosen contacts, snapshots of u and v
— into their output arrays (:class:`~granlammps.engines.chain.recorder.KernelPlan`).
A sample then costs what copying its numbers costs.  Reductions (energy,
momentum, virial, force maps) are recorded there too, bit-identical to
NumPy's sums (:mod:`~granlammps.engines.chain.reductions`).
"""
from __future__ import annotations

import math

import numpy as np

from granlammps.engines.chain import hermite
from granlammps.engines.chain import reductions
from granlammps.engines.chain.events import refined_step
from granlammps.engines.chain.kernels_base import AVAILABLE, accel, njit  # noqa: F401 (AVAILABLE: public)
from granlammps.engines.chain.kernels_base import NO_RC, exact_overlap, total_force
from granlammps.engines.chain.schemes import step as scheme_step


@njit(cache=True, nogil=True, **NO_RC)
def _peaks(step, dt, f, has2, f2, v, m, do_force, peak_f, peak_t, do_ke, peak_ke, tot):
    """Running peaks at ``step`` from the forces f (f2) at the start of the step (mirrors ``Recorder.peaks``)."""
    n = v.shape[0]
    if do_force:
        total_force(f, has2, f2, tot)
        t = step * dt
        for i in range(n):  # selects, not branches, so that the loop vectorises (same values stored)
            x, p = tot[i], peak_f[i]
            up = x > p
            peak_f[i] = x if up else p
            peak_t[i] = t if up else peak_t[i]
    if do_ke:
        for i in range(n):
            e, p = 0.5 * m[i] * v[i] * v[i], peak_ke[i]
            peak_ke[i] = e if e > p else p


@njit(cache=True, nogil=True, **NO_RC)
def _contact_peaks(step, dt, f, f2, pc_idx, pc_second, peak_c, peak_ct):
    """Running peaks of chosen contacts' forces (f2: second-neighbour contacts) (mirrors ``Recorder.peaks``)."""
    src = f2 if pc_second else f
    for q in range(pc_idx.shape[0]):
        x = src[pc_idx[q]]
        if x > peak_c[q]:
            peak_c[q] = x
            peak_ct[q] = step * dt


@njit(cache=True, nogil=True)
def _copy(step, ptr, which, steps, idx, src, out_b):
    """If ``step`` is the next recording step of copy observer ``which``: out_b[row] = src[idx], advance."""
    p = ptr[which]
    if p < steps.shape[0] and steps[p] == step:
        row = out_b[p]
        for q in range(idx.shape[0]):
            row[q] = src[idx[q]]
        ptr[which] = p + 1


@njit(cache=True, nogil=True)
def _snapshot(step, ptr, steps, ub, vb, u_out_b, v_out_b):
    """If ``step`` is the next snapshot step: copy u and v of the chain, advance."""
    p = ptr[2]
    if p < steps.shape[0] and steps[p] == step:
        u_out_b[p, :] = ub
        v_out_b[p, :] = vb
        ptr[2] = p + 1


@njit(cache=True, nogil=True)
def _record_hist(step, b, ptr, ub, vb, f, P, f2, m, hist):
    """The histories recorded at ``step`` of chain ``b`` (copies, snapshots, reductions; f, f2: forces at the
    step's state).  They see the whole chain.  Called only at steps where one is due (:func:`_next_hist`)."""
    vel_steps, vel_idx, vel_out, cf_steps, cf_idx, cf_out, snap_steps, u_out, v_out = hist[:9]
    _copy(step, ptr, 0, vel_steps, vel_idx, vb, vel_out[b])
    _copy(step, ptr, 1, cf_steps, cf_idx, f, cf_out[b])
    _snapshot(step, ptr, snap_steps, ub, vb, u_out[b], v_out[b])
    reductions.record(step, b, ub, vb, m, f, f2, P, hist[9])


@njit(cache=True, nogil=True)
def _next_hist(step, b, ptr, hist):
    """The first step >= ``step`` at which a history of chain ``b`` records (a large number if none)."""
    nxt = reductions.next_due(step, b, hist[9])
    nxt = _next_of(ptr[0], hist[0], nxt)
    nxt = _next_of(ptr[1], hist[3], nxt)
    return _next_of(ptr[2], hist[6], nxt)


@njit(cache=True, nogil=True, **NO_RC)
def _next_of(p, steps, nxt):
    """min(nxt, steps[p]) (steps[p]: a schedule's next recording step, if any is left)."""
    return steps[p] if p < steps.shape[0] and steps[p] < nxt else nxt


@njit(cache=True, nogil=True, **NO_RC)
def _record_peaks(step, b, ub, vb, ab, f, P, f2, m, dt, pk, tot, ke_t):
    """The running peaks of chain ``b`` at a peak step (:func:`_advance`; ub, vb, ab, tot, ke_t cut to the active
    window: past it nothing moves, the peaks stay 0 and the Hermite rows keep the zeros they hold).  Compiled
    without numba's reference counting (``_nrt=False``; nothing here allocates): unpacking pk's arrays and
    taking their rows of chain b cost ~2 atomic reference-count updates per array per step otherwise, which
    for a 520-bead chain cost about what the peaks' arithmetic does.  Numba gives callees their caller's
    flags, so only functions that never allocate may be called from here."""
    (peak_every, use_hermite, do_force, peak_f, peak_t, do_ke, peak_ke, do_pc, pc_idx, pc_second, peak_c, peak_ct,
     ring, rstep, count, rtot, rpc) = pk
    has2 = P[2]
    if do_pc:
        _contact_peaks(step, dt, f, f2, pc_idx, pc_second, peak_c[b], peak_ct[b])
    if use_hermite and do_force and not has2 and ub.shape[0] >= 4:  # the total force's peaks in one pass
        _peaks(step, dt, f, has2, f2, vb, m, False, peak_f[b], peak_t[b], do_ke, peak_ke[b], tot)
        hermite.sample_total(step, dt, ub, vb, ab, f, P, m, ring[b], rstep[b], count[b], rtot[b], peak_f[b],
                             peak_t[b], do_ke, peak_ke[b], ke_t, do_pc, pc_idx, pc_second, rpc[b],
                             f2 if pc_second else f, peak_c[b], peak_ct[b])
        return
    _peaks(step, dt, f, has2, f2, vb, m, do_force, peak_f[b], peak_t[b], do_ke, peak_ke[b], tot)
    if use_hermite:
        hermite.sample(step, dt, ub, vb, ab, P, m, ring[b], rstep[b], count[b], rtot[b], tot, do_force,
                       peak_f[b], peak_t[b], do_ke, peak_ke[b], ke_t, do_pc, pc_idx, pc_second, rpc[b],
                       f2 if pc_second else f, peak_c[b], peak_ct[b])


@njit(cache=True, nogil=True)
def _start(first_step, vel_steps, cf_steps, snap_steps):
    """Per-chain pointers into the three copy schedules: the first recording step >= first_step."""
    ptr = np.empty(3, np.int64)
    ptr[0] = np.searchsorted(vel_steps, first_step)
    ptr[1] = np.searchsorted(cf_steps, first_step)
    ptr[2] = np.searchsorted(snap_steps, first_step)
    return ptr


@njit(cache=True, nogil=True)
def _records_at(step, ptr, peak_every, do_peaks, vel_steps, cf_steps, snap_steps):
    """True if anything is recorded at ``step`` (used to skip a force evaluation that nobody reads)."""
    if do_peaks and step % peak_every == 0:
        return True
    due = ptr[0] < vel_steps.shape[0] and vel_steps[ptr[0]] == step
    due = due or (ptr[1] < cf_steps.shape[0] and cf_steps[ptr[1]] == step)
    return due or (ptr[2] < snap_steps.shape[0] and snap_steps[ptr[2]] == step)


@njit(cache=True, nogil=True, **NO_RC)
def last_moving(ub, vb, lo, hi):
    """Index of the last bead in [lo, hi) whose displacement or velocity is not exactly 0, else lo - 1."""
    for i in range(hi - 1, lo - 1, -1):
        if ub[i] != 0.0 or vb[i] != 0.0:
            return i
    return lo - 1


@njit(cache=True, nogil=True, **NO_RC)
def _passed(peak_c, qr, qp, fraction):
    """The stop rule of ``PeakContactForce.stop_probe``: has the probe's peak reached fraction x the reference's?"""
    return peak_c[qp] >= fraction * peak_c[qr] and peak_c[qp] > 0.0


@njit(cache=True, nogil=True)
def run_steps(scheme, fsal, ev, window, halt, u, v, a, m, inv_m, k, d0, has2, k2, d02, load, law, dt, first_step,
              n_steps, last, pk, hist, stats):
    """Advance every chain of the batch (rows of u, v) by ``n_steps`` steps of scheme id ``scheme``
    (:mod:`~granlammps.engines.chain.schemes`), in place, recording at steps ``first_step ... first_step +
    n_steps - 1`` (and at the step after the last one if ``last``).

    a: (B, N) accelerations; for the first-same-as-last schemes a(u) in and out (others: work).
    law: (exact, G), the contact law (``ChainSystem.law_arrays``: None or True, and the (B, 6, .) geometry;
    P: :mod:`~granlammps.engines.chain.kernels_base`).
    ev: (refine, cap, M, g, tol) of the contact-event refinement (:mod:`~granlammps.engines.chain.events`);
    stats: (B, 4) its counters and (column 3) the bead-steps integrated, the window's length summed over
    the steps.  window: (B,) the active window's margin R in beads (0: off; see
    :func:`granlammps.engines.chain.window.margins`): a step integrates only beads 0 ... z + R, z the last bead
    that moves at the step's start; the beads past it are at rest, exactly, and stay so (bit-identical).
    halt: (on, qr, qp, fraction, stop_step) (``Recorder.halt_args``): chain b stops at the first step at which
    its peak force at contact position qp has reached fraction x that at qr (> 0); stop_step[b] is set to
    that step (chains with stop_step >= 0 on entry have stopped in an earlier call and are skipped).
    pk: (peak_every, hermite, do_force, peak_f, peak_t, do_ke, peak_ke, do_pc, pc_idx, pc_second, peak_c,
    peak_ct, ring, rstep, count, rtot, rpc) (ring ... rpc: the Hermite peak
    state, :mod:`~granlammps.engines.chain.hermite`); hist: (vel_steps, vel_idx, vel_out, cf_steps, cf_idx,
    cf_out, snap_steps, u_out, v_out, red), red being the reductions' tuple (energy, virial, momentum and
    force_snapshot schedules, their (B, 4) pointers, outputs ke, pe, virial, momentum, force_snapshot and a
    (B, N) scratch: ``Recorder.reduction_args``, :func:`granlammps.engines.chain.reductions.record`)."""
    B, n = u.shape
    cap = ev[1]
    w = np.empty((5, n))
    save = np.empty((3, n))
    th = np.empty(cap)
    kind = np.empty(cap, np.int64)
    f = np.zeros(max(n - 1, 1))
    f2 = np.zeros(max(n - 2, 1))
    tot = np.empty(n)
    ke_t = np.empty(n)
    z = np.empty(1, np.int64)  # the last moving bead, carried between the calls of _advance
    stop = n_steps + 1 if last else n_steps
    do_peaks = pk[2] or pk[5] or pk[7]
    scratch = (w, save, th, kind, tot, ke_t)
    for b in range(B):
        if halt[0] and halt[4][b] >= 0:
            continue
        ub, vb, ab, mb = u[b], v[b], a[b], m[b]
        P = (k[b], d0[b], has2, k2[b], d02[b], load[b], inv_m[b], law[0], law[1][b])
        ptr = _start(first_step, hist[0], hist[3], hist[6])
        R = window[b]
        z[0] = n - 1
        if R > 0:  # forces past the window are those of beads at rest: 0 (f, f2 are shared by the chains)
            f[:] = 0.0
            f2[:] = 0.0
            z[0] = last_moving(ub, vb, 0, n)
        if fsal and (_records_at(first_step, ptr, pk[0], do_peaks, hist[0], hist[3], hist[6])
                     or reductions.due_at(first_step, b, hist[9])):
            accel(ub, P, f, f2, w[0])  # forces at the first step's state (a is given)
        j, resume = 0, False
        while j < stop:  # stretches of steps without histories, compiled without reference counting
            due = _next_hist(first_step + j, b, ptr, hist) - first_step
            j = _advance(scheme, fsal, ev, R, halt, b, ub, vb, ab, mb, P, dt, first_step, j, stop, n_steps,
                         due, resume, pk, f, f2, z, scratch, stats[b])
            if j < stop and j == due:  # a history is due at step j: its forces are in f, f2
                _record_hist(first_step + j, b, ptr, ub, vb, f, P, f2, mb, hist)
                resume = True
            else:
                break


@njit(cache=True, nogil=True, **NO_RC)
def _advance(scheme, fsal, ev, R, halt, b, ub, vb, ab, mb, P, dt, first_step, j0, stop, n_steps, due, resume,
             pk, f, f2, z, scratch, stats_b):
    """Steps j0, j0 + 1, ... of one chain (see :func:`run_steps`) up to the first step ``due`` at which a
    history records: there it returns ``due`` once the peaks are recorded and the forces f, f2 are those of
    the step's state (the caller records the histories and calls again with ``resume``, which skips that
    step's forces and peaks).  Returns ``stop`` (or more) when the segment is done or the chain stopped.

    Compiled without numba's reference counting (nothing here allocates): the views of the window and the
    unpacking of the peak and scratch tuples cost no atomic updates, which made up most of a step's fixed
    cost (~1.2 us a step of a 4-bead chain before, measured with the histories' calls inside the loop)."""
    refine, cap, M, g, tol = ev
    w, save, th, kind, tot, ke_t = scratch
    n = ub.shape[0]
    do_peaks = pk[2] or pk[5] or pk[7]
    for j in range(j0, stop):
        step = first_step + j
        hi = min(n, z[0] + 1 + R) if R > 0 else n
        uw, vw, aw = ub[:hi], vb[:hi], ab[:hi]
        if not (resume and j == j0):
            if not fsal:
                accel(uw, P, f, f2, aw)
            if do_peaks and step % pk[0] == 0:
                _record_peaks(step, b, uw, vw, aw, f, P, f2, mb, dt, pk, tot[:hi], ke_t[:hi])
            if j == due:
                return j
        if halt[0] and _passed(pk[10][b], halt[1], halt[2], halt[3]):
            halt[4][b] = step
            return stop
        if j == n_steps:
            return stop
        stats_b[3] += hi
        if refine:
            refined_step(scheme, fsal, uw, vw, aw, dt, P, f, f2, w, save, th, kind, cap, M, g, tol, stats_b)
        else:
            scheme_step(scheme, uw, vw, aw, dt, P, f, f2, w)
        if R > 0 and z[0] < n - 1:
            z[0] = max(z[0], last_moving(ub, vb, z[0] + 1, min(n, z[0] + 1 + R)))
    return stop


@njit(cache=True, nogil=True)
def forces_batch(u, k, d0, has2, k2, d02, load, inv_m, law, d, f, d2, f2, acc):
    """``reference.Forces.__call__`` for the whole batch: overlaps d (d2), forces f (f2) and acc, same arithmetic.
    law: (exact, G) (see :func:`run_steps`)."""
    exact, G = law
    B, n = u.shape
    for b in range(B):
        ub, db, fb = u[b], d[b], f[b]
        if exact:
            Gb = G[b]
            _exact_overlaps(ub, 1, Gb[0], Gb[1], Gb[2], db)
            if has2:
                _exact_overlaps(ub, 2, Gb[3], Gb[4], Gb[5], d2[b])
        else:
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
        accel(ub, (k[b], d0[b], has2, k2[b], d02[b], load[b], inv_m[b], exact, G[b]), fb, f2[b], acc[b])


@njit(cache=True, nogil=True)
def _exact_overlaps(ub, o, ell, h, D, out):
    """Clipped exact-law overlaps <D - sqrt(ell^2 + (h - du)^2)> [m] of the contacts (c, c + o) into ``out``."""
    for c in range(ub.shape[0] - o):
        x = exact_overlap(ub[c] - ub[c + o], ell[c], h[c], D[c])[0]
        out[c] = x if x > 0.0 else 0.0
