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
  for omega dt < 2, classical RK4 for omega dt < 2 sqrt(2), the chain engine's
  default bm6 (Blanes-Moan SRKN6b) for omega dt < 3.16 (its harmonic-oscillator
  stability interval, computed from its coefficients); scenes run on either
  engine, so the limit is the Verlet one, 2 / omega_max.

:func:`suggest_dt` is ``SAFETY_FRACTION * t_c``.  The fraction comes from
benchmarks/work_precision.py (see benchmarks/README.md): on the ordered
1000-bead steel chain at 1 m/s, dt = 0.01 t_c = 2.9e-7 s gives peak-force and
energy errors of ~4e-7 and ~1e-6 with RK4, ~4e-5 and ~6e-5 with velocity
Verlet (LAMMPS); the chain engine's default bm6 with peaks read between steps
gives ~5e-8 there (benchmarks/chain_schemes.py).  :func:`check_dt` refuses a dt above the stability
limit and warns above the accuracy fraction; :func:`check_steps` and :func:`timed` refuse runs of more than
:data:`MAX_STEPS` steps before anything of that length is allocated.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from granlammps.physics import contact
from granlammps.errors import ScenarioError, integer, real, require

#: dt / t_c of :func:`suggest_dt` and the threshold of the accuracy warning.
SAFETY_FRACTION = 0.01
#: omega_max dt below which velocity Verlet (the stricter of the two engines) is stable.
VERLET_STABILITY = 2.0
#: the most steps a run may have (checked before any array of the run is allocated).
MAX_STEPS = 10**10


class TimeStepWarning(UserWarning):
    """A time step is stable but coarser than the accuracy fraction of the contact time."""


@dataclass(frozen=True)
class ContactTable:
    """What the time-step rule needs of a scene (or a batch of B chains), SI units.

    masses (B, N) kg; pairs: one (i, j, k, delta0) per family of contacts, i, j (C,)
    particle indices, k (B, C) N/m^1.5 (0 = a pair that never touches), delta0 (B, C) m
    reference overlap (precompression > 0, gap < 0); energy (B,) J: the most kinetic
    energy one contact can receive (the scene's impact energy bound).
    """

    masses: np.ndarray
    pairs: tuple
    energy: np.ndarray


def _table(obj) -> ContactTable:
    """A scene's (or ensemble's) :class:`ContactTable` (``obj.contact_table()``), or ``obj`` itself."""
    return obj if isinstance(obj, ContactTable) else obj.contact_table()


def contact_time(obj, approach_speed: float | None = None) -> float:
    """Shortest Hertz contact time [s] over every contact of a scene, an ensemble or a :class:`ContactTable`.

    Each pair collides head-on at ``approach_speed`` [m/s] if given, else at the
    largest relative speed the energy bound allows, sqrt(2 E / mu).
    """
    tab = _table(obj)
    m = tab.masses
    t = np.inf
    for i, j, k, _ in tab.pairs:
        mu = contact.effective_mass(m[:, i], m[:, j])
        v_rel = np.sqrt(2.0 * tab.energy[:, None] / mu) if approach_speed is None else approach_speed
        touching = k > 0  # second-neighbour tables may hold zeros (pairs that never touch)
        if touching.any():
            v = v_rel[touching] if approach_speed is None else v_rel
            t = min(t, float(np.min(contact.contact_duration(k[touching], mu[touching], v))))
    return t


def max_frequency(obj) -> float:
    """Bound omega_max [rad/s] on the linearised frequencies (module docstring)."""
    tab = _table(obj)
    m = tab.masses
    B, N = m.shape
    load = np.zeros((B, N))
    for i, j, k, d0 in tab.pairs:
        v_d0 = 0.4 * k * np.maximum(d0, 0.0) ** 2.5
        with np.errstate(divide="ignore", invalid="ignore"):
            delta = ((tab.energy[:, None] + v_d0) / (0.4 * k)) ** 0.4
            k_lin = np.where(k > 0, 1.5 * k * np.sqrt(delta), 0.0)
        for b in range(B):
            load[b] += np.bincount(i, k_lin[b], N)
            load[b] += np.bincount(j, k_lin[b], N)
    return float(np.sqrt(np.max(2.0 * load / m)))


