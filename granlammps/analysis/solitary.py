"""Solitary wave in an ordered chain: speed, amplitude, width, energy shares.

All functions work on :class:`~granlammps.results.Result` arrays (first
realization) and bead positions x [m]; the fit window is a bead range
:class:`~granlammps.analysis.windows.Window` [first, last] in which the wave has
formed (away from the struck end and the far end), usually
``Window.solitary(n_beads)``.
"""
from __future__ import annotations

from functools import lru_cache
from typing import Callable

import numpy as np

from granlammps.analysis import energetics
from granlammps.analysis.windows import Window
from granlammps.physics import contact


def speed(x: np.ndarray, peak_time: np.ndarray, w: Window) -> float:
    """Wave speed [m/s]: slope of bead position against the time of its peak force."""
    idx = np.arange(w.first, w.last + 1)
    slope, _ = np.polyfit(peak_time[idx], x[idx], 1)
    return float(slope)


def amplitude(peak_force: np.ndarray, w: Window) -> float:
    """Mean peak force [N] over the window (total force (2.3) if given F_m per bead)."""
    return float(np.mean(peak_force[w.first : w.last + 1]))


def width_beads(force_history: np.ndarray, time: np.ndarray, wave_speed: float, spacing: float) -> float:
    """Spatial width of the pulse in bead diameters, from one contact's force history.

    The duration over which the contact force exceeds 1 % of its peak,
    times the wave speed, divided by the bead spacing (one diameter).
    """
    f = force_history
    above = np.flatnonzero(f > 0.01 * f.max())
    duration = time[above[-1]] - time[above[0]]
    return float(duration * wave_speed / spacing)


def summary(scene, res, w: Window) -> dict:
    """Solitary-wave numbers of an ordered-chain run (first realization) in window ``w``.

    ``res`` needs contact_force (contacts inside ``w``), peak_force(_time), ke, pe.
    F0_N: mean peak total force (2.3) [N]; contact_force_N: mean contact-force amplitude [N];
    speed [m/s]; A = speed / F^{1/6} with either force; width in diameters; KE/PE time means
    over the impact energy between the peak times at the window's ends.
    """
    x = scene.positions
    spd = speed(x, res["peak_force_time"][0], w)
    f_contact = float(np.mean(res["contact_force"][0].max(axis=0)))
    f_total = amplitude(res["peak_force"][0], w)
    t0, t1 = res["peak_force_time"][0][[w.first, w.last]]
    ke, pe = energetics.time_means(res["time"], res["ke"][0], res["pe"][0], scene.impact_energy, t0, t1)
    j = len(res["contact_index"]) // 2
    width = width_beads(res["contact_force"][0][:, j], res["time"], spd, 2 * scene.radii[0])
    a_theory = contact.nesterenko_A(scene.E[0], scene.nu[0], scene.radii[0], scene.densities[0])
    return {"F0_N": f_total, "contact_force_N": f_contact, "speed_m_per_s": spd,
            "A_simulated": spd / f_contact ** (1 / 6), "A_simulated_total": spd / f_total ** (1 / 6),
            "A_theory": float(a_theory), "width_diameters": width, "ke_mean_fraction": ke, "pe_mean_fraction": pe}



#: [m/s] below the ordered solitary-wave speed at 1 m/s (~450 m/s): the speed run lasts until the wave
#: has crossed its chain
SLOWEST_SPEED = 300.0


@lru_cache(maxsize=None)
def ordered_speed(run: Callable, n_beads: int, velocity: float, radius: float) -> float:
    """Solitary-wave speed [m/s] of an ordered steel chain of ``n_beads`` beads of ``radius`` [m] struck at
    ``velocity`` [m/s], measured over beads n/4 .. 3n/4 on the run ``run(scene)`` makes (``granlammps.run``;
    this module runs no engine itself).  Memoised: the reproductions of one process measure it once."""
    from granlammps.observe import Every, PeakForce
    from granlammps.scene.chain import ChainScene

    scene = ChainScene.uniform(n_beads, radius=radius, impact_velocity=velocity,
                               duration=n_beads * 2 * radius / SLOWEST_SPEED, observers=(PeakForce(Every(1)),))
    res = run(scene)
    return speed(scene.positions, res["peak_force_time"][0], Window(n_beads // 4, 3 * n_beads // 4))
