"""The common output of every engine, and its HDF5 file.

Array names and units (leading axis = realization/batch B, T = samples):
  time (T,) s;  velocity (B, T, nv) m/s of beads ``velocity_beads`` (nv,);
  contact_force (B, T, nc) N of contacts ``contact_index`` (nc,);
  ke, pe (B, T) J;  peak_force, peak_force_time (B, N) N, s;  peak_ke (B, N) J;
  u_history, v_history (B, T, N) m, m/s;  momentum (B, T) kg m/s (chain) or (B, T, 3) (LAMMPS);
  layer_velocity (B, T, nl, 3) m/s of layers ``layer_velocity_layers``;
  layer_contact_force (B, T, nlc, 2) N per upper-layer sphere, classes I/II, of ``layer_contact_layers``.
Only the arrays a scene asked for are present.

HDF5 layout: root attribute ``schema`` = "granlammps.result/1"; one group
per named result with attributes ``engine``, ``scene``, ``provenance`` (JSON)
and a group ``arrays`` holding one dataset per array, bit-for-bit.  Files are written atomically (temporary file + rename).
"""
from __future__ import annotations

import contextlib
import json
import os
import platform
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granlammps import __version__

SCHEMA = "granlammps.result/1"


@dataclass
class Result:
    """Arrays of one run (or one batch of runs) plus provenance."""

    engine: str
    scene: str
    arrays: dict[str, np.ndarray]
    provenance: dict = field(default_factory=dict)
    #: array name -> units (from the observers); stored as each dataset's ``units`` attribute
    units: dict[str, str] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def __contains__(self, name: str) -> bool:
        return name in self.arrays

    def save(self, path: str | Path) -> Path:
        """Write this result alone to an HDF5 file, atomically; returns the path."""
        return save_results(path, {"result": self})

    @classmethod
    def load(cls, path: str | Path, name: str | None = None) -> "Result":
        """Read one result (``name``, or the only one) from a file written by :func:`save_results`."""
        results = load_results(path)
        if name is None:
            if len(results) != 1:
                raise ValueError(f"{path}: holds {sorted(results)}; pass name=")
            return next(iter(results.values()))
        return results[name]

    def _write(self, grp) -> None:
        grp.attrs["engine"] = self.engine
        grp.attrs["scene"] = self.scene
        grp.attrs["provenance"] = json.dumps(self.provenance, sort_keys=True, default=_jsonable)
        arrays = grp.create_group("arrays")
        for name, arr in self.arrays.items():
            ds = arrays.create_dataset(name, data=np.asarray(arr))
            if name in self.units:
                ds.attrs["units"] = self.units[name]

    @classmethod
    def _read(cls, grp) -> "Result":
        arrays = {name: ds[()] for name, ds in grp["arrays"].items()}
        units = {name: str(ds.attrs["units"]) for name, ds in grp["arrays"].items() if "units" in ds.attrs}
        return cls(engine=str(grp.attrs["engine"]), scene=str(grp.attrs["scene"]), arrays=arrays,
                   provenance=json.loads(grp.attrs["provenance"]), units=units)

    @classmethod
    def stack(cls, results: list["Result"], shared: set[str]) -> "Result":
        """One Result of several members' results: arrays concatenated along the batch axis,
        except the ``shared`` ones (time axes, index arrays), taken from the first."""
        first = results[0]
        arrays = {name: arr if name in shared else np.concatenate([r.arrays[name] for r in results])
                  for name, arr in first.arrays.items()}
        prov = dict(first.provenance, members=len(results),
                    wall_s=float(sum(r.provenance.get("wall_s", 0.0) for r in results)))
        return cls(engine=first.engine, scene=first.scene, arrays=arrays, provenance=prov, units=dict(first.units))


@contextlib.contextmanager
def atomic_h5(path: str | Path):
    """An HDF5 file open for writing that appears at ``path`` only once it is complete (temporary file in
    the same folder, renamed when the block ends; removed if the block raises)."""
    import h5py

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name, suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as h5:
            yield h5
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_results(path: str | Path, results: dict[str, Result], attrs: dict | None = None) -> Path:
    """Write several named results to one HDF5 file, atomically (temporary file + rename)."""
    with atomic_h5(path) as h5:
        h5.attrs["schema"] = SCHEMA
        for key, value in (attrs or {}).items():
            h5.attrs[key] = json.dumps(value, default=_jsonable)
        for name, res in results.items():
            res._write(h5.create_group(name))
    return Path(path)


def load_results(path: str | Path) -> dict[str, Result]:
    """All results in a file written by :func:`save_results`, by name."""
    import h5py

    with h5py.File(path, "r") as h5:
        schema = h5.attrs.get("schema")
        if schema != SCHEMA:
            raise ValueError(f"{path}: not a granlammps result file (schema {schema!r}, expected {SCHEMA!r})")
        return {name: Result._read(grp) for name, grp in h5.items()}


def provenance(engine: str, dt: float, steps: int, wall_s: float, ranks: int = 1, seed=None, **extra) -> dict:
    """The provenance record every engine attaches to its Result."""
    import numpy

    rec = {
        "granlammps_version": __version__, "engine": engine, "dt_s": dt, "steps": steps, "wall_s": wall_s,
        "ranks": ranks, "seed": seed, "python": platform.python_version(), "numpy": numpy.__version__,
        "host": platform.node(),
    }
    rec.update(extra)
    return rec


def _jsonable(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")
