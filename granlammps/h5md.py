"""Trajectories in the H5MD 1.1 layout (https://nongnu.org/h5md/), which MDAnalysis, OVITO and VMD read.

:func:`write_h5md` writes the particle data of a chain run (either engine) that has a
:class:`~granlammps.observe.Snapshot` observer::

    h5md/                 version [1, 1]; author/name; creator/name, version; modules/units (system "SI")
    particles/trajectory/
        box/              dimension 3, boundary ["none"] * 3; edges/{step, time, value (T, 3)}
        position/         step (T,), time (T,) [s], value (T, N, 3) [length_unit]: x = x0 + u along x
        velocity/         step, time, value (T, N, 3) [m s-1] (along x; the chain moves along x only)
        total_compressive_force/  step, time, value (T, N) [N] (a ForceSnapshot, when observed)
        mass (N,) [kg], radius (N,) [length_unit]

Units follow H5MD's notation (``unit`` attribute of every value and time dataset).  Lengths are
written in nanometres by default: MDAnalysis' H5MD reader knows Angstrom, nm, pm and fm but not m
(``MDAnalysis.Universe(path)`` refuses a file whose positions are in "m"); ``length_unit="m"``
writes metres for other readers.  MDAnalysis then converts to its own units (Angstrom, ps,
Angstrom/ps) unless opened with ``convert_units=False``, and holds positions as float32 (relative
precision 6e-8: displacements are better read from the result file's u_history).  The group is
named ``trajectory`` so that MDAnalysis builds its minimal topology from the file alone.

The box is the bounding box of the reference state padded by one diameter (the LAMMPS engine's
box); H5MD 1.1 stores its edges, not its origin: positions are the scene's coordinates.  Only the
total compressive force (2.3) is observed per particle, a scalar, so no ``force`` group (a vector
per particle) is written.

:func:`write_h5md_dump` writes a LAMMPS run's dump (a packing, or a chain, with a Snapshot
``Every(k)``: the run folder's ``traj.dump``) the same way, with the full 3D positions and
velocities LAMMPS wrote (read back by MDAnalysis, float32), the box LAMMPS held at each frame and
its boundary ("periodic" where LAMMPS' box is: the scene's periodic directions, and z in 2D; else "none").  A packing's Result holds only the
displacement along the impact axis, so :func:`write_h5md` refuses packings.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from granlammps import __version__
from granlammps.errors import require
from granlammps.results import atomic_h5

#: metres per unit of the lengths written
LENGTH_UNITS = {"nm": 1e-9, "m": 1.0}


def write_h5md(path: str | Path, result, scene, member: int = 0, length_unit: str = "nm",
               author: str = "granlammps user") -> Path:
    """Write member ``member`` of ``result`` (a chain run with a Snapshot) to ``path`` in H5MD 1.1, atomically.

    ``scene``: the ChainScene (or Ensemble) the result came from (reference positions, radii, masses).
    Returns the path.
    """
    from granlammps.scene.chain import ChainScene
    from granlammps.scene.ensemble import Ensemble

    require(length_unit in LENGTH_UNITS, "length_unit", f"one of {sorted(LENGTH_UNITS)}", length_unit)
    require("u_history" in result, "observe.snapshot", "recorded (H5MD needs the particles' positions: add a "
            "Snapshot observer)")
    one = scene.member(member) if isinstance(scene, Ensemble) else scene
    require(isinstance(one, ChainScene), "scene", "a chain scene (a packing's Snapshot holds the axial displacement "
            "only; its LAMMPS run folder keeps the 3D dump)", type(one).__name__)
    require(0 <= member < result["u_history"].shape[0], "member", f"in [0, {result['u_history'].shape[0] - 1}]", member)
    frames = _frames(result, one, member, LENGTH_UNITS[length_unit])
    with atomic_h5(path) as h5:
        _header(h5, author)
        _particles(h5.create_group("particles/trajectory"), frames, length_unit)
    return Path(path)


def write_h5md_dump(path: str | Path, workdir: str | Path, scene, dt: float, length_unit: str = "nm",
                    author: str = "granlammps user") -> Path:
    """Write the LAMMPS dump in ``workdir`` of a run of ``scene`` (steps of ``dt`` [s]) to ``path`` in
    H5MD 1.1, atomically; returns the path."""
    from granlammps.engines.lammps.dumps import read_trajectory

    require(length_unit in LENGTH_UNITS, "length_unit", f"one of {sorted(LENGTH_UNITS)}", length_unit)
    f = read_trajectory(workdir, scene, dt)
    metre = LENGTH_UNITS[length_unit]
    f.update(position=f["position"] / metre, edges=f["edges"] / metre, radius=f["radius"] / metre)
    boundary = ["periodic" if per else "none" for per in f["periodic"]]
    with atomic_h5(path) as h5:
        _header(h5, author)
        _particles(h5.create_group("particles/trajectory"), f, length_unit, boundary)
    return Path(path)


def _time_axis(result, name: str) -> np.ndarray:
    return result["time"] if "time" in result else result[f"{name}_time"]


def _frames(result, scene, member: int, metre: float) -> dict:
    """Arrays to write, in the file's units: step, time [s], position (T, N, 3), velocity [m/s], box edges."""
    beads = scene.beads(1)
    radii, masses = beads["radii"][0], beads["masses"][0]
    x0 = radii[0] + np.concatenate([[0.0], np.cumsum(radii[:-1] + radii[1:] + scene.gaps)])
    u, v = result["u_history"][member], result["v_history"][member]
    time = np.asarray(_time_axis(result, "u_history"), float)
    pos = np.zeros(u.shape + (3,))
    pos[..., 0] = (x0 + u) / metre
    vel = np.zeros(v.shape + (3,))
    vel[..., 0] = v
    pad = 2.0 * radii.max()
    edges = np.array([x0[-1] - x0[0] + 2 * pad, 2 * pad, 2 * pad]) / metre
    dt = float(result.provenance.get("dt_s", scene.dt))
    out = {"step": np.rint(time / dt).astype(np.int64), "time": time, "position": pos, "velocity": vel,
           "edges": np.broadcast_to(edges, (len(time), 3)).copy(), "mass": masses, "radius": radii / metre}
    if "force_snapshot" in result:
        ft = np.asarray(_time_axis(result, "force_snapshot"), float)
        out["force"] = (np.rint(ft / dt).astype(np.int64), ft, result["force_snapshot"][member])
    return out


