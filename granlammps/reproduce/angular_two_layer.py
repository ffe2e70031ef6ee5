"""``angular-two-layer``: the two-layer model (4.24), (4.27) vs LAMMPS; q and r (Figs. 4.11, 4.12, Table 4.1).

Two periodic rows of steel spheres (R = 5 mm, two per row), the upper one
struck at v_p0 = 1 m/s, theta = 60 deg.  The ODEs are solved with SciPy
(DOP853) from (4.28); the same system runs in LAMMPS; the iteration
(4.29, 4.30) is driven by either, for both readings of how later iterations
set v̇(0) (see :mod:`granlammps.theory.two_layer`).
"""
from __future__ import annotations

import math

import numpy as np

from granlammps.engines import run_packing
from granlammps.physics.materials import STEEL
from granlammps.observe.observables import Observables
from granlammps.scene.packing import Impact, PackingScene
from granlammps.build.packings import hexagonal_2d
from granlammps.theory import planar, two_layer
from granlammps.reproduce import Context, Report, register
from granlammps.reproduce.angular import shear_study
from granlammps.reproduce.plane_waves import R, drifts

THETA, V_P0 = 60.0, 1.0
CONFIG = {"quick": dict(dt=5e-9, every=4), "full": dict(dt=1e-9, every=10)}


def _scales():
    s = STEEL
    beta = planar.time_scale(s.E, s.nu, R, s.rho)
    return beta, R / beta  # time [s], velocity [m/s] units


class LammpsTwoLayer:
    """Two-layer collisions in LAMMPS; velocities in the non-dimensional units of the ODEs."""

    def __init__(self, ctx: Context):
        self.ctx, self.cfg = ctx, CONFIG[ctx.mode]
        self.beta, self.vs = _scales()
        self.runs = []

    def run(self, du0: float, dv0: float):
        """One collision from u̇(0) = du0, v̇(0) = dv0; returns (time [nd], u̇ [nd], v̇ [nd], result)."""
        pk = hexagonal_2d(2, R=R)
        speed = math.hypot(du0, dv0) * self.vs
        theta = math.degrees(math.atan2(dv0, du0))
        t_sep = two_layer.collide(du0, dv0).t_separation * self.beta
        obs = Observables(every=self.cfg["every"], layer_velocities=(0, 1), layer_contacts=(0,), energy=True,
                          momentum=True)
        scene = PackingScene.timed(pk, Impact("planar", speed, theta), 1.3 * t_sep, self.cfg["dt"],
                                   observables=obs, name=f"two-layer-{len(self.runs)}")
        workdir = self.ctx.out / f"lammps-two-layer-{len(self.runs)}"
        res = self.ctx.cached(f"two-layer-{len(self.runs)}", key=scene.fingerprint(),
                              compute=lambda: run_packing(scene, comm=self.ctx.comm, workdir=workdir))
        self.runs.append(res)
        lv = res["layer_velocity"][0]
        du = (lv[:, 0, 0] - lv[:, 1, 0]) / self.vs
        dv = ((lv[:, 0] - lv[:, 1]) @ pk.propagation) / self.vs
        return res["time"] / self.beta, du, dv, res

    def du_final(self, du0: float, dv0: float) -> float:
        """u̇ after separation (the run's last sample, contacts open)."""
        _, du, _, res = self.run(du0, dv0)
        force = res["layer_contact_force"][0][:, 0].sum(axis=1)
        if force[-1] != 0.0:
            raise RuntimeError("two-layer LAMMPS run ended before the contacts separated")
        return float(du[-1])


