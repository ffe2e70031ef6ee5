"""In-house batched RK4 solver for 1D Hertz chains (SPEC.md §2, eq. 2.1).

A batch of B chains of N beads is integrated at once (arrays of shape B x N).
Displacements u [m] are measured from the reference state; the overlap of
contact c (beads c, c+1) is  delta_c = u_c - u_{c+1} + delta0_c, where
delta0_c [m] is the overlap in the reference state (precompression > 0, gap < 0).
Optional second-neighbour contacts (i, i+2) have their own stiffness and
reference overlap.  Ends are free; a precompressed chain with free ends is
held by a constant end load (the static contact force) pushing bead 0 towards
+x and bead N-1 towards -x, so that the reference state is an equilibrium.
"""
from __future__ import annotations

import numpy as np

from granlammps.engines.chain.system import ChainSystem
from granlammps.errors import require
from granlammps.observe.observables import Observables


class _Forces:
    """Force evaluation with preallocated work arrays (hot path)."""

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
        """Acceleration [m/s^2] at displacement u; contact forces left in self.f (, self.f2)."""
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

    def potential(self, u: np.ndarray) -> np.ndarray:
        """Potential energy [J] per chain (B,), after a call at the same u."""
        s = self.s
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


#: Output keys of ``_Recorder`` that the compiled path knows how to keep up to
#: date (running peaks inside the kernel, the rest at the sample steps).  A
#: recorder producing anything else runs on the NumPy reference loop.
_JIT_KNOWN_OUTPUTS = frozenset({
    "time", "velocity_beads", "velocity", "contact_index", "contact_force", "ke", "pe",
    "u_history", "v_history", "peak_force", "peak_force_time", "peak_ke",
    "virial",  # sampled by _Recorder.observe at the sample steps, like ke/pe
    "momentum",
})
_PEAK_OUTPUTS = frozenset({"peak_force", "peak_force_time", "peak_ke"})
KERNELS = ("auto", "numba", "numpy")


class _CompiledForces(_Forces):
    """:class:`_Forces` whose evaluation runs compiled (same arrays, bit-identical values)."""

    def __init__(self, system: ChainSystem):
        super().__init__(system)
        B, N = system.shape
        self._has2 = system.k2 is not None
        if not self._has2:
            self._k2 = self._d02 = self.d2 = self.f2 = np.zeros((B, 1))
        else:
            self._k2, self._d02 = system.k2, system.delta0_2

    def __call__(self, u: np.ndarray) -> np.ndarray:
        from granlammps.engines.chain import kernels as chain_jit

        s = self.s
        chain_jit.forces_batch(u, s.k, s.delta0, self._has2, self._k2, self._d02, s.end_load, self.inv_m,
                               self.d, self.f, self.d2, self.f2, self.acc)
        return self.acc


def rk4(system: ChainSystem, dt: float, steps: int, observables: Observables, progress=None,
        kernel: str = "auto") -> dict:
    """Integrate ``steps`` classical RK4 steps of size ``dt`` [s].

    Returns the requested observables as arrays with a leading batch axis
    (see :class:`granlammps.results.Result` for names and units).

    ``kernel``: "numpy" is the reference loop below; "numba" the compiled
    loop of :mod:`granlammps.engines.chain.kernels` (same arithmetic, bit-identical
    results, ~10-50x faster); "auto" takes numba when it is importable.
    """
    require(dt > 0, "time.dt_s", "> 0 s", dt)
    require(steps >= 1, "time.steps", ">= 1", steps)
    require(kernel in KERNELS, "kernel", f"one of {KERNELS}", kernel)
    rec = _Recorder(system, dt, steps, observables)
    forces = _Forces(system)
    u = np.zeros(system.shape)
    v = system.v0.copy()
    bar = _progress(steps, progress)
    if kernel == "auto":
        from granlammps.engines.chain import kernels as chain_jit

        kernel = "numba" if chain_jit.AVAILABLE and set(rec.out) <= _JIT_KNOWN_OUTPUTS else "numpy"
    if kernel == "numba":
        forces = _CompiledForces(system)
        _rk4_compiled(system, dt, steps, observables, rec, forces, u, v, bar)
    else:
        _rk4_numpy(dt, steps, rec, forces, u, v, bar)
    forces(u)
    rec.observe(steps, u, v, forces)
    if bar is not None:
        bar.close()
    return rec.arrays()


def _rk4_numpy(dt, steps, rec, forces, u, v, bar) -> None:
    """The reference: one RK4 step per Python iteration, observing every step."""
    h, h2, h6 = dt, 0.5 * dt, dt / 6.0
    for step in range(steps):
        a1 = forces(u).copy()
        rec.observe(step, u, v, forces)
        u2 = u + h2 * v
        v2 = v + h2 * a1
        a2 = forces(u2).copy()
        u3 = u + h2 * v2
        v3 = v + h2 * a2
        a3 = forces(u3).copy()
        u4 = u + h * v3
        v4 = v + h * a3
        a4 = forces(u4)
        u += h6 * (v + 2.0 * (v2 + v3) + v4)
        v += h6 * (a1 + 2.0 * (a2 + a3) + a4)
        if bar is not None and step % 1000 == 999:
            bar.update(1000)


