"""Figure functions: each takes arrays (SI units) and an optional ``ax``, returns the axes."""
from __future__ import annotations

import numpy as np


def _axes(ax):
    if ax is None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 4))
    return ax


def new_figure(ncols: int = 1, nrows: int = 1, width: float = 7.0, height: float = 4.0):
    """A figure with a grid of axes (Agg backend, no screen needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows), squeeze=False)
    return fig, axes.ravel()


def velocity_histories(time, lines, markers=None, beads=(), ax=None, line_label="chain engine", marker_label="LAMMPS"):
    """Bead velocities [m/s] against time [ms]: ``lines`` (T, nb) as lines, ``markers`` as dots."""
    ax = _axes(ax)
    t_ms = np.asarray(time) * 1e3
    step = max(1, len(t_ms) // 80)
    for j, bead in enumerate(beads):
        (line,) = ax.plot(t_ms, lines[:, j], lw=1.2, label=f"bead {bead} ({line_label})" if j == 0 else f"bead {bead}")
        if markers is not None:
            ax.plot(t_ms[::step], markers[::step, j], "o", ms=3, mfc="none", color=line.get_color(),
                    label=marker_label if j == 0 else None)
    ax.set_xlabel("time t [ms]")
    ax.set_ylabel("bead velocity v [m/s]")
    ax.legend(fontsize=7, ncol=2)
    return ax


def energy_error(time, series: dict, ax=None):
    """Relative energy error |E(t) - E(0)|/E(0) per engine against time [ms] (log y)."""
    ax = _axes(ax)
    for label, energy in series.items():
        err = np.abs(energy - energy[0]) / energy[0]
        ax.semilogy(np.asarray(time) * 1e3, np.maximum(err, 1e-17), label=label)
    ax.set_xlabel("time t [ms]")
    ax.set_ylabel("|E(t) - E(0)| / E(0)")
    ax.legend(fontsize=8)
    return ax


def peak_force_profile(x, profiles: dict, ax=None, ylabel="peak total force F_m [N]"):
    """Peak force per bead against position x [m] for several labelled profiles."""
    ax = _axes(ax)
    for label, (fm, style) in profiles.items():
        ax.plot(x, fm, style, ms=3, label=label)
    ax.set_xlabel("bead position x [m]")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    return ax


def decay_profiles(x, profiles: dict, fits: dict | None = None, ax=None, loglog=False,
                   ylabel="F_m / F0"):
    """Normalised peak profiles against distance x [m] from the interface (log y; log x if ``loglog``).

    ``profiles``: label -> (N,) array; ``fits``: label -> DecayFit (regime I dashed, II dotted).
    """
    ax = _axes(ax)
    x = np.asarray(x)
    pos = x > 0
    for label, prof in profiles.items():
        (line,) = ax.plot(x[pos], np.asarray(prof)[pos], lw=1, label=label)
        fit = (fits or {}).get(label)
        if fit is not None:
            xi = np.linspace(max(fit.x_start, 1e-3), fit.x_break, 50)
            ax.plot(xi, fit.curve_I(xi), "--", color=line.get_color(), lw=1)
            if fit.regime2:
                xj = np.linspace(fit.x_break, fit.x_end, 50)
                ax.plot(xj, fit.curve_II(xj), ":", color=line.get_color(), lw=1.5)
    ax.set_yscale("log")
    if loglog:
        ax.set_xscale("log")
    ax.set_xlabel("distance from the interface x [m]")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7, ncol=2)
    return ax


def series(xs: dict, ys: dict, ax=None, xlabel="", ylabel="", style="o-", logy=False):
    """Several labelled (x, y) series; ``xs`` and ``ys`` keyed alike."""
    ax = _axes(ax)
    for label in ys:
        ax.plot(xs[label], ys[label], style, ms=4, lw=1, label=label)
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    return ax


def finish(ax, xlabel: str, ylabel: str, title: str | None = None, legend: bool = True, fontsize: int = 8):
    """Label an axes (units in the labels), title it in a small font and add its legend."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=fontsize + 1)
    if legend:
        ax.legend(fontsize=fontsize)


#: style of every thesis statement drawn on a figure (grey, dashed), so that ours and the thesis' read apart
THESIS_STYLE = {"color": "0.45", "ls": "--", "lw": 1.0}


def thesis_value(ax, value: float, label: str, axis: str = "y", band: float | None = None):
    """Draw a thesis statement on ``ax``: a dashed line at ``value`` (horizontal for ``axis="y"``, vertical
    for "x"), labelled "thesis: <label>", with an optional shaded band of half-width ``band`` (the
    statement's stated or read-off uncertainty).  Returns the line."""
    line = (ax.axhline if axis == "y" else ax.axvline)(value, label=f"thesis: {label}", **THESIS_STYLE)
    if band is not None:
        span = ax.axhspan if axis == "y" else ax.axvspan
        span(value - band, value + band, color=THESIS_STYLE["color"], alpha=0.15, lw=0)
    return line


def thesis_points(ax, x, y, label: str):
    """Thesis values read off a figure or table, as open grey diamonds labelled "thesis: <label>"."""
    return ax.plot(x, y, "D", mfc="none", mec=THESIS_STYLE["color"], ms=6, label=f"thesis: {label}")[0]
