"""``dimer-sw-example`` and ``dimer-long-decay``: single runs of the nonlocal dimer chain (SPEC.md §5).

The chain (5.4) of :mod:`granlammps.scene.dimer` (sizes ``inputs/dimer.toml``), non-dimensional:
u in R1, time tau, forces in K1 R1^(3/2) (a heavy-heavy contact force is (u_i - u_{i+2})^(3/2)).

* ``dimer-sw-example`` (Fig. 5.3): heavy and light velocity histories of a 100-bead chain at
  eps = 0.0525 (a solitary wave at alpha = 0.6436).
* ``dimer-long-decay`` (Fig. 5.5): the peak force of every heavy-heavy contact along a 3551-bead chain
  for eps = 0.095 and 0.3: the leading wave decays, then nearly plateaus.
"""
from __future__ import annotations

import numpy as np

from granlammps import run
from granlammps.analysis.drift import energy_drift
from granlammps.analysis.runlength import extend_until_reached, wave_passed
from granlammps.observe import Energy, Every, ParticleVelocity, PeakContactForce
from granlammps.plots import new_figure
from granlammps.reproduce import Context, Report, register
from granlammps.scene.dimer import dimer_scene, heavy_contacts
from granlammps.scene.files import sizes

FAMILY = "dimer"
UNITS_NOTE = ("non-dimensional (5.4): u in R1, time tau, forces in K1 R1^1.5 (heavy-heavy contact force "
              "(u_i - u_{i+2})^1.5)")


@register("dimer-sw-example")
def dimer_sw_example(ctx: Context) -> Report:
    sz = sizes(FAMILY, ctx.mode, "dimer-sw-example")
    beads = tuple(sz["beads"])
    obs = (ParticleVelocity(Every(10), particles=beads), Energy(Every(10)))
    scene = dimer_scene(sz["eps"], sz["alpha"], sz["n"], sz["v0"], sz["duration"], observers=obs)
    res = run(scene, "chain")
    v = np.asarray(res["velocity"][0])
    t = np.asarray(res["time"])
    values = {"eps": sz["eps"], "alpha": sz["alpha"], "beads": list(beads), "energy_rel_drift": energy_drift(res),
              "peak_velocity": {str(b): float(v[:, j].max()) for j, b in enumerate(beads)},
              "peak_time": {str(b): float(t[np.argmax(v[:, j])]) for j, b in enumerate(beads)}}
    fig, axes = new_figure(1, 2, width=7.0, height=3.0)
    for ax, pick, kind in zip(axes, (slice(0, None, 2), slice(1, None, 2)), ("heavy", "light")):
        for j, b in list(enumerate(beads))[pick]:
            ax.plot(t, v[:, j] / sz["v0"], lw=0.8, label=f"bead {b}")
        ax.set_title(f"{kind} beads, eps = {sz['eps']}, alpha = {sz['alpha']}", fontsize=9)
        ax.set_ylabel("v / v0")
        ax.legend(fontsize=7)
    axes[-1].set_xlabel("tau")
    fig.tight_layout()
    notes = [f"{sz['n']}-bead chain (5.4), bead 0 struck at v0 = {sz['v0']} (non-dimensional); dt {scene.dt:.4g} "
             "tau from the dt rule", UNITS_NOTE]
    return Report(values=values, results={"chain": res}, figures={"dimer-sw-example": fig}, engine="chain",
                  notes=notes, thesis={"eps": 0.0525})


@register("dimer-long-decay")
def dimer_long_decay(ctx: Context) -> Report:
    sz = sizes(FAMILY, ctx.mode, "dimer-long-decay")
    n = sz["n"]
    contacts = heavy_contacts(0, (n - 2) // 2)
    values = {k: {} for k in ("amplitude_ratio_end_to_start", "decay_rate_first_third", "decay_rate_last_third",
                              "energy_rel_drift")}
    curves, results = {}, {}
    for eps in map(float, sz["eps"]):
        x = np.asarray(contacts, float)
        first, last = _window(x, sz["skip_beads"])
        res = _long_run(ctx, sz, eps, contacts, last[-1])
        key = f"{eps:g}"
        F = np.asarray(res["peak_contact_force"][0])
        values["amplitude_ratio_end_to_start"][key] = float(F[last[-1]] / F[first[0]])
        third = max(3, len(first) // 3)
        for name, sel in (("decay_rate_first_third", first[:third]), ("decay_rate_last_third", last[-third:])):
            values[name][key] = float(-np.polyfit(x[sel], np.log(F[sel]), 1)[0])
        values["energy_rel_drift"][key] = energy_drift(res)
        curves[key], results[f"eps{key}"] = (x, F), res
    fig, axes = new_figure(1, 1, width=6.0, height=3.4)
    for key, (x, F) in curves.items():
        axes[0].semilogy(x, F, lw=0.8, label=f"eps = {key}")
    axes[0].set_xlabel("heavy bead i (contact i-(i+2))")
    axes[0].set_ylabel("peak heavy-heavy force [K1 R1^1.5]")
    axes[0].set_title(f"{n}-bead dimer chain, alpha = {sz['alpha']}", fontsize=9)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    notes = [UNITS_NOTE, f"start: the contact at bead {sz['skip_beads']} (the wave has formed), end: the last "
             f"contact {sz['skip_beads']} beads before the free end; decay rates: slope of -ln F per bead over "
             "the first and the last third of that stretch"]
    return Report(values=values, results=results, figures={"dimer-long-decay": fig}, engine="chain", notes=notes,
                  thesis={"behaviour": "amplitude decays, then nearly plateaus"})


def _long_run(ctx: Context, sz: dict, eps: float, contacts: tuple, end: int):
    """The long chain of ``eps``, run until its leading wave has passed the end contact (index ``end``)."""
    obs = (PeakContactForce(Every(1), contacts=contacts, neighbour=2), Energy(Every(1000)))

    def run_for(duration: float):
        return run(dimer_scene(eps, sz["alpha"], sz["n"], sz["v0"], duration, observers=obs,
                               name=f"dimer-long-eps{eps:g}"), "chain")

    def needed(res, duration: float):
        F, T = res["peak_contact_force"][0], res["peak_contact_force_time"][0]
        return None if wave_passed(F[-1], F[end], T[-1], duration) else 1.6 * duration

    key = f"{eps!r}|{sorted(sz.items())!r}"
    return ctx.cached(f"dimer-long-eps{eps:g}", lambda: extend_until_reached(run_for, sz["duration"], needed,
                                                                             max_extensions=6).result, key=key)


def _window(x: np.ndarray, skip: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the contacts from bead ``skip`` on and of those ending ``skip`` beads before the far end
    (the same stretch, returned twice for readability at the call)."""
    sel = np.flatnonzero((x >= skip) & (x <= x[-1] - skip))
    return sel, sel