def _rk4_compiled(system, dt, steps, obs, rec, forces, u, v, bar) -> None:
    """The compiled loop between sample steps; ``rec`` observes at each sample step.

    Running peaks are updated inside the kernel at every ``peak_every``-th
    step; the recorder is only called where it samples something (every
    ``obs.every`` steps), or only at the first and last step when nothing but
    peaks is requested.
    """
    from granlammps.engines.chain import kernels as chain_jit

    if not set(rec.out) <= _JIT_KNOWN_OUTPUTS:
        raise ValueError(f"the compiled chain kernel cannot record {sorted(set(rec.out) - _JIT_KNOWN_OUTPUTS)}")
    s = system
    has2, k2, d02, do_force, peak_f, peak_t, do_ke, peak_ke, events = _kernel_plan(s, steps, obs, rec)
    for s0, s1 in zip(events[:-1], events[1:]):
        forces(u)
        rec.observe(int(s0), u, v, forces)
        chain_jit.rk4_steps(u, v, s.masses, forces.inv_m, s.k, s.delta0, has2, k2, d02, s.end_load, float(dt),
                            int(s0), int(s1 - s0), int(obs.peak_every), do_force, peak_f, peak_t, do_ke, peak_ke)
        if bar is not None:
            bar.update(int(s1 - s0))


def _kernel_plan(s: ChainSystem, steps: int, obs: Observables, rec: "_Recorder"):
    """Arguments shared by the compiled loops: second-neighbour tables (dummies if none), the
    running-peak arrays (dummies if not requested) and the steps at which the recorder samples."""
    B = s.shape[0]
    has2 = s.k2 is not None
    k2 = s.k2 if has2 else np.zeros((B, 1))
    d02 = s.delta0_2 if has2 else np.zeros((B, 1))
    out = rec.out
    do_force, do_ke = "peak_force" in out, "peak_ke" in out
    dummy = np.zeros((B, 1))
    peak_f = out["peak_force"] if do_force else dummy
    peak_t = out["peak_force_time"] if do_force else dummy
    peak_ke = out["peak_ke"] if do_ke else dummy
    sampled = bool(set(out) - _PEAK_OUTPUTS - {"time"})
    events = np.append(np.arange(0, steps, obs.every) if sampled else np.array([0]), steps)
    return has2, k2, d02, do_force, peak_f, peak_t, do_ke, peak_ke, events


def _progress(steps: int, progress):
    """A tqdm bar for long runs (auto: only on a terminal, only above 1e5 steps)."""
    if progress is False or (progress is None and steps < 100_000):
        return None
    from tqdm import tqdm

    return tqdm(total=steps, unit="step", desc="chain RK4", disable=None if progress is None else False)


class _Recorder:
    """Collects the requested observables at the trigger steps."""

    def __init__(self, system: ChainSystem, dt: float, steps: int, obs: Observables):
        self.s, self.dt, self.obs = system, dt, obs
        B, N = system.shape
        obs.check_indices(N)
        n_samples = steps // obs.every + 1
        self.sample_steps = np.arange(n_samples) * obs.every
        self.i = 0
        self.out: dict[str, np.ndarray] = {"time": self.sample_steps * dt}
        if obs.velocity_beads:
            self.vb = np.asarray(obs.velocity_beads)
            self.out["velocity_beads"] = self.vb
            self.out["velocity"] = np.zeros((B, n_samples, len(self.vb)))
        if obs.contact_forces:
            self.cf = np.asarray(obs.contact_forces)
            self.out["contact_index"] = self.cf
            self.out["contact_force"] = np.zeros((B, n_samples, len(self.cf)))
        if obs.energy:
            self.out["ke"] = np.zeros((B, n_samples))
            self.out["pe"] = np.zeros((B, n_samples))
        if obs.histories:
            self.out["u_history"] = np.zeros((B, n_samples, N))
            self.out["v_history"] = np.zeros((B, n_samples, N))
        if getattr(obs, "virial", False):
            self.out["virial"] = np.zeros((B, n_samples))
        if obs.momentum:
            self.out["momentum"] = np.zeros((B, n_samples))
        if obs.peak_force:
            self.out["peak_force"] = np.zeros((B, N))
            self.out["peak_force_time"] = np.zeros((B, N))
        if obs.peak_ke:
            self.out["peak_ke"] = np.zeros((B, N))

    def observe(self, step: int, u, v, forces: _Forces) -> None:
        obs, out = self.obs, self.out
        if step % obs.peak_every == 0 and (obs.peak_force or obs.peak_ke):
            self._peaks(step, v, forces)
        if step % obs.every:
            return
        i = self.i
        self.i += 1
        if obs.velocity_beads:
            out["velocity"][:, i] = v[:, self.vb]
        if obs.contact_forces:
            out["contact_force"][:, i] = forces.f[:, self.cf]
        if obs.energy:
            out["ke"][:, i] = 0.5 * np.sum(self.s.masses * v * v, axis=1)
            out["pe"][:, i] = forces.potential(u)
        if obs.histories:
            out["u_history"][:, i] = u
            out["v_history"][:, i] = v
        if "virial" in out:
            out["virial"][:, i] = np.sum(self.s.masses * v * u, axis=1)
        if "momentum" in out:
            out["momentum"][:, i] = np.sum(self.s.masses * v, axis=1)

    def _peaks(self, step: int, v, forces: _Forces) -> None:
        out = self.out
        if self.obs.peak_force:
            tot = forces.total_compressive()
            new = tot > out["peak_force"]
            out["peak_force"][new] = tot[new]
            out["peak_force_time"][new] = step * self.dt
        if self.obs.peak_ke:
            np.maximum(out["peak_ke"], 0.5 * self.s.masses * v * v, out=out["peak_ke"])

    def arrays(self) -> dict:
        return self.out
