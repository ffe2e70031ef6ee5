"""Time step from physics (SPEC.md §1, §7): contact time, stability limit, checks.

Time scales of a chain (or batch of chains) with impact energy E = sum m v0^2 / 2:

* Highest relative speed of a pair (i, j) the impact can produce: the pair's
  relative kinetic energy mu v_rel^2 / 2 (mu the reduced mass) cannot exceed
  E, so v_rel <= sqrt(2 E / mu).  For an ordered chain struck at v0 this is
  sqrt(2) v0; for a light bead next to a heavy one it grows as mu -> 0.
* Shortest Hertz contact time t_c: the head-on collision time of the pair
  with that relative speed (:func:`granlammps.physics.contact.contact_duration`,
  equal to LIGGGHTS' t_H = 2.87 (mu^2/(R* E*^2 v))^{1/5}), minimised over
  every contact (nearest and second neighbours).
* Stability limit: the largest linearised frequency omega_max.  Every
  contact is at most as compressed as if the whole energy sat in it,
  (2/5) k delta^{5/2} <= E + (2/5) k delta0^{5/2}; its tangent stiffness
  there is (3/2) k delta^{1/2}; Gershgorin's bound on M^-1 K gives
  omega_max^2 = max_i (2/m_i) sum_{contacts c of i} (3/2) k_c delta_c^{1/2}
  (exact for the band edge of an ordered chain).  Velocity Verlet is stable
  for omega dt < 2, classical RK4 for omega dt < 2 sqrt(2); scenes run on
  either engine, so the limit is the Verlet one, 2 / omega_max.

:func:`suggest_dt` is ``SAFETY_FRACTION * t_c``.  The fraction comes from
benchmarks/work_precision.py (see benchmarks/README.md): on the ordered
1000-bead steel chain at 1 m/s, dt = 0.01 t_c = 2.9e-7 s gives peak-force and
energy errors of ~4e-7 and ~1e-6 with RK4, ~4e-5 and ~6e-5 with velocity
Verlet (LAMMPS).  :func:`check_dt` refuses a dt above the stability
limit and warns above the accuracy fraction.
"""
from __future__ import annotations

import warnings

import numpy as np

from granlammps.physics import contact
from granlammps.errors import ScenarioError

#: dt / t_c of :func:`suggest_dt` and the threshold of the accuracy warning.
SAFETY_FRACTION = 0.01
#: omega_max dt below which velocity Verlet (the stricter of the two engines) is stable.
VERLET_STABILITY = 2.0


class TimeStepWarning(UserWarning):
    """A time step is stable but coarser than the accuracy fraction of the contact time."""


def _arrays(obj):
    """(masses, [(k, delta0, i, j), ...], impact energy) per chain, from a ChainScene or a ChainSystem."""
    system = obj.to_system() if hasattr(obj, "to_system") else obj
    m = system.masses
    pairs = [(system.k, system.delta0, 1)]
    if system.k2 is not None:
        pairs.append((system.k2, system.delta0_2, 2))
    # A chain at rest has no impact time scale: as before, count it as struck at 1 um/s.
    energy = np.maximum(0.5 * np.sum(m * system.v0**2, axis=1), 0.5 * np.max(m, axis=1) * 1e-12)
    return m, pairs, energy


def _packing_contacts(scene):
    """Per contact of a packing scene: (i, j, k [N/m^1.5], mu [kg]) and the energy bound E [J].

    E is the largest kinetic energy one sphere gets from the impact: the energy
    a pulse carries along one column of a laterally periodic packing, and an
    upper bound of any pair's relative kinetic energy mu v_rel^2 / 2 until
    several struck spheres converge on one contact (point impact: two).
    """
    pk = scene.packing
    i, j, _ = pk.contacts()
    mats = scene.materials
    E = np.array([m.E for m in mats])[pk.kinds]
    nu = np.array([m.nu for m in mats])[pk.kinds]
    k = contact.stiffness(E[i], nu[i], pk.radii[i], E[j], nu[j], pk.radii[j])
    m = scene.masses
    v = scene.impact.velocities(pk)
    energy = max(float(np.max(0.5 * m * np.sum(v * v, axis=1))), 0.5 * float(m.max()) * 1e-12)
    if scene.impact.kind == "point":
        energy *= 2.0
    return i, j, k, contact.effective_mass(m[i], m[j]), m, energy