def _header(h5, author: str) -> None:
    """The ``h5md`` group: version, author, creator, units module (SI)."""
    h = h5.create_group("h5md")
    h.attrs["version"] = np.array([1, 1], np.int32)
    h.create_group("author").attrs["name"] = author
    creator = h.create_group("creator")
    creator.attrs["name"] = "granlammps"
    creator.attrs["version"] = __version__
    units = h.create_group("modules/units")
    units.attrs["version"] = np.array([1, 0], np.int32)
    units.attrs["system"] = "SI"


def _element(grp, name: str, step, time, value, unit: str, step_ds=None, time_ds=None):
    """A time-dependent H5MD element ``name``/{step, time, value}; step and time hard-linked when given."""
    e = grp.create_group(name)
    if step_ds is None:
        step_ds = e.create_dataset("step", data=step)
        time_ds = e.create_dataset("time", data=time)
        time_ds.attrs["unit"] = "s"
    else:
        e["step"], e["time"] = step_ds, time_ds
    e.create_dataset("value", data=value).attrs["unit"] = unit
    return step_ds, time_ds


def _particles(grp, f: dict, length_unit: str, boundary=("none",) * 3) -> None:
    """particles/trajectory: box, position, velocity, (total_compressive_force), mass, radius."""
    box = grp.create_group("box")
    box.attrs["dimension"] = np.int32(3)
    box.attrs["boundary"] = np.array(list(boundary), dtype="S8")
    step, time = _element(grp, "position", f["step"], f["time"], f["position"], length_unit)
    _element(grp, "velocity", None, None, f["velocity"], "m s-1", step, time)
    _element(box, "edges", None, None, f["edges"], length_unit, step, time)
    if "force" in f:
        fs, ft, fv = f["force"]
        _element(grp, "total_compressive_force", fs, ft, fv, "N")
    grp.create_dataset("mass", data=f["mass"]).attrs["unit"] = "kg"
    grp.create_dataset("radius", data=f["radius"]).attrs["unit"] = length_unit
