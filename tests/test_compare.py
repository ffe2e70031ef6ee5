"""Comparisons of two runs (granlammps.analysis.compare) on constructed pulses."""
import numpy as np
import pytest

from granlammps.analysis.compare import max_rel_diff, pulse_diffs


def test_max_rel_diff_is_relative_to_the_reference_maximum():
    ref = np.array([[0.0, 2.0], [-4.0, 1.0]])
    assert max_rel_diff(ref + np.array([[0.0, 0.1], [0.0, -0.2]]), ref) == pytest.approx(0.05, rel=1e-14)
    assert max_rel_diff(ref, ref) == 0.0


def _pulses(t, layers, speed, amp, width=3e-6):
    arrival = 1e-5 + np.asarray(layers, float) / speed  # depth in layers, speed in layers/s
    return amp * np.exp(-(((t[:, None] - arrival[None, :]) / width) ** 2))


def test_pulse_diffs_recover_a_speed_offset_and_a_peak_ratio():
    t = np.arange(0.0, 4e-4, 2.5e-7)
    layers = [0, 5, 10, 15, 20, 25, 30, 35]
    ref = _pulses(t, layers, 1.0e5, 1.0)
    faster = _pulses(t, layers, 1.01e5, 1.02)
    speed, peak = pulse_diffs(t, faster, ref, layers)
    assert speed == pytest.approx(0.01, rel=1e-3)
    assert peak == pytest.approx(0.02, rel=1e-3)


def test_pulse_diffs_need_two_complete_pulses():
    t = np.arange(0.0, 1e-4, 2.5e-7)
    layers = [0, 10, 20, 30]
    ref = _pulses(t, layers, 1.0e5, 1.0)  # pulses beyond layer 10 arrive after 95 % of the run
    assert np.isnan(pulse_diffs(t, ref, ref, layers)).all()
