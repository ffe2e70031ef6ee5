"""Shear locking: first clamped-clamped frequency of the epoxy beam against mesh size, Q4 vs QM6 (issue 12 item 5).

    python benchmarks/fem_locking.py [--quick] [--out benchmarks/out]

The SPEC.md §6 beam (0.5 x 0.01 x 0.01 m, E = 2.3 GPa, nu = 0.37, rho = 1200 kg/m^3), both ends clamped
(every node of x = 0 and x = L fixed), lumped (row-sum) mass, plane stress, meshes nx = 20 ... 200 by
ny = 2, 4, 6, elements "q4" (2 x 2 Gauss) and "qm6" (Wilson-Taylor incompatible modes).  The first
frequency is compared with three references: Euler-Bernoulli f1 = (4.7300^2 / 2 pi) sqrt(EI / (rho A L^4)),
a Timoshenko beam (shear k = 5/6 and rotary inertia, clamped w = psi = 0, by a transfer matrix) and the
converged 2D value (QM6 on 800 x 16).  Writes fem_locking.json (every frequency and relative error) and
fem_locking.png (log-log |error| against nx; open markers where the FEM value lies below the reference).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from granlammps.engines.fem import assembly, mesh, modes, q4

#: SPEC.md §6 epoxy beam: length, height, thickness [m], E [Pa], nu, rho [kg/m^3]
LENGTH, HEIGHT, T, E, NU, RHO = 0.5, 0.01, 0.01, 2.3e9, 0.37, 1200.0
NX = {"full": (20, 30, 40, 60, 80, 100, 140, 200), "quick": (20, 50, 100, 200)}
NY = (2, 4, 6)
REFERENCE_MESH = (800, 16)


def euler_bernoulli_hz() -> float:
    """Clamped-clamped Euler-Bernoulli first frequency [Hz], beta L = 4.7300 as SPEC.md §6 writes it."""
    i2, area = T * HEIGHT**3 / 12, T * HEIGHT
    return float(4.7300**2 / (2 * np.pi) * np.sqrt(E * i2 / (RHO * area * LENGTH**4)))


def timoshenko_hz(kappa: float = 5 / 6) -> float:
    """Clamped-clamped Timoshenko first frequency [Hz]: the root near Euler-Bernoulli of the 2 x 2 end
    determinant of the transfer matrix expm(A L) over the state (w, w', psi, psi')."""
    area, i2, g = T * HEIGHT, T * HEIGHT**3 / 12, E / (2 * (1 + NU))
    s = kappa * g * area / (E * i2)

    def det(f):
        w2 = (2 * np.pi * f) ** 2
        a = np.array([[0, 1, 0, 0], [-RHO * w2 / (kappa * g), 0, 0, 1], [0, 0, 0, 1],
                      [0, -s, s - RHO * w2 / E, 0]])
        return np.linalg.det(expm(a * LENGTH)[np.ix_([0, 2], [1, 3])])

    eb = euler_bernoulli_hz()
    return float(brentq(det, 0.95 * eb, 1.0001 * eb, xtol=1e-12))


def first_frequency(element: str, nx: int, ny: int) -> float:
    """First natural frequency [Hz] of the clamped-clamped beam on an nx x ny mesh of ``element``."""
    m = mesh.rectangle(LENGTH, HEIGHT, nx, ny)
    k = assembly.assemble(m, assembly.element_stiffness_function(element)(m, E, NU, T))
    c = assembly.condensation(m.n_dofs, m.clamped_ends())
    return float(modes.natural_frequencies(c.matrix(k), c.vector(q4.lumped_mass(m, RHO, T)), 1)[0])


def _plot(runs: list, refs: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    titles = {"euler_bernoulli": "vs Euler-Bernoulli", "timoshenko": "vs Timoshenko (k = 5/6)",
              "converged_2d": f"vs 2D QM6 {REFERENCE_MESH[0]} x {REFERENCE_MESH[1]}"}
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), sharey=True)
    colours = {2: "tab:blue", 4: "tab:orange", 6: "tab:green"}
    for ax, ref in zip(axes, titles):
        for el, style in (("q4", "-"), ("qm6", "--")):
            for ny in NY:
                rs = [r for r in runs if r["element"] == el and r["ny"] == ny]
                nx = np.array([r["nx"] for r in rs])
                err = np.array([r["rel_err"][ref] for r in rs])
                ax.loglog(nx, np.abs(err), style, color=colours[ny], label=f"{el.upper()} ny = {ny}")
                neg = err < 0
                ax.loglog(nx[~neg], err[~neg], "o", color=colours[ny], ms=4)
                ax.loglog(nx[neg], -err[neg], "o", mfc="none", color=colours[ny], ms=4)
        ax.set_title(f"{titles[ref]}: {refs[ref]:.3f} Hz", fontsize=10)
        ax.set_xlabel("nx (elements along the beam)")
        ax.set_xticks([20, 50, 100, 200], ["20", "50", "100", "200"])
        ax.minorticks_off()
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("|f1 / f_ref - 1|  (open: below the reference)")
    axes[0].legend(fontsize=7, ncol=2)
    fig.suptitle("Clamped-clamped epoxy beam 0.5 x 0.01 m, first frequency: Q4 (solid) locks, QM6 (dashed)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def slopes(runs: list, ref: str = "converged_2d") -> dict:
    """Least-squares slope of log |rel_err[ref]| against log nx per element and ny (-2: error ~ h^2)."""
    out = {}
    for el in sorted({r["element"] for r in runs}):
        for ny in NY:
            rs = [r for r in runs if r["element"] == el and r["ny"] == ny]
            x = np.log([r["nx"] for r in rs])
            out[f"{el} ny={ny}"] = float(np.polyfit(x, np.log([abs(r["rel_err"][ref]) for r in rs]), 1)[0])
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "out"))
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    refs = {"euler_bernoulli": euler_bernoulli_hz(), "timoshenko": timoshenko_hz(),
            "converged_2d": first_frequency("qm6", *REFERENCE_MESH)}
    runs = []
    for element in ("q4", "qm6"):
        for ny in NY:
            for nx in NX["quick" if args.quick else "full"]:
                f1 = first_frequency(element, nx, ny)
                runs.append({"element": element, "nx": nx, "ny": ny, "f1_hz": f1,
                             "rel_err": {k: f1 / v - 1 for k, v in refs.items()}})
                e = runs[-1]["rel_err"]
                print(f"{element:4s} {nx:4d} x {ny}: f1 = {f1:9.4f} Hz, vs EB {e['euler_bernoulli']:+.3e}, "
                      f"vs Timoshenko {e['timoshenko']:+.3e}, vs 2D {e['converged_2d']:+.3e}", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary = {"references_hz": refs, "reference_mesh": REFERENCE_MESH,
               "timoshenko_correction": refs["timoshenko"] / refs["euler_bernoulli"] - 1,
               "converged_2d_vs_euler_bernoulli": refs["converged_2d"] / refs["euler_bernoulli"] - 1,
               "material": {"E_pa": E, "nu": NU, "rho_kg_m3": RHO, "length_m": LENGTH, "height_m": HEIGHT,
                            "thickness_m": T}, "mass": "lumped (row-sum)",
               "slope_vs_converged_2d": slopes(runs), "runs": runs,
               "wall_s": time.perf_counter() - t0}
    (out / "fem_locking.json").write_text(json.dumps(summary, indent=1))
    _plot(runs, refs, out / "fem_locking.png")
    print(f"references [Hz]: {refs}; Timoshenko correction {summary['timoshenko_correction']:+.4%}; "
          f"2D vs EB {summary['converged_2d_vs_euler_bernoulli']:+.4%}; {summary['wall_s']:.1f} s")
    rounded = {k: round(v, 2) for k, v in summary["slope_vs_converged_2d"].items()}
    print(f"log-log slopes of the error vs the 2D value: {rounded}")


if __name__ == "__main__":
    main()
