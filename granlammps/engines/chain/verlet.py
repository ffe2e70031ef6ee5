"""Other time integrators of the chain solver (classical RK4 is :func:`granlammps.engines.chain.solver.rk4`).

:func:`verlet`: velocity Verlet (kick-drift-kick), the scheme of LAMMPS' ``fix
nve``: second order, symplectic, one force evaluation per step against RK4's
four.  On the ordered chain it reaches a peak-force error of 1e-4 with
fewer force evaluations than RK4 (whose advantage, order ~2.3 here, is
limited by the non-smooth Hertz onset), so it is the cheaper scheme at
moderate accuracy; RK4 wins below ~1e-5 (benchmarks/README.md).

Same ChainSystem, Observables and returned arrays as :func:`~granlammps.engines.chain.solver.rk4`.
"""
from __future__ import annotations

import numpy as np

from granlammps.engines.chain.system import ChainSystem
from granlammps.engines.chain.solver import _JIT_KNOWN_OUTPUTS, KERNELS, _CompiledForces, _Forces, _progress, _Recorder
from granlammps.errors import require
from granlammps.observe.observables import Observables


def verlet(system: ChainSystem, dt: float, steps: int, observables: Observables, progress=None,
           kernel: str = "auto") -> dict:
    """Integrate ``steps`` velocity-Verlet steps of size ``dt`` [s]; arrays as :func:`granlammps.engines.chain.solver.rk4`."""
    require(dt > 0, "time.dt_s", "> 0 s", dt)
    require(steps >= 1, "time.steps", ">= 1", steps)
    require(kernel in KERNELS, "kernel", f"one of {KERNELS}", kernel)
    rec = _Recorder(system, dt, steps, observables)
    if kernel == "auto":
        from granlammps.engines.chain import kernels as chain_jit

        kernel = "numba" if chain_jit.AVAILABLE and set(rec.out) <= _JIT_KNOWN_OUTPUTS else "numpy"
    forces = _CompiledForces(system) if kernel == "numba" else _Forces(system)
    u = np.zeros(system.shape)
    v = system.v0.copy()
    bar = _progress(steps, progress)
    if kernel == "numba":
        _verlet_compiled(system, dt, steps, observables, rec, forces, u, v, bar)
    else:
        _verlet_numpy(dt, steps, rec, forces, u, v, bar)
    forces(u)
    rec.observe(steps, u, v, forces)
    if bar is not None:
        bar.close()
    return rec.arrays()


def _verlet_numpy(dt, steps, rec, forces, u, v, bar) -> None:
    """The reference loop: kick, drift, force, kick; observing each step at the start."""
    h2 = 0.5 * dt
    a = forces(u).copy()
    for step in range(steps):
        rec.observe(step, u, v, forces)  # forces hold f(u_step)
        v += h2 * a
        u += dt * v
        a = forces(u).copy()
        v += h2 * a
        if bar is not None and step % 1000 == 999:
            bar.update(1000)


def _verlet_compiled(system, dt, steps, obs, rec, forces, u, v, bar) -> None:
    from granlammps.engines.chain import kernels as chain_jit
    from granlammps.engines.chain.solver import _kernel_plan

    s = system
    has2, k2, d02, do_force, peak_f, peak_t, do_ke, peak_ke, events = _kernel_plan(s, steps, obs, rec)
    a = forces(u).copy()
    for s0, s1 in zip(events[:-1], events[1:]):
        forces(u)
        rec.observe(int(s0), u, v, forces)
        chain_jit.verlet_steps(u, v, a, s.masses, forces.inv_m, s.k, s.delta0, has2, k2, d02, s.end_load, float(dt),
                               int(s0), int(s1 - s0), int(obs.peak_every), do_force, peak_f, peak_t, do_ke, peak_ke)
        if bar is not None:
            bar.update(int(s1 - s0))
