"""The chain engine's active window and per-chain stop (granlammps.engines.chain.window, PeakContactForce.stop_probe).

The window integrates only the beads the wave has reached; the beads past it are
at rest exactly, so every array must equal the whole chain's bit for bit.  The stop
ends each chain's run once the leading wave has passed a reference contact; the
peaks up to that contact must equal those of the run that goes on.
"""

import numpy as np
import pytest

from granlammps.engines.chain import kernels, solver, window
from granlammps.engines.chain.recorder import span_of
from granlammps.engines.chain.solver import integrate
from granlammps.engines.chain.system import ChainSystem
from granlammps.engines.chain.window import margins, max_substeps
from granlammps.errors import ScenarioError
from granlammps.observe import (ContactForce, Energy, Every, Momentum, ParticleVelocity, PeakContactForce, PeakForce,
                                PeakKE, Snapshot, Virial)
from granlammps.observe.observers import validate_all

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not installed")

M, K, DT = 4.1e-3, 8.6e9, 1e-7  # steel bead of R = 5 mm [kg], its Hertz stiffness [N/m^1.5], step [s]


def _chains(n: int = 60, nonlocal_: bool = False, gaps: bool = True, **kw) -> ChainSystem:
    """Two random-mass chains of n beads, touching or with small random gaps, struck at bead 0 (second
    neighbours optional).  The pulse crosses ~20 beads in 3000 steps of DT."""
    rng = np.random.default_rng(11)
    extra = dict(k2=np.full((2, n - 2), 0.3 * K), delta0_2=0.0) if nonlocal_ else {}
    v0 = np.zeros((2, n))
    v0[:, 0] = [1.0, 0.4]
    masses = M * (1 + 0.5 * rng.uniform(-1, 1, (2, n)))
    delta0 = -rng.uniform(0, 1e-7, (2, n - 1)) if gaps else 0.0
    return ChainSystem(masses=masses, k=K, delta0=delta0, v0=v0, **extra, **kw)