@register("angular-two-layer")
def angular_two_layer(ctx: Context) -> Report:
    beta, vs = _scales()
    v0 = V_P0 / vs
    th = math.radians(THETA)
    values = {"theta_deg": THETA, "v_p0_nondim": v0}
    for model, tag in (("4.27", "ode427"), ("4.24", "ode424")):
        for reading in two_layer.NORMAL_READINGS:
            it = two_layer.iterate(v0, THETA, R, 3, model, reading)
            suffix = "" if reading == "kept" else "_rescaled"
            values[f"q_{tag}{suffix}"], values[f"r_{tag}_per_m{suffix}"] = it["q"], it["r_per_m"]
    lmp = LammpsTwoLayer(ctx)
    for reading in two_layer.NORMAL_READINGS:
        it = two_layer.iterate(v0, THETA, R, 3, normal=reading, collide_fn=lmp.du_final)
        suffix = "" if reading == "kept" else "_rescaled"
        values[f"q_two_layer_lammps{suffix}"], values[f"r_two_layer_lammps_per_m{suffix}"] = it["q"], it["r_per_m"]
    # histories of the first collision
    t_l, du_l, dv_l, res = lmp.run(v0 * math.cos(th), v0 * math.sin(th))
    ode = {m: two_layer.collide(v0 * math.cos(th), v0 * math.sin(th), m, t_out=t_l) for m in two_layer.MODELS}
    n = ode["4.24"].t.size
    diff = max(np.max(np.abs(du_l[:n] - ode["4.24"].y[2])) / np.max(np.abs(ode["4.24"].y[2])),
               np.max(np.abs(dv_l[:n] - ode["4.24"].y[3])) / np.max(np.abs(ode["4.24"].y[3])))
    n7 = ode["4.27"].t.size
    diff427 = max(np.max(np.abs(du_l[:n7] - ode["4.27"].y[2])) / np.max(np.abs(ode["4.24"].y[2])),
                  np.max(np.abs(dv_l[:n7] - ode["4.27"].y[3])) / np.max(np.abs(ode["4.24"].y[3])))
    values["ode_vs_lammps_max_rel_diff"] = float(diff)
    values["ode427_vs_lammps_max_rel_diff"] = float(diff427)
    full, peaks, reg, r1, h = shear_study(ctx)
    values["r_full_sim_per_m"] = r1
    values["r_full_sim_layers"] = list(reg["r1"])
    e, p = zip(*(drifts(r) for r in lmp.runs))
    values["energy_rel_drift"] = max(max(e), full.energy_rel_drift)
    values["momentum_rel_drift"] = max(max(p), full.momentum_rel_drift)
    from granlammps.plots import new_figure

    fig, axes = new_figure(2, 1, width=4.6, height=3.6)
    for ax, k, lab in ((axes[0], 2, "relative x-velocity u'"), (axes[1], 3, "relative y-velocity v'")):
        ax.plot(t_l, (du_l, dv_l)[k - 2] / v0, "k.", ms=2, label="LAMMPS two-layer")
        ax.plot(ode["4.24"].t, ode["4.24"].y[k] / v0, "-", label="ODE (4.24)")
        ax.plot(ode["4.27"].t, ode["4.27"].y[k] / v0, "--", label="ODE (4.27)")
        ax.set_xlabel(r"time $t/\beta$")
        ax.set_ylabel(f"{lab} / v_p0")
        ax.legend(fontsize=7)
    axes[0].set_title("Fig. 4.11")
    axes[1].set_title("Fig. 4.12")
    fig.suptitle(f"two-layer model, theta = {THETA:g} deg, v_p0 = {V_P0} m/s")
    fig.tight_layout()
    notes = ["q, r: iteration (4.29, 4.30); plain names keep v̇(0) = v_p0 sin theta in later iterations, "
             "*_rescaled set v̇(0) = u̇2_(i-1) tan theta (theta kept); by the homogeneity of the Hertz law "
             "the rescaled reading gives the same q every iteration",
             "integration stops when the contacts separate; the LAMMPS iteration reads u̇ after separation",
             f"r_full_sim_per_m: exponential fit of the peak x-velocity over R1 = layers {reg['r1']} of the "
             "full packing at theta = 60 (rule: granlammps.reproduce.angular.shear_regimes)"]
    results = {f"two-layer-{i}": r for i, r in enumerate(lmp.runs)} | {"full-theta60": full.result}
    return Report(values=values, results=results, figures={"angular-two-layer": fig}, engine="lammps+scipy",
                  notes=notes)
