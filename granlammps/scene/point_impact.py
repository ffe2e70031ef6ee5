"""Scenes of chapter 3 (SPEC.md §3): the square packing with intruders under a point impact.

:func:`point_impact_scene` builds one realization, :func:`point_impact_ensemble`
the ensemble of a degree of randomness ``eps`` at the sizes of ``inputs/sq2d.toml``
(quick or full), with its time step from the one dt rule over all members.  What is
recorded is the caller's (observers).  SI units.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from granlammps.build.packings import square_intruder_2d
from granlammps.physics.materials import material
from granlammps.physics.timestep import suggest_dt
from granlammps.scene.ensemble import Ensemble
from granlammps.scene.files import sizes
from granlammps.scene.packing import Impact, MassRandomness, PackingScene

FAMILY = "sq2d"


def point_impact_scene(n: int, eps: float, duration: float, observers=(), seed: int = 12345,
                       R_b: float = 5e-3, speed: float = float(np.sqrt(2.0)), mat: str = "steel",
                       dt: float | None = None) -> PackingScene:
    """n x n big + (n-1) x (n-1) small spheres (R_b [m]), uniform random masses of degree ``eps``
    (both kinds), the four-sphere point impact at ``speed`` [m/s], run for ``duration`` [s]
    (dt: the dt rule of this realization unless given)."""
    m = material(mat)
    pk = square_intruder_2d(n, R_b=R_b, mode="point")
    return PackingScene.timed(pk, Impact("point", speed), duration, dt, observers=tuple(observers),
                              materials=(m, m), randomness=MassRandomness(eps), seed=seed,
                              name=f"sq2d-n{n}-eps{eps:g}")


def point_impact_ensemble(mode: str, eps: float, observers_for=lambda dt: (), seed: int = 12345,
                          realizations: int | None = None) -> Ensemble:
    """The ensemble of ``eps`` at the sizes of ``mode``; dt from the dt rule over every member;
    ``observers_for(dt)`` gives the observers (sample intervals in steps depend on dt);
    ``realizations`` overrides the file's count (a smaller machine).  The ordered packing
    (eps = 0) has one member: every realization of it is the same run."""
    sz = sizes(FAMILY, mode)
    n_real = sz["realizations"] if realizations is None else realizations
    n_real = 1 if eps == 0 else n_real
    base = point_impact_scene(sz["n"], eps, sz["duration_s"], seed=seed, R_b=sz["R_b_m"],
                              speed=sz["impact_speed_m_per_s"], mat=sz["material"])
    dt = suggest_dt(Ensemble(base, realizations=n_real, seed=seed))
    scene = replace(base, dt=dt, steps=max(1, int(round(sz["duration_s"] / dt))), observers=())
    scene = replace(scene, observers=tuple(observers_for(dt)))
    return Ensemble(scene, realizations=n_real, seed=seed)


def peak_energy_observers(sz: dict):
    """``observers_for(dt)`` of the sq2d ensembles: the peak force (3.3) sampled every ``peak_sample_s``
    and refined by a parabola, and the energy every ``energy_sample_s`` (``sz``: the family's sizes).
    Every sq2d-* id uses these, so the ensemble store shares their runs."""
    from granlammps.observe import Energy, Every, PeakForce

    def observers_for(dt: float):
        return (PeakForce(Every(round(sz["peak_sample_s"] / dt)), refine=True),
                Energy(Every(round(sz["energy_sample_s"] / dt))))

    return observers_for


def tau_per_s(R_b: float = 5e-3, mat: str = "steel") -> float:
    """tau / t = (k_bb sqrt(R_b) / m_0b)^{1/2} [1/s] (SPEC.md §3 normalised time)."""
    from granlammps.physics import contact

    m = material(mat)
    k = float(contact.stiffness(m.E, m.nu, R_b, m.E, m.nu, R_b))
    m0 = 4.0 / 3.0 * np.pi * R_b**3 * m.rho
    return float(np.sqrt(k * np.sqrt(R_b) / m0))
