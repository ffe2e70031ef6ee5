"""``plane-speed-force`` and ``plane-normalized``: normal planar impact, V against F_m (Figs. 4.2, 4.3).

Every packing (2D hexagonal, FCC, HCP, BCC; steel R = 5 mm) runs in LAMMPS
for impact speeds spanning a decade; the 1D chain of the same spheres runs on
the chain engine.  From each run: the leading pulse's contact force
amplitude F_m (per contact: the layer pair's force per upper sphere over
n_c) and the wavefront speed V (:mod:`granlammps.analysis.wavefront`).  In
the units (4.13) every packing should follow V_hat = c F_hat^{1/6} with
c = n_c^{1/2} h_bar^2 B_hat (4.14); c_sim is fitted with the exponent fixed.

Durations follow a rule: the packing's 1D equivalent chain (chain engine,
cheap) is run first and the LAMMPS run lasts 1.15 times the time its leading
pulse needs to pass the last layer pair of the fit window.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granlammps.analysis.wavefront import Window, front, speed_force_coefficient
from granlammps.engines.chain.system import ChainSystem
from granlammps.engines import run_chain_system, run_packing
from granlammps.build.equivalents import equivalent_chain
from granlammps.build.layers import layer_geometry
from granlammps.physics.materials import STEEL
from granlammps.observe.observables import Observables
from granlammps.scene.packing import Impact, PackingScene
from granlammps.build.packings import bcc, fcc, hcp, hexagonal_2d
from granlammps.theory import planar
from granlammps.reproduce import Context, Report, register

R = 5e-3
PACKINGS = {"hex2d": hexagonal_2d, "fcc": fcc, "hcp": hcp, "bcc": bcc}
#: Sizes per mode: layers, impact speeds [m/s], dt [s], sampling interval [steps].
CONFIG = {
    "quick": dict(layers=30, speeds=(0.1, 0.3, 1.0), dt=2.5e-8, every=20),
    "full": dict(layers=100, speeds=(0.05, 0.1, 0.2, 0.5, 1.0, 2.0), dt=1.0e-8, every=50),
}
DURATION_MARGIN = 1.15


@dataclass
class Run:
    """One impact: the front, the run's Result, its drifts."""

    front: object
    result: object
    energy_rel_drift: float
    momentum_rel_drift: float


def drifts(res) -> tuple[float, float]:
    """(max |E - E0|/E0, max |P - P0|/|P0|) of a Result with ke, pe and momentum."""
    e = res["ke"][0] + res["pe"][0]
    p = np.asarray(res["momentum"][0], float)
    p = p.reshape(len(e), -1)
    dp = np.linalg.norm(p - p[0], axis=1).max() / np.linalg.norm(p[0])
    return float(np.max(np.abs(e - e[0])) / e[0]), float(dp)


def per_contact_force(res, n_c: int) -> np.ndarray:
    """(T, L) mean force of one contact between layers l and l+1 [N] from ``layer_contact_force``."""
    return res["layer_contact_force"][0].sum(axis=2) / n_c


def chain_run(n: int, speed: float, dt: float, every: int, duration: float | None = None,
              masses=None, k=None) -> Run:
    """1D chain of ``n`` steel beads (R = 5 mm) on the chain engine, bead 0 struck at ``speed`` [m/s].

    ``masses``/``k`` override the beads (the equivalent chain of a packing); ``duration``
    [s] defaults to the pass of the leading pulse through the fit window (rule above).
    """
    m = planar.sphere_mass(R, STEEL.rho) if masses is None else masses
    kk = planar.contact_stiffness(STEEL.E, STEEL.nu, R) if k is None else k
    v0 = np.zeros(n)
    v0[0] = speed
    system = ChainSystem(masses=np.broadcast_to(m, (n,))[None], k=np.broadcast_to(kk, (n - 1,))[None],
                         delta0=0.0, v0=v0[None])
    if duration is None:
        # rough wave speed bound: 1D Hertz chain at this speed, 2R spacing; grow until the window is passed
        duration = 4e-4 * (n / 30) * max(speed, 1e-3) ** -0.2
    obs = Observables(every=every, contact_forces=tuple(range(n - 1)), energy=True, momentum=True)
    w = Window.default(n - 1)
    for _ in range(6):
        res = run_chain_system(system, dt, int(round(duration / dt)), obs, f"chain-{speed}")
        f = res["contact_force"][0]
        last = f[:, w.last]
        if last.max() > 0 and np.argmax(last) < len(last) - 3:
            break
        duration *= 1.6
    fr = front(res["time"], f, np.arange(n - 1) * 2 * R, w)
    return Run(fr, res, *drifts(res))


def packing_duration(scene: PackingScene) -> float:
    """Duration [s] by the rule of this module (equivalent chain first)."""
    eq = equivalent_chain(scene)
    n = scene.packing.n_layers
    run = chain_run(n, float(eq.v0[0]), scene.dt, scene.observables.every, masses=eq.masses, k=eq.k_local)
    return DURATION_MARGIN * float(run.front.peak_time[run.front.window.last])