def contact_time(obj) -> float:
    """Shortest Hertz contact time [s] in a :class:`~granlammps.scene.chain.ChainScene`, a
    :class:`~granlammps.engines.chain.solver.ChainSystem` or a :class:`~granlammps.scene.packing.PackingScene`."""
    if hasattr(obj, "packing"):
        i, j, k, mu, _, energy = _packing_contacts(obj)
        return float(np.min(contact.contact_duration(k, mu, np.sqrt(2.0 * energy / mu))))
    m, pairs, energy = _arrays(obj)
    t = np.inf
    for k, _, gap in pairs:
        mu = contact.effective_mass(m[:, :-gap], m[:, gap:])
        v_rel = np.sqrt(2.0 * energy[:, None] / mu)
        touching = k > 0  # second-neighbour tables may hold zeros (pairs that never touch)
        if touching.any():
            t = min(t, float(np.min(contact.contact_duration(k[touching], mu[touching], v_rel[touching]))))
    return t


def max_frequency(obj) -> float:
    """Bound omega_max [rad/s] on the linearised frequencies (module docstring)."""
    if hasattr(obj, "packing"):
        i, j, k, _, m, energy = _packing_contacts(obj)
        k_lin = 1.5 * k * np.sqrt((energy / (0.4 * k)) ** 0.4)
        load = np.bincount(i, k_lin, len(m)) + np.bincount(j, k_lin, len(m))
        return float(np.sqrt(np.max(2.0 * load / m)))
    m, pairs, energy = _arrays(obj)
    B, N = m.shape
    load = np.zeros((B, N))
    for k, d0, gap in pairs:
        v_d0 = 0.4 * k * np.maximum(d0, 0.0) ** 2.5
        with np.errstate(divide="ignore", invalid="ignore"):
            delta = ((energy[:, None] + v_d0) / (0.4 * k)) ** 0.4
            k_lin = np.where(k > 0, 1.5 * k * np.sqrt(delta), 0.0)
        load[:, :-gap] += k_lin
        load[:, gap:] += k_lin
    return float(np.sqrt(np.max(2.0 * load / m)))


def stability_limit(obj) -> float:
    """Largest stable dt [s] for both engines (velocity Verlet's 2 / omega_max)."""
    return VERLET_STABILITY / max_frequency(obj)


def suggest_dt(obj, fraction: float = SAFETY_FRACTION) -> float:
    """Time step [s]: ``fraction`` of the shortest contact time, never above the stability limit."""
    if not 0 < fraction <= 1:
        raise ScenarioError(f"time.dt_fraction: must be in (0, 1] (got {fraction!r})")
    return float(min(fraction * contact_time(obj), 0.5 * stability_limit(obj)))


def check_dt(obj, dt: float) -> None:
    """Refuse ``dt`` above the stability limit; warn (:class:`TimeStepWarning`) above the accuracy fraction."""
    limit = stability_limit(obj)
    if dt > limit:
        raise ScenarioError(
            f"time.dt_s: must be <= {limit:.3g} s, the stability limit 2/omega_max of this scene "
            f"(got {dt:.3g} s; the suggested dt is {suggest_dt(obj):.3g} s)"
        )
    accurate = SAFETY_FRACTION * contact_time(obj)
    if dt > accurate:
        warnings.warn(
            f"time.dt_s = {dt:.3g} s is above {SAFETY_FRACTION:g} x the shortest contact time "
            f"({accurate:.3g} s): stable, but peak forces and energy are less accurate than the "
            "default (benchmarks/README.md shows the error against dt)",
            TimeStepWarning, stacklevel=3,
        )


def timed(scene, duration: float, dt: float | None):
    """A copy of ``scene`` running ``duration`` [s]: dt from :func:`suggest_dt` if None,
    else ``dt`` [s] after :func:`check_dt` (refused above the stability limit, warned
    above the accuracy fraction)."""
    from dataclasses import replace

    if not duration > 0:
        raise ScenarioError(f"time.duration_s: must be > 0 s (got {duration!r})")
    if dt is None:
        dt = suggest_dt(scene)
    else:
        if not dt > 0:
            raise ScenarioError(f"time.dt_s: must be > 0 s (got {dt!r})")
        check_dt(scene, dt)
    return replace(scene, dt=dt, steps=max(1, int(round(duration / dt))))

