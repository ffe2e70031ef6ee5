"""Work-precision benchmark: error against wall time for the chain solver, LAMMPS and DOP853.

    python benchmarks/work_precision.py [--quick] [--out benchmarks/out]

One problem, three engines, one run: a steel chain (R = 5 mm, struck at
1 m/s, 1000 beads), ordered and with uniform random mass eps = 0.5.  Errors
are against a reference, on both chains the chain engine's best scheme at a fine
dt (bm6 with contact-event refinement), cross-checked by a second scheme at the
same dt (rk4 with refinement; SciPy's DOP853 at rtol = 1e-12, the ordered chain's
reference before session 6, is reported beside it).  Quantities: peak total
force of the leading pulse at beads N/4, N/2, 3N/4 (max error over the
three), arrival time of the leading pulse at bead N-10, max relative energy
drift.  The wall time of one run is what the engine needs for it.  See
benchmarks/_engines.py for how each engine is run and measured.

Writes out/work_precision.json and out/work_precision.png.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _engines as E  # noqa: E402

from granlammps.physics import timestep

TARGET = 1e-4  # peak-force error at which speeds are compared
TARGET_2 = 1e-6  # and a tighter one
ORDER_KEY = {"peak_force_rel_err": "peak_force", "arrival_rel_err": "arrival", "energy_rel_drift": "energy"}
LADDERS = {
    "quick": {"chain_rk4": [4e-6, 2e-6, 1e-6, 5e-7, 2.5e-7, 1.25e-7], "lammps_verlet": [8e-7, 4e-7, 2e-7, 1e-7],
              "chain_rk4_refine": [4e-6, 2e-6, 1e-6, 5e-7, 2.5e-7], "chain_bm6": [4e-6, 2e-6, 1e-6, 5e-7, 2.5e-7],
              "chain_bm6_refine": [4e-6, 2e-6, 1e-6, 5e-7, 2.5e-7],
              "chain_verlet": [8e-7, 4e-7, 2e-7, 1e-7],
              "dop853": [1e-3, 1e-4, 1e-5, 1e-7, 1e-9], "dop853_random": [1e-3, 1e-4, 1e-5, 1e-6],
              "random_ref_dt": 3.125e-8, "ordered_ref_dt": 5e-8, "sampling_k": [1, 2, 4, 8, 16, 32, 64]},
    "full": {"chain_rk4": [4e-6, 2e-6, 1e-6, 5e-7, 2.5e-7, 1.25e-7, 6.25e-8],
             "chain_rk4_refine": [4e-6, 2e-6, 1e-6, 5e-7, 2.5e-7, 1.25e-7, 6.25e-8],
             "chain_bm6": [4e-6, 2e-6, 1e-6, 5e-7, 2.5e-7, 1.25e-7],
             "chain_bm6_refine": [4e-6, 2e-6, 1e-6, 5e-7, 2.5e-7, 1.25e-7],
             "chain_verlet": [8e-7, 4e-7, 2e-7, 1e-7, 5e-8, 2.5e-8],
             "lammps_verlet": [8e-7, 4e-7, 2e-7, 1e-7, 5e-8, 2.5e-8],
             "dop853": [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10],
             "dop853_random": [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8], "random_ref_dt": 1.5625e-8,
             "ordered_ref_dt": 1.25e-8,
             "sampling_k": [1, 2, 4, 8, 16, 32, 64, 128]},
}
REF_RTOL = 1e-12  # DOP853's tightest run, compared with the reference
#: the chain engine's runs: (name, scheme, contact-event refinement)
CHAIN_RUNS = (("chain_rk4", "rk4", False), ("chain_verlet", "verlet", False), ("chain_rk4_refine", "rk4", True),
              ("chain_bm6", "bm6", False), ("chain_bm6_refine", "bm6", True))
N_BEADS = 1000
#: the best scheme again with the active window off (every bead integrated at every step): the same errors,
#: and the speedups without the window's gain (DOP853 and LAMMPS integrate every bead)
WHOLE = ("chain_bm6_refine_whole", "bm6", True)


def errors(funcs, ref):
    peaks, arrival, drift = funcs
    rpeaks, rarrival, _ = ref
    return {
        "peak_force_rel_err": float(np.max(np.abs(peaks - rpeaks) / rpeaks)),
        "arrival_rel_err": float(abs(arrival - rarrival) / rarrival),
        "energy_rel_drift": drift,
    }


def fit_order(x, y, floor):
    """Slope of log y against log x over the points with y above ``floor``."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = y > floor
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def local_orders(x, y):
    pts = sorted(zip(x, y), reverse=True)
    return [float(np.log(y0 / y1) / np.log(x0 / x1)) if y0 > 0 and y1 > 0 else None
            for (x0, y0), (x1, y1) in zip(pts[:-1], pts[1:])]


