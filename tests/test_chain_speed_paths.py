"""The compiled chain kernel against the pure-NumPy reference: same arithmetic, same arrays, bit for bit.

These are the chain engine's own tests (kernel internals), so they call
:func:`granlammps.engines.chain.solver.integrate` directly on hand-made batches.
"""

import numpy as np
import pytest

from granlammps.engines.chain import kernels
from granlammps.engines.chain.recorder import span_of
from granlammps.engines.chain.reference import CompiledForces, Forces
from granlammps.engines.chain.solver import integrate
from granlammps.engines.chain.system import ChainSystem
from granlammps.errors import ScenarioError
from granlammps.observe import (At, AtEnd, ContactForce, Energy, Every, LayerVelocity, Momentum, ParticleVelocity,
                                PeakContactForce, PeakForce, PeakKE, Snapshot, Virial)
from granlammps.observe.observers import validate_all

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not installed")

M, K, DT = 4.1e-3, 8.6e9, 1e-7  # steel bead of R = 5 mm [kg], its Hertz stiffness [N/m^1.5], step [s]


def _batch(nonlocal_: bool, precompressed: bool, n: int = 40) -> ChainSystem:
    """Three random-mass, random-stiffness chains of n beads; optional second neighbours, gaps and precompression."""
    rng = np.random.default_rng(5)
    d0 = 2e-7 if precompressed else 0.0
    delta0 = d0 - (0.0 if precompressed else rng.uniform(0, 2e-7, (3, n - 1)))  # random small gaps
    extra = dict(k2=np.full((3, n - 2), 0.3 * K), delta0_2=-2e-6) if nonlocal_ else {}
    v0 = np.zeros((3, n))
    v0[:, 0] = [1.0, 2.0, 0.5]
    masses = M * (1 + 0.6 * rng.uniform(-1, 1, (3, n)))
    k = K * (1 + 0.2 * rng.uniform(-1, 1, (3, n - 1)))
    return ChainSystem(masses=masses, k=k, delta0=delta0, v0=v0, end_load=np.full(3, K * d0**1.5), **extra)


def _all(every: int = 7, peak: int = 3, n: int = 40) -> tuple:
    return (ParticleVelocity(Every(every), particles=(0, 5, n - 1)),
            ContactForce(Every(every), contacts=(1, 20, n - 2)), Energy(Every(every)), Momentum(Every(every)), Virial(Every(every)), Snapshot(Every(every)),
            PeakForce(Every(peak)), PeakKE(Every(peak)))


def _both(system, steps, observers, integrator="rk4", hermite=True):
    obs = validate_all(observers, span_of(system, DT, steps))
    ref = integrate(system, DT, steps, obs, integrator=integrator, kernel="numpy", hermite=hermite)
    fast = integrate(system, DT, steps, obs, integrator=integrator, kernel="numba", hermite=hermite)
    assert set(ref) == set(fast)
    for key in ref:
        assert ref[key].dtype == fast[key].dtype and np.array_equal(ref[key], fast[key]), key
    return fast