def packing_run(ctx: Context, name: str, packing, speed: float, theta_deg: float, dt: float, every: int,
                duration: float | None = None, tag: str = "", extra=()) -> Run:
    """LAMMPS run of a planar impact recording every layer pair's contact force; the front from it."""
    g = layer_geometry(packing)
    obs = Observables(every=every, layer_contacts=tuple(range(packing.n_layers - 1)), energy=True,
                      momentum=True, **dict(extra))
    scene = PackingScene(packing=packing, impact=Impact("planar", speed, theta_deg), dt=dt, steps=1,
                         observables=obs, name=f"{name}-{speed:g}-{theta_deg:g}")
    if duration is None:
        normal = PackingScene(packing=packing, impact=Impact("planar", speed, 90.0), dt=dt, steps=1, observables=obs)
        duration = packing_duration(normal)
    scene = PackingScene.timed(packing, scene.impact, duration, dt, observables=obs, name=scene.name)
    workdir = ctx.out / f"lammps-{name}{tag}-{speed:g}-{theta_deg:g}"
    res = ctx.cached(scene.name, lambda: run_packing(scene, comm=ctx.comm, workdir=workdir), key=scene.fingerprint())
    fr = front(res["time"], per_contact_force(res, g.n_c), np.arange(packing.n_layers - 1) * g.h)
    return Run(fr, res, *drifts(res))


def normalised(run: Run) -> tuple[float, float]:
    """(V_hat, F_hat) of a run (4.13), steel R = 5 mm."""
    s = STEEL
    return (float(planar.velocity_hat(run.front.speed, s.E, s.nu, R, s.rho)),
            float(planar.force_hat(run.front.amplitude, s.E, s.nu, R)))


def sweep(ctx: Context) -> dict:
    """All runs of the normal-impact study: {packing: {"runs": [Run], "n_c", "h_bar"}}."""
    cfg = CONFIG[ctx.mode]
    out = {"chain": {"n_c": 1, "h_bar": 1.0,
                     "runs": [chain_run(cfg["layers"], v, cfg["dt"], cfg["every"]) for v in cfg["speeds"]]}}
    for name, make in PACKINGS.items():
        pk = make(cfg["layers"], R=R)
        g = layer_geometry(pk)
        runs = [packing_run(ctx, name, pk, v, 90.0, cfg["dt"], cfg["every"]) for v in cfg["speeds"]]
        out[name] = {"n_c": g.n_c, "h_bar": g.h_bar, "runs": runs, "spheres": pk.n}
    return out


def summarise(data: dict, speeds) -> tuple[dict, dict]:
    """values and thesis dicts of both ids from a :func:`sweep`."""
    b = planar.B_hat()
    v = {k: {} for k in ("coeff_sim", "coeff_derived", "coeff_thesis", "exponent_sim", "n_c", "h_bar",
                         "V_m_per_s", "F_m_N", "V_hat", "F_hat", "energy_rel_drift", "momentum_rel_drift",
                         "amplitude_spread_in_window")}
    spread = []
    for name, d in data.items():
        vf = np.array([normalised(r) for r in d["runs"]])
        c, p = speed_force_coefficient(vf[:, 0], vf[:, 1])
        factor = float(planar.speed_factor(d["n_c"], d["h_bar"]))
        spread.extend(vf[:, 0] / factor / (b * vf[:, 1] ** (1 / 6)) - 1.0)
        for key, val in (("coeff_sim", c), ("coeff_derived", planar.coefficient(d["n_c"], d["h_bar"])),
                         ("coeff_thesis", planar.THESIS_FACTOR[name] * b), ("exponent_sim", p),
                         ("n_c", d["n_c"]), ("h_bar", d["h_bar"]),
                         ("V_m_per_s", [r.front.speed for r in d["runs"]]),
                         ("F_m_N", [r.front.amplitude for r in d["runs"]]),
                         ("V_hat", vf[:, 0].tolist()), ("F_hat", vf[:, 1].tolist()),
                         ("energy_rel_drift", max(r.energy_rel_drift for r in d["runs"])),
                         ("momentum_rel_drift", max(r.momentum_rel_drift for r in d["runs"])),
                         ("amplitude_spread_in_window", max(r.front.amplitude_spread for r in d["runs"]))):
            v[key][name] = val
    v["coeff_sim_over_derived"] = {k: v["coeff_sim"][k] / v["coeff_derived"][k] for k in data}
    v["hcp_over_fcc"] = v["coeff_sim"]["hcp"] / v["coeff_sim"]["fcc"]
    v["collapse_max_rel_spread"] = float(np.max(np.abs(spread)))
    v["B_hat"] = b
    v["impact_speeds_m_per_s"] = list(speeds)
    v["energy_rel_drift_max"] = max(v["energy_rel_drift"].values())
    v["momentum_rel_drift_max"] = max(v["momentum_rel_drift"].values())
    thesis = {f"coeff_{k}": planar.THESIS_FACTOR[k] * b for k in data}
    thesis.update({f"factor_{k}": planar.THESIS_FACTOR[k] for k in data})
    thesis.update({"energy_rel_drift": 1e-7, "momentum_rel_drift": 1e-12})
    return v, thesis


