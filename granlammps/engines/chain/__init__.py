"""The in-house chain engine: batched RK4 (or velocity Verlet) on 1D Hertz chains.

:func:`run_chain` runs a chain scene, the 1D equivalent of a packing scene, or
all members of an ensemble as one batch.  Reach it through ``granlammps.run``.
"""
from __future__ import annotations

import time

from granlammps.engines.chain.recorder import span_of
from granlammps.engines.chain.system import LAWS, observers_of, system_of
from granlammps.errors import require
from granlammps.observe.observers import check_supported, units, validate_all
from granlammps.results import Result, provenance

INTEGRATORS = {"rk4": "classical RK4", "rkn4": "Runge-Kutta-Nystrom 4 (3 stages)",
               "bm6": "Blanes-Moan SRKN6b (symplectic, order 4)", "verlet": "velocity Verlet"}


def run_chain(scene, count: int = 1, start: int | None = None, *, integrator: str = "bm6", kernel: str = "auto",
              progress=None, refine: bool = False, hermite: bool = True, law: str = "hertz", window: bool = True,
              **extra) -> Result:
    """Integrate realizations ``start`` .. ``start+count-1`` of ``scene`` as one batch; ``extra`` goes
    into the provenance.  ``refine``: contact-event refinement; ``hermite``: peaks between samples
    (:mod:`granlammps.engines.chain.solver`); ``law``: "hertz", or "exact" for a packing's exact-geometry
    layer chain (:mod:`granlammps.engines.chain.system`); ``window``: integrate only the beads the wave has
    reached (:mod:`granlammps.engines.chain.window`; bit-identical: off only to measure what it saves)."""
    from granlammps.engines.chain.solver import SUPPORTED, integrate

    require(integrator in INTEGRATORS, "integrator", f"one of {sorted(INTEGRATORS)}", integrator)
    require(law in LAWS, "law", f"one of {LAWS}", law)
    require(isinstance(window, bool), "window", "true or false", window)
    system = system_of(scene, count, start, law=law)
    span = span_of(system, scene.dt, scene.steps)
    observers = validate_all(observers_of(scene), span)
    check_supported(observers, "chain", SUPPORTED)
    t0 = time.perf_counter()
    stats: dict = {}
    arrays = integrate(system, scene.dt, scene.steps, observers, integrator=integrator, kernel=kernel,
                       progress=progress, refine=refine, hermite=hermite, window=window, stats=stats)
    wall = time.perf_counter() - t0
    drift = stats.pop("energy_drift")
    bead_steps = stats.pop("bead_steps")
    events = {"event_refinement": stats} if refine else {}
    prov = provenance("chain", scene.dt, scene.steps, wall, seed=scene.seed, integrator=INTEGRATORS[integrator],
                      energy_drift=drift, bead_steps_integrated=bead_steps, active_window=window,
                      batch=system.shape[0], beads=system.shape[1], law=law, peaks="hermite" if hermite else "samples",
                      **events, **extra)
    return Result(engine="chain", scene=scene.name, arrays=arrays, provenance=prov, units=units(observers))
