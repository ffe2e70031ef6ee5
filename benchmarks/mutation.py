"""Mutation testing of the physics core with cosmic-ray: does the default suite catch a wrong number?

    python benchmarks/mutation.py [--sample 25] [--seed 1] [--only contact,deck] [--work DIR]

For each target module of :data:`TARGETS` (contact law, chain kernels, schemes, peaks between steps,
contact events, LAMMPS deck writing, peak observers, decay and wavefront analysis, solitary-wave
width) it asks cosmic-ray for every mutant, keeps the operators listed in :data:`KEEP` (one
meaningful change per site: + <-> -, * <-> /, ** -> *, a comparison's boundary and direction, a
number, a negation, a boolean, a loop that never runs; bit-shift and bitwise swaps are left out: they
turn floats into TypeErrors that any test kills, which would inflate the score, and removing
``@njit`` only makes code slower), draws ``--sample`` of them at random (``--seed``), and runs each
against the tests of the DEFAULT suite that exercise the module (``tests`` of the target; a subset
of the default suite, so a mutant killed here is killed by the default suite; a survivor may still
be killed by another default test, so the score is a lower bound).

Mutations are applied to a copy of the working tree (``--work``, default
``/tmp/granlammps-mutation``), never to the tree itself; the copy is imported through PYTHONPATH.
A rerun resumes: finished mutants are kept in ``<work>/<target>.sqlite``.  The summary (score per
target and overall, every survivor with its diff) goes to ``benchmarks/out/mutation.json`` and is
printed.  Equivalent mutants (same program behaviour) are classified by hand in
:data:`EQUIVALENT` (job diff hash -> reason) and left out of the score.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import shlex
import sqlite3
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent

#: target name -> (module path, tests of the default suite that exercise it)
TARGETS = {
    "contact": ("granlammps/physics/contact.py", ["tests/test_contact.py", "tests/test_chain_schemes.py"]),
    "kernels_base": ("granlammps/engines/chain/kernels_base.py", ["tests/test_chain_schemes.py", "tests/test_contact.py"]),
    "schemes": ("granlammps/engines/chain/schemes.py", ["tests/test_chain_schemes.py"]),
    "hermite": ("granlammps/engines/chain/hermite.py", ["tests/test_chain_schemes.py", "tests/test_peaks.py"]),
    "events": ("granlammps/engines/chain/events.py", ["tests/test_chain_schemes.py", "tests/test_contact.py"]),
    "deck": ("granlammps/engines/lammps/deck.py", ["tests/test_lammps_engine.py", "tests/test_scene_minimal.py"]),
    "peaks": ("granlammps/observe/peaks.py", ["tests/test_peaks.py", "tests/test_observers.py"]),
    "decay": ("granlammps/analysis/decay.py",
              ["tests/test_decay_analysis.py", "tests/test_decay_rates.py", "tests/test_regimes.py"]),
    "wavefront": ("granlammps/analysis/wavefront.py", ["tests/test_wavefront.py", "tests/test_plane_waves.py"]),
    "solitary": ("granlammps/analysis/solitary.py",
                 ["tests/test_runlength.py", "tests/test_chain_study.py", "-k", "width or solitary or runlength or wave"]),
}

#: cosmic-ray operators kept (one meaningful mutation per site, see the module docstring)
KEEP = (
    "core/NumberReplacer", "core/AddNot", "core/ReplaceTrueWithFalse", "core/ReplaceFalseWithTrue",
    "core/ZeroIterationForLoop", "core/ReplaceAndWithOr", "core/ReplaceOrWithAnd",
    "core/ReplaceBinaryOperator_Add_Sub", "core/ReplaceBinaryOperator_Sub_Add",
    "core/ReplaceBinaryOperator_Mul_Div", "core/ReplaceBinaryOperator_Div_Mul",
    "core/ReplaceBinaryOperator_Pow_Mul", "core/ReplaceUnaryOperator_USub_UAdd",
    "core/ReplaceComparisonOperator_Lt_LtE", "core/ReplaceComparisonOperator_LtE_Lt",
    "core/ReplaceComparisonOperator_Gt_GtE", "core/ReplaceComparisonOperator_GtE_Gt",
    "core/ReplaceComparisonOperator_Lt_Gt", "core/ReplaceComparisonOperator_Gt_Lt",
    "core/ReplaceComparisonOperator_LtE_GtE", "core/ReplaceComparisonOperator_GtE_LtE",
    "core/ReplaceComparisonOperator_Eq_NotEq", "core/ReplaceComparisonOperator_NotEq_Eq",
    "core/ReplaceBreakWithContinue", "core/ReplaceContinueWithBreak",
)

#: "module function: mutated line" of a survivor (:func:`_key`) -> why the mutant is equivalent (the same
#: results; filled in by reading the survivors)
EQUIVALENT: dict[str, str] = {
    "deck.py render_deck: data_name=data_name, pair_coeffs=pair_coeff_lines(p), skin=f\"{ 1.2 * p.radii.min():.17g}\",":
        "the neighbour skin only sets how often LAMMPS rebuilds its lists: 1.2 R instead of 0.2 R is slower, same forces",
    "deck.py render_deck: observables=observable_lines(observers), thermo_every=max( 0, steps), steps=\"{steps}\",":
        "thermo output interval: runs have >= 1 step, so max(0, steps) = max(1, steps); thermo is only logged",
    "deck.py render_deck: observables=observable_lines(observers), thermo_every=max( 2, steps), steps=\"{steps}\",":
        "thermo output interval of a 1-step run (2 instead of 1): only the log changes",
    "peaks.py _refine: idx = np.flatnonzero((y1 >= y0) & (y1 > y2) & (curv <= 0.0))":
        "y1 >= y0 and y1 > y2 already give curv = (y0 - y1) + (y2 - y1) < 0: the curvature test never decides",
    "peaks.py _refine: idx = np.flatnonzero((y1 >= y0) & (y1 > y2) & (curv < 1.0))":
        "y1 >= y0 and y1 > y2 already give curv < 0: the curvature test never decides",
    "peaks.py _refine: idx = np.flatnonzero((y1 >= y0) & (y1 >= y2) & (curv < 0.0))":
        "differs only when two consecutive samples are exactly equal; then the neighbouring triple refines the "
        "same top by its parabola instead",
    "peaks.py _refine: idx = np.flatnonzero((y1 > y0) & (y1 > y2) & (curv < 0.0))":
        "differs only on exactly equal consecutive samples (as above)",
    "kernels_base.py exact_force: d = d if d >= 0.0 else 0.0": "at d = 0 both branches give 0",
    "peaks.py __init__: self._t1 = -1.0": "overwritten by the first update before any use",
    "peaks.py __init__: self._dt = -1.0": "a dead attribute (never read)",
    "peaks.py _refine: if idx.size == -1:": "an early return for an empty selection: the code after it does nothing then",
    "decay.py fit_decay: finite = alpha > 0 and beta > 0 and 0 < F01 < np.inf and 0 < F02 <= np.inf":
        "F02 = exp(intercept of a least-squares fit of finite data) is finite",
    "wavefront.py leading_peaks: off = np.where(den < 0, 0.5 * (y0 - y2) / np.where(den < 1, den, -1.0), 0.0).clip(-0.5, 0.5)":
        "the inner where only guards the division; the outer where den < 0 discards every value it changes",
    "decay.py fit_decay: tiny = -1.0":
        "differs only for a residual of exactly 0, where log(0) = -inf orders the two BICs as 1e-300 does",
    'solitary.py summary: f_total = amplitude(res["peak_force"][ -1], w)': "a run of one chain: its member -1 is its member 0",
    'solitary.py summary: ke, pe = energetics.time_means(res["time"], res["ke"][0], res["pe"][ -1], scene.impact_energy, t0, t1)':
        "a run of one chain: its member -1 is its member 0",
    'solitary.py ordered_speed: return speed(scene.positions, res["peak_force_time"][ -1], Window(n_beads // 4, 3 * n_beads // 4))':
        "a run of one chain: its member -1 is its member 0",
    "solitary.py summary: a_theory = contact.nesterenko_A(scene.E[0], scene.nu[ 1], scene.radii[0], scene.densities[0])":
        "summary() and ordered_speed() are for ordered chains: every bead has the same E, nu, R, rho",
    "solitary.py summary: a_theory = contact.nesterenko_A(scene.E[0], scene.nu[0], scene.radii[ 1], scene.densities[0])":
        "summary() and ordered_speed() are for ordered chains: every bead has the same E, nu, R, rho",
    "solitary.py summary: a_theory = contact.nesterenko_A(scene.E[0], scene.nu[0], scene.radii[0], scene.densities[ 1])":
        "summary() and ordered_speed() are for ordered chains: every bead has the same E, nu, R, rho",
    "solitary.py None: SLOWEST_SPEED = 299.0": "a longer run: the peaks in the window are the same (the run only goes on after the wave has passed)",
    "solitary.py ordered_speed: duration=n_beads * 3 * radius / SLOWEST_SPEED, observers=(PeakForce(Every(1)),))":
        "a longer run: the peaks in the window are the same (the run only goes on after the wave has passed)",
}

#: survivors that are not equivalent but that no test can see by design (reason kept in the report)
UNSEEN = {
    "solitary.py amplitude: return float(np.mean(peak_force[w.first : w.last + 0]))":
        "one bead fewer in the mean peak force of a steady pulse: its peaks are equal along the window (not measured how closely)",
    "solitary.py amplitude: return float(np.mean(peak_force[w.first : w.last + 2]))":
        "one bead more in the mean peak force of a steady pulse (as above)",
    "solitary.py speed: idx = np.arange(w.first, w.last + 2)":
        "one bead more in the speed fit of a steady pulse (as above)",
    'solitary.py ordered_speed: return speed(scene.positions, res["peak_force_time"][0], Window(n_beads // 4, 3 * n_beads // 5))':
        "a shorter interior window for the ordered chain's speed: a steady pulse has the same speed over any",
}


def _key(module: str, function: str | None, diff: str | None) -> str:
    """A survivor's identity that survives edits elsewhere in the file: file, function, the mutated line."""
    plus = [ln[1:].strip() for ln in (diff or "").splitlines() if ln.startswith("+") and not ln.startswith("+++")]
    return f"{Path(module).name} {function}: {plus[0] if plus else ''}"


