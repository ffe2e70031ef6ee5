"""``crosscheck-chain``: LAMMPS against the in-house RK4 solver on an ordered chain."""
from __future__ import annotations

import numpy as np

from granlammps.analysis import solitary
from granlammps.engines import run
from granlammps.physics.materials import STEEL
from granlammps.observe.observables import Observables
from granlammps.plots import energy_error, new_figure, peak_force_profile, velocity_histories
from granlammps.scene.chain import ChainScene
from granlammps.reproduce import Context, Report, register

#: (beads, duration [s], dt [s]) per mode; the duration lets the wave (~670 m/s) pass the
#: end of the analysis window (80 % of the chain) before it reaches the free end.  dt = 2.5e-8 s is t_contact/1200:
#: velocity Verlet's energy error scales as dt^2 (7.5e-6 at 1e-7 s, 4.8e-7
#: at 2.5e-8 s, measured), so this is the step at which LAMMPS conserves
#: energy to better than 1e-6.
SIZES = {"quick": (100, 1.4e-3, 2.5e-8), "full": (300, 4.2e-3, 1.25e-8)}
SAMPLE_INTERVAL_S = 1e-6


def ordered_chain_scene(n: int, duration: float, dt: float, velocity: float = 1.0) -> ChainScene:
    """Ordered steel chain, R = 5 mm, bead 0 at ``velocity`` [m/s]; every 5th bead recorded."""
    every = max(1, int(round(SAMPLE_INTERVAL_S / dt)))
    w = solitary.Window.default(n)
    obs = Observables(
        every=every, peak_every=max(1, every // 10), velocity_beads=tuple(range(0, n, 5)),
        contact_forces=tuple(range(w.first, w.last + 1, 5)), peak_force=True, energy=True,
    )
    return ChainScene.uniform(n, radius=5e-3, mat=STEEL, impact_velocity=velocity, duration=duration, dt=dt,
                              observables=obs, name="ordered-steel-chain")


def _drift(res) -> float:
    e = res["ke"][0] + res["pe"][0]
    return float(np.max(np.abs(e - e[0])) / e[0])


@register("crosscheck-chain")
def crosscheck_chain(ctx: Context) -> Report:
    n, duration, dt = SIZES[ctx.mode]
    scene = ordered_chain_scene(n, duration, dt)
    chain = run(scene, "chain")
    lmp = run(scene, "lammps", comm=ctx.comm, workdir=ctx.out / "lammps")
    v_c, v_l = chain["velocity"][0], lmp["velocity"][0]
    w = solitary.Window.default(n)
    wave = solitary.summary(scene, chain, w)
    values = {
        "max_rel_velocity_diff": float(np.max(np.abs(v_l - v_c)) / np.max(np.abs(v_c))),
        "energy_rel_drift_lammps": _drift(lmp),
        "energy_rel_drift_chain": _drift(chain),
        "ke_mean_fraction": wave["ke_mean_fraction"],
        "pe_mean_fraction": wave["pe_mean_fraction"],
        "solitary_speed_m_per_s": wave["speed_m_per_s"],
        "solitary_force_N": wave["contact_force_N"],
        "solitary_total_force_N": wave["F0_N"],
        "A_simulated": wave["A_simulated"],
        "A_theory": wave["A_theory"],
        "max_rel_peak_force_diff": float(np.max(np.abs(lmp["peak_force"][0] - chain["peak_force"][0])[w.first:w.last + 1])
                                         / wave["F0_N"]),
        "n_beads": n, "dt_s": dt, "recorded_beads": len(scene.observables.velocity_beads),
        "lammps_ranks": lmp.provenance["ranks"],
    }
    thesis = {"ke_mean_fraction": 5 / 9, "pe_mean_fraction": 4 / 9, "A": wave["A_theory"]}
    notes = [
        "solitary_force_N is the contact-force amplitude (Nesterenko's F_m); solitary_total_force_N is the total force (2.3)",
        f"fit window: beads {w.first}..{w.last}; energy means between the peak times at those beads",
    ]
    return Report(values=values, thesis=thesis, results={"chain": chain, "lammps": lmp},
                  figures={"crosscheck": _figure(scene, chain, lmp)}, engine="lammps+chain", notes=notes)


def _figure(scene, chain, lmp):
    fig, (ax1, ax2, ax3) = new_figure(3, 1, width=5.5)
    beads = scene.observables.velocity_beads
    pick = list(range(0, len(beads), max(1, len(beads) // 5)))
    velocity_histories(chain["time"], chain["velocity"][0][:, pick], lmp["velocity"][0][:, pick],
                       [beads[j] for j in pick], ax=ax1)
    ax1.set_title("solitary wave: chain RK4 (lines) vs LAMMPS (markers)")
    energy_error(chain["time"], {"chain RK4": chain["ke"][0] + chain["pe"][0],
                                 "LAMMPS (velocity Verlet)": lmp["ke"][0] + lmp["pe"][0]}, ax=ax2)
    ax2.set_title(f"energy error, dt = {scene.dt:.3g} s")
    peak_force_profile(scene.positions, {"chain RK4": (chain["peak_force"][0], "-"),
                                         "LAMMPS": (lmp["peak_force"][0], "o")}, ax=ax3)
    ax3.set_title("peak total compressive force per bead (2.3)")
    fig.tight_layout()
    return fig
