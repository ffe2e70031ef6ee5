"""``granlammps demo``: a solitary wave in an ordered steel chain, on both engines.

100 steel beads (R = 5 mm, E = 200 GPa, nu = 0.3, rho = 7850 kg/m^3), bead 0
struck at 1 m/s, 1.2 ms with dt = 5e-8 s.  LAMMPS writes a dump that is read
back with MDAnalysis; the chain solver stores the same histories in memory.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from granlammps.engines import run
from granlammps.observe import Every, ParticleVelocity, PeakForce, Snapshot
from granlammps.plots import new_figure, velocity_histories
from granlammps.results import save_results
from granlammps.scene.chain import ChainScene

N_BEADS, DURATION_S, DT_S = 100, 1.2e-3, 5e-8


def demo_scene() -> ChainScene:
    every = Every(20)
    obs = (ParticleVelocity(every, particles=(0, 20, 40, 60, 80)), PeakForce(every), Snapshot(every))
    return ChainScene.uniform(N_BEADS, radius=5e-3, impact_velocity=1.0, duration=DURATION_S, dt=DT_S,
                              observers=obs, name="demo-steel-chain")


def demo(out: Path, comm=None) -> dict:
    """Run the demo into ``out``; return the paths of the figure, the data and the deck."""
    scene = demo_scene()
    rank = 0 if comm is None else comm.rank
    lammps_dir = out / "lammps"
    chain = run(scene, "chain")
    lmp = run(scene, "lammps", comm=comm, workdir=lammps_dir)
    paths = {"figure": out / "demo.png", "data": out / "demo.h5", "deck": lammps_dir / f"in.{scene.name}.lmp"}
    if rank == 0:
        save_results(paths["data"], {"chain": chain, "lammps": lmp})
        _figure(scene, chain, lmp).savefig(paths["figure"], dpi=130, bbox_inches="tight")
    return paths


def _figure(scene: ChainScene, chain, lmp):
    fig, (ax1, ax2) = new_figure(2, 1, width=6.0)
    velocity_histories(chain["time"], chain["velocity"][0], lmp["velocity"][0], chain["velocity_beads"], ax=ax1)
    ax1.set_title("bead velocities: chain RK4 (lines), LAMMPS (markers)")
    x_mm = scene.positions * 1e3
    for t_ms in (0.3, 0.6, 0.9):
        i = int(np.argmin(np.abs(chain["time"] - t_ms * 1e-3)))
        (line,) = ax2.plot(x_mm, chain["v_history"][0, i], lw=1.2, label=f"t = {t_ms} ms, chain RK4")
        ax2.plot(x_mm, lmp["v_history"][0, i], "o", ms=3, mfc="none", color=line.get_color(),
                 label=f"t = {t_ms} ms, LAMMPS dump (MDAnalysis)")
    ax2.set_xlabel("bead position x [mm]")
    ax2.set_ylabel("bead velocity v [m/s]")
    ax2.set_title("solitary wave profile")
    ax2.legend(fontsize=7)
    fig.suptitle(f"{scene.n} steel beads, R = 5 mm, struck at {scene.impact_velocity} m/s, dt = {scene.dt:.2g} s")
    fig.tight_layout()
    return fig
