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
from granlammps.plots import THESIS_STYLE, finish, new_figure, thesis_points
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
    res = run(scene, "chain", progress=ctx.progress)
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
        ax.set_ylabel("v / v0 (normalised)")
        ax.set_xlabel("tau (non-dimensional)")
        ax.legend(fontsize=7)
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
    axes[0].set_xlabel("heavy bead i, contact i-(i+2) (bead index, non-dimensional)")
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
                               name=f"dimer-long-eps{eps:g}"), "chain", progress=ctx.progress)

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


def _travelling_wave(sz: dict, eps: float, alpha: float, v0: float):
    """One chain (5.4) at (eps, alpha, v0): (speed [beads/tau] over the window, mean heavy-heavy peak force
    there, support width [beads] of the heavy strain pulse (u_i - u_{i+2})/2 at the window's middle contact,
    energy drift)."""
    from scipy.integrate import cumulative_trapezoid

    from granlammps.analysis.pulses import strain_width

    lo, hi = sz["window_beads"]
    mid = (lo + hi) // 4 * 2
    contacts = heavy_contacts(lo, (hi - lo) // 2)
    obs = (ParticleVelocity(Every(1), particles=(mid, mid + 2)), PeakContactForce(Every(1), contacts=contacts,
                                                                                   neighbour=2), Energy(Every(100)))
    scene = dimer_scene(eps, alpha, sz["n"], v0, sz["duration"], observers=obs, name=f"dimer-wave-eps{eps:g}")
    res = run(scene, "chain")
    x = np.asarray(contacts, float)
    T, F = np.asarray(res["peak_contact_force_time"][0]), np.asarray(res["peak_contact_force"][0])
    speed = float(1.0 / np.polyfit(x, T, 1)[0])
    t = np.asarray(res["velocity_time"])
    u = cumulative_trapezoid(np.asarray(res["velocity"][0]), t, axis=0, initial=0.0)
    strain = np.maximum(u[:, 0] - u[:, 1], 0.0) / 2.0  # per bead spacing a (heavy beads are 2 apart)
    width = strain_width(speed * t, strain)
    return speed, float(F.mean()), width, energy_drift(res)


@register("dimer-wave-width")
def dimer_wave_width(ctx: Context) -> Report:
    """Width of the leading wave against the quasi-continuum (5.18), at the eps of the sizes file, each at the
    alpha of the Q = 0 curve (the curve (5.18) belongs to) and at the largest realisable alpha."""
    from granlammps.theory.dimer_qc import q_zero_alpha, width_over_a

    sz = sizes(FAMILY, ctx.mode, "dimer-wave-width")
    values = {k: {} for k in ("width_over_a_sim", "width_over_a_theory", "alpha", "speed_beads_per_tau",
                              "energy_rel_drift")}
    for eps in map(float, sz["eps"]):
        for tag, alpha in (("q0", float(q_zero_alpha(eps))), ("alpha_max", sz["alpha_max"])):
            key = f"{eps:g}" if tag == "q0" else f"{eps:g}@alpha_max"
            speed, _, width, drift = _travelling_wave(sz, eps, alpha, sz["v0"])
            values["width_over_a_sim"][key] = width
            values["width_over_a_theory"][key] = float(width_over_a(eps))
            values["alpha"][key], values["speed_beads_per_tau"][key] = alpha, speed
            values["energy_rel_drift"][key] = drift
    e = np.linspace(0.01, 1.0, 200)
    fig, axes = new_figure(1, 1, width=5.5, height=3.6)
    axes[0].plot(e, width_over_a(e), label="(5.18) on Q = 0")
    for key, w in values["width_over_a_sim"].items():
        eps = float(key.split("@")[0])
        axes[0].plot(eps, w, "o" if "@" not in key else "s", ms=5,
                     label=f"chain, eps {eps:g}, alpha {values['alpha'][key]:.3g}")
    w1 = float(width_over_a(1.0))
    thesis_points(axes[0], 1.0, w1, f"eps = 1, Nesterenko's five diameters (w/a = {w1:.2f})")
    axes[0].set_xlabel("eps = m2/m1 (non-dimensional)")
    axes[0].set_ylabel("w / a (normalised, a = bead spacing)")
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    notes = [UNITS_NOTE, "width: support of the cos^4 pulse from the second moment of the heavy strain "
             "(u_i - u_{i+2})/2 at one contact over time, times the measured speed (granlammps.analysis.pulses."
             "strain_width); a = one bead spacing", "alpha: on Q = 0 where (5.18) holds (at eps = 0.7 that is "
             f"{q_zero_alpha(0.7):.2f}, above any material pair's alpha_max ~ 1.287, run as a model chain) and at "
             f"alpha = {sz['alpha_max']}"]
    return Report(values=values, figures={"dimer-wave-width": fig}, engine="chain+theory", notes=notes,
                  thesis={"width_over_a_eps1": float(width_over_a(1.0))})


@register("dimer-speed-force")
def dimer_speed_force(ctx: Context) -> Report:
    """Wave speed against heavy-heavy force amplitude at eps = 0.165 on the Q = 0 curve, simulated for several
    impact velocities, against the quasi-continuum B(eps) relation (5.16, 5.17)."""
    from granlammps.theory.dimer_qc import q_zero_alpha, speed_of_amplitude, time_scale

    sz = sizes(FAMILY, ctx.mode, "dimer-speed-force")
    eps = float(sz["eps"])
    alpha = float(q_zero_alpha(eps))
    rows = [_travelling_wave(sz, eps, alpha, float(v)) for v in sz["impact_velocities"]]
    speed, force = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
    strain = force ** (2.0 / 3.0) / 2.0  # (2 a B)^{3/2} = F with a = 1 bead spacing
    theory = speed_of_amplitude(eps, strain) * time_scale(eps, 1.0)  # beads per tau
    slope = float(np.polyfit(np.log(force), np.log(speed), 1)[0])
    values = {"eps": eps, "alpha": alpha, "impact_velocities": list(sz["impact_velocities"]),
              "speed_beads_per_tau": speed.tolist(), "force_amplitude": force.tolist(),
              "speed_theory_beads_per_tau": theory.tolist(), "speed_sim_over_theory": (speed / theory).tolist(),
              "exponent": slope}
    fig, axes = new_figure(1, 1, width=5.5, height=3.6)
    axes[0].loglog(force, speed, "o", label="chain (5.4)")
    f = np.geomspace(force.min(), force.max(), 50)
    axes[0].loglog(f, speed_of_amplitude(eps, f ** (2 / 3) / 2) * time_scale(eps, 1.0), label="quasi-continuum")
    _slope_guide(axes[0], f, force, speed, 1 / 6, "V ~ F^1/6")
    finish(axes[0], "heavy-heavy force amplitude [K1 R1^1.5]", "speed [beads / tau]",
           f"eps = {eps}, alpha = {alpha:.4f} (Q = 0)")
    fig.tight_layout()
    notes = [UNITS_NOTE, "strain from force: the heavy-heavy contact carries (2 a B)^{3/2} (a = one bead spacing, "
             "granlammps.theory.dimer_qc.contact_force_amplitudes); speed of the theory in beads per tau: "
             "V(B) in the time of (5.15) times its time scale", "alpha on the Q = 0 curve, where (5.16-5.17) hold"]
    return Report(values=values, figures={"dimer-speed-force": fig}, engine="chain+theory", notes=notes,
                  thesis={"exponent": 1 / 6})


def _slope_guide(ax, f: np.ndarray, force: np.ndarray, speed: np.ndarray, exponent: float, label: str):
    """A thesis power law speed ~ force^exponent on the log-log ``ax`` over the forces ``f``, through the
    geometric means of the simulated (force, speed) (figure only: a guide of the slope, not a fit)."""
    f0, v0 = np.exp(np.mean(np.log(force))), np.exp(np.mean(np.log(speed)))
    ax.loglog(f, v0 * (f / f0) ** exponent, label=f"thesis: {label}", **THESIS_STYLE)
