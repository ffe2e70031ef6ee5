"""Shared machinery of the chapter-2 reproductions (random 1D chains, SPEC.md §2).

Sizes per mode, the run length rule, one ensemble runner (one batch per case,
cases in two threads: the compiled kernel releases the GIL), an in-process
memo so that reproductions run in one process share their ensembles, and the
decay fit of a case.  The experiment functions live in
:mod:`.chain_decay` and :mod:`.chain_dynamics`.

Run length rule: a first guess of ``DURATION_FACTOR`` x (chain length /
ordered solitary-wave speed at the impact velocity) (the speed is measured on
a short ordered chain, :func:`ordered_speed`; random mass and modulus slow the
pulse by up to ~1.45x at eps = 0.9 over 1000 random beads, measured, so the
guess is enough for them).  Random radius slows the pulse much more (beads of
0.2-1.8 R0), so the run is then checked against the measured pulse front
(:func:`needed_duration`): if in some realization the far-end bead was never
compressed (F_m = 0), the run is repeated with the duration at which the
front, extrapolated from its measured speed and decay, reaches the far end,
up to ``MAX_EXTENSIONS`` times and at most ``MAX_DURATION_FACTOR`` ordered
travel times.  A fit whose window is still cut short is flagged
(:attr:`granlammps.analysis.decay.DecayFit.complete`) and its alpha not reported.
Time step: the shortest Hertz contact duration of the batch / ``STEPS_PER_CONTACT``.
"""
from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from granlammps.analysis import decay, solitary
from granlammps.engines.chain.solver import rk4
from granlammps.engines import run_chain_system
from granlammps.observe.observables import Observables
from granlammps.build.random_chain import RandomChain, stable_dt
from granlammps.scene.chain import ChainScene

DURATION_FACTOR = 1.6
MAX_EXTENSIONS = 3
MAX_DURATION_FACTOR = 8.0
#: beads at the front excluded from the front-speed measurement (still rising at the end of the run)
FRONT_SKIP = 10
STEPS_PER_CONTACT = 30
#: sample interval of energy / virial histories [s]
SAMPLE_S = 2e-6
WORKERS = 2


@dataclass(frozen=True)
class Size:
    n_ordered: int
    n_random: int
    realizations: int


SIZES = {"quick": Size(40, 300, 3), "full": Size(100, 1000, 10)}


@lru_cache(maxsize=None)
def ordered_speed(velocity: float = 1.0, radius: float = 5e-3) -> float:
    """Solitary-wave speed [m/s] of the ordered steel chain struck at ``velocity`` [m/s] (80 beads)."""
    scene = ChainScene.uniform(80, radius=radius, impact_velocity=velocity, duration=80 * 2 * radius / 300.0,
                               observables=Observables(every=1000, peak_force=True))
    res = rk4(scene.to_system(), scene.dt, scene.steps, scene.observables)
    return solitary.speed(scene.positions, res["peak_force_time"][0], solitary.Window(20, 60))


def ordered_travel_time(chain: RandomChain) -> float:
    """Time [s] the ordered solitary wave needs to cross the whole chain."""
    return chain.n * 2 * chain.radius / ordered_speed(chain.impact_velocity, chain.radius)


def duration_for(chain: RandomChain) -> float:
    """First-guess run length [s] by the module's rule (``DURATION_FACTOR`` ordered travel times)."""
    return DURATION_FACTOR * ordered_travel_time(chain)


def needed_duration(chain: RandomChain, res, duration: float) -> float | None:
    """Run length [s] at which the pulse front reaches the far-end bead, or None if it did within ``duration``.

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
    realization's arrival time, at least ``duration`` + s D, and at most
    ``MAX_DURATION_FACTOR`` ordered travel times.
    """
    pf, pt, x = np.atleast_2d(res["peak_force"]), np.atleast_2d(res["peak_force_time"]), np.atleast_2d(res["x"])
    if np.all(pf[:, -1] > 0):
        return None
    s_ordered = 1.0 / ordered_speed(chain.impact_velocity, chain.radius)
    need = 0.0
    for b in np.flatnonzero(pf[:, -1] <= 0):
        unreached = np.flatnonzero(pf[b] <= 0)
        last = int(unreached[0]) - 1
        hi = max(chain.n_ordered + 1, last - FRONT_SKIP)
        lo = max(chain.n_ordered, hi - max(20, int(0.2 * (hi - chain.n_ordered))))
        xs, ts, fs = x[b, lo:hi + 1], pt[b, lo:hi + 1], pf[b, lo:hi + 1]
        if len(xs) >= 5:
            a = max(float(-np.polyfit(xs, np.log(fs), 1)[0]), 0.0)
            # the regression slope is the mean slowness of the stretch, i.e. that at its midpoint;
            # with s(x) ~ F^(-1/6) ~ e^(a x/6) it is carried to the stretch's end
            x_ref = float(xs[-1])
            slow = max(float(np.polyfit(xs, ts, 1)[0]), s_ordered) * np.exp(a * (x_ref - float(np.mean(xs))) / 6.0)
            t_ref = float(ts[-1])
        else:
            slow, a, t_ref, x_ref = s_ordered, 0.0, float(pt[b, last]), float(x[b, last])
        dist = float(x[b, -1] - x_ref)
        grow = dist if a * dist < 1e-9 else (6.0 / a) * np.expm1(a * dist / 6.0)
        need = max(need, t_ref + slow * grow, duration + slow * float(x[b, -1] - x[b, last]))
    return float(min(need, MAX_DURATION_FACTOR * ordered_travel_time(chain)))