def wall_at_error(rows, target, key="peak_force_rel_err"):
    """Wall time [s] at error ``target``, interpolated (log-log) on the measured curve; (wall, extrapolated)."""
    pts = sorted((r[key], r["wall_s"]) for r in rows if r[key] > 0)
    e = np.log([p[0] for p in pts])
    w = np.log([p[1] for p in pts])
    lt = np.log(target)
    if e[0] <= lt <= e[-1]:
        return float(np.exp(np.interp(lt, e, w))), False
    # outside the measured range: the straight line through the two nearest points
    i = 0 if lt < e[0] else len(e) - 2
    slope = (w[i + 1] - w[i]) / (e[i + 1] - e[i])
    return float(np.exp(w[i] + slope * (lt - e[i]))), True


def timed(fn, *args, quick_s=3.0, repeats=3):
    """fn(*args) -> (wall, ...); runs shorter than ``quick_s`` are repeated and the best wall time kept
    (the machine is shared: the minimum is the least disturbed run; results are identical)."""
    res = fn(*args)
    if res[0] < quick_s:
        for _ in range(repeats - 1):
            again = fn(*args)
            res = (min(res[0], again[0]),) + tuple(res[1:])
    return res


def run_problem(eps, ladder, outdir, log):
    scene, duration, probes, far = E.problem(N_BEADS, eps)
    if eps == 0:
        # the reference: the best scheme at a fine dt (bm6 with contact-event refinement), cross-checked by a
        # second scheme at the same dt (rk4 with refinement); DOP853 at rtol 1e-12 (the reference until
        # session 6) is reported beside them: it is good only to ~5e-9
        dt_ref = ladder["ordered_ref_dt"]
        log(f"[eps={eps}] reference chain bm6+refine dt={dt_ref:g} ...")
        ref_wall, ref, _ = E.run_chain(scene, duration, probes, far, dt_ref, "numba", "bm6", True)
        _, check, _ = E.run_chain(scene, duration, probes, far, dt_ref, "numba", "rk4", True)
        _, dop, dop_nfev = E.run_dop853(scene, duration, probes, far, REF_RTOL)
        reference = {"method": "chain bm6 + refine", "dt": dt_ref, "wall_s": ref_wall,
                     "check": f"rk4 + refine at dt {dt_ref:g}",
                     f"dop853_rtol_{REF_RTOL:g}_difference": errors(dop, ref), "dop853_nfev": dop_nfev}
        tolerances = ladder["dop853"]
    else:
        # DOP853 is no usable reference here: the random chain's many contact onsets make it
        # slow (2.5e6 evaluations at rtol 1e-10, 50 s) and its energy drift (2.6e-6 at 1e-10) is
        # worse than the chain's.  The reference is the best scheme at a fine dt, bm6 with contact-event
        # refinement, cross-checked by a second one, rk4 with refinement, at the same dt (plain RK4, the
        # reference until session 6, differed from its own check by 6e-6: it could not resolve 1e-6)
        dt_ref = ladder["random_ref_dt"]
        log(f"[eps={eps}] reference chain bm6+refine dt={dt_ref:g} ...")
        ref_wall, ref, _ = E.run_chain(scene, duration, probes, far, dt_ref, "numba", "bm6", True)
        _, check, _ = E.run_chain(scene, duration, probes, far, dt_ref, "numba", "rk4", True)
        reference = {"method": "chain bm6 + refine", "dt": dt_ref, "wall_s": ref_wall,
                     "check": f"rk4 + refine at dt {dt_ref:g}"}
        tolerances = ladder["dop853_random"]
    ref_acc = errors(check, ref)
    engines = {name: [] for name, _, _ in CHAIN_RUNS + (WHOLE,)}
    engines.update(lammps_verlet=[], dop853=[])
    for name, scheme, refine in CHAIN_RUNS + (WHOLE,):
        window = name != WHOLE[0]
        for dt in ladder.get(name, ladder["chain_bm6_refine"]):
            wall, funcs, steps = timed(E.run_chain, scene, duration, probes, far, dt, "numba", scheme, refine, window)
            engines[name].append({"dt": dt, "wall_s": wall, "steps": steps, **errors(funcs, ref)})
            log(f"  {name:17s} dt={dt:.3g}: {wall:.3f} s  {engines[name][-1]}")
    for dt in ladder["lammps_verlet"]:
        wall, funcs, steps = timed(E.run_lammps, scene, duration, probes, far, dt, outdir / "lammps_wp")
        engines["lammps_verlet"].append({"dt": dt, "wall_s": wall, "steps": steps, **errors(funcs, ref)})
        log(f"  LAMMPS     dt={dt:.3g}: {wall:.3f} s  {engines['lammps_verlet'][-1]}")
    for rtol in tolerances:
        wall, funcs, nfev = timed(E.run_dop853, scene, duration, probes, far, rtol)
        engines["dop853"].append({"dt": None, "rtol": rtol, "wall_s": wall, "nfev": nfev, **errors(funcs, ref)})
        log(f"  DOP853   rtol={rtol:.0e}: {wall:.3f} s  {engines['dop853'][-1]}")
    floor = 30 * max(ref_acc["peak_force_rel_err"], 1e-13)
    orders = {}
    for name, rows in engines.items():
        x = [r["dt"] for r in rows] if name != "dop853" else [1.0 / r["nfev"] for r in rows]
        orders[name] = {
            "peak_force": fit_order(x, [r["peak_force_rel_err"] for r in rows], floor),
            "arrival": fit_order(x, [r["arrival_rel_err"] for r in rows], 30 * max(ref_acc["arrival_rel_err"], 1e-14)),
            "energy": fit_order(x, [r["energy_rel_drift"] for r in rows], 1e-13),
            "in": "dt" if name != "dop853" else "1/nfev (work)",
            # slope between consecutive ladder points (coarse to fine): shows where the order changes
            "local_peak_force": local_orders(x, [r["peak_force_rel_err"] for r in rows]),
            "local_energy": local_orders(x, [r["energy_rel_drift"] for r in rows]),
        }
    walls = {name: wall_at_error(rows, TARGET) for name, rows in engines.items()}
    # the chain solver's time at the target: RK4 (the contract's scheme), and its faster scheme there
    best = min((name for name, _, _ in CHAIN_RUNS), key=lambda k: walls[k][0])
    speed = {
        "target_peak_force_rel_err": TARGET,
        "wall_s_at_target": {k: w for k, (w, _) in walls.items()},
        "extrapolated": {k: x for k, (_, x) in walls.items()},
        "lammps_verlet": walls["lammps_verlet"][0] / walls["chain_rk4"][0],
        "dop853": walls["dop853"][0] / walls["chain_rk4"][0],
        "chain_best_scheme": best,
        "lammps_verlet_vs_best_chain": walls["lammps_verlet"][0] / walls[best][0],
        "dop853_vs_best_chain": walls["dop853"][0] / walls[best][0],
        "dop853_vs_whole_chain": walls["dop853"][0] / walls[WHOLE[0]][0],
        "lammps_verlet_vs_whole_chain": walls["lammps_verlet"][0] / walls[WHOLE[0]][0],
    }
    # the same at a second, tighter target (issue 16 asks for both)
    w6 = {name: wall_at_error(rows, TARGET_2) for name, rows in engines.items()}
    best6 = min((name for name, _, _ in CHAIN_RUNS), key=lambda k: w6[k][0])
    speed["at_second_target"] = {
        "target_peak_force_rel_err": TARGET_2, "wall_s": {k: w for k, (w, _) in w6.items()},
        "extrapolated": {k: x for k, (_, x) in w6.items()}, "chain_best_scheme": best6,
        "lammps_verlet_vs_best_chain": w6["lammps_verlet"][0] / w6[best6][0],
        "dop853_vs_best_chain": w6["dop853"][0] / w6[best6][0],
        "dop853_vs_whole_chain": w6["dop853"][0] / w6[WHOLE[0]][0],
        "lammps_verlet_vs_whole_chain": w6["lammps_verlet"][0] / w6[WHOLE[0]][0]}
    dt_s = timestep.suggest_dt(scene)
    at_default = {}
    for name in ("chain_rk4", "chain_verlet", "lammps_verlet"):
        rows = sorted(engines[name], key=lambda r: r["dt"])
        at_default[name] = {
            key: float(np.exp(np.interp(np.log(dt_s), np.log([r["dt"] for r in rows]), np.log([max(r[key], 1e-16) for r in rows]))))
            for key in ("peak_force_rel_err", "arrival_rel_err", "energy_rel_drift")
        }
    return {
        "eps": eps, "n_beads": N_BEADS, "duration_s": duration, "probe_beads": probes, "far_bead": far,
        "engines": engines, "orders": orders, "speedup_at_equal_error": speed,
        "reference": {**reference, "peak_force_N": ref[0].tolist(), "arrival_s": ref[1], "energy_rel_drift": ref[2],
                      "difference_to_check": ref_acc},
        "suggested_dt": {"fraction": timestep.SAFETY_FRACTION, "dt_s": dt_s,
                         "contact_time_s": timestep.contact_time(scene), "stability_limit_s": timestep.stability_limit(scene),
                         "errors_at_suggested_dt": at_default},
    }


