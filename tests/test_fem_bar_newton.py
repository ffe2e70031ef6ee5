"""Newton in bar space (engines/fem/bar_newton.py, solver "bars") against the "schur" and "full" solvers.

"bars" is Newton rewritten on the bars' n_bars-dimensional system with one banded solve per step
(modified Newton: a step reuses its first iteration's factor), so its stopping decisions are the other
solvers' and its iterates theirs up to round-off (grown over a run: A is solved by banded Cholesky in
"bars", by SuperLU in "schur"; modified Newton stops ~1e-11 relative from the full Newton).  Measured on the
20 x 2 beam with the steel chain (quick sizes of beam-embedded-sweep), dt 2e-4 s, 61.5 Hz (about its
first mode with the spheres) unless said; the values are in the comments.
"""
import numpy as np
import pytest

from granlammps.engines.fem import newmark
from granlammps.errors import ScenarioError
from granlammps.reproduce import beam
from granlammps.scene.files import sizes

DT, STEPS = 2.0e-4, 300
FREQS = (48.0, 61.5, 75.0)   # [Hz]
CASES = [("on_beam", 0.0), ("in_channel", 5e-4)]   # (reading, Delta = delta0 / R)


def _system(reading, delta=0.0):
    return beam.beam_system(sizes("beam", "quick", "beam-embedded-sweep"), 20, 2, reading, delta)


def _load(system, freq):
    omega = 2.0 * np.pi * freq
    return lambda t: system.load * np.sin(omega * t)


def _run(system, solver, freq=61.5, steps=STEPS, tol=1e-8, **kw):
    stats = {}
    ds = np.array([d for _, d, _, _ in newmark.newmark(system.stiffness, system.mass, system.bars,
                                                       _load(system, freq), DT, steps, tol=tol, solver=solver,
                                                       stats=stats, **kw)])
    return ds, stats


@pytest.mark.parametrize("reading, delta", CASES)
def test_bars_trajectory_is_the_schur_trajectory(reading, delta):
    system = _system(reading, delta)
    (ref, st_ref), (ds, st) = _run(system, "schur"), _run(system, "bars")
    # the same Newton iteration counts (measured 618 on_beam, 601 in_channel with Delta = 5e-4)
    assert st["iterations"] == st_ref["iterations"] > STEPS
    # "bars" solves A by banded Cholesky, "schur" by SuperLU: each solve errs by ~1e-13 (cond(A) 2.6e3),
    # grown over the 300 steps to 8.0e-11 (on_beam) and 5.0e-11 (in_channel, precompressed) of the
    # largest displacement (9.6e-14 and 1.5e-13 when both used the one SuperLU factorisation)
    assert np.abs(ds - ref).max() < 8e-10 * np.abs(ref).max()


@pytest.mark.parametrize("reading, delta", CASES)
def test_one_step_with_active_bars_is_the_full_newton_step(reading, delta):
    system = _system(reading, delta)
    load = _load(system, 61.5)
    *_, (_, d, v, _) = newmark.newmark(system.stiffness, system.mass, system.bars, load, DT, 150, tol=1e-8)
    assert np.count_nonzero(system.bars.force(d)) >= system.bars.n_bars // 2   # measured 10 and 20 of 20
    one = {s: list(newmark.newmark(system.stiffness, system.mass, system.bars, load, DT, 1, d0=d, v0=v,
                                   tol=1e-10, solver=s))[-1][1] for s in ("bars", "full")}
    # measured 1.0e-13 (on_beam) and 1.0e-13 (in_channel)
    assert np.abs(one["bars"] - one["full"]).max() < 1e-12 * np.abs(one["full"]).max()


@pytest.mark.parametrize("reading, delta", CASES)
def test_a_chain_at_rest_stays_exactly_at_rest(reading, delta):
    # with precompression every bar is active and pushes equally: the forces cancel node by node exactly
    system = _system(reading, delta)
    stats = {}
    states = list(newmark.newmark(system.stiffness, system.mass, system.bars, None, DT, 50, solver="bars",
                                  stats=stats))
    assert all(np.all(d == 0.0) and np.all(v == 0.0) and np.all(a == 0.0) for _, d, v, a in states)
    assert stats["iterations"] == 50                        # one iteration a step: ||dx|| == 0


@pytest.mark.parametrize("reading, delta", CASES)
def test_batch_columns_are_the_single_bars_runs_bit_for_bit(reading, delta):
    system = _system(reading, delta)
    omegas = np.array([2.0 * np.pi * f for f in FREQS])
    stats = {}
    batch = [(d.copy(), v.copy()) for _, d, v, _ in newmark.newmark_batch(
        system.stiffness, system.mass, system.bars, lambda t: system.load[:, None] * np.sin(omegas * t),
        DT, STEPS, tol=1e-8, stats=stats)]
    assert stats["solver"] == "bars"                        # the batch's default
    for j, f in enumerate(FREQS):
        one = {}
        single = list(newmark.newmark(system.stiffness, system.mass, system.bars, _load(system, f), DT, STEPS,
                                      tol=1e-8, solver="bars", stats=one))
        assert one["iterations"] == stats["iterations"][j] > STEPS
        for (_, d, v, _), (bd, bv) in zip(single, batch):
            assert np.array_equal(d, bd[:, j]) and np.array_equal(v, bv[:, j])   # measured: 0.0


def test_without_bars_a_step_is_one_solve_as_schur():
    system = beam.beam_system(sizes("beam", "quick", "beam-linear-sweep"), 20, 2)
    (ref, st_ref), (ds, st) = _run(system, "schur", steps=100), _run(system, "bars", steps=100)
    assert st["iterations"] == st_ref["iterations"] == 100
    # banded Cholesky ("bars") against SuperLU ("schur"): measured 1.3e-11 of the largest displacement
    assert np.abs(ds - ref).max() < 1.5e-10 * np.abs(ref).max()


def test_refuses_unknown_solvers_and_reports_no_convergence():
    system = _system("on_beam")
    with pytest.raises(ScenarioError, match="solver"):
        newmark.newmark(system.stiffness, system.mass, system.bars, None, DT, 5, solver="dense")
    with pytest.raises(ScenarioError, match="solver"):
        newmark.newmark_batch(system.stiffness, system.mass, system.bars,
                              lambda t: system.load[:, None] * np.ones((1, 2)), DT, 5, solver="full")
    with pytest.raises(ScenarioError, match="max_iter = 1 .* column 0"):
        _run(system, "bars", tol=1e-14, max_iter=1)
