"""Shared machinery of the chapter-2 reproductions (random 1D chains, SPEC.md §2).

Sizes per mode, the run length rule, one ensemble runner (one batch per case,
cases in two threads: the compiled kernel releases the GIL), an in-process
memo so that reproductions run in one process share their ensembles, and the
decay fit of a case.  The experiment functions live in
:mod:`.chain_decay` and :mod:`.chain_dynamics`.

Run length rule: duration = ``DURATION_FACTOR`` x (chain length / ordered
solitary-wave speed at the impact velocity); the speed is measured on a short
ordered chain (:func:`ordered_speed`).  Randomness slows the pulse (by up to
~1.45x at eps = 0.9 over 1000 random beads, measured), so 1.6 lets the
leading pulse reach the far end in every case.
Time step: the shortest Hertz contact duration of the batch / ``STEPS_PER_CONTACT``.
"""
from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..analysis import decay, solitary
from ..chain import rk4
from ..engines import run_chain_system
from ..observables import Observables
from ..randomchain import RandomChain, stable_dt
from ..scene import ChainScene

DURATION_FACTOR = 1.6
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


def duration_for(chain: RandomChain) -> float:
    """Run length [s] by the module's rule."""
    return DURATION_FACTOR * chain.n * 2 * chain.radius / ordered_speed(chain.impact_velocity, chain.radius)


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
    duration = duration_for(chain) if duration is None else duration
    key = (chain, duration, histories_dt)
    with _LOCK:
        if key in _MEMO:
            return _MEMO[key]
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
    with _LOCK:
        _MEMO[key] = res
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
    return 0.0 if fit is None else fit.alpha


def resolved_regime2(fit) -> bool:
    """Regime II accepted and covering at least half of the fit window (else it is the end of regime I)."""
    return fit is not None and fit.regime2 and (fit.x_end - fit.x_break) >= 0.5 * (fit.x_end - fit.x_start)


def mean_beta(fits) -> float:
    """Mean beta over the fits with a resolved regime II (:func:`resolved_regime2`; NaN if none)."""
    b = [f.beta for f in fits if resolved_regime2(f)]
    return float(np.mean(b)) if b else float("nan")


def transition_bead(fit: decay.DecayFit | None, radius: float) -> int:
    """Bead number counted from the interface (1 = first random bead) at x0 of (2.4); -1 if none."""
    if fit is None or not np.isfinite(fit.x0):
        return -1
    return int(np.floor(fit.x0 / (2 * radius))) + 1


def fits_dict(fits: list[CaseFit]) -> dict:
    """Per case key: the DecayFit parameters (JSON-able), for the notes/values."""
    return {c.chain.key: {"F": c.fit_F.as_dict() if c.fit_F else None,
                          "K": c.fit_K.as_dict() if c.fit_K else None} for c in fits}


def with_velocity(chain: RandomChain, velocity: float) -> RandomChain:
    return replace(chain, impact_velocity=velocity)


RULE_NOTE = ("fit window: random beads from the 5th after the interface to 5 % before the far end; regime I/II "
             "breakpoint by segmented least squares on ln F_m, regime II kept only if it wins by BIC "
             "(granlammps.analysis.decay); beta averaged over cases whose regime II covers >= half the window")
