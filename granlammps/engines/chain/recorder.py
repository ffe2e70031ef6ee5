"""The chain engine's output arrays and what fills them at each observer's recording steps.

One :class:`Recorder` per run allocates the arrays of the observers
(:mod:`granlammps.observe.observers`: names, shapes (B, T, ...) and units are
theirs) and writes them at each observer's own trigger steps.  The NumPy
reference loop calls :meth:`Recorder.observe` at every step; the compiled
loop writes the copies (velocities, contact forces, snapshots), the running
peaks and the reductions (energy, momentum, virial, force maps: NumPy sums
in the NumPy path, :mod:`~granlammps.engines.chain.reductions`' bit-identical
copies of them in the compiled one) itself (:meth:`Recorder.kernel_args`).
"""
from __future__ import annotations

import mmap

import numpy as np

from granlammps.engines.chain.system import ChainSystem
from granlammps.errors import require
from granlammps.observe.observers import (ContactForce, ParticleVelocity, PeakContactForce, PeakForce, PeakKE, Span, find,
                                          peak_every, time_axes)

#: observers whose samples are sums over beads (NumPy's pairwise summation; :mod:`~granlammps.engines.chain.reductions`)
REDUCTIONS = ("energy", "momentum", "virial", "force_snapshot")


#: arrays above this size [bytes] are mapped on transparent huge pages (see :func:`zeros`)
_HUGE = 1 << 22


def zeros(shape) -> np.ndarray:
    """A float64 array of zeros; a large one on anonymous memory advised to use transparent huge pages.

    A history is written once, in order, from inside the compiled loop.  On this project's
    VMs (THP "madvise") 2 MiB pages made the 1 GB history of the 256 x 520 batch cheaper
    (run time 1.75x the run without history, against 2.47x with np.zeros, one run each;
    benchmarks/history_cost.py, benchmarks/README.md).  Same values, dtype and layout as np.zeros.
    """
    n = int(np.prod(shape)) * 8
    if n < _HUGE or not hasattr(mmap, "MADV_HUGEPAGE"):
        return np.zeros(shape)
    buf = mmap.mmap(-1, n)
    buf.madvise(mmap.MADV_HUGEPAGE)
    return np.frombuffer(buf, dtype=np.float64).reshape(shape)


def span_of(system: ChainSystem, dt: float, steps: int) -> Span:
    """What the chain's observers are checked against (layer l is bead l)."""
    N = system.shape[1]
    return Span(n_particles=N, n_layers=N, chain=True, n_steps=steps, dt=dt)