def stability_limit(obj) -> float:
    """Largest stable dt [s] for both engines (velocity Verlet's 2 / omega_max; inf if omega_max is 0)."""
    with np.errstate(divide="ignore"):
        return float(np.float64(VERLET_STABILITY) / max_frequency(obj))


def suggest_dt(obj, fraction: float = SAFETY_FRACTION, *, steps_per_contact: float | None = None,
               approach_speed: float | None = None) -> float:
    """The one time-step rule [s]: a fraction of the shortest Hertz contact time, never above half
    the stability limit.

    ``fraction`` multiplies the contact time; ``steps_per_contact`` (if given) divides it
    instead (t_c / n: chapter 2 uses 30); ``approach_speed`` [m/s] fixes the collision speed
    of the contact time (default: the energy bound, see :func:`contact_time`).
    """
    real(fraction, "time.dt_fraction", "in (0, 1]", low=0.0, low_open=True, high=1.0)
    if steps_per_contact is not None:
        real(steps_per_contact, "time.steps_per_contact", ">= 10", low=10.0)
    if approach_speed is not None:
        real(approach_speed, "time.approach_speed_m_per_s", "> 0 m/s (finite)", low=0.0, low_open=True)
    tab = _table(obj)
    t_c = contact_time(tab, approach_speed)
    dt = t_c / steps_per_contact if steps_per_contact is not None else fraction * t_c
    return float(min(dt, 0.5 * stability_limit(tab)))


def check_steps(steps, dt: float) -> int:
    """``steps`` as an int in [1, MAX_STEPS] (``dt`` [s] only for the message), or a ScenarioError."""
    steps = integer(steps, "time.duration_s", allowed="> 0 s (at least one step)", low=1)
    require(steps <= MAX_STEPS, "time.duration_s", f"at most {MAX_STEPS:.0e} steps of dt = {dt:.3g} s, i.e. <= "
            f"{MAX_STEPS * dt:.3g} s".replace("e+0", "e").replace("e+", "e"), f"{steps:.3g} steps")
    return steps


def _scales_finite(value: float, what: str) -> None:
    """Refuse a scene whose ``what`` (the stability limit, the dt rule's step) is not a positive finite time."""
    require(bool(np.isfinite(value)) and value > 0, "time.dt_s",
            f"derived from finite time scales ({what} of this scene is {value:.3g} s: its masses, stiffnesses "
            "or impact energy are out of the range of floats)")


def check_dt(obj, dt: float) -> None:
    """Refuse ``dt`` above the stability limit; warn (:class:`TimeStepWarning`) above the accuracy fraction."""
    obj = _table(obj)
    with np.errstate(all="ignore"):
        limit = stability_limit(obj)
    _scales_finite(limit, "the stability limit 2/omega_max")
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

    real(duration, "time.duration_s", "a finite number > 0 s", low=0.0, low_open=True)
    if dt is None:
        with np.errstate(all="ignore"):
            dt = suggest_dt(scene)
        _scales_finite(dt, "the dt rule's step")
    else:
        real(dt, "time.dt_s", "a finite number > 0 s", low=0.0, low_open=True)
        check_dt(scene, dt)
    n = duration / dt
    require(n <= MAX_STEPS, "time.duration_s", f"at most {MAX_STEPS:.0e} steps of dt = {dt:.3g} s, i.e. <= "
            f"{MAX_STEPS * dt:.3g} s".replace("e+0", "e").replace("e+", "e"), duration)
    return replace(scene, dt=dt, steps=max(1, int(round(n))))

