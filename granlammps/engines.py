"""Run a scene on an engine and get a :class:`~granlammps.results.Result`.

``run(scene, engine="chain" | "lammps")``: both engines return the same array
names and units, so that analysis does not care which one ran.
"""
from __future__ import annotations

import time

from .chain import rk4
from .errors import require
from .results import Result, provenance
from .scene import ChainScene

ENGINES = ("chain", "lammps")


def run_chain(scene: ChainScene, progress=None) -> Result:
    """The in-house RK4 chain solver on ``scene``."""
    t0 = time.perf_counter()
    arrays = rk4(scene.to_system(), scene.dt, scene.steps, scene.observables, progress=progress)
    wall = time.perf_counter() - t0
    prov = provenance("chain", scene.dt, scene.steps, wall, seed=scene.seed, integrator="classical RK4")
    return Result(engine="chain", scene=scene.name, arrays=arrays, provenance=prov)


def run_lammps_scene(scene: ChainScene, workdir=None, comm=None, progress=None) -> Result:
    """``scene`` in LAMMPS (all ranks of ``comm`` must call)."""
    from .runner import run_lammps

    return run_lammps(scene.to_particles(), scene.observables, scene.dt, scene.steps, scene.name,
                      workdir=workdir, comm=comm, progress=progress, seed=scene.seed)


def run(scene: ChainScene, engine: str = "chain", workdir=None, comm=None, progress=None) -> Result:
    """Run ``scene`` on ``engine`` ("chain" or "lammps")."""
    require(engine in ENGINES, "engine", f"one of {ENGINES}", engine)
    if engine == "chain":
        return run_chain(scene, progress=progress)
    return run_lammps_scene(scene, workdir=workdir, comm=comm, progress=progress)
