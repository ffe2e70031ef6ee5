"""``run(scene | ensemble, engine)``: the one way to run anything; returns a :class:`~granlammps.results.Result`.

Both engines return the same array names and units, so that analysis does not
care which one ran.  A chain scene runs on either engine; a packing scene runs
in LAMMPS, or on the chain engine as its 1D equivalent (normal planar impact,
layer l = bead l).  An :class:`~granlammps.scene.ensemble.Ensemble` runs all
its members: as one batch on the chain engine, in turn in LAMMPS; the Result's
leading axis is the member.  With ``store=DIR`` each member's result is written
to DIR as soon as it is finished, and found there (not run again) on a rerun of
the same ensemble (same scene, members, seed, engine and package version).
"""
from __future__ import annotations

import hashlib
from pathlib import Path

from granlammps import __version__
from granlammps.errors import require
from granlammps.observe.observers import time_axes, units
from granlammps.results import Result
from granlammps.scene.ensemble import Ensemble

ENGINES = ("chain", "lammps")


def run(target, engine: str = "chain", *, workdir=None, comm=None, progress=None, store=None,
        integrator: str = "rk4", kernel: str = "auto") -> Result:
    """Run ``target`` (a ChainScene, a PackingScene or an Ensemble) on ``engine``.

    workdir: LAMMPS run folder (data file, deck, log; a temporary one if None).
    comm: the mpi4py communicator of the LAMMPS run (all its ranks call; default COMM_WORLD).
    progress: a progress bar (None = only on a terminal for long runs; True/False).
    store: folder of finished ensemble members (written as they finish, reused on a rerun).
    integrator, kernel: chain engine only ("rk4" | "verlet"; "auto" | "numba" | "numpy").
    """
    require(engine in ENGINES, "engine", f"one of {ENGINES}", engine)
    if engine == "lammps":
        require(integrator == "rk4" or integrator == "verlet", "integrator", "rk4 or verlet", integrator)
    if isinstance(target, Ensemble):
        return _run_ensemble(target, engine, workdir, comm, progress, store, integrator, kernel)
    return _run_one(target, engine, workdir, comm, progress, integrator, kernel)


def world():
    """MPI.COMM_WORLD (mpi4py imported before LAMMPS, as the wheel needs), or LammpsUnavailableError."""
    from granlammps.engines.lammps.runner import load_lammps

    MPI, _ = load_lammps()
    return MPI.COMM_WORLD


def _run_one(scene, engine, workdir, comm, progress, integrator, kernel, count=1, start=None) -> Result:
    if engine == "lammps":
        from granlammps.engines.lammps import run_lammps_scene

        return run_lammps_scene(scene, workdir=workdir, comm=comm, progress=progress)
    from granlammps.engines.chain import run_chain

    return run_chain(scene, count, start, integrator=integrator, kernel=kernel, progress=progress)


def _member_path(store, ens: Ensemble, engine: str, k: int) -> Path | None:
    if store is None:
        return None
    tag = hashlib.sha1(f"{__version__}|{engine}|{ens.fingerprint()}".encode()).hexdigest()[:12]
    return Path(store) / f"{ens.name}-{engine}-{tag}-m{k:04d}.h5"


def _shared(ens: Ensemble) -> set[str]:
    """Arrays common to every member (time axes, index arrays): not stacked."""
    obs = ens.observers
    return set(time_axes(obs, ens.span())) | {name for name, u in units(obs).items() if u == "1"}


def _run_ensemble(ens: Ensemble, engine, workdir, comm, progress, store, integrator, kernel) -> Result:
    """Every member of ``ens``; finished members are loaded from ``store``, the others run and saved."""
    rank = 0 if comm is None else comm.rank
    paths = [_member_path(store, ens, engine, k) for k in range(ens.realizations)]
    found = [p is not None and p.exists() for p in paths]
    if comm is not None and comm.size > 1:  # every rank follows what rank 0 (the writer) sees
        found = comm.bcast(found if rank == 0 else None, root=0)
    done = {k: Result.load(p) for k, (p, ok) in enumerate(zip(paths, found)) if ok}
    todo = [k for k in range(ens.realizations) if k not in done]
    scene = ens.member(0)
    if engine == "chain" and store is None:  # one batch, nothing to save per member: no split and restack
        res = _run_one(scene, "chain", None, None, progress, integrator, kernel, count=ens.realizations, start=0)
        res.provenance.update(members=ens.realizations, ensemble_seed=ens.seed)
        return res
    if engine == "chain" and todo:
        batch = _contiguous(todo)
        for start, count in batch:
            res = _run_one(scene, "chain", None, None, progress, integrator, kernel, count=count, start=start)
            for j in range(count):
                done[start + j] = _member_of(res, j, _shared(ens))
                _save(done[start + j], paths[start + j], rank)
    for k in todo if engine == "lammps" else ():
        member_dir = None if workdir is None else Path(workdir) / f"member-{k:04d}"
        done[k] = _run_one(ens.member(k), "lammps", member_dir, comm, progress, integrator, kernel)
        _save(done[k], paths[k], rank)
    res = Result.stack([done[k] for k in range(ens.realizations)], _shared(ens))
    res.provenance.update(members=ens.realizations, ensemble_seed=ens.seed)
    return res


def _contiguous(ks: list[int]) -> list[tuple[int, int]]:
    """Runs of consecutive member indices as (start, count)."""
    runs, start, prev = [], ks[0], ks[0]
    for k in ks[1:]:
        if k != prev + 1:
            runs.append((start, prev - start + 1))
            start = k
        prev = k
    runs.append((start, prev - start + 1))
    return runs


def _member_of(res: Result, j: int, shared: set[str]) -> Result:
    """Row ``j`` of a batch as a member's own result (its share of the batch's wall time)."""
    arrays = {name: arr if name in shared else arr[j:j + 1] for name, arr in res.arrays.items()}
    batch = res.arrays[next(n for n in res.arrays if n not in shared)].shape[0]
    prov = dict(res.provenance, batch_wall_s=res.provenance["wall_s"], wall_s=res.provenance["wall_s"] / batch)
    return Result(engine=res.engine, scene=res.scene, arrays=arrays, provenance=prov, units=dict(res.units))


def _save(res: Result, path, rank: int) -> None:
    if path is not None and rank == 0:
        res.save(path)