STYLE = {"chain": ("k", "o"), "hex2d": ("C0", "s"), "fcc": ("C1", "^"), "hcp": ("C2", "v"), "bcc": ("C3", "D")}


def figure(values: dict, normalise: bool):
    """Fig. 4.2 (V_hat vs F_hat per packing, derived solid, thesis dashed) or Fig. 4.3 (collapse)."""
    from granlammps.plots import new_figure

    fig, (ax,) = new_figure(1, 1, width=5.5, height=4.2)
    b = values["B_hat"]
    fh_all = np.concatenate([values["F_hat"][k] for k in values["F_hat"]])
    fx = np.geomspace(fh_all.min() / 1.5, fh_all.max() * 1.5, 50)
    for name, (col, mk) in STYLE.items():
        fh, vh = np.array(values["F_hat"][name]), np.array(values["V_hat"][name])
        div = planar.speed_factor(values["n_c"][name], values["h_bar"][name]) if normalise else 1.0
        ax.loglog(fh, vh / div, mk, color=col, mfc="none", label=f"{name} (simulation)")
        if not normalise:
            ax.loglog(fx, values["coeff_derived"][name] * fx ** (1 / 6), "-", color=col, lw=1)
            if abs(values["coeff_thesis"][name] / values["coeff_derived"][name] - 1) > 1e-9:
                ax.loglog(fx, values["coeff_thesis"][name] * fx ** (1 / 6), "--", color=col, lw=1,
                          label=f"{name}: thesis constant")
    if normalise:
        ax.loglog(fx, b * fx ** (1 / 6), "k-", lw=1, label=r"$B\,\hat F^{1/6}$ (4.14)")
        ax.set_ylabel(r"$\hat V / (n_c^{1/2}\,\bar h^2)$")
        ax.set_title(f"collapse (4.14): max spread {values['collapse_max_rel_spread']:.2%}")
    else:
        ax.set_ylabel(r"wavefront speed $\hat V$")
        ax.set_title("normal impact: lines = n_c^{1/2} h^2 B F^{1/6} (derived), dashed = thesis")
    ax.set_xlabel(r"contact force amplitude $\hat F_m$")
    ax.legend(fontsize=6)
    fig.tight_layout()
    return fig


NOTES = [
    "F_m: leading-pulse force of ONE contact between adjacent layers (layer pair force per upper sphere / n_c); "
    "V: slope of depth vs leading-peak time over the window first = max(5, L//4) .. last = L-1-max(3, L//10) "
    "(granlammps.analysis.wavefront); c_sim fitted in log space with the exponent fixed at 1/6",
    "derived: V = n_c^{1/2} h_bar^2 B F_m^{1/6}; n_c and h_bar measured from the generated packings "
    "(hex2d 2, sqrt3/2; fcc/hcp 3, sqrt(2/3); bcc (001) 4, 1/sqrt3); B_hat = B in (4.13) units = 4/sqrt5",
    "thesis BCC constant 1 = n_c^{1/2} h_bar^2 with n_c = 4, h_bar = 1/sqrt2: square layers of touching "
    "spheres stacked in the hollows (contacts at 45 deg), i.e. FCC seen along [001], not BCC "
    "(a = 4R/sqrt3, contacts at 54.7 deg, factor 2/3)",
    "c_sim / c_derived is the same for every packing and the 1D chain (the layer chains are exact 1D Hertz "
    "chains up to the small-displacement approximation): it measures the discrete solitary wave against the "
    "long-wave constant B (4.10)",
]


def _report(ctx: Context, normalise: bool) -> Report:
    data = sweep(ctx)
    values, thesis = summarise(data, CONFIG[ctx.mode]["speeds"])
    values["spheres"] = {k: d.get("spheres", CONFIG[ctx.mode]["layers"]) for k, d in data.items()}
    results = {f"{k}-{v:g}": r.result for k, d in data.items()
               for v, r in zip(CONFIG[ctx.mode]["speeds"], d["runs"])}
    cfg = CONFIG[ctx.mode]
    notes = NOTES + [f"{cfg['layers']} layers, dt = {cfg['dt']} s, impact speeds {cfg['speeds']} m/s; "
                     "LAMMPS for the packings, chain engine (RK4) for the 1D chain"]
    name = "plane-normalized" if normalise else "plane-speed-force"
    return Report(values=values, thesis=thesis, results=results, figures={name: figure(values, normalise)},
                  engine="lammps+chain", notes=notes)


@register("plane-speed-force")
def plane_speed_force(ctx: Context) -> Report:
    return _report(ctx, normalise=False)


@register("plane-normalized")
def plane_normalized(ctx: Context) -> Report:
    return _report(ctx, normalise=True)
