"""Running peaks sampled every k steps, with parabolic refinement."""
import numpy as np

from granlammps.observe.peaks import RunningPeak


def _pulse(t, t0, width):
    return np.cos(np.clip((t - t0) / width, -np.pi / 2, np.pi / 2)) ** 6  # Hertz-like pulse, peak 1 at t0


def test_refined_peak_beats_plain_sampling():
    t0 = np.array([3.1234, 5.55, 7.9])
    width = 1.0
    dt = 0.05  # 1/60 of the pulse width, as for 20-step sampling of a Hertz pulse at dt = t_c/1200
    plain, refined = RunningPeak(3, refine=False), RunningPeak(3)
    for t in np.arange(0, 12, dt):
        y = _pulse(t, t0, width)
        plain.update(y, t)
        refined.update(y, t)
    err_plain = np.max(np.abs(plain.value - 1))
    err_refined = np.max(np.abs(refined.value - 1))
    # plain sampling misses up to (1/8) dt^2 |F''| = (1/8)(2.5e-3)(6) = 1.9e-3; the parabola leaves
    # the quartic term, ~ (9/2) dt^4 = 3e-5
    assert err_plain > 1e-4
    assert err_refined < err_plain / 20
    assert np.max(np.abs(refined.time - t0)) < 0.05 * dt and np.max(np.abs(plain.time - t0)) <= dt / 2


def test_exact_maximum_when_sampled_every_step():
    rng = np.random.default_rng(0)
    ys = rng.random((50, 4))
    peak = RunningPeak(4, refine=False)
    for k, y in enumerate(ys):
        peak.update(y, float(k))
    assert np.array_equal(peak.value, ys.max(axis=0))
    assert np.array_equal(peak.time, ys.argmax(axis=0).astype(float))


def test_peak_time_is_the_first_time_the_peak_is_reached():
    # a sphere the wave never reaches keeps time 0; a flat top keeps the time it was first reached
    peak = RunningPeak(2, refine=False)
    for t, y in ((0.0, (0.0, 0.0)), (1.0, (0.0, 2.0)), (2.0, (0.0, 2.0)), (3.0, (0.0, 1.0))):
        peak.update(np.array(y), t)
    assert list(peak.value) == [0.0, 2.0] and list(peak.time) == [0.0, 1.0]
