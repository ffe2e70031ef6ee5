"""Sen's solitary-wave shape and the asymptotic fast dynamics of the dimer chain (SPEC.md §5, (5.19)-(5.30))."""
import numpy as np
import pytest

import granlammps
from granlammps.errors import ScenarioError
from granlammps.observe import Every, Snapshot
from granlammps.scene.chain import ChainScene
from granlammps.theory import dimer_asymptotic as da
from granlammps.theory import sen

ALPHA = 0.6436


@pytest.fixture(scope="module")
def unit_chain():
    """60-bead unit chain (5.4 form: masses 1, stiffness 1) struck at bead 0 with velocity 1."""
    n = 60
    ones = np.ones(n)
    scene = ChainScene(radii=ones, masses=ones, E=ones, nu=np.zeros(n), impact_velocity=1.0, dt=0.005,
                       steps=9000, observers=(Snapshot(Every(1)),), stiffness=np.ones(n - 1))
    res = granlammps.run(scene, "chain")
    return res["time"], res["u_history"][0]


def _half_time(t, u):
    return float(np.interp(0.5, u / u.max(), t))


def test_sen_fits_the_simulated_chain(unit_chain):
    t, u = unit_chain
    delay = np.mean(np.diff([_half_time(t, u[:, b]) for b in (29, 30, 31)]))
    spec = sen.fit_sen(t, u[:, 30])
    assert spec["max_rel"] < 3e-3  # measured 2.37e-4 (rms 9.1e-5): SPEC.md's ~0.03 %
    assert spec["T"] == pytest.approx(delay, rel=4e-3)  # measured 3.4e-4
    assert spec["T"] * spec["A"] ** 0.25 == pytest.approx(sen.delay_constant(), rel=5e-3)  # measured 4.7e-4
    other = sen.fit_sen(t, u[:, 30], halved=False, delay=delay)
    assert other["max_rel"] > 0.1  # measured 0.144: the unhalved reading with T the true delay, SPEC's ~15 %


def test_sen_derivatives_are_consistent():
    z = np.linspace(-6, 6, 4001)
    S, dS, d2S = sen.sen_displacement(z, 0.7, 1.3)
    assert np.allclose(np.gradient(S, z), dS, atol=1e-5 * dS.max())
    assert np.allclose(np.gradient(dS, z), d2S, atol=1e-4 * np.abs(d2S).max())
    assert S[0] == pytest.approx(0.0, abs=1e-12) and S[-1] == pytest.approx(0.7)


def test_halved_reading_satisfies_the_equation_of_motion():
    assert sen.motion_residual(sen.delay_constant(True)) < 7e-3  # measured 7.4e-4
    assert sen.motion_residual(sen.delay_constant(False), halved=False) > 0.05  # measured 0.13


def test_oscillator_against_closed_form():
    eps, om2, F0, nu = 0.01, 2.0, 0.3, 1.7
    w = np.sqrt(om2 / eps)
    t = np.linspace(0.0, 5.0, 51)
    sol = da.integrate_oscillator(lambda s: om2, lambda s: F0 * np.sin(nu * s), eps, (0.0, 5.0), t_eval=t)
    exact = F0 / eps / (w**2 - nu**2) * (np.sin(nu * t) - nu / w * np.sin(w * t))
    assert np.max(np.abs(sol.y[0] - exact)) < 1e-7 * np.max(np.abs(exact))  # measured ~1e-10 relative


def test_slow_fields_symmetry_and_scalar_form():
    L = da.half_span(ALPHA)
    t = np.linspace(-L, L, 2001)
    f = da.slow_fields(t, ALPHA)
    assert np.allclose(f["Omega2"], f["Omega2"][::-1], rtol=0, atol=1e-13)  # even; measured 9e-16
    assert np.allclose(f["f"], -f["f"][::-1], rtol=0, atol=1e-13)  # odd; measured 1e-15
    assert np.allclose(f["s"], 0.5 * (f["u_i0"] + f["u_i2"]))
    fd = np.gradient(np.gradient(f["s"], t), t)  # measured 2.9e-5 of max |s''| off
    assert np.allclose(fd, f["s_dd"], atol=3e-4 * np.abs(f["s_dd"]).max())
    scalar = np.array([da.slow_scalar(ALPHA)(x) for x in t])  # measured 2e-16, 1.4e-14 apart
    assert np.allclose(scalar[:, 0], f["Omega2"], rtol=0, atol=1e-13)
    assert np.allclose(scalar[:, 1], f["f"], rtol=0, atol=1e-12)
    assert f["Omega2"][0] < 1e-6 * f["Omega2"].max() and abs(f["f"][0]) < 1e-12
    assert da.heavy_stiffness(ALPHA) == pytest.approx(1 + ALPHA / 2**1.5)


def test_root_refinement_changes_sign_and_stops_the_light_bead():
    roots = da.solitary_eps(ALPHA, (0.1, 0.2), n=4)
    assert len(roots) == 1  # SW6: measured 0.153529 (thesis' full simulation ~0.165)
    r = roots[0]
    assert da.fast_residual(r * (1 - 1e-3), ALPHA) * da.fast_residual(r * (1 + 1e-3), ALPHA) < 0
    at, off = da.fast_response(r, ALPHA), da.fast_response(0.12, ALPHA)
    assert abs(at["v_late"]) < 1e-4 * abs(off["v_late"])  # measured 2e-7 relative
    assert abs(at["u_late"]) < 1e-4 * abs(off["u_late"])  # odd response: back at rest, undisplaced


def test_fast_residual_scales_with_amplitude():
    # Hertz scaling: the residual is linear in the amplitude, so the roots do not depend on it
    ratio = da.fast_residual(0.1, ALPHA, amplitude=1e-3) / da.fast_residual(0.1, ALPHA)
    assert ratio == pytest.approx(1e-3, rel=1e-6)  # measured 1e-3 to 3e-12


@pytest.mark.parametrize("call, field", [
    (lambda: da.fast_residual(0.0, ALPHA), "dimer.eps"),
    (lambda: da.fast_residual(1.5, ALPHA), "dimer.eps"),
    (lambda: da.fast_residual(0.1, -1.0), "dimer.alpha"),
    (lambda: da.fast_residual(0.1, ALPHA, amplitude=0.0), "dimer.amplitude"),
    (lambda: da.solitary_eps(ALPHA, (0.2, 0.1)), "dimer.eps_range"),
    (lambda: da.scan_eps(ALPHA, (0.1, 0.2), n=1), "dimer.n_scan"),
    (lambda: sen.sen_displacement(0.0, -1.0, 1.0), "sen.amplitude"),
    (lambda: sen.sen_displacement(0.0, 1.0, 0.0), "sen.delay"),
    (lambda: sen.fit_sen(np.arange(10.0), np.ones(9)), "sen.fit.history"),
    (lambda: sen.fit_sen(np.arange(10.0), np.zeros(10)), "sen.fit.u"),
])
def test_refused_inputs(call, field):
    with pytest.raises(ScenarioError, match=field):
        call()