def case_observables(dt: float, histories_every: int | None = None) -> Observables:
    every = max(1, int(round(SAMPLE_S / dt)))
    if histories_every:
        return Observables(every=histories_every, peak_force=True, peak_ke=True, histories=True)
    return Observables(every=every, peak_force=True, peak_ke=True, energy=True, virial=True)


_MEMO: dict = {}
_LOCK = threading.Lock()


def run_case(chain: RandomChain, duration: float | None = None, histories_dt: float | None = None):
    """Run the realizations of ``chain`` as one batch; returns a Result (memoised in-process).

    ``histories_dt`` [s]: also store u, v of every bead every that many seconds
    (for snapshots); otherwise energies and the virial every ``SAMPLE_S``.
    """
    key = (chain, duration, histories_dt)
    with _LOCK:
        if key in _MEMO:
            return _MEMO[key]
    if duration is not None:
        res = _run_once(chain, duration, histories_dt)
    else:
        res = run_to_far_end(chain, duration_for(chain), histories_dt)
    with _LOCK:
        _MEMO[key] = res
    return res


def run_to_far_end(chain: RandomChain, first_guess: float, histories_dt: float | None = None):
    """Run ``chain`` for ``first_guess`` [s], extended by :func:`needed_duration` until the pulse front
    reaches the far-end bead in every realization (module docstring); the durations tried go into the
    provenance (``run_lengths_s``, ``reached_far_end``)."""
    tried, duration = [], first_guess
    while True:
        res = _run_once(chain, duration, histories_dt)
        tried.append(duration)
        need = needed_duration(chain, res, duration)
        if need is None or len(tried) > MAX_EXTENSIONS or need <= duration * (1 + 1e-9):
            break
        duration = need
    res.provenance["run_lengths_s"] = tried
    res.provenance["reached_far_end"] = need is None
    res.provenance["ordered_travel_time_s"] = ordered_travel_time(chain)
    return res


def _run_once(chain: RandomChain, duration: float, histories_dt: float | None):
    system = chain.system()
    dt = stable_dt(system, max(chain.impact_velocity, 1e-6), STEPS_PER_CONTACT)
    steps = int(np.ceil(duration / dt))
    hist_every = None if histories_dt is None else max(1, int(round(histories_dt / dt)))
    obs = case_observables(dt, hist_every)
    res = run_chain_system(system, dt, steps, obs, f"random-{chain.prop}-{chain.key}", seed=chain.seed,
                           n_ordered=chain.n_ordered, n_random=chain.n_random, prop=chain.prop, dist=chain.dist,
                           eps=chain.eps, impact_velocity=chain.impact_velocity)
    res.arrays["stiffness"] = system.k
    res.arrays["masses"] = system.masses
    res.arrays["x"] = chain.positions()
    return res


def run_cases(chains, **kw) -> list:
    """:func:`run_case` for each chain, ``WORKERS`` at a time."""
    with ThreadPoolExecutor(max_workers=WORKERS) as pool:
        return list(pool.map(lambda c: run_case(c, **kw), chains))


def chains_for(ctx, cases, prop: str = "mass", velocity: float = 1.0, size: Size | None = None) -> list[RandomChain]:
    """RandomChains of ``cases`` [(eps, dist), ...] at the mode's size, all from ctx.seed."""
    s = size or SIZES[ctx.mode]
    return [RandomChain(n_ordered=s.n_ordered, n_random=s.n_random, prop=prop, dist=dist, eps=eps,
                        n_realizations=s.realizations, seed=ctx.seed, impact_velocity=velocity) for eps, dist in cases]