def _copy_tree(work: Path, rev: str | None) -> Path:
    """The working tree's tracked and new (unignored) files copied to ``work/tree`` (or commit ``rev``'s
    files, by ``git archive``)."""
    tree = work / "tree"
    if rev:
        tree.mkdir(parents=True, exist_ok=True)
        arch = subprocess.run(["git", "archive", rev], cwd=ROOT, check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", tree], input=arch, check=True)
        return tree
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.split()
    for rel in files:
        src, dst = ROOT / rel, tree / rel
        if not src.is_file():
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        data = src.read_bytes()
        if not dst.exists() or dst.read_bytes() != data:
            dst.write_bytes(data)
    return tree


def _command(module: str, tests: list[str]) -> str:
    """The test command of one mutant.  For the compiled chain kernels, numba's on-disk cache goes to a
    fresh folder each time: its cache checks only each function's own file, so a mutant of
    kernels_base.py would otherwise run the schemes compiled with the unmutated law inlined."""
    cmd = shlex.join([str(BIN / "python"), "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests])
    if "engines/chain/" not in module:
        return cmd
    return "sh -c " + shlex.quote(f"d=$(mktemp -d); NUMBA_CACHE_DIR=$d {cmd}; r=$?; rm -rf $d; exit $r")


def _config(work: Path, name: str, module: str, tests: list[str]) -> Path:
    cfg = work / f"{name}.toml"
    command = json.dumps(_command(module, tests))  # a TOML basic string is a JSON string
    cfg.write_text(f'[cosmic-ray]\nmodule-path = "{module}"\ntimeout = 900.0\nexcluded-modules = []\n'
                   f'test-command = {command}\n\n[cosmic-ray.distributor]\nname = "local"\n')
    return cfg


def _baseline(tree: Path, env: dict, module: str, tests: list[str]) -> None:
    """The unmutated tests must pass, or every mutant would count as killed."""
    r = subprocess.run(shlex.split(_command(module, tests)), cwd=tree, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"baseline fails ({' '.join(tests)}):\n{r.stdout[-2000:]}")


def _init(tree: Path, cfg: Path, db: Path, sample: int, seed: int) -> None:
    """A new session holding ``sample`` mutants drawn from the kept operators (nothing if ``db`` exists)."""
    if db.exists():
        return
    subprocess.run([BIN / "cosmic-ray", "init", cfg, db], cwd=tree, check=True, capture_output=True)
    con = sqlite3.connect(db)
    jobs = [j for j, op in con.execute("select job_id, operator_name from mutation_specs") if op in KEEP]
    keep = set(random.Random(seed).sample(sorted(jobs), min(sample, len(jobs))))
    drop = [(j,) for (j,) in con.execute("select job_id from work_items") if j not in keep]
    con.executemany("delete from mutation_specs where job_id = ?", drop)
    con.executemany("delete from work_items where job_id = ?", drop)
    con.commit()
    con.close()


def _results(db: Path) -> list[dict]:
    con = sqlite3.connect(db)
    rows = con.execute(
        "select s.job_id, s.operator_name, s.start_pos_row, s.definition_name, r.worker_outcome, r.test_outcome, "
        "r.diff "
        "from mutation_specs s left join work_results r on s.job_id = r.job_id").fetchall()
    con.close()
    keys = ("job", "operator", "line", "function", "worker_outcome", "test_outcome", "diff")
    return [dict(zip(keys, row)) for row in rows]


def _wide_tests(tree: Path, module: str, function: str | None) -> list[str]:
    """The default-suite test files that name the mutated ``function`` (or, for a private one, a public
    function of the module that calls it; else the module's dotted path)."""
    import ast
    import re

    body = ast.parse((tree / module).read_text()).body
    defs = {n.name: n for n in body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    names = {function} if function and not function.startswith("_") else set()
    if not names and function in defs:
        names = {n for n, d in defs.items() if not n.startswith("_")
                 and any(isinstance(x, ast.Name) and x.id == function for x in ast.walk(d))}
    names = names or {module.removesuffix(".py").replace("/", ".")}
    pat = re.compile(r"\b(" + "|".join(re.escape(n) for n in sorted(names)) + r")\b")
    return sorted(str(p.relative_to(tree)) for p in (tree / "tests").glob("test_*.py") if pat.search(p.read_text()))


def _module_tests(tree: Path, module: str) -> list[str]:
    """The default-suite test files that name the module itself (``decay.``, ``from ... import decay``):
    the wider set for a mutant in a function no test names (a helper the module's public functions use)."""
    import re

    stem = Path(module).stem
    pat = re.compile(rf"\b{re.escape(stem)}\.|import [^\n]*\b{re.escape(stem)}\b")
    return sorted(str(p.relative_to(tree)) for p in (tree / "tests").glob("test_*.py") if pat.search(p.read_text()))


def _retry_survivors(tree: Path, env: dict, db: Path, module: str) -> None:
    """Run each survivor again against the test files that name its function or use its module
    (:func:`_wide_tests`, :func:`_module_tests`; the
    mutant applied by ``cosmic-ray apply``, the file restored afterwards); the outcome is kept in the
    session's ``wide`` table."""
    con = sqlite3.connect(db)
    con.execute("create table if not exists wide (job_id primary key, outcome, tests)")
    rows = con.execute("select r.job_id, s.definition_name, s.operator_name, s.occurrence from work_results r join "
                       "mutation_specs s on r.job_id = s.job_id where r.test_outcome = 'SURVIVED' and r.job_id not in "
                       "(select job_id from wide)").fetchall()
    source = tree / module
    original = source.read_bytes()
    for job, function, operator, occurrence in rows:
        tests = sorted(set(_wide_tests(tree, module, function)) | set(_module_tests(tree, module)))
        subprocess.run([BIN / "cosmic-ray", "apply", module, operator, str(occurrence)], cwd=tree, check=True,
                       capture_output=True)
        try:
            r = subprocess.run(shlex.split(_command(module, tests)), cwd=tree, env=env, capture_output=True,
                               text=True, timeout=1800)
            outcome = "survived_wide" if r.returncode == 0 else "killed_wide"
        except subprocess.TimeoutExpired:
            outcome = "killed_wide"  # a timeout: cosmic-ray counts it as killed too
        finally:
            source.write_bytes(original)
        con.execute("insert into wide values (?, ?, ?)", (job, outcome, " ".join(tests)))
        con.commit()
    con.close()


def _wide(db: Path) -> dict:
    con = sqlite3.connect(db)
    try:
        return dict(con.execute("select job_id, outcome from wide"))
    except sqlite3.OperationalError:
        return {}
    finally:
        con.close()


def _summary(name: str, module: str, rows: list[dict], wide: dict) -> dict:
    """Counts of one target: cosmic-ray's KILLED (a timeout counts as killed), SURVIVED, INCOMPETENT (the
    mutant does not run at all: left out of the score), the survivors killed by the wider tests, and the
    equivalent survivors of :data:`EQUIVALENT`."""
    done = [r for r in rows if r["test_outcome"] is not None]
    outcome = [(r["test_outcome"] or "").upper() for r in done]
    incompetent = outcome.count("INCOMPETENT")
    surv = [r for r, o in zip(done, outcome) if o == "SURVIVED"]
    wide_kills = [r for r in surv if wide.get(r["job"]) == "killed_wide"]
    surv = [r for r in surv if wide.get(r["job"]) != "killed_wide"]
    for r in surv:
        r["key"] = _key(module, r["function"], r["diff"])
        r["equivalent"] = EQUIVALENT.get(r["key"])
        r["why_unseen"] = UNSEEN.get(r["key"])
    real = [r for r in surv if not r["equivalent"]]
    killed = outcome.count("KILLED") + len(wide_kills)
    scored = killed + len(real)
    return {"module": module, "sampled": len(rows), "done": len(done), "killed": killed,
            "killed_by_wider_tests": len(wide_kills), "incompetent": incompetent, "survived": len(real),
            "equivalent": len(surv) - len(real), "score": killed / scored if scored else None, "survivors": surv}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--sample", type=int, default=25, help="mutants drawn per target (default 25)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--only", default="", help="comma-separated target names (default: all)")
    p.add_argument("--work", default="/tmp/granlammps-mutation")
    p.add_argument("--rev", default=None, help="mutate this commit's files instead of the working tree")
    p.add_argument("--wide", action="store_true",
                   help="run each survivor again against every default-suite test file naming its function")
    p.add_argument("--report-only", action="store_true", help="summarise the sessions already run")
    a = p.parse_args(argv)
    work = Path(a.work)
    work.mkdir(parents=True, exist_ok=True)
    names = [n for n in TARGETS if not a.only or n in a.only.split(",")]
    tree = work / "tree" if a.report_only else _copy_tree(work, a.rev)
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = {}
    for name in names:
        module, tests = TARGETS[name]
        tests = [t for t in tests if not t.endswith(".py") or (tree / t).exists()]
        db = work / f"{name}.sqlite"
        if not a.report_only:
            cfg = _config(work, name, module, tests)
            _baseline(tree, env, module, tests)
            _init(tree, cfg, db, a.sample, a.seed)
            subprocess.run([BIN / "cosmic-ray", "exec", cfg, db], cwd=tree, env=env, check=True)
            if a.wide:
                _retry_survivors(tree, env, db, module)
        out[name] = _summary(name, module, _results(db), _wide(db)) | {"tests": tests}
        s = out[name]
        print(f"{name:13s} {s['done']:3d}/{s['sampled']:3d} run, killed {s['killed']:3d}, survived {s['survived']:3d}, "
              f"equivalent {s['equivalent']:2d}, score {s['score'] if s['score'] is None else round(s['score'], 3)}",
              flush=True)
    tot = [s for s in out.values() if s["score"] is not None]
    killed = sum(s["killed"] for s in tot)
    scored = killed + sum(s["survived"] for s in tot)
    print(f"overall: {killed}/{scored} non-equivalent mutants killed = {killed / max(scored, 1):.3f}")
    dest = ROOT / "benchmarks" / "out" / "mutation.json"
    dest.parent.mkdir(exist_ok=True)
    dest.write_text(json.dumps({"sample": a.sample, "seed": a.seed, "targets": out,
                                "overall": {"killed": killed, "scored": scored}}, indent=1))
    print(f"written {dest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
