"""Run lengths of the planar-impact studies (SPEC.md §4): run until the front has passed, extending if needed.

The rule, in two steps:

* a chain (the 1D chain of the spheres, or a packing's equivalent layer chain)
  first runs for a rough guess (:func:`chain_guess`); while the leading pulse
  has not passed the last contact of the fit window (:func:`pulse_passed`)
  the run is repeated ``GROWTH`` times longer, at most ``MAX_EXTENSIONS`` times
  (the one run-length loop, :func:`granlammps.analysis.runlength.extend_until_reached`,
  with :func:`grow_until_passed` as its ``needed`` rule);
* a packing's LAMMPS run lasts ``DURATION_MARGIN`` times the time its
  equivalent chain's leading pulse needs to reach that contact
  (:func:`passing_time`), and ``OBLIQUE_DURATION`` times that for an
  oblique impact (:func:`granlammps.analysis.planar_runs.equivalent_duration`).

:func:`chain_pass` takes the run as a callable (duration [s] -> Result), so
analysis stays free of engines: the caller passes e.g.
``lambda d: granlammps.run(scene_of(d), "chain")``.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from granlammps.analysis.runlength import extend_until_reached
from granlammps.analysis.wavefront import Front, front
from granlammps.analysis.windows import Window

#: a run found too short is repeated this many times longer
GROWTH = 1.6
#: at most this many longer runs after the first (the last one is kept even if still too short)
MAX_EXTENSIONS = 5
#: a packing's run lasts this many times its equivalent chain's passing time
DURATION_MARGIN = 1.15
#: an oblique impact's run lasts this many times the normal impact's (its front is slower)
OBLIQUE_DURATION = 1.6


def pulse_passed(history) -> bool:
    """True when the force history (T,) of one contact has peaked more than two samples before its end."""
    h = np.asarray(history)
    return bool(h.max() > 0 and np.argmax(h) < len(h) - 3)


def grow_until_passed(contact: int, growth: float = GROWTH) -> Callable[[object, float], float | None]:
    """The ``needed`` rule of :func:`~granlammps.analysis.runlength.extend_until_reached`: ``growth`` x
    longer until the pulse has passed chain contact ``contact`` (a column of ``contact_force``)."""

    def extend(res, duration: float) -> float | None:
        return None if pulse_passed(res["contact_force"][0][:, contact]) else duration * growth

    return extend


def chain_guess(n_beads: int, speed: float) -> float:
    """First guess [s] of a chain run: a rough bound of the time a 1D Hertz chain's front at
    ``speed`` [m/s] (V ~ v^(1/5), 2R spacing) needs for ``n_beads`` beads, from 0.4 ms for 30 at 1 m/s."""
    return 4e-4 * (n_beads / 30) * max(speed, 1e-3) ** -0.2


def passing_time(fr: Front, margin: float = DURATION_MARGIN) -> float:
    """``margin`` x the time [s] the leading pulse of ``fr`` reaches the last layer pair of its window."""
    return margin * float(fr.peak_time[fr.window.last])


def chain_pass(run_for: Callable[[float], object], n_beads: int, speed: float, spacing: float) -> tuple[object, Front]:
    """Run a chain of ``n_beads`` struck at ``speed`` [m/s] by the rule above and measure its front.

    ``run_for(duration)`` returns a Result whose ``contact_force`` history holds every contact;
    ``spacing`` [m] is the distance between successive contacts.  Returns (the last run's Result,
    its :class:`~granlammps.analysis.wavefront.Front` over :meth:`Window.wavefront`)."""
    w = Window.wavefront(n_beads - 1)
    res = extend_until_reached(run_for, chain_guess(n_beads, speed), grow_until_passed(w.last),
                               MAX_EXTENSIONS).result
    return res, front(res["time"], res["contact_force"][0], np.arange(n_beads - 1) * spacing, w)