class Recorder:
    """Arrays of the requested observers of one run, filled at their recording steps."""

    def __init__(self, system: ChainSystem, dt: float, steps: int, observers: tuple, hermite: bool = True):
        self.s, self.dt, self.hermite = system, dt, hermite
        span = span_of(system, dt, steps)
        B, N = system.shape
        self.sched = {o.kind: o.steps(span) for o in observers if o.history}
        self.next = dict.fromkeys(self.sched, 0)
        self.peak_every = peak_every(observers)
        self.out: dict[str, np.ndarray] = {}
        T = {kind: len(st) for kind, st in self.sched.items()}
        if (o := find(observers, ParticleVelocity)) is not None:
            self.vb = np.asarray(o.particles, dtype=np.int64)
            self.out["velocity_beads"] = self.vb
            self.out["velocity"] = zeros((B, T[o.kind], len(self.vb)))
        if (o := find(observers, ContactForce)) is not None:
            self.cf = np.asarray(o.contacts, dtype=np.int64)
            self.out["contact_index"] = self.cf
            self.out["contact_force"] = zeros((B, T[o.kind], len(self.cf)))
        if "energy" in T:
            self.out["ke"] = np.zeros((B, T["energy"]))
            self.out["pe"] = np.zeros((B, T["energy"]))
        if "snapshot" in T:
            self.out["u_history"] = zeros((B, T["snapshot"], N))
            self.out["v_history"] = zeros((B, T["snapshot"], N))
        if "virial" in T:
            self.out["virial"] = np.zeros((B, T["virial"]))
        if "momentum" in T:
            self.out["momentum"] = np.zeros((B, T["momentum"]))
        if "force_snapshot" in T:
            self.out["force_snapshot"] = zeros((B, T["force_snapshot"], N))
        self.do_force = find(observers, PeakForce) is not None
        self.do_ke = find(observers, PeakKE) is not None
        if self.do_force:
            self.out["peak_force"] = np.zeros((B, N))
            self.out["peak_force_time"] = np.zeros((B, N))
        if self.do_ke:
            self.out["peak_ke"] = np.zeros((B, N))
        self.pc = None
        if (o := find(observers, PeakContactForce)) is not None:
            require(o.neighbour == 1 or system.k2 is not None, "observe.peak_contact_force.neighbour",
                    "1 for a chain without second-neighbour contacts (chain.stiffness2)", o.neighbour)
            self.pc, self.pc_second = np.asarray(o.contacts, dtype=np.int64), o.neighbour == 2
            self.out["peak_contact_index"] = self.pc
            self.out["peak_contact_force"] = np.zeros((B, len(self.pc)))
            self.out["peak_contact_force_time"] = np.zeros((B, len(self.pc)))
            if o.stops:
                self.out["peak_contact_stop_time"] = np.full(B, np.nan)
        self.do_pc = self.pc is not None
        self.halt = _halt_rule(o, observers) if self.do_pc else None
        self.stop_step = np.full(B, -1, np.int64)
        self.out.update(time_axes(observers, span))
        self._hermite_state()

    def _hermite_state(self) -> None:
        """The state :mod:`~granlammps.engines.chain.hermite` keeps per chain: u, v, a, steps, sampled totals and
        contact forces of the last three peak samples, the sample count, a scratch for the KE peak times."""
        B, N = self.s.shape
        npc = 1 if self.pc is None else len(self.pc)
        self.ring = np.zeros((B, 3, 3, N))
        self.rstep = np.zeros((B, 3), np.int64)
        self.count = np.zeros((B, 1), np.int64)
        self.rtot = np.zeros((B, 3, N))
        self.rpc = np.zeros((B, 3, npc))
        self.ke_t = np.zeros((B, N))
        self._params = None  # each chain's parameter tuple, built at the first sample (NumPy path only)

    def _due(self, kind: str, step: int) -> int | None:
        """Row of ``kind``'s arrays to write at ``step``, or None (advances the observer's counter)."""
        sched = self.sched.get(kind)
        i = self.next.get(kind, 0)
        if sched is None or i >= len(sched) or sched[i] != step:
            return None
        self.next[kind] = i + 1
        return i

    def observe(self, step: int, u, v, forces) -> None:
        """Everything due at ``step``; ``forces`` has just been evaluated at ``u``.  Chains that have stopped
        (``PeakContactForce.stop_probe``) record nothing more; this step may stop some."""
        if (self.do_force or self.do_ke or self.do_pc) and step % self.peak_every == 0:
            self.peaks(step, u, v, forces)
        if self.halt is not None:
            qr, qp, frac = self.halt
            pcf, live = self.out["peak_contact_force"], self.stop_step < 0
            self.stop_step[live & (pcf[:, qp] >= frac * pcf[:, qr]) & (pcf[:, qp] > 0.0)] = step
        out = self.out
        if (i := self._due("velocity", step)) is not None:
            out["velocity"][:, i] = v[:, self.vb]
        if (i := self._due("contact_force", step)) is not None:
            out["contact_force"][:, i] = forces.f[:, self.cf]
        if (i := self._due("snapshot", step)) is not None:
            out["u_history"][:, i] = u
            out["v_history"][:, i] = v
        self.reduce(step, u, v, forces)

    def reduce(self, step: int, u, v, forces) -> None:
        """The reductions due at ``step`` (energy [J], momentum [kg m/s], virial [J s]) and the force
        maps (total compressive force per bead [N], NumPy sums as the running peak's)."""
        out, m = self.out, self.s.masses
        if (i := self._due("energy", step)) is not None:
            out["ke"][:, i] = 0.5 * np.sum(m * v * v, axis=1)
            out["pe"][:, i] = forces.potential(u)
        if (i := self._due("virial", step)) is not None:
            out["virial"][:, i] = np.sum(m * v * u, axis=1)
        if (i := self._due("momentum", step)) is not None:
            out["momentum"][:, i] = np.sum(m * v, axis=1)
        if (i := self._due("force_snapshot", step)) is not None:
            out["force_snapshot"][:, i] = forces.total_compressive()

    def peaks(self, step: int, u, v, forces) -> None:
        """Running peaks of the total compressive force [N] (and its time [s]), of the kinetic energy [J] and
        of chosen contacts' forces [N] (and their times [s]): the largest samples, then (``hermite``) the
        maxima between samples (:mod:`~granlammps.engines.chain.hermite`, the compiled loop's own code)."""
        out = self.out
        live = (self.stop_step < 0)[:, None]
        if self.do_pc:
            f = (forces.f2 if self.pc_second else forces.f)[:, self.pc]
            new = (f > out["peak_contact_force"]) & live
            out["peak_contact_force"][new] = f[new]
            out["peak_contact_force_time"][new] = step * self.dt
        tot = None
        if self.do_force:
            tot = forces.total_compressive()
            new = (tot > out["peak_force"]) & live
            out["peak_force"][new] = tot[new]
            out["peak_force_time"][new] = step * self.dt
        if self.do_ke:
            ke = 0.5 * self.s.masses * v * v
            np.copyto(out["peak_ke"], np.maximum(out["peak_ke"], ke), where=live)
        if self.hermite:
            self._hermite_peaks(step, u, v, forces, tot)

    def _hermite_peaks(self, step: int, u, v, forces, tot) -> None:
        """Per chain, :func:`granlammps.engines.chain.hermite.sample` on this sample (as the compiled loop calls it)."""
        from granlammps.engines.chain import hermite

        s, out, flat = self.s, self.out, np.zeros((self.s.shape[0], 1))
        tot = np.zeros(s.shape) if tot is None else tot
        f2 = forces.f2 if s.k2 is not None else flat
        no_idx = np.zeros(0, np.int64)
        if self._params is None:
            self._params = [s.params(b) for b in range(s.shape[0])]
        for b in np.flatnonzero(self.stop_step < 0):
            P = self._params[b]
            fsrc = (f2 if self.do_pc and self.pc_second else forces.f)[b]
            hermite.sample(step, self.dt, u[b], v[b], forces.acc[b], P, s.masses[b], self.ring[b], self.rstep[b],
                           self.count[b], self.rtot[b], tot[b], self.do_force, out.get("peak_force", flat)[b],
                           out.get("peak_force_time", flat)[b], self.do_ke, out.get("peak_ke", flat)[b], self.ke_t[b],
                           self.do_pc, self.pc if self.do_pc else no_idx, self.do_pc and self.pc_second,
                           self.rpc[b], fsrc, out.get("peak_contact_force", flat)[b],
                           out.get("peak_contact_force_time", flat)[b])

    def kernel_args(self) -> tuple:
        """The recording arguments of the compiled loop (dummies for what is not requested): the peak tuple
        (peak_every, hermite, do_force, peak_f, peak_t, do_ke, peak_ke, do_pc, pc_idx, pc_second, peak_c,
        peak_ct, then the Hermite state ring, rstep, count, rtot, rpc) and the history tuple ((steps, index,
        out) of the velocity and contact-force histories, (steps, u_out, v_out) of the snapshots, then the
        reductions' tuple :meth:`reduction_args`)."""
        B = self.s.shape[0]
        no_steps, no_idx, no_out = np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((B, 0, 0))
        flat = np.zeros((B, 1))
        out, sched = self.out, self.sched
        vel = (sched["velocity"], self.vb, out["velocity"]) if "velocity" in sched else (no_steps, no_idx, no_out)
        cf = ((sched["contact_force"], self.cf, out["contact_force"]) if "contact_force" in sched
              else (no_steps, no_idx, no_out))
        snap = ((sched["snapshot"], out["u_history"], out["v_history"]) if "snapshot" in sched
                else (no_steps, no_out, no_out))
        peaks = (self.peak_every, self.hermite, self.do_force, out.get("peak_force", flat),
                 out.get("peak_force_time", flat), self.do_ke, out.get("peak_ke", flat),
                 self.do_pc, self.pc if self.do_pc else no_idx, self.do_pc and self.pc_second,
                 out.get("peak_contact_force", flat), out.get("peak_contact_force_time", flat),
                 self.ring, self.rstep, self.count, self.rtot, self.rpc)
        return peaks, (*vel, *cf, *snap, self.reduction_args())

    def reduction_args(self) -> tuple:
        """The reductions' part of the compiled loop's history tuple (:func:`granlammps.engines.chain.reductions.record`):
        the schedules of energy, virial, momentum and force_snapshot, a (B, 4) pointer per chain into them, the
        outputs ke, pe, virial, momentum (B, T) and force_snapshot (B, T, N), and a (B, N) scratch (dummies for
        what is not requested)."""
        B, N = self.s.shape
        out, sched = self.out, self.sched
        none = np.zeros(0, np.int64)
        steps = tuple(np.ascontiguousarray(sched[k], dtype=np.int64) if k in sched else none
                      for k in ("energy", "virial", "momentum", "force_snapshot"))
        row = np.zeros((B, 0))
        ptr = np.zeros((B, 4), np.int64)
        work = np.zeros((B, N)) if any(k in sched for k in REDUCTIONS) else np.zeros((B, 1))
        return (*steps, ptr, out.get("ke", row), out.get("pe", row), out.get("virial", row),
                out.get("momentum", row), out.get("force_snapshot", np.zeros((B, 0, 0))), work)

    def halt_args(self) -> tuple:
        """The compiled loop's stop rule: (on, reference and probe positions in the contacts, fraction,
        the (B,) stop steps it fills, -1 while running)."""
        qr, qp, frac = self.halt if self.halt is not None else (0, 0, 1.0)
        return self.halt is not None, qr, qp, float(frac), self.stop_step

    def arrays(self) -> dict[str, np.ndarray]:
        if "peak_contact_stop_time" in self.out:
            stopped = self.stop_step >= 0
            self.out["peak_contact_stop_time"][stopped] = self.stop_step[stopped] * self.dt
        return self.out


def _halt_rule(o: PeakContactForce, observers: tuple) -> tuple | None:
    """(reference, probe positions in o.contacts, fraction) of o's stop rule, or None; refused when
    another observer would need the state after a chain's stop."""
    if not o.stops:
        return None
    others = [x.kind for x in observers if x.history]
    require(not others, "observe.peak_contact_force.stop_probe", "only with peak observers (a stopped chain "
            "is no longer integrated)", f"set, with {others}")
    return o.contacts.index(o.stop_reference), o.contacts.index(o.stop_probe), o.stop_fraction