def case_key(chain: RandomChain) -> str:
    return chain.key


@dataclass(frozen=True)
class CaseFit:
    """Profiles (N,) normalised by the ordered part, their references and fits of one case."""

    chain: RandomChain
    x: np.ndarray
    force: np.ndarray
    ke: np.ndarray
    F0: float
    K0: float
    fit_F: decay.DecayFit | None
    fit_K: decay.DecayFit | None


def fit_case(chain: RandomChain, res) -> CaseFit:
    """Ensemble profiles F_m/F0, K_m/K0 against the mean positions and their decay fits (eps > 0)."""
    x = chain.mean_positions()
    force, F0 = decay.normalised_profile(res["peak_force"], chain.n_ordered)
    ke, K0 = decay.normalised_profile(res["peak_ke"], chain.n_ordered)
    fit_F = decay.fit_decay(x, force, chain.n_ordered) if chain.eps > 0 else None
    fit_K = decay.fit_decay(x, ke, chain.n_ordered) if chain.eps > 0 else None
    return CaseFit(chain, x, force, ke, F0, K0, fit_F, fit_K)


def alpha(fit: decay.DecayFit | None) -> float:
    """alpha [1/m] of a fit: 0 for the ordered chain (no fit), NaN (reported as null) when the fit window
    is shorter than the stated minimum (:attr:`~granlammps.analysis.decay.DecayFit.complete`)."""
    if fit is None:
        return 0.0
    return fit.alpha if fit.complete else float("nan")


def short_window_note(fits) -> list[str]:
    """A note naming the cases whose alpha is withheld because their fit window was cut short."""
    bad = [f"{c.chain.prop}-{c.chain.key} ({w.window_fraction:.2f})" for c in fits
           for w in (c.fit_F, c.fit_K) if w is not None and not w.complete]
    if not bad:
        return []
    return [f"alpha reported as null where the fit window (cut at the first bead the pulse never reached) is "
            f"shorter than {decay.MIN_WINDOW_FRACTION:g} of the rule's window: " + ", ".join(sorted(set(bad)))]


def json_safe(obj):
    """``obj`` with every non-finite float replaced by None (JSON null), recursively."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    return obj


def resolved_regime2(fit) -> bool:
    """Regime II accepted and covering at least half of the fit window (else it is the end of regime I)."""
    return fit is not None and fit.regime2 and (fit.x_end - fit.x_break) >= 0.5 * (fit.x_end - fit.x_start)


def mean_beta(fits) -> float:
    """Mean beta over the fits with a resolved regime II (:func:`resolved_regime2`; NaN if none)."""
    b = [f.beta for f in fits if resolved_regime2(f)]
    return float(np.mean(b)) if b else float("nan")


def transition_bead(fit: decay.DecayFit | None, radius: float) -> int | None:
    """Bead number counted from the interface (1 = first random bead) at x0 of (2.4) [radius in m].

    None (JSON null) unless the transition is resolved: regime II resolved
    (:func:`resolved_regime2`), a complete window, and x0 inside the fit window
    [x_start, x_end] (a crossing of the two fitted curves outside the data is
    an extrapolation, not a measured transition).
    """
    if fit is None or not fit.complete or not resolved_regime2(fit) or not np.isfinite(fit.x0):
        return None
    if not fit.x_start <= fit.x0 <= fit.x_end:
        return None
    return int(np.floor(fit.x0 / (2 * radius))) + 1


TRANSITION_NOTE = ("transition_bead: counted from the interface (1 = first random bead), from x0 of (2.4); null "
                   "where the transition is not resolved: no regime II covering >= half the fit window, an "
                   "incomplete window, no crossing of the two fitted curves, or x0 outside the fit window")


def fits_dict(fits: list[CaseFit]) -> dict:
    """Per case key: the DecayFit parameters (JSON-able), for the notes/values."""
    return {c.chain.key: {"F": c.fit_F.as_dict() if c.fit_F else None,
                          "K": c.fit_K.as_dict() if c.fit_K else None} for c in fits}


def with_velocity(chain: RandomChain, velocity: float) -> RandomChain:
    return replace(chain, impact_velocity=velocity)


RULE_NOTE = ("fit window: random beads from the 5th after the interface to 5 % before the far end; regime I/II "
             "breakpoint by segmented least squares on ln F_m, regime II kept only if it wins by BIC "
             "(granlammps.analysis.decay); beta averaged over cases whose regime II covers >= half the window")
