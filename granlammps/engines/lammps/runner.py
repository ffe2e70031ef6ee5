"""The LAMMPS engine: a scene's deck run through the LAMMPS Python module, on MPI.

All ranks execute the same deck; LAMMPS owns the dynamics (velocity Verlet,
``fix nve``).  Between chunks of steps the runner reads the requested
observables: velocities gathered by atom id, per-contact forces from
``compute pair/local`` (+ ``property/local patom1 patom2``) reduced per atom
with ``np.bincount`` and summed over ranks.  Potential energy is
V = (2/5) F delta with delta = R_i + R_j - dist, since ``pair granular`` does
not tally energy.  Only rank 0 writes files.
"""
from __future__ import annotations

import contextlib
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from granlammps import __version__
from granlammps.errors import LammpsUnavailableError
from granlammps.engines.lammps.deck import CONTACT_IDS, CONTACTS, DUMP_FILE, KE, render_deck, write_inputs
from granlammps.observe.observables import Observables
from granlammps.engines.lammps.particles import Particles
from granlammps.observe.peaks import RunningPeak
from granlammps.results import Result, provenance

INSTALL_HINT = (
    "install the LAMMPS wheel with MPI support and mpi4py: pip install 'lammps[mpi]' mpi4py "
    "(mpi4py.MPI must be imported before lammps so that libmpi.so.12 is found)"
)


def load_lammps():
    """Import mpi4py.MPI, then lammps; return (MPI, lammps module) or raise LammpsUnavailableError."""
    try:
        from mpi4py import MPI
    except ImportError as exc:
        raise LammpsUnavailableError(f"mpi4py is not importable ({exc}); {INSTALL_HINT}") from exc
    try:
        import lammps
    except (ImportError, OSError) as exc:
        raise LammpsUnavailableError(f"the LAMMPS Python module cannot be loaded ({exc}); {INSTALL_HINT}") from exc
    return MPI, lammps


def event_steps(steps: int, obs: Observables) -> np.ndarray:
    """Steps at which the runner must stop LAMMPS to observe (always 0 and ``steps``).

    Only observables read from Python stop the run: histories come from a dump
    that LAMMPS writes itself, and a scene with nothing to read runs in one go.
    """
    pts = [np.array([0, steps])]
    sampled = obs.velocity_beads or obs.layer_velocities or obs.contact_forces or obs.layer_contacts \
        or obs.energy or obs.momentum
    if sampled:
        pts.append(np.arange(0, steps + 1, obs.every))
    if obs.peak_force or obs.peak_ke:
        pts.append(np.arange(0, steps + 1, obs.peak_every))
    return np.unique(np.concatenate(pts))


class Contacts(NamedTuple):
    """Contact rows of one rank: atom indices (m, 2) 0-based, distance [m], normal force [N], (fx, fy, fz) [N]."""

    pairs: np.ndarray
    dist: np.ndarray
    force: np.ndarray
    fxyz: np.ndarray


