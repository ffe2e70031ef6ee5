"""The one run-length rule: run until the pulse front has passed the far end, extending if needed.

A run of a chain is first tried for a guessed duration [s]; after each try a
``needed(result, duration)`` callable says whether the front has reached the
far-end bead (None) or gives the duration [s] at which it will; the run is
repeated with that duration, up to ``MAX_EXTENSIONS`` times
(:func:`extend_until_reached`).  The run itself is a callable
``run_for(duration) -> Result``, so this module never touches an engine.

For the random chains of SPEC.md §2, :func:`front_arrival` is the ``needed``
rule (front speed and decay measured behind the front, V = A F^(1/6));
:func:`travel_time` is the time the ordered solitary wave, at its measured
speed, needs to cross a chain.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

#: repetitions of a run after the first try
MAX_EXTENSIONS = 3
#: longest run [ordered travel times] :func:`front_arrival` asks for
MAX_DURATION_FACTOR = 8.0
#: beads at the front excluded from the front-speed measurement (still rising at the end of the run)
FRONT_SKIP = 10


def travel_time(n_beads: int, radius: float, speed: float) -> float:
    """Time [s] a wave at ``speed`` [m/s] needs to cross ``n_beads`` touching beads of ``radius`` [m]."""
    return n_beads * 2 * radius / speed


@dataclass
class Extended:
    """The last run of :func:`extend_until_reached`, the durations tried [s], and whether the front
    reached the far end in the last run."""

    result: object
    tried: list
    reached: bool


def extend_until_reached(run_for: Callable[[float], object], first_guess: float,
                         needed: Callable[[object, float], float | None],
                         max_extensions: int = MAX_EXTENSIONS) -> Extended:
    """Run ``run_for(first_guess)``; while ``needed(result, duration)`` asks for a longer run [s]
    (and at most ``max_extensions`` times) run again for that duration."""
    tried, duration = [], first_guess
    while True:
        res = run_for(duration)
        tried.append(duration)
        need = needed(res, duration)
        if need is None or len(tried) > max_extensions or need <= duration * (1 + 1e-9):
            break
        duration = need
    return Extended(res, tried, need is None)


def front_arrival(peak_force: np.ndarray, peak_force_time: np.ndarray, x: np.ndarray, n_ordered: int,
                  duration: float, slowness: float, longest: float) -> float | None:
    """Run length [s] at which the pulse front reaches the far-end bead, or None if it did within ``duration``.

    ``peak_force`` [N], ``peak_force_time`` [s], ``x`` [m]: (B, N) per realization and bead;
    ``n_ordered``: ordered beads before the random part; ``slowness`` [s/m]: 1 / the ordered
    solitary-wave speed (a floor of the measured slowness); ``longest`` [s]: the cap.

    Per realization whose last bead has F_m = 0: the front is the last bead
    with F_m > 0; over the random beads behind it (the last 20 % of the reached
    random part, at least 20 beads, without the ``FRONT_SKIP`` beads at the front,
    still rising) ln F_m(x) gives the local decay rate a [1/m] and the peak-force
    time t(x) the mean slowness dt/dx [s/m] of the stretch, carried from its
    midpoint to its end with s ~ F^{-1/6} ~ e^{a x/6} (2.11): the front
    slowness s.  With V = A F^{1/6} (2.11) and F decaying on as e^{-a x} (the
    faster, regime-I decay: a bound from below on the speed), the time to
    cover the remaining distance D is
    s (6/a)(e^{a D/6} - 1) (2.12 inverted).  The answer is the latest
    realization's arrival time, at least ``duration`` + s D, and at most ``longest``.
    """
    pf, pt, x = np.atleast_2d(peak_force), np.atleast_2d(peak_force_time), np.atleast_2d(x)
    if np.all(pf[:, -1] > 0):
        return None
    need = 0.0
    for b in np.flatnonzero(pf[:, -1] <= 0):
        unreached = np.flatnonzero(pf[b] <= 0)
        last = int(unreached[0]) - 1
        hi = max(n_ordered + 1, last - FRONT_SKIP)
        lo = max(n_ordered, hi - max(20, int(0.2 * (hi - n_ordered))))
        xs, ts, fs = x[b, lo:hi + 1], pt[b, lo:hi + 1], pf[b, lo:hi + 1]
        if len(xs) >= 5:
            a = max(float(-np.polyfit(xs, np.log(fs), 1)[0]), 0.0)
            # the regression slope is the mean slowness of the stretch, i.e. that at its midpoint;
            # with s(x) ~ F^(-1/6) ~ e^(a x/6) it is carried to the stretch's end
            x_ref = float(xs[-1])
            slow = max(float(np.polyfit(xs, ts, 1)[0]), slowness) * np.exp(a * (x_ref - float(np.mean(xs))) / 6.0)
            t_ref = float(ts[-1])
        else:
            slow, a, t_ref, x_ref = slowness, 0.0, float(pt[b, last]), float(x[b, last])
        dist = float(x[b, -1] - x_ref)
        grow = dist if a * dist < 1e-9 else (6.0 / a) * np.expm1(a * dist / 6.0)
        need = max(need, t_ref + slow * grow, duration + slow * float(x[b, -1] - x[b, last]))
    return float(min(need, longest))


def far_end_rule(n_ordered: int, ordered_speed: float, travel: float,
                 max_factor: float = MAX_DURATION_FACTOR) -> Callable[[object, float], float | None]:
    """The ``needed`` callable of :func:`extend_until_reached` for a chain whose Result holds
    peak_force, peak_force_time and x: :func:`front_arrival` with the slowness floor
    1 / ``ordered_speed`` [m/s] and the cap ``max_factor`` x ``travel`` [s] (the ordered travel time)."""
    slowness, longest = 1.0 / ordered_speed, max_factor * travel

    def needed(res, duration: float) -> float | None:
        return front_arrival(res["peak_force"], res["peak_force_time"], res["x"], n_ordered, duration,
                             slowness, longest)

    return needed


#: first try [ordered travel times]: random mass and modulus slow the pulse by up to ~1.45x at
#: eps = 0.9 over 1000 random beads (measured), so 1.6 suffices for them; random radius is extended
FIRST_GUESS = 1.6


def run_to_far_end(run_for: Callable[[float], object], n_ordered: int, n_beads: int, radius: float,
                   ordered_speed: float, first_guess: float = FIRST_GUESS):
    """``run_for(duration)`` (a chain's Result with peak_force, peak_force_time, x) for ``first_guess``
    ordered travel times of the ``n_beads`` chain (beads of ``radius`` [m], ordered solitary wave at
    ``ordered_speed`` [m/s]), extended by :func:`front_arrival` until the front reaches the far end.
    The durations tried go into the provenance (``run_lengths_s``, ``reached_far_end``,
    ``ordered_travel_time_s``)."""
    travel = travel_time(n_beads, radius, ordered_speed)
    ext = extend_until_reached(run_for, first_guess * travel, far_end_rule(n_ordered, ordered_speed, travel))
    ext.result.provenance["run_lengths_s"] = ext.tried
    ext.result.provenance["reached_far_end"] = ext.reached
    ext.result.provenance["ordered_travel_time_s"] = travel
    return ext.result


def wave_passed(f_probe, f_ref, t_probe, duration: float, fraction: float = 0.5) -> np.ndarray:
    """Per member: has the leading wave passed a reference contact?  True when a probe contact further on
    has peaked at >= ``fraction`` of the reference's peak force (``f_probe``, ``f_ref``, any force unit)
    before the last 1 % of the run (``t_probe`` its peak time, ``duration`` the run's, same time unit)."""
    f_probe, f_ref, t_probe = (np.asarray(a, float) for a in (f_probe, f_ref, t_probe))
    return (f_probe >= fraction * f_ref) & (f_probe > 0) & (t_probe < 0.99 * duration)
