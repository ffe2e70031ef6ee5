"""Scenes of the planar-impact studies (SPEC.md §4) and what is measured on their runs.

The reproductions ``plane-*`` and ``angular-*`` build their scenes here, run
them with :func:`granlammps.run` (this module never runs an engine) and
measure them here:

* :func:`chain_scene`: the 1D chain of the spheres, recording every contact;
* :func:`impact_scene`: a planar impact on a packing, recording every layer
  pair's contact forces (and, if asked, every layer's mean velocity); on the
  chain engine a normal one runs as the packing's equivalent layer chain;
* :func:`oblique_scene`: the oblique-impact study's scene (hexagonal_2d,
  sizes of ``inputs/angular.toml``);
* :func:`chain_run` and :func:`equivalent_duration`: the run-length rule of
  :mod:`granlammps.analysis.durations` on the 1D chain and on a packing's
  equivalent layer chain; they take the run as a callable
  ``run_chain(scene) -> Result`` (``lambda s: granlammps.run(s, "chain")``);
* :func:`packing_front`, :class:`Run` and :func:`hat`: the leading pulse's
  front (:mod:`granlammps.analysis.wavefront`), the conservation drifts
  (:mod:`granlammps.analysis.drift`) of a run, and the front in the units (4.13).

SI units; layer 0 is the struck layer.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granlammps.analysis.drift import drifts
from granlammps.analysis.durations import OBLIQUE_DURATION, chain_pass, passing_time
from granlammps.analysis.wavefront import Front, front, normalised, per_contact_force
from granlammps.build.layers import layer_geometry
from granlammps.build.packings import hexagonal_2d
from granlammps.observe import ContactForce, Energy, Every, LayerContactForce, LayerVelocity, Momentum
from granlammps.physics.materials import STEEL, Material, material
from granlammps.scene.chain import ChainScene
from granlammps.scene.packing import Impact, PackingScene


def _histories(every: int):
    e = Every(every)
    return e, (Energy(e), Momentum(e))


def chain_scene(n: int, speed: float, duration: float, dt: float, every: int, radius: float,
                mat: Material = STEEL) -> ChainScene:
    """Ordered chain of ``n`` spheres (``radius`` [m], ``mat``), bead 0 struck at ``speed`` [m/s], run for
    ``duration`` [s] with step ``dt`` [s]; every contact's force, energy and momentum every ``every`` steps."""
    e, conserved = _histories(every)
    return ChainScene.uniform(n, radius, mat, speed, duration, dt,
                              observers=(ContactForce(e, contacts=range(n - 1)), *conserved), name=f"chain-{speed}")


def impact_scene(packing, speed: float, theta_deg: float, duration: float, dt: float, every: int,
                 velocities: bool = False, name: str = "packing", mat: Material = STEEL) -> PackingScene:
    """Planar impact on ``packing`` at ``speed`` [m/s], ``theta_deg`` to the layer (90 = normal), run for
    ``duration`` [s] with step ``dt`` [s]; every ``every`` steps: every layer pair's contact forces,
    energy, momentum, and with ``velocities`` every layer's mean velocity."""
    e, conserved = _histories(every)
    n = packing.n_layers
    obs = (LayerContactForce(e, layers=range(n - 1)), *conserved)
    if velocities:
        obs += (LayerVelocity(e, layers=range(n)),)
    return PackingScene.timed(packing, Impact("planar", speed, theta_deg), duration, dt, observers=obs,
                              materials=(mat, mat), name=f"{name}-{speed:g}-{theta_deg:g}")


def oblique_packing(sz: dict):
    """The packing of the oblique-impact study: hexagonal_2d of ``sz["layers"]`` layers, R = ``sz["radius_m"]``."""
    return hexagonal_2d(sz["layers"], R=sz["radius_m"])


def oblique_scene(sz: dict, theta_deg: float, duration: float, speed: float | None = None,
                  velocities: bool = False) -> PackingScene:
    """:func:`impact_scene` of the oblique-impact study (sizes ``sz`` of ``inputs/angular.toml``) at
    ``theta_deg``, ``speed`` [m/s] (default ``sz["impact_speed_m_per_s"]``), for ``duration`` [s]."""
    speed = sz["impact_speed_m_per_s"] if speed is None else speed
    return impact_scene(oblique_packing(sz), speed, theta_deg, duration, sz["dt_s"], sz["every"],
                        velocities=velocities, name="hex2d", mat=material(sz["material"]))


@dataclass
class Run:
    """One impact: its front, the run's Result, and the run's max relative energy and momentum drifts."""

    front: Front
    result: object
    energy_rel_drift: float
    momentum_rel_drift: float

    @classmethod
    def of(cls, fr: Front, res) -> "Run":
        return cls(fr, res, *drifts(res))


def hat(r: Run, sz: dict) -> tuple[float, float]:
    """(V_hat, F_hat) (4.13) of a run's front, for the spheres of the sizes ``sz`` (radius_m, material)."""
    m = material(sz["material"])
    return normalised(r.front, m.E, m.nu, sz["radius_m"], m.rho)


def packing_front(res, packing) -> Front:
    """Front of a packing run recording every layer pair (``layer_contact_force``): the force of one
    contact between adjacent layers (per upper sphere / n_c) at depths l h [m]."""
    g = layer_geometry(packing)
    return front(res["time"], per_contact_force(res["layer_contact_force"][0], g.n_c),
                 np.arange(packing.n_layers - 1) * g.h)


def chain_run(run_chain, n: int, speed: float, dt: float, every: int, radius: float, mat: Material = STEEL) -> Run:
    """:func:`chain_scene` (``n`` beads struck at ``speed`` [m/s]) run by ``run_chain(scene) -> Result`` for
    as long as the duration rule needs (:func:`granlammps.analysis.durations.chain_pass`); its front and drifts."""
    res, fr = chain_pass(lambda d: run_chain(chain_scene(n, speed, d, dt, every, radius, mat)), n, speed, 2 * radius)
    return Run.of(fr, res)


def equivalent_duration(run_chain, packing, speed: float, dt: float, every: int, radius: float,
                        mat: Material = STEEL, theta_deg: float = 90.0) -> float:
    """Duration [s] of a LAMMPS run of a planar impact at ``speed`` [m/s], ``theta_deg`` on ``packing``: the
    normal impact's equivalent layer chain, run by ``run_chain(scene) -> Result``, until its leading pulse has
    passed the fit window, times the margin (:func:`granlammps.analysis.durations.passing_time`), times
    ``OBLIQUE_DURATION`` if the impact is oblique."""
    _, fr = chain_pass(lambda d: run_chain(impact_scene(packing, speed, 90.0, d, dt, every, mat=mat)),
                       packing.n_layers, speed, 2 * radius)
    return passing_time(fr) * (1.0 if theta_deg == 90.0 else OBLIQUE_DURATION)