class _Observer:
    """Reads observables out of a running LAMMPS instance (collective on all ranks)."""

    def __init__(self, lmp, comm, p: Particles, obs: Observables, dt: float, steps: int):
        self.lmp, self.comm, self.p, self.obs, self.dt = lmp, comm, p, obs, dt
        n = p.n
        self.masses = p.masses
        n_samples = steps // obs.every + 1
        self.i = 0
        self.out: dict[str, np.ndarray] = {"time": np.arange(n_samples) * obs.every * dt}
        if obs.velocity_beads:
            self.out["velocity_beads"] = np.asarray(obs.velocity_beads)
            self.out["velocity"] = np.zeros((1, n_samples, len(obs.velocity_beads)))
        if obs.contact_forces:
            self.out["contact_index"] = np.asarray(obs.contact_forces)
            self.out["contact_force"] = np.zeros((1, n_samples, len(obs.contact_forces)))
        if obs.energy:
            self.out["ke"] = np.zeros((1, n_samples))
            self.out["pe"] = np.zeros((1, n_samples))
        if obs.peak_force:
            # the running maximum of the samples; with peak_refine, each sampled local
            # maximum refined by a parabola through three samples (granlammps.observe.peaks)
            self.peak = RunningPeak(n, refine=obs.peak_refine)
        if obs.peak_ke:
            self.out["peak_ke"] = np.zeros((1, n))
        if obs.layer_velocities or obs.layer_contacts:
            self._layer_setup(n_samples)
        if obs.momentum:
            self.out["momentum"] = np.zeros((1, n_samples, 3))

    def _layer_setup(self, n_samples: int) -> None:
        """Sphere counts per layer, output arrays, and the slot of each recorded layer pair."""
        p, obs = self.p, self.obs
        self.layer_count = np.bincount(p.layers)
        if obs.layer_velocities:
            self.out["layer_velocity_layers"] = np.asarray(obs.layer_velocities)
            self.out["layer_velocity"] = np.zeros((1, n_samples, len(obs.layer_velocities), 3))
        if obs.layer_contacts:
            self.out["layer_contact_layers"] = np.asarray(obs.layer_contacts)
            self.out["layer_contact_force"] = np.zeros((1, n_samples, len(obs.layer_contacts), 2))
            slot = np.full(p.layers.max() + 1, -1)
            slot[list(obs.layer_contacts)] = np.arange(len(obs.layer_contacts))
            self.contact_slot = slot

    # -- raw reads ------------------------------------------------------
    def velocities(self) -> np.ndarray:
        """(n, 3) velocities of all atoms ordered by id, on every rank."""
        raw = self.lmp.gather_atoms("v", 1, 3)
        return np.ctypeslib.as_array(raw).reshape(self.p.n, 3)

    def contacts(self) -> Contacts:
        """This rank's contact rows (``compute pair/local`` + ``property/local``)."""
        from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

        vals = self.lmp.numpy.extract_compute(CONTACTS, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        ids = self.lmp.numpy.extract_compute(CONTACT_IDS, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        if vals is None or ids is None or np.size(vals) == 0:
            return Contacts(np.zeros((0, 2), np.int64), np.zeros(0), np.zeros(0), np.zeros((0, 3)))
        vals = np.atleast_2d(np.asarray(vals, float))
        pairs = np.atleast_2d(np.asarray(ids)).astype(np.int64) - 1
        return Contacts(pairs, vals[:, 0], vals[:, 1], vals[:, 2:5])

    # -- observation ----------------------------------------------------
    def observe(self, step: int) -> None:
        obs = self.obs
        sample = step % obs.every == 0
        peaks = (obs.peak_force or obs.peak_ke) and step % obs.peak_every == 0
        if not (sample or peaks):
            return
        needs_v = obs.velocity_beads or obs.layer_velocities or obs.peak_ke or obs.momentum
        v = self.velocities() if needs_v else None
        c = self.contacts() if obs.needs_contacts else None
        if peaks and obs.peak_force:
            self._peak_force(step, c.pairs, c.fxyz)
        if peaks and obs.peak_ke:
            ke = 0.5 * self.masses * np.sum(v * v, axis=1)
            np.maximum(self.out["peak_ke"][0], ke, out=self.out["peak_ke"][0])
        if sample:
            self._sample(v, c)

    def _sample(self, v, c: Contacts | None) -> None:
        pairs, dist, fmag = (c.pairs, c.dist, c.force) if c is not None else (None, None, None)
        obs, out, i = self.obs, self.out, self.i
        self.i += 1
        axis = self.p.axis
        if obs.velocity_beads:
            out["velocity"][0, i] = v[list(obs.velocity_beads), axis]
        if obs.contact_forces:
            per_contact = np.zeros(self.p.n - 1)
            lo = pairs.min(axis=1)
            chain = np.abs(pairs[:, 0] - pairs[:, 1]) == 1
            np.add.at(per_contact, lo[chain], fmag[chain])
            out["contact_force"][0, i] = self._sum_ranks(per_contact)[list(obs.contact_forces)]
        if obs.energy:
            from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR

            out["ke"][0, i] = self.lmp.numpy.extract_compute(KE, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)
            overlap = self.p.radii[pairs[:, 0]] + self.p.radii[pairs[:, 1]] - dist
            out["pe"][0, i] = self.comm.allreduce(float(0.4 * np.sum(fmag * np.maximum(overlap, 0.0))))
        if obs.layer_velocities or obs.layer_contacts:
            self._layer_sample(i, v, pairs, fmag)
        if obs.momentum:
            out["momentum"][0, i] = self.masses @ v

    def _layer_sample(self, i: int, v, pairs, fmag) -> None:
        """Mean velocity of chosen layers; contact force per upper-layer sphere, by class I/II."""
        p, obs, out = self.p, self.obs, self.out
        if obs.layer_velocities:
            sums = np.stack([np.bincount(p.layers, v[:, d], len(self.layer_count)) for d in range(3)], axis=1)
            out["layer_velocity"][0, i] = (sums / self.layer_count[:, None])[list(obs.layer_velocities)]
        if obs.layer_contacts:
            la, lb = p.layers[pairs[:, 0]], p.layers[pairs[:, 1]]
            upper = np.where(la <= lb, pairs[:, 0], pairs[:, 1])
            lower = np.where(la <= lb, pairs[:, 1], pairs[:, 0])
            lu = p.layers[upper]
            keep = (p.layers[lower] - lu == 1) & (self.contact_slot[lu] >= 0)
            d = p.minimum_image(p.positions[lower[keep]] - p.positions[upper[keep]])
            cls = (d[:, 0] > 1e-9 * p.radii.min()).astype(int)
            slot = self.contact_slot[lu[keep]]
            sums = np.zeros((len(obs.layer_contacts), 2))
            np.add.at(sums, (slot, cls), fmag[keep])
            sums = self._sum_ranks(sums)
            out["layer_contact_force"][0, i] = sums / self.layer_count[list(obs.layer_contacts)][:, None]

    def _peak_force(self, step: int, pairs, fxyz) -> None:
        """Running peak of the total compressive force (3.3) = |(sum_j |F_x|, sum_j |F_y|, sum_j |F_z|)|."""
        n = self.p.n
        absf = np.abs(fxyz)
        sums = np.empty((3, n))
        for d in range(3):
            sums[d] = np.bincount(pairs[:, 0], absf[:, d], n) + np.bincount(pairs[:, 1], absf[:, d], n)
        self.peak.update(np.sqrt(np.sum(self._sum_ranks(sums) ** 2, axis=0)), step * self.dt)

    def _sum_ranks(self, arr: np.ndarray) -> np.ndarray:
        """Element-wise sum of ``arr`` over ranks (buffer Allreduce; no copy on one rank)."""
        if self.comm.size == 1:
            return arr
        from mpi4py import MPI

        self.comm.Allreduce(MPI.IN_PLACE, arr, op=MPI.SUM)
        return arr

    def arrays(self) -> dict:
        """The observables collected so far."""
        if self.obs.peak_force:
            self.out["peak_force"] = self.peak.value[None].copy()
            self.out["peak_force_time"] = self.peak.time[None].copy()
        return self.out


def run_lammps(p: Particles, obs: Observables, dt: float, steps: int, name: str, workdir=None, comm=None,
               progress=None, seed=None, title: str | None = None) -> Result:
    """Run particles ``p`` for ``steps`` steps of ``dt`` [s] in LAMMPS; return the observables.

    ``workdir`` receives the data file, the deck and LAMMPS' log (a temporary
    folder if None).  Collective: call on every rank of ``comm``.
    """
    MPI, lammps_mod = load_lammps()
    comm = MPI.COMM_WORLD if comm is None else comm
    title = title or name
    deck = render_deck(p, obs, dt, steps, name, title)
    with _workdir(workdir, comm) as wd:
        if comm.rank == 0:
            write_inputs(p, deck, wd, title)
        comm.Barrier()
        t0 = time.perf_counter()
        with contextlib.chdir(wd):
            lmp = lammps_mod.lammps(comm=comm, cmdargs=["-log", "log.lammps", "-screen", "none", "-nocite"])
            try:
                lmp.commands_string(deck.setup)
                version = lmp.version()
                out = _drive(lmp, comm, p, obs, dt, steps, progress)
            finally:
                lmp.close()
        wall = comm.allreduce(time.perf_counter() - t0, op=MPI.MAX)
        if obs.histories:
            from granlammps.engines.lammps.dumps import read_histories

            out.update(read_histories(wd / DUMP_FILE, p, dt))
    prov = provenance("lammps", dt, steps, wall, ranks=comm.size, seed=seed, lammps_version=version,
                      integrator="velocity Verlet (fix nve)", deck=deck.deck_name)
    return Result(engine="lammps", scene=name, arrays=out, provenance=prov)


def _drive(lmp, comm, p, obs, dt, steps, progress) -> dict:
    """Run in chunks between observation steps; return the observable arrays."""
    observer = _Observer(lmp, comm, p, obs, dt, steps)
    events = event_steps(steps, obs)
    lmp.command("run 0 post no")
    observer.observe(0)
    bar = _progress(steps, progress, comm)
    chunked = len(events) > 2
    if chunked:  # each `run` would log its thermo header and lines: megabytes for long runs
        lmp.command("log none")
    done = 0
    for step in events[1:]:
        lmp.command(f"run {step - done} pre no post no")
        done = step
        observer.observe(step)
        if bar is not None:
            bar.update(step - bar.n)
    if chunked:
        lmp.command("log log.lammps append")
        lmp.command(f'print "granlammps: ran {steps} steps in {len(events) - 1} chunks between observations '
                    f'(their per-run output is not logged)"')
    if bar is not None:
        bar.close()
    return observer.arrays()


def _progress(steps, progress, comm):
    if comm.rank != 0 or progress is False or (progress is None and steps < 50_000):
        return None
    from tqdm import tqdm

    return tqdm(total=steps, unit="step", desc="LAMMPS", disable=None if progress is None else False)


@contextlib.contextmanager
def _workdir(workdir, comm):
    """The run folder: ``workdir`` or a temporary one shared by all ranks."""
    if workdir is not None:
        path = Path(workdir)
        if comm.rank == 0:
            path.mkdir(parents=True, exist_ok=True)
        comm.Barrier()
        yield path.resolve()
        return
    tmp = tempfile.mkdtemp(prefix="granlammps-") if comm.rank == 0 else None
    tmp = comm.bcast(tmp, root=0)
    try:
        yield Path(tmp)
    finally:
        comm.Barrier()
        if comm.rank == 0:
            import shutil

            shutil.rmtree(tmp, ignore_errors=True)
