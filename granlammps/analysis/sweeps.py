"""Frequency sweeps of a driven structure: amplitude of a history, the peak with automatic refinement, jump side.

Pure functions on numbers and arrays (SPEC.md §6, the beam sweeps): frequencies in Hz, amplitudes in
the units of the history given (the beam reproductions pass the normalised deflection d-bar).

* :func:`steady_amplitude`: half the peak-to-peak of a history over ``t >= start``.
* :func:`peak`: the sampled maximum of a response curve.
* :func:`refinement`: the new frequencies of a finer grid about the current peak.
* :func:`refined_peak`: a whole sweep: a coarse grid, extended while the peak sits on its edge, then
  refined about the peak with each finer step in turn; ``evaluate`` computes the amplitudes of a
  batch of frequencies (one run each, in any order or in parallel: the caller decides).
* :func:`side_slopes`, :func:`jump_side`: on which side of the peak the response curve drops sharply
  (the jump phenomenon of a hardening or softening oscillator).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from granlammps.errors import require

#: frequencies closer than this [Hz] are the same grid point
SAME_HZ = 1e-9


def steady_amplitude(time, x, start: float = 0.0) -> float:
    """Half the peak-to-peak ``(max x - min x) / 2`` over the samples with ``time >= start`` (units of x).

    For a history that oscillates about zero this is its largest |x| (the envelope maximum, which
    for an undamped system driven from rest includes the beats); a static offset does not count.
    """
    time, x = np.asarray(time, float), np.asarray(x, float)
    require(time.shape == x.shape and time.ndim == 1, "x", f"a history of the same shape as time {time.shape}",
            x.shape)
    sel = time >= start
    require(int(sel.sum()) >= 2, "start", f"<= {time[-2] if time.size > 1 else None} (two samples at least)",
            start)
    return float(0.5 * (x[sel].max() - x[sel].min()))


def _curve(freqs, amps) -> tuple[np.ndarray, np.ndarray]:
    f, a = np.asarray(freqs, float).ravel(), np.asarray(amps, float).ravel()
    require(f.size == a.size and f.size >= 1, "amps", f"one amplitude per frequency ({f.size})", a.size)
    require(bool(np.all(np.isfinite(f)) and np.all(np.isfinite(a))), "amps", "finite numbers", None)
    order = np.argsort(f, kind="stable")
    return f[order], a[order]


def peak(freqs, amps) -> tuple[float, float]:
    """``(f, a)`` of the largest sampled amplitude (the lowest such frequency on ties)."""
    f, a = _curve(freqs, amps)
    i = int(np.argmax(a))
    return float(f[i]), float(a[i])


def refinement(freqs, amps, step: float, half_width: float) -> np.ndarray:
    """Frequencies [Hz] of a grid of ``step`` over ``[f* - half_width, f* + half_width]`` about the
    sampled peak ``f*``, those already in ``freqs`` left out (sorted, rounded to 1e-9 Hz)."""
    require(bool(np.isfinite(step)) and step > 0, "step", "a positive frequency step [Hz]", step)
    require(bool(np.isfinite(half_width)) and half_width >= step, "half_width", f">= step ({step}) [Hz]",
            half_width)
    f, _ = _curve(freqs, amps)
    centre, _ = peak(freqs, amps)
    m = int(np.floor(half_width / step + 1e-9))
    grid = np.round(centre + step * np.arange(-m, m + 1), 9)
    new = grid[np.min(np.abs(grid[:, None] - f[None, :]), axis=1) > SAME_HZ]
    return np.sort(new)


def refined_peak(evaluate: Callable[[np.ndarray], np.ndarray], grid, steps=(), max_extend: int = 4,
                 floor: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A sweep: ``evaluate(frequencies) -> amplitudes`` on ``grid`` (uniform, step h0 = its spacing),
    then, while the peak lies on an end of the grid (at most ``max_extend`` times, never below
    ``floor`` Hz), one more point of h0 beyond it; then for each ``step`` in ``steps`` (finer and
    finer) the points of :func:`refinement` with half-width the previous step.  Returns all
    ``(frequencies, amplitudes)`` evaluated, sorted by frequency.  ``evaluate`` gets only new frequencies.
    """
    grid = np.round(np.asarray(grid, float).ravel(), 9)
    require(grid.size >= 2 and bool(np.all(np.diff(grid) > 0)), "grid", "at least two increasing frequencies",
            grid.tolist()[:4])
    h0 = float(grid[1] - grid[0])
    f, a = grid, np.asarray(evaluate(grid), float)
    for _ in range(max_extend):
        i = int(np.argmax(a))
        beyond = f[0] - h0 if i == 0 else f[-1] + h0 if i == f.size - 1 else None
        if beyond is None or beyond <= floor:
            break
        new = np.round(np.array([beyond]), 9)
        f, a = _curve(np.append(f, new), np.append(a, evaluate(new)))
    previous = h0
    for step in steps:
        require(0 < step < previous, "steps", f"decreasing positive steps below {previous} Hz", step)
        new = refinement(f, a, step, previous)
        if new.size:
            f, a = _curve(np.append(f, new), np.append(a, evaluate(new)))
        previous = step
    return _curve(f, a)


def side_slopes(freqs, amps) -> tuple[float, float]:
    """Steepest rise towards the peak from the left and steepest fall after it on the right, per Hz
    and relative to the peak amplitude: ``(max (a[i+1] - a[i]) / df, max (a[i] - a[i+1]) / df) / a*``
    over neighbouring samples left and right of the sampled peak [1/Hz] (0 where a side is empty)."""
    f, a = _curve(freqs, amps)
    i = int(np.argmax(a))
    require(a[i] > 0, "amps", "a positive peak amplitude", float(a[i]))
    slope = np.diff(a) / np.diff(f)
    left = float(slope[:i].max()) if i > 0 else 0.0
    right = float(-slope[i:].min()) if i < f.size - 1 else 0.0
    return left / a[i], right / a[i]


def jump_side(freqs, amps) -> str:
    """"right" if the response curve falls more steeply after its peak than it rises before it
    (:func:`side_slopes`), else "left": where a hardening (right) or softening (left) resonance jumps."""
    left, right = side_slopes(freqs, amps)
    return "right" if right > left else "left"
