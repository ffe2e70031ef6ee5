"""Markdown tables of the latest benchmark outputs (what benchmarks/README.md quotes).

    python benchmarks/summarize.py [--out benchmarks/out]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path


def g(x, fmt=".2g"):
    return "—" if x is None else format(x, fmt)


def tables(out: Path) -> dict[str, str]:
    t = {}
    thr = json.loads((out / "chain_throughput.json").read_text())
    rows = ["| case | compiled (bead-steps/s) | NumPy reference | ratio | goal 5e7 |", "|---|---|---|---|---|"]
    for k, v in thr["bead_steps_per_s"].items():
        rows.append(f"| {k} | {v:.3g} | {thr['numpy_bead_steps_per_s'][k]:.3g} | {thr['speedup_over_numpy'][k]:.1f} | "
                    f"{'met' if v >= thr['goal_bead_steps_per_s'] else 'not met'} |")
    t["THROUGHPUT_TABLE"] = "\n".join(rows)
    wp = json.loads((out / "work_precision.json").read_text())
    names = {"chain_rk4": "chain RK4", "chain_verlet": "chain Verlet", "lammps_verlet": "LAMMPS Verlet", "dop853": "DOP853"}

    def wp_table(res):
        rows = ["| engine | dt [s] / rtol | wall [s] | peak force | arrival | energy drift |", "|---|---|---|---|---|---|"]
        for name, lst in res["engines"].items():
            for r in lst:
                step = g(r["dt"], ".3g") if r["dt"] is not None else f"rtol {r['rtol']:.0e}"
                rows.append(f"| {names[name]} | {step} | {r['wall_s']:.3f} | {g(r['peak_force_rel_err'])} | "
                            f"{g(r['arrival_rel_err'])} | {g(r['energy_rel_drift'])} |")
        return "\n".join(rows)

    t["WP_TABLE"] = wp_table(wp["ordered"])
    t["RANDOM_TABLE"] = wp_table(wp["random_eps0.5"])
    rows = ["| engine | fit: peak force | fit: arrival | fit: energy | local, coarse → fine (peak force) | local (energy) |",
            "|---|---|---|---|---|---|"]
    for name, o in wp["ordered"]["orders"].items():
        loc = lambda xs: ", ".join(g(x, ".1f") for x in xs)  # noqa: E731
        rows.append(f"| {names[name]} ({o['in']}) | {g(o['peak_force'], '.2f')} | {g(o['arrival'], '.2f')} | "
                    f"{g(o['energy'], '.2f')} | {loc(o.get('local_peak_force', []))} | {loc(o.get('local_energy', []))} |")
    t["ORDERS_TABLE"] = "\n".join(rows)
    sp = wp["ordered"]["speedup_at_equal_error"]
    rows = ["| engine | wall at 1e-4 [s] | ratio to chain RK4 | ratio to chain Verlet |", "|---|---|---|---|"]
    for name, w in sp["wall_s_at_target"].items():
        rows.append(f"| {names[name]} | {w:.3g}{' (extrapolated)' if sp['extrapolated'][name] else ''} | "
                    f"{w / sp['wall_s_at_target']['chain_rk4']:.1f} | {w / sp['wall_s_at_target']['chain_verlet']:.1f} |")
    t["SPEEDUP_TABLE"] = "\n".join(rows)
    t["REF_CHECK"] = g(wp["ordered"]["reference"]["difference_to_check"]["peak_force_rel_err"])
    rows = ["| chain | dt = 0.01 t_c [s] | engine | peak force | arrival | energy drift |", "|---|---|---|---|---|---|"]
    for label, key in (("ordered", "ordered"), ("ε = 0.5", "random_eps0.5")):
        sd = wp[key]["suggested_dt"]
        for name, e in sd["errors_at_suggested_dt"].items():
            rows.append(f"| {label} | {sd['dt_s']:.3g} | {names[name]} | {g(e['peak_force_rel_err'])} | "
                        f"{g(e['arrival_rel_err'])} | {g(e['energy_rel_drift'])} |")
    t["FRACTION_TABLE"] = "\n".join(rows)
    s = wp["sampling_error"]
    rows = ["| k | k dt [s] | peak-force error |", "|---|---|---|"]
    for k, e in zip(s["k"], s["peak_force_rel_err"]):
        rows.append(f"| {k} | {k * s['dt']:.3g} | {g(e)} |")
    t["SAMPLING_TABLE"] = "\n".join(rows)
    st = json.loads((out / "stability.json").read_text())
    rows = ["| case | outcome | energy drift | dt [s] | steps | thesis dt 1e-7 | note |", "|---|---|---|---|---|---|---|"]
    for r in st:
        note = r.get("note") or r.get("message", "")
        rows.append(f"| {r['case']} | {r['outcome']} | {g(r.get('energy_rel_drift'))} | {g(r.get('dt'), '.3g')} | "
                    f"{r.get('steps', 0)} | {r.get('thesis_dt_1e-7', '—')} | {note} |")
    t["STABILITY_TABLE"] = "\n".join(rows)
    return t


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "out")
    args = ap.parse_args(argv)
    for name, text in tables(args.out).items():
        print(f"<!-- {name} -->\n{text}\n")


if __name__ == "__main__":
    main()
