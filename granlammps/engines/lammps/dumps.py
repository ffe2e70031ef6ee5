"""Reading LAMMPS dump files back through MDAnalysis.

MDAnalysis sorts atoms by id and stores positions and velocities as float32;
displacements are therefore taken from the ``compute displace/atom`` columns
(read as float64 additional columns), not from differences of float32
positions of a metre-sized box.  Units are left as written (SI): no unit
conversion is applied.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from granlammps.engines.lammps.deck import DISPLACEMENT
from granlammps.engines.lammps.particles import Particles


def _universe(path, dt: float, **kw):
    """A LAMMPS dump opened by MDAnalysis as written (SI, no unit conversion), frames ``dt`` [s] apart."""
    import MDAnalysis as mda

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return mda.Universe(str(path), topology_format="LAMMPSDUMP", format="LAMMPSDUMP", convert_units=False,
                            dt=dt, **kw)


def read_histories(path: Path, p: Particles, dt: float) -> dict:
    """``u_history`` [m] and ``v_history`` [m/s] along the propagation axis, (1, T, N)."""
    col = f"c_{DISPLACEMENT}[{p.axis + 1}]"
    u = _universe(path, dt, additional_columns=[col])
    disp, vel = [], []
    for ts in u.trajectory:
        disp.append(np.array(ts.data[col], dtype=float))
        vel.append(ts.velocities[:, p.axis].astype(float))
    return {"u_history": np.array(disp)[None], "v_history": np.array(vel)[None]}


def read_trajectory(workdir: Path, scene, dt: float) -> dict:
    """The 3D trajectory of a LAMMPS run of ``scene`` (steps of ``dt`` [s]) from its dump in ``workdir``
    (a Snapshot ``Every(k)``), SI: ``step`` (T,), ``time`` (T,) [s], ``position`` (T, N, 3) [m],
    ``velocity`` (T, N, 3) [m/s] (float32 precision, atoms by id), ``edges`` (T, 3) [m] of LAMMPS' box,
    ``mass`` (N,) [kg], ``radius`` (N,) [m], ``periodic`` (3,) of LAMMPS' box (the scene's, and z in 2D)."""
    from granlammps.engines.lammps.deck import DUMP_FILE, boundary
    from granlammps.engines.lammps.particles import particles_of
    from granlammps.errors import require

    dump = Path(workdir) / DUMP_FILE
    require(dump.is_file(), "observe.snapshot", f"an every-k snapshot of a LAMMPS run (its dump {dump} is missing)")
    p = particles_of(scene)
    u = _universe(dump, dt)
    step, pos, vel, edges = [], [], [], []
    for ts in u.trajectory:
        step.append(int(round(ts.time / dt)))
        pos.append(np.asarray(ts.positions, float))
        vel.append(np.asarray(ts.velocities, float))
        edges.append(np.asarray(ts.dimensions[:3], float))
    step = np.asarray(step, np.int64)
    return {"step": step, "time": step * dt, "position": np.array(pos), "velocity": np.array(vel),
            "edges": np.array(edges), "mass": p.masses, "radius": p.radii,
            "periodic": [flag == "p" for flag in boundary(p).split()]}