def _histories(n: int) -> tuple:
    return (ParticleVelocity(Every(9), particles=(0, n // 2, n - 1)), ContactForce(Every(9), contacts=(1, n - 2)),
            Energy(Every(9)), Momentum(Every(9)), Virial(Every(9)), Snapshot(Every(50)), PeakForce(Every(1)),
            PeakKE(Every(1)))


def _pair(system, steps, observers, **kw):
    """(whole chain, windowed) runs and their stats."""
    obs = validate_all(observers, span_of(system, DT, steps))
    out, stats = [], []
    for windowed in (False, True):
        st: dict = {}
        out.append(integrate(system, DT, steps, obs, window=windowed, stats=st, **kw))
        stats.append(st)
    return out, stats


@pytest.mark.parametrize("integrator", ["rk4", "rkn4", "bm6", "verlet"])
@pytest.mark.parametrize("nonlocal_", [False, True])
@pytest.mark.parametrize("refine", [False, True])
@pytest.mark.parametrize("gaps", [False, True])
def test_window_is_bit_identical_to_the_whole_chain(integrator, nonlocal_, refine, gaps):
    # the pulse crosses about 20 of the 60 beads, so the window matters; with refinement the margin is
    # up to 2 x (6 x 41 + 1) = 494 beads (bm6, second neighbours): a longer chain
    n, steps = (1000 if refine else 60), 3000
    (whole, win), (s_whole, s_win) = _pair(_chains(n, nonlocal_, gaps), steps, _histories(n), integrator=integrator,
                                           refine=refine)
    assert set(whole) == set(win)
    for key in whole:
        assert np.array_equal(whole[key], win[key]), key
    assert np.max(win["peak_force"]) > 1.0 and np.max(win["peak_force"][:, -10:]) == 0.0  # half-way, not at the end
    assert s_whole["bead_steps"] == 2 * n * steps
    assert s_win["bead_steps"] < 0.9 * s_whole["bead_steps"]  # measured 0.18-0.80 of the whole chain's (one session)


def test_window_survives_the_chunked_loop_of_a_progress_bar(monkeypatch):
    # with a bar the compiled loop returns every _CHUNK steps; each call finds the moving part again
    monkeypatch.setattr(solver, "_CHUNK", 37)
    (whole, win), _ = _pair(_chains(60, gaps=False), 2000, _histories(60), progress=True)
    for key in whole:
        assert np.array_equal(whole[key], win[key]), key


def test_window_margin_covers_what_a_step_can_reach():
    # R = reach (evaluations x most substeps + 1); precompressed, loaded and exact-law chains are not windowed
    assert list(margins(_chains(), "rk4", False)) == [5, 5]
    assert list(margins(_chains(nonlocal_=True), "bm6", False)) == [2 * 7, 2 * 7]
    assert list(margins(_chains(), "bm6", True)) == [6 * max_substeps(True) + 1] * 2
    pre = _chains()
    pre.delta0[1, 7] = 1e-9
    assert list(margins(pre, "rk4", False)) == [5, 0]
    loaded = _chains(end_load=np.array([0.0, 1.0]))
    assert list(margins(loaded, "rk4", False)) == [5, 0]


def test_a_too_small_window_changes_the_result(monkeypatch):
    # the check above is not vacuous: with a margin of 1 bead the disturbance outruns the window (in a
    # chain without gaps: a gap holds the disturbance back until it closes)
    system = _chains(60, gaps=False)
    obs = validate_all((PeakForce(Every(1)),), span_of(system, DT, 2000))
    good = integrate(system, DT, 2000, obs, integrator="rk4")
    monkeypatch.setattr(window, "margins", lambda *a: np.ones(2, np.int64))
    bad = integrate(system, DT, 2000, obs, integrator="rk4")
    assert not np.array_equal(good["peak_force"], bad["peak_force"])


def _stop_obs(**kw):
    return (PeakContactForce(Every(1), contacts=(5, 20, 24), stop_probe=24, stop_reference=20, **kw),)


@pytest.mark.parametrize("integrator", ["rk4", "bm6"])
def test_stop_keeps_the_peaks_before_the_reference_and_ends_the_run(integrator):
    system = _chains(60)
    steps = 8000  # long enough for the slower chain's wave to pass contact 24
    plain = (PeakContactForce(Every(1), contacts=(5, 20, 24)),)
    (go_on, _), _ = _pair(system, steps, plain, integrator=integrator)
    obs = validate_all(_stop_obs(), span_of(system, DT, steps))
    st: dict = {}
    stop = integrate(system, DT, steps, obs, integrator=integrator, stats=st)
    assert np.array_equal(stop["peak_contact_force"][:, :2], go_on["peak_contact_force"][:, :2])
    assert np.array_equal(stop["peak_contact_force_time"][:, :2], go_on["peak_contact_force_time"][:, :2])
    t_stop = stop["peak_contact_stop_time"]
    assert np.all(np.isfinite(t_stop)) and np.all(t_stop < steps * DT)
    # it stopped when the probe first carried half of the reference's peak, after the reference's peak
    assert np.all(stop["peak_contact_force"][:, 2] >= 0.5 * stop["peak_contact_force"][:, 1])
    assert np.all(t_stop > stop["peak_contact_force_time"][:, 1])
    assert st["bead_steps"] < np.sum(np.round(t_stop / DT)) * 60 * 0.8  # stopped, and windowed before


@pytest.mark.parametrize("integrator", ["rk4", "bm6"])
def test_stop_agrees_between_the_compiled_and_numpy_paths(integrator):
    system = _chains(40, nonlocal_=True, gaps=False)
    obs = validate_all((PeakContactForce(Every(2), contacts=(3, 12, 16), neighbour=2, stop_probe=16,
                                         stop_reference=12),), span_of(system, DT, 6000))
    ref = integrate(system, DT, 6000, obs, integrator=integrator, kernel="numpy")
    fast = integrate(system, DT, 6000, obs, integrator=integrator, kernel="numba")
    for key in ref:
        assert np.array_equal(ref[key], fast[key], equal_nan=True), key
    assert np.all(np.isfinite(fast["peak_contact_stop_time"]))


def test_a_chain_whose_wave_has_not_passed_runs_to_the_end():
    system = _chains(60)
    obs = validate_all(_stop_obs(), span_of(system, DT, 1000))
    out = integrate(system, DT, 1000, obs)
    assert np.all(np.isnan(out["peak_contact_stop_time"]))


def test_stop_rules_are_checked():
    with pytest.raises(ScenarioError, match="stop_probe"):
        PeakContactForce(Every(1), contacts=(10, 60), stop_probe=68, stop_reference=60)
    with pytest.raises(ScenarioError, match="stop_reference"):
        PeakContactForce(Every(1), contacts=(10, 60), stop_probe=60, stop_reference=11)
    with pytest.raises(ScenarioError, match="stop_probe"):
        PeakContactForce(Every(1), contacts=(10, 60), stop_probe=60, stop_reference=60)
    for bad in (0.0, 1.5, float("nan")):
        with pytest.raises(ScenarioError, match="stop_fraction"):
            PeakContactForce(Every(1), contacts=(10, 60), stop_probe=60, stop_reference=10, stop_fraction=bad)
    system = _chains(60)
    obs = validate_all(_stop_obs() + (Energy(Every(10)),), span_of(system, DT, 100))
    with pytest.raises(ScenarioError, match="only with peak observers"):
        integrate(system, DT, 100, obs)
