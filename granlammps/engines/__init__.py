"""Run a scene on an engine and get a :class:`~granlammps.results.Result`.

``run(scene, engine="chain" | "lammps")``: both engines return the same array
names and units, so that analysis does not care which one ran.
"""
from __future__ import annotations

import time

from granlammps.engines.chain.system import ChainSystem
from granlammps.engines.chain.solver import rk4
from granlammps.errors import require
from granlammps.observe.observables import Observables
from granlammps.results import Result, provenance
from granlammps.scene.chain import ChainScene

ENGINES = ("chain", "lammps")


def run_chain(scene: ChainScene, progress=None) -> Result:
    """The in-house RK4 chain solver on ``scene``."""
    return run_chain_system(scene.to_system(), scene.dt, scene.steps, scene.observables, scene.name,
                            seed=scene.seed, progress=progress)


def run_chain_system(system: ChainSystem, dt: float, steps: int, observables: Observables, name: str,
                     seed=None, progress=None, **extra) -> Result:
    """The RK4 solver on a (batched) :class:`ChainSystem`; ``extra`` goes into the provenance."""
    require(not observables.peak_refine, "observables.peak_refine", "false for the chain engine, which tracks "
            "peaks inside its loop cheaply: use peak_every = 1 there")
    t0 = time.perf_counter()
    arrays = rk4(system, dt, steps, observables, progress=progress)
    wall = time.perf_counter() - t0
    prov = provenance("chain", dt, steps, wall, seed=seed, integrator="classical RK4",
                      batch=system.shape[0], beads=system.shape[1], **extra)
    return Result(engine="chain", scene=name, arrays=arrays, provenance=prov)


def run_lammps_scene(scene, workdir=None, comm=None, progress=None) -> Result:
    """A chain or packing scene in LAMMPS (all ranks of ``comm`` must call)."""
    from granlammps.engines.lammps.runner import run_lammps

    return run_lammps(scene.to_particles(), scene.observables, scene.dt, scene.steps, scene.name,
                      workdir=workdir, comm=comm, progress=progress, seed=scene.seed)


def run(scene, engine: str = "chain", workdir=None, comm=None, progress=None) -> Result:
    """Run ``scene`` on ``engine`` ("chain" or "lammps").

    A :class:`~granlammps.scene.packing.PackingScene` runs in LAMMPS, or on the
    chain engine as its 1D equivalent (normal planar impact only; layer l is
    bead l, so ``layer_velocities`` become ``velocity_beads``).
    """
    require(engine in ENGINES, "engine", f"one of {ENGINES}", engine)
    if engine == "lammps":
        return run_lammps_scene(scene, workdir=workdir, comm=comm, progress=progress)
    if isinstance(scene, ChainScene):
        return run_chain(scene, progress=progress)
    return run_equivalent(scene, progress=progress)


#: A :class:`~granlammps.scene.packing.PackingScene` in LAMMPS (the same path as chain scenes).
run_packing = run_lammps_scene


def run_equivalent(scene, progress=None) -> Result:
    """The 1D equivalent chain of a planar packing scene on the chain engine."""
    from dataclasses import replace

    from granlammps.build.equivalents import equivalent_chain

    require(scene.impact.kind == "planar" and scene.impact.theta_deg == 90.0, "impact",
            "a normal planar impact (theta_deg = 90) for the 1D equivalent chain; use --engine lammps", scene.impact.kind)
    require(scene.randomness.eps == 0.0, "randomness.eps", "0 for the 1D equivalent chain (layers move alike only "
            "when ordered); use --engine lammps", scene.randomness.eps)
    obs = scene.observables
    chain_obs = replace(obs, velocity_beads=obs.layer_velocities, layer_velocities=(),
                        contact_forces=obs.layer_contacts, layer_contacts=())
    eq = equivalent_chain(scene)
    return run_chain_system(eq.system(), scene.dt, scene.steps, chain_obs, scene.name, seed=scene.seed,
                            progress=progress, equivalent_of=scene.packing.lattice)