def plot(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    keys = [("peak_force_rel_err", "peak force (3 beads)"), ("arrival_rel_err", "arrival time, far end"),
            ("energy_rel_drift", "max energy drift")]
    probs = [("ordered", result["ordered"]), ("random eps=0.5", result["random_eps0.5"])]
    fig, axes = plt.subplots(3, 3, figsize=(13, 11))
    styles = {"chain_rk4": ("C0", "o", "chain RK4"), "chain_verlet": ("C3", "v", "chain Verlet"),
              "chain_rk4_refine": ("C4", "D", "chain RK4 + refine"), "chain_bm6": ("C5", "P", "chain bm6"),
              "chain_bm6_refine": ("C6", "X", "chain bm6 + refine"),
              "chain_bm6_refine_whole": ("C7", "x", "chain bm6 + refine, whole chain (no window)"),
              "lammps_verlet": ("C1", "s", "LAMMPS Verlet"),
              "dop853": ("C2", "^", "SciPy DOP853")}
    for row, (title, res) in enumerate(probs):
        for col, (key, label) in enumerate(keys):
            ax = axes[row, col]
            for name, rows in res["engines"].items():
                c, mk, lab = styles[name]
                order = res["orders"][name][ORDER_KEY[key]]
                o = f" (order {order:.2f} in {'dt' if name != 'dop853' else '1/nfev'})" if order is not None else ""
                ax.loglog([r["wall_s"] for r in rows], [max(r[key], 1e-16) for r in rows], marker=mk, color=c, label=lab + o)
            if key == "peak_force_rel_err":
                ax.axhline(TARGET, color="0.6", ls=":", lw=1)
            ax.set_title(f"{title}: {label}")
            ax.set_xlabel("wall time [s]")
            ax.set_ylabel("relative error")
            ax.legend(fontsize=7)
    ax = axes[2, 0]
    s = result["sampling_error"]
    ax.loglog(np.array(s["k"][1:]) * s["dt"], s["peak_force_rel_err"][1:], "o-", label="running peak every k steps")
    x = np.array(s["k"][1:]) * s["dt"]
    ax.loglog(x, s["peak_force_rel_err"][-1] * (x / x[-1]) ** 2, "k:", label="slope 2")
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("sampling interval k dt [s]")
    ax.set_ylabel("peak-force error vs k = 1")
    ax.set_title(f"sampling error (chain RK4, dt = {s['dt']:.3g} s)")
    ax.legend(fontsize=7)
    ax = axes[2, 1]
    for name in ("chain_rk4", "chain_verlet", "lammps_verlet"):
        rows = result["ordered"]["engines"][name]
        c, mk, lab = styles[name]
        ax.loglog([r["dt"] for r in rows], [r["peak_force_rel_err"] for r in rows], marker=mk, color=c, label=lab)
    sd = result["ordered"]["suggested_dt"]
    ax.axvline(sd["dt_s"], color="k", ls="--", lw=1, label=f"suggest_dt ({sd['fraction']:g} t_c)")
    ax.axvline(sd["stability_limit_s"], color="r", ls="--", lw=1, label="stability limit")
    ax.set_xlabel("dt [s]")
    ax.set_ylabel("peak-force error")
    ax.set_title("ordered chain: error against dt")
    ax.legend(fontsize=7)
    axes[2, 2].axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter dt / tolerance ladders (a minute or two)")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "out")
    args = ap.parse_args(argv)
    mode = "quick" if args.quick else "full"
    ladder = LADDERS[mode]
    args.out.mkdir(parents=True, exist_ok=True)
    log = lambda msg: print(msg, flush=True)  # noqa: E731
    result = {"mode": mode}
    result["ordered"] = run_problem(0.0, ladder, args.out, log)
    result["random_eps0.5"] = run_problem(0.5, ladder, args.out, log)
    # the contract: per engine the list of measurements and the speedups, on the ordered chain
    result["engines"] = result["ordered"]["engines"]
    result["speedup_at_equal_error"] = result["ordered"]["speedup_at_equal_error"]
    scene, duration, probes, _ = E.problem(N_BEADS, 0.0)
    dt_s = 1.25e-7
    samp = E.sampling_error(scene, duration, probes, dt_s, ladder["sampling_k"])
    herm = E.sampling_error(scene, duration, probes, dt_s, ladder["sampling_k"], hermite=True)
    result["sampling_error"] = {"dt": dt_s, "k": list(samp), "peak_force_rel_err": list(samp.values()),
                                "peak_force_rel_err_hermite": list(herm.values()),
                                "against": "running peak sampled every step (k = 1) at the same dt"}
    log(f"sampling error at dt={dt_s:g}: largest sample {samp}; read between samples {herm}")
    (args.out / "work_precision.json").write_text(json.dumps(result, indent=1))
    report(result, args.out, log)


def report(result: dict, out: Path, log=print) -> None:
    """The figure and the printed summary of a finished run (``python -c "...report(json.load(...))"``
    redraws them from out/work_precision.json)."""
    plot(result, out / "work_precision.png")
    sp = result["speedup_at_equal_error"]
    log(f"speedup at peak-force error {TARGET:g} (ordered): LAMMPS/chain RK4 = {sp['lammps_verlet']:.2f}, "
        f"DOP853/chain RK4 = {sp['dop853']:.2f}; against the faster chain scheme ({sp['chain_best_scheme']}): "
        f"{sp['lammps_verlet_vs_best_chain']:.2f}, {sp['dop853_vs_best_chain']:.2f}; orders: "
        + json.dumps(result["ordered"]["orders"]))
    for key in ("ordered", "random_eps0.5"):
        for sp in (result[key]["speedup_at_equal_error"], result[key]["speedup_at_equal_error"]["at_second_target"]):
            log(f"{key}, peak-force error {sp['target_peak_force_rel_err']:g}: DOP853 / chain "
                f"({sp['chain_best_scheme']}) = {sp['dop853_vs_best_chain']:.1f}, whole chain (no window) "
                f"{sp['dop853_vs_whole_chain']:.1f}; LAMMPS / chain = {sp['lammps_verlet_vs_best_chain']:.1f}, "
                f"whole chain {sp['lammps_verlet_vs_whole_chain']:.1f}")
    log(f"wrote {out / 'work_precision.json'} and work_precision.png")


if __name__ == "__main__":
    main()
