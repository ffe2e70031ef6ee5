"""The chain engine's schemes (rk4, rkn4, bm6, verlet), contact-event refinement and peaks read between samples.

Orders and accuracies asserted here were measured with the same problems (values in the comments);
benchmarks/chain_schemes.py measures them at benchmark size.
"""
import numpy as np
import pytest

from granlammps.engines.chain import hermite, kernels
from granlammps.engines.chain.recorder import span_of
from granlammps.engines.chain.schemes import BM_A1, BM_A2, BM_A3, BM_B1, BM_B2, BM_B3, BM_B4
from granlammps.engines.chain.solver import integrate
from granlammps.engines.chain.system import ChainSystem
from granlammps.observe import Energy, Every, PeakForce, PeakKE, Snapshot
from granlammps.observe.observers import validate_all

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not installed")

M, K = 4.1e-3, 8.6e9  # steel bead of R = 5 mm [kg], Hertz constant [N/m^1.5]


def _run(system, dt, steps, observers, **kw):
    return integrate(system, dt, steps, validate_all(observers, span_of(system, dt, steps)), **kw)


def _precompressed(n=12, d0=1e-6, v=0.02):
    """A precompressed chain struck gently: no contact ever opens (a smooth problem)."""
    v0 = np.zeros(n)
    v0[0] = v
    return ChainSystem(masses=np.full(n, M), k=np.full(n - 1, K), delta0=d0, v0=v0, end_load=np.array([K * d0**1.5]))


def _final_state(system, dt, T, scheme, refine=False):
    steps = int(round(T / dt))
    out = _run(system, dt, steps, (Snapshot(Every(steps)),), integrator=scheme, refine=refine)
    return out["u_history"][0, -1], out["v_history"][0, -1]


def test_bm6_coefficients_are_consistent_and_symmetric():
    # Blanes & Moan (2002) Table 3: the drifts and kicks each sum to one step
    assert 2 * (BM_A1 + BM_A2 + BM_A3) == pytest.approx(1.0, abs=1e-15)
    assert 2 * (BM_B1 + BM_B2 + BM_B3) + BM_B4 == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("scheme, order", [("rk4", 4), ("rkn4", 4), ("bm6", 4), ("verlet", 2)])
def test_each_scheme_has_its_order_on_a_smooth_chain(scheme, order):
    # precompressed, gently struck: the force is smooth along the trajectory, so the formal order shows
    # (measured slopes between dt = 4e-7, 2e-7, 1e-7 against bm6 at 2.5e-8: rk4 4.0, rkn4 4.0, bm6 4.0, verlet 2.0)
    s, T = _precompressed(), 4e-5
    u_ref, v_ref = _final_state(s, 2.5e-8, T, "bm6")
    errs = [np.max(np.abs(_final_state(s, dt, T, scheme)[1] - v_ref)) for dt in (4e-7, 2e-7, 1e-7)]
    slopes = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(slopes > order - 0.3), slopes


def test_refinement_changes_nothing_where_no_contact_opens_or_closes():
    s = _precompressed()
    obs = (Snapshot(Every(50)), PeakForce(Every(1)))
    plain = _run(s, 1e-7, 400, obs, integrator="rk4")
    stats = {}
    refined = _run(s, 1e-7, 400, obs, integrator="rk4", refine=True, stats=stats)
    assert stats["steps_redone"] == 0
    for key in plain:
        assert np.array_equal(plain[key], refined[key]), key


@pytest.mark.parametrize("scheme, gain", [("rk4", 100), ("rkn4", 100), ("bm6", 1000), ("verlet", 3)])
def test_refinement_lands_on_a_collision(scheme, gain):
    # two equal beads collide (contact closes at t = 0, opens at ~T_c): after the collision the energy is
    # kinetic again; the error of that energy at dt = 2.5e-7, without / with refinement (measured):
    # rk4 1.5e-7 / 2.4e-10, rkn4 1.5e-7 / 1.7e-10, bm6 3.0e-8 / 4.9e-12, verlet 1.6e-6 / 2.1e-7
    s = ChainSystem(masses=[M, M], k=[K], delta0=0.0, v0=[1.0, 0.0])
    dt, steps = 2.5e-7, 160
    obs = (Energy(Every(steps)),)

    def err(refine):
        out = _run(s, dt, steps, obs, integrator=scheme, refine=refine)
        return abs(out["ke"][0, -1] + out["pe"][0, -1] - out["ke"][0, 0]) / out["ke"][0, 0]

    assert err(True) * gain < err(False)