@pytest.mark.parametrize("integrator", ["rk4", "rkn4", "bm6", "verlet"])
@pytest.mark.parametrize("nonlocal_", [False, True])
@pytest.mark.parametrize("precompressed", [False, True])
def test_compiled_and_numpy_paths_agree_bit_for_bit(integrator, nonlocal_, precompressed):
    # both paths do the same IEEE operations in the same order (no fastmath, no FMA contraction),
    # so every recorded array must be identical, not merely close
    out = _both(_batch(nonlocal_, precompressed), 1000, _all(), integrator)
    assert np.max(out["peak_force"]) > 1.0  # the pulse did load the contacts (the comparison is not of zeros)
    assert out["velocity"].shape == (3, 1000 // 7 + 1, 3) and np.array_equal(out["time"], np.arange(0, 1001, 7) * DT)


@pytest.mark.parametrize("integrator", ["rk4", "bm6"])
@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_short_chains_agree_bit_for_bit(integrator, n):
    # chains of fewer than 4 beads take their own assembly loop in the compiled kernel (kernels_base)
    nonlocal_ = n >= 3
    obs = (ParticleVelocity(Every(5), particles=tuple(range(n))), ContactForce(Every(5), contacts=(0, n - 2)),
           Energy(Every(5)), PeakForce(Every(1)))
    out = _both(_batch(nonlocal_, False, n=n), 400, obs, integrator)
    assert np.max(out["peak_force"]) > 1.0


@pytest.mark.parametrize("integrator", ["rk4", "verlet"])
def test_each_observer_records_at_its_own_trigger_bit_for_bit(integrator):
    # two Every(k) schedules, At and AtEnd: copies (in the kernel) and reductions (in NumPy) at their own steps
    steps = 600
    times = (0.0, 123 * DT, 455.2 * DT, steps * DT)
    obs = (ParticleVelocity(Every(3), particles=(0, 9, 39)), ContactForce(Every(25), contacts=(0, 38)),
           Snapshot(At(times)), Energy(Every(25)), Momentum(AtEnd()), Virial(At(times[1:3])), PeakForce(Every(2)))
    system = _batch(True, False)
    out = _both(system, steps, obs, integrator)
    assert "time" not in out  # schedules differ: one time axis per history
    assert np.array_equal(out["velocity_time"], np.arange(0, steps + 1, 3) * DT)
    assert np.array_equal(out["contact_force_time"], np.arange(0, steps + 1, 25) * DT)
    assert np.array_equal(out["u_history_time"], np.array([0, 123, 455, steps]) * DT)
    assert out["momentum"].shape == (3, 1) and out["virial"].shape == (3, 2)
    # the last snapshot is the state after the final step: it equals a run that only records AtEnd
    end = integrate(system, DT, steps, validate_all((Snapshot(AtEnd()),), span_of(system, DT, steps)),
                    integrator=integrator)
    assert np.array_equal(out["u_history"][:, -1], end["u_history"][:, 0])
    assert np.array_equal(out["v_history"][:, 0], system.v0)  # step 0: the initial state
    # momentum of free chains: the impacts' sum, exact up to round-off (measured 1.6e-15 relative)
    p0 = np.sum(system.masses * system.v0, axis=1)
    assert np.max(np.abs(out["momentum"][:, 0] / p0 - 1)) < 2e-14


def test_recording_does_not_perturb_the_trajectory():
    # the same run with and without histories ends in the same state, bit for bit
    system = _batch(False, False)
    end = validate_all((Snapshot(AtEnd()),), span_of(system, DT, 500))
    with_hist = validate_all((Snapshot(AtEnd()),) + _all()[:4], span_of(system, DT, 500))
    a = integrate(system, DT, 500, end)
    b = integrate(system, DT, 500, with_hist)
    assert np.array_equal(a["u_history"], b["u_history"]) and np.array_equal(a["v_history"], b["v_history"])


def test_peak_only_runs_the_kernel_in_one_piece_and_agrees():
    # nothing but peaks: one compiled call keeps the running peaks at every 4th step
    system = _batch(True, False)
    out = _both(system, 999, (PeakForce(Every(4)), PeakKE(Every(4))), hermite=False)
    assert set(out) == {"peak_force", "peak_force_time", "peak_ke"}
    t = np.round(out["peak_force_time"] / DT)
    assert np.all(t % 4 == 0)  # the largest samples: peak times lie on the sampling grid
    between = _both(system, 999, (PeakForce(Every(4)), PeakKE(Every(4))))  # read between samples
    assert np.all(between["peak_force"] >= out["peak_force"]) and np.all(between["peak_ke"] >= out["peak_ke"])
    assert np.any(np.round(between["peak_force_time"] / DT) % 4 != 0)


def test_compiled_forces_equal_numpy_forces():
    system = _batch(True, True)
    u = np.random.default_rng(1).normal(scale=1e-6, size=system.shape)
    a, b = Forces(system), CompiledForces(system)
    assert np.array_equal(a(u), b(u))
    for name in ("d", "f", "d2", "f2"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(a.potential(u), b.potential(u))


def test_unknown_kernel_integrator_and_observers_are_refused():
    system = _batch(False, False)
    obs = validate_all(_all(), span_of(system, DT, 10))
    with pytest.raises(ScenarioError, match="kernel"):
        integrate(system, DT, 10, obs, kernel="fortran")
    with pytest.raises(ScenarioError, match="integrator"):
        integrate(system, DT, 10, obs, integrator="euler")
    with pytest.raises(ScenarioError, match="observe.peak_force.refine"):
        integrate(system, DT, 10, (PeakForce(Every(1), refine=True),))
    with pytest.raises(ScenarioError, match="layer_velocity.*chain engine"):
        integrate(system, DT, 10, (LayerVelocity(Every(1), layers=(0,)),))


def test_verlet_and_rk4_converge_to_the_same_trajectory():
    # two schemes, one solution: Verlet's error is O(dt^2), so at dt = 2.5e-8 s the peak forces agree
    # with RK4's to ~1e-6 (benchmarks/README.md: Verlet peak-force error 5e-6 at 1e-7 s, order 2)
    n, dt, steps = 60, 2.5e-8, 32000
    system = ChainSystem(masses=np.full((1, n), M), k=K, delta0=0.0, v0=np.r_[1.0, np.zeros(n - 1)][None])
    obs = (PeakForce(Every(1)),)
    a = integrate(system, dt, steps, obs)["peak_force"][0][5:35]
    b = integrate(system, dt, steps, obs, integrator="verlet")["peak_force"][0][5:35]
    assert np.max(np.abs(a - b) / a) < 2e-6


@pytest.mark.parametrize("integrator", ["rk4", "verlet"])
@pytest.mark.parametrize("neighbour", [1, 2])
def test_peak_contact_force_is_the_largest_sampled_contact_force_bit_for_bit(integrator, neighbour):
    # a dimer-like chain (second neighbours touching): the running peak of chosen contacts, sampled every
    # 3 steps, is the largest of k (u_c - u_{c+s})^{3/2} over the snapshots at the same steps, on both paths
    base = _batch(True, False)
    system = ChainSystem(masses=base.masses, k=base.k, delta0=base.delta0, v0=base.v0, k2=base.k2, delta0_2=0.0)
    contacts = (2, 17, 37)
    obs = (PeakContactForce(Every(3), contacts=contacts, neighbour=neighbour), Snapshot(Every(3)))
    out = _both(system, 900, obs, integrator, hermite=False)
    u, c = out["u_history"], np.array(contacts)
    d0 = system.delta0[:, c] if neighbour == 1 else system.delta0_2[:, c]
    k = system.k[:, c] if neighbour == 1 else system.k2[:, c]
    delta = np.maximum(u[:, :, c] - u[:, :, c + neighbour] + d0[:, None], 0.0)
    f = k[:, None] * np.sqrt(delta) * delta
    assert np.max(out["peak_contact_force"]) > 1.0  # the pulse reached the chosen contacts
    # same arithmetic up to the order of the product (measured: identical or 1 ulp)
    np.testing.assert_allclose(out["peak_contact_force"], f.max(axis=1), rtol=1e-14, atol=0)
    t = np.asarray(out["u_history_time"] if "u_history_time" in out else out["time"])
    assert np.array_equal(out["peak_contact_force_time"], t[np.argmax(f, axis=1)])
    assert np.array_equal(out["peak_contact_index"], c)


def test_second_neighbour_peaks_need_second_neighbour_contacts():
    system = _batch(False, False)
    obs = validate_all((PeakContactForce(Every(1), contacts=(3,), neighbour=2),), span_of(system, DT, 10))
    with pytest.raises(ScenarioError, match="observe.peak_contact_force.neighbour"):
        integrate(system, DT, 10, obs)
    with pytest.raises(ScenarioError, match=r"observe.peak_contact_force.contacts.*\[0, 37\]"):
        validate_all((PeakContactForce(Every(1), contacts=(38,), neighbour=2),), span_of(system, DT, 10))


# --- the exact-geometry law (issue 15): a packing's layer chain, both paths bit for bit -------------------

def _exact_batch(name: str) -> ChainSystem:
    """The exact-geometry layer chain of bundled scene ``name`` (quick) as a batch of two, struck at 1 and 0.4 m/s."""
    from granlammps.engines.chain.system import system_of
    from granlammps.scene.files import bundled_scene

    s = system_of(bundled_scene(f"{name}.quick"), law="exact")
    rep = {f: None if getattr(s, f) is None else np.repeat(getattr(s, f), 2, axis=0)
           for f in ("masses", "k", "k2", "ell", "h", "D", "ell2", "h2", "D2")}
    v0 = np.repeat(s.v0, 2, axis=0) * np.array([[1.0], [0.4]])
    return ChainSystem(delta0=0.0, v0=v0, delta0_2=None if s.k2 is None else 0.0, **rep)


def _exact_observers(system: ChainSystem, every: int = 7, peak: int = 3) -> tuple:
    n = system.shape[1]
    second = (PeakContactForce(Every(peak), contacts=(1, 8, n - 3), neighbour=2),) if system.k2 is not None else \
        (PeakContactForce(Every(peak), contacts=(1, 8, n - 2)),)
    return (ParticleVelocity(Every(every), particles=(0, 5, n - 1)), ContactForce(Every(every), contacts=(1, 8, n - 2)),
            Energy(Every(every)), Snapshot(Every(every)), PeakForce(Every(peak)), PeakKE(Every(peak))) + second


@pytest.mark.parametrize("integrator", ["rk4", "rkn4", "bm6", "verlet"])
@pytest.mark.parametrize("name", ["plane-equivalence-bcc", "dimer-equivalence"])
def test_exact_law_compiled_and_numpy_paths_agree_bit_for_bit(integrator, name):
    # BCC (local contacts at 55 degrees) and the dimer (45-degree heavy-light contacts, in-line second neighbours)
    system = _exact_batch(name)
    out = _both(system, 1500, _exact_observers(system), integrator)
    assert system.law == "exact" and np.max(out["peak_force"]) > 1.0 and np.max(out["peak_contact_force"]) > 1.0
    # energy: (2/5) n_k delta^{5/2} + KE is conserved to the scheme's error at dt = 1e-7 s
    # (measured 7e-9 bm6, 3e-8 .. 6e-8 rk4/rkn4, 8e-6 .. 1.2e-5 verlet)
    e = out["ke"] + out["pe"]
    assert np.max(np.abs(e / e[:, :1] - 1)) < (1e-4 if integrator == "verlet" else 1e-6)


@pytest.mark.parametrize("name", ["plane-equivalence-bcc", "dimer-equivalence"])
def test_exact_law_compiled_forces_equal_numpy_forces(name):
    system = _exact_batch(name)
    # the reference state touches exactly (D = sqrt(ell^2 + h^2) as the kernels compute it): no force at rest
    assert not np.any(Forces(system)(np.zeros(system.shape)))
    rng = np.random.default_rng(3)
    u = np.cumsum(rng.uniform(-1e-6, 3e-6, system.shape), axis=1)[:, ::-1].copy()  # most contacts compressed
    a, b = Forces(system), CompiledForces(system)
    assert np.array_equal(a(u), b(u))
    names = ("d", "f", "d2", "f2") if system.k2 is not None else ("d", "f")
    for name_ in names:
        assert np.array_equal(getattr(a, name_), getattr(b, name_)), name_
    assert np.count_nonzero(a.f) > a.f.size // 2 and np.array_equal(a.potential(u), b.potential(u))
    # d is the overlap D - sqrt(ell^2 + (h - du)^2), f its axial part: f = n_k d^{3/2} cos, cos = (h - du) / r
    du = u[:, :-1] - u[:, 1:]
    cos = (system.h - du) / np.sqrt(system.ell**2 + (system.h - du) ** 2)
    np.testing.assert_allclose(a.f, system.k * a.d**1.5 * cos, rtol=1e-13, atol=0)
    np.testing.assert_allclose(a.potential(u), 0.4 * np.sum(system.k * a.d**2.5, axis=1)
                               + (0.4 * np.sum(system.k2 * a.d2**2.5, axis=1) if system.k2 is not None else 0),
                               rtol=1e-13)


def _hertz_and_in_line_exact(n: int = 40):
    """One random chain (no gaps) under the Hertz law and as the exact law with ell = 0, h = D = 2R."""
    base = _batch(True, False, n)
    hertz = ChainSystem(masses=base.masses, k=base.k, delta0=0.0, v0=base.v0, k2=base.k2, delta0_2=0.0)
    exact = ChainSystem(masses=base.masses, k=base.k, delta0=0.0, v0=base.v0, k2=base.k2, delta0_2=0.0,
                        ell=0.0, h=1e-2, D=1e-2, ell2=0.0, h2=2e-2, D2=2e-2)
    return hertz, exact


@pytest.mark.parametrize("refine", [False, True])
def test_in_line_exact_law_is_the_hertz_law_to_round_off(refine):
    # ell = 0: delta = h - (h - du) = du up to the rounding of h - du (ulp(h) ~ 2e-18 m against du ~ 1e-6 m),
    # and the axial cosine is 1: the same trajectory, event refinement and peaks between samples included
    hertz, exact = _hertz_and_in_line_exact()
    obs = validate_all((ParticleVelocity(Every(5), particles=(0, 10, 39)), PeakForce(Every(1))),
                       span_of(hertz, DT, 1000))
    a = integrate(hertz, DT, 1000, obs, refine=refine)
    b = integrate(exact, DT, 1000, obs, refine=refine)
    assert np.max(a["peak_force"]) > 1.0
    # measured 4e-15 (velocity, relative to its largest), 1e-13 (peak forces, relative to the largest)
    assert np.max(np.abs(a["velocity"] - b["velocity"])) / np.max(np.abs(a["velocity"])) < 5e-14
    np.testing.assert_allclose(b["peak_force"], a["peak_force"], rtol=0, atol=1e-12 * np.max(a["peak_force"]))


def test_exact_law_arrays_are_checked():
    hertz, _ = _hertz_and_in_line_exact()
    with pytest.raises(ScenarioError, match="chain.delta0"):
        ChainSystem(masses=hertz.masses, k=hertz.k, delta0=1e-7, v0=hertz.v0, ell=0.0, h=1e-2, D=1e-2)
    with pytest.raises(ScenarioError, match="chain.h"):
        ChainSystem(masses=hertz.masses, k=hertz.k, delta0=0.0, v0=hertz.v0, ell=0.0, h=0.0, D=1e-2)
    with pytest.raises(ScenarioError, match="chain.ell2"):
        ChainSystem(masses=hertz.masses, k=hertz.k, delta0=0.0, v0=hertz.v0, k2=hertz.k2, ell=0.0, h=1e-2, D=1e-2)


@pytest.mark.parametrize("integrator", ["rk4", "verlet"])
def test_exact_law_refinement_compiled_and_numpy_agree_bit_for_bit(integrator):
    # events._scan_exact and reference_loops._overlaps: same crossings, same graded substeps
    system = _exact_batch("dimer-equivalence")
    st_ref, st_fast = {}, {}
    obs = validate_all(_exact_observers(system), span_of(system, DT, 800))
    ref = integrate(system, DT, 800, obs, integrator=integrator, kernel="numpy", refine=True, stats=st_ref)
    fast = integrate(system, DT, 800, obs, integrator=integrator, kernel="numba", refine=True, stats=st_fast)
    assert st_ref == st_fast and st_fast["steps_redone"] >= 1  # measured 25 steps redone
    for key in ref:
        assert np.array_equal(ref[key], fast[key]), key
