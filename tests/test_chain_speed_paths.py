"""The compiled chain kernel against the pure-NumPy reference: same arithmetic, same arrays, bit for bit."""

import numpy as np
import pytest

from granlammps.engines.chain import kernels as chain_jit
from granlammps.engines.chain.system import ChainSystem
from granlammps.engines.chain.solver import _CompiledForces, _Forces, rk4
from granlammps.errors import ScenarioError
from granlammps.observe.observables import Observables
from granlammps.scene.chain import ChainScene

pytestmark = pytest.mark.skipif(not chain_jit.AVAILABLE, reason="numba not installed")

ALL = Observables(every=7, peak_every=3, velocity_beads=(0, 5, 39), contact_forces=(1, 20, 38), peak_force=True,
                  peak_ke=True, energy=True, histories=True)


def _batch(nonlocal_: bool, precompressed: bool) -> ChainSystem:
    """Three random-mass chains of 40 beads; optional second neighbours, gaps and precompression."""
    base = ChainScene.uniform(40, duration=1e-4, dt=1e-7, precompression=2e-7 if precompressed else 0.0).to_system()
    rng = np.random.default_rng(5)
    masses = base.masses * (1 + 0.6 * rng.uniform(-1, 1, (3, 40)))
    delta0 = base.delta0 - (0.0 if precompressed else rng.uniform(0, 2e-7, (3, 39)))  # random small gaps
    extra = dict(k2=0.3 * base.k[:, :-1], delta0_2=-2e-6) if nonlocal_ else {}
    return ChainSystem(masses=masses, k=base.k * (1 + 0.2 * rng.uniform(-1, 1, (3, 39))), delta0=delta0,
                       v0=np.array([[1.0] + [0.0] * 39, [2.0] + [0.0] * 39, [0.5] + [0.0] * 39]),
                       end_load=base.end_load, **extra)


@pytest.mark.parametrize("nonlocal_", [False, True])
@pytest.mark.parametrize("precompressed", [False, True])
def test_compiled_and_numpy_paths_agree_bit_for_bit(nonlocal_, precompressed):
    # both paths do the same IEEE operations in the same order (no fastmath, no FMA contraction),
    # so every recorded array must be identical, not merely close
    system = _batch(nonlocal_, precompressed)
    ref = rk4(system, 1e-7, 1000, ALL, kernel="numpy")
    fast = rk4(system, 1e-7, 1000, ALL, kernel="numba")
    assert set(ref) == set(fast)
    assert np.max(ref["peak_force"]) > 10.0  # the pulse did load the contacts (the comparison is not of zeros)
    for key in ref:
        assert np.array_equal(ref[key], fast[key]), key


def test_peak_only_plan_runs_the_kernel_in_one_piece_and_agrees():
    # nothing sampled: the compiled path calls the recorder at the first and last step only
    # and keeps the running peaks itself, at every peak_every-th step
    system = _batch(True, False)
    obs = Observables(every=10, peak_every=4, peak_force=True, peak_ke=True)
    ref = rk4(system, 1e-7, 999, obs, kernel="numpy")
    fast = rk4(system, 1e-7, 999, obs, kernel="numba")
    for key in ("peak_force", "peak_force_time", "peak_ke"):
        assert np.array_equal(ref[key], fast[key]), key
    # peak times lie on the peak_every grid (or at the last step)
    t = fast["peak_force_time"] / 1e-7
    assert np.all((np.round(t) % 4 == 0) | (np.round(t) == 999))


def test_compiled_forces_equal_numpy_forces():
    system = _batch(True, True)
    u = np.random.default_rng(1).normal(scale=1e-6, size=system.shape)
    a, b = _Forces(system), _CompiledForces(system)
    assert np.array_equal(a(u), b(u))
    for name in ("d", "f", "d2", "f2"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(a.potential(u), b.potential(u))


def test_unknown_kernel_is_refused():
    with pytest.raises(ScenarioError, match="kernel"):
        rk4(_batch(False, False), 1e-7, 10, ALL, kernel="fortran")


@pytest.mark.parametrize("nonlocal_", [False, True])
def test_verlet_compiled_and_numpy_paths_agree_bit_for_bit(nonlocal_):
    from granlammps.engines.chain.verlet import verlet

    system = _batch(nonlocal_, True)
    ref = verlet(system, 1e-7, 1000, ALL, kernel="numpy")
    fast = verlet(system, 1e-7, 1000, ALL, kernel="numba")
    assert np.max(ref["peak_force"]) > 1.0
    for key in ref:
        assert np.array_equal(ref[key], fast[key]), key


def test_verlet_and_rk4_converge_to_the_same_trajectory():
    # two schemes, one solution: Verlet's error is O(dt^2), so at dt = 2.5e-8 s the peak forces agree
    # with RK4's to ~1e-6 (benchmarks/README.md: Verlet peak-force error 5e-6 at 1e-7 s, order 2)
    from granlammps.engines.chain.verlet import verlet

    scene = ChainScene.uniform(60, duration=8e-4, dt=2.5e-8)
    obs = Observables(every=10**6, peak_force=True)
    a = rk4(scene.to_system(), scene.dt, scene.steps, obs)["peak_force"][0][5:35]
    b = verlet(scene.to_system(), scene.dt, scene.steps, obs)["peak_force"][0][5:35]
    assert np.max(np.abs(a - b) / a) < 2e-6