@pytest.mark.parametrize("scheme", ["rk4", "rkn4", "bm6", "verlet"])
@pytest.mark.parametrize("nonlocal_", [False, True])
def test_refined_compiled_and_numpy_paths_agree_bit_for_bit(scheme, nonlocal_):
    # three random chains with small gaps (contacts close and open all along): the NumPy reference redoes
    # the same rows with the same crossings and substeps as the compiled loop
    rng = np.random.default_rng(5)
    n = 30
    v0 = np.zeros((3, n))
    v0[:, 0] = [1.0, 2.0, 0.5]
    extra = dict(k2=np.full((3, n - 2), 0.3 * K), delta0_2=-2e-6) if nonlocal_ else {}
    s = ChainSystem(masses=M * (1 + 0.6 * rng.uniform(-1, 1, (3, n))), k=K * (1 + 0.2 * rng.uniform(-1, 1, (3, n - 1))),
                    delta0=-rng.uniform(0, 2e-7, (3, n - 1)), v0=v0, **extra)
    obs = (Snapshot(Every(37)), PeakForce(Every(2)), PeakKE(Every(2)), Energy(Every(50)))
    stats_c, stats_n = {}, {}
    fast = _run(s, 2e-7, 700, obs, integrator=scheme, refine=True, stats=stats_c)
    ref = _run(s, 2e-7, 700, obs, integrator=scheme, refine=True, kernel="numpy", stats=stats_n)
    assert stats_c == stats_n and stats_c["steps_redone"] > 20, stats_c
    for key in fast:
        assert np.array_equal(fast[key], ref[key]), key


def test_hermite_interpolants_are_exact_on_their_polynomials():
    c = np.array([0.3, -1.1, 0.7, 2.0, -0.4, 0.9])  # a quintic on [0, H]
    H = 0.37
    y = lambda t: np.polyval(c[::-1], t)  # noqa: E731
    dy = lambda t: np.polyval(np.polyder(c[::-1]), t)  # noqa: E731
    d2y = lambda t: np.polyval(np.polyder(c[::-1], 2), t)  # noqa: E731
    for th in (0.0, 0.21, 0.5, 0.93, 1.0):
        got = hermite.quintic(y(0), dy(0), d2y(0), y(H), dy(H), d2y(H), H, th)
        assert got == pytest.approx(y(th * H), rel=1e-13, abs=1e-13)
    cub = np.array([0.2, 0.5, -1.3, 0.8])
    p = lambda t: np.polyval(cub[::-1], t)  # noqa: E731
    dp = lambda t: np.polyval(np.polyder(cub[::-1]), t)  # noqa: E731
    assert hermite.cubic(p(0), dp(0), p(H), dp(H), H, 0.4) == pytest.approx(p(0.4 * H), rel=1e-13)


def test_peaks_read_between_samples_converge_far_faster_than_the_largest_sample():
    # ordered chain, peaks sampled every k steps: the largest sample is off by O((k dt)^2); the Hermite
    # peak by O((k dt)^6) in the force, O((k dt)^4) in the KE.  Measured at k = 16 (dt 1e-7) against
    # every step, beads 3..9: samples 1.4e-3 (force) / 7.2e-3 (KE); Hermite 1.1e-8 / 1.3e-5; peak time
    # 7.8e-7 s / 3.0e-12 s
    n = 30
    v0 = np.zeros(n)
    v0[0] = 1.0
    s = ChainSystem(masses=np.full(n, M), k=np.full(n - 1, K), delta0=0.0, v0=v0)
    dense = _run(s, 1e-7, 3000, (PeakForce(Every(1)), PeakKE(Every(1))))
    sl = slice(3, 10)

    def err(out, key):
        return np.max(np.abs(out[key][0, sl] - dense[key][0, sl]) / dense[key][0, sl])

    coarse = _run(s, 1e-7, 3000, (PeakForce(Every(16)), PeakKE(Every(16))), hermite=False)
    between = _run(s, 1e-7, 3000, (PeakForce(Every(16)), PeakKE(Every(16))))
    assert err(between, "peak_force") < 1e-7 and err(coarse, "peak_force") > 1e4 * err(between, "peak_force")
    assert err(between, "peak_ke") < 1e-4 and err(coarse, "peak_ke") > 100 * err(between, "peak_ke")
    t_err = np.max(np.abs(between["peak_force_time"][0, sl] - dense["peak_force_time"][0, sl]))
    assert t_err < 3e-11  # [s]: the peak time too, well inside one step
