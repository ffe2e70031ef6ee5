"""Records of full runs (granlammps/reproduce/records/<id>.json) and the catalog views made from them."""
import json
import os
import re
import shlex
import subprocess
from datetime import datetime, timezone
from pathlib import Path

import pytest

import granlammps
import granlammps.reproduce as reproduce
from granlammps import cli
from granlammps.errors import ScenarioError
from granlammps.reproduce import DESCRIPTIONS, Report, parse_realizations, records, registry

ROOT = Path(__file__).resolve().parents[1]
EID = "chain-solitary"  # its function is replaced by a stub below: no engine runs in this file


@pytest.fixture
def stub(monkeypatch):
    """``EID`` replaced by an experiment that runs nothing and notes the Context it got."""
    seen = []

    def experiment(ctx):
        seen.append(ctx)
        return Report(values={"speed_m_per_s": 668.2544, "eps": [0.0, 0.5], "ratio": [1.0, 0.25], "wall_s": 12.34},
                      thesis={"speed_m_per_s": 670.0})

    registry()
    monkeypatch.setitem(reproduce._REGISTRY, EID, experiment)
    return seen


def _reproduce(tmp_path, *flags):
    return cli.main(["reproduce", EID, *flags, "--out", str(tmp_path / "out"), "--records", str(tmp_path / "rec")])


def test_record_refuses_a_quick_result(tmp_path, stub):
    assert _reproduce(tmp_path, "--record") == 2  # refused before running
    assert stub == [] and not (tmp_path / "out").exists()
    _reproduce(tmp_path)  # a quick run, then recording its result by hand
    with pytest.raises(ScenarioError, match="--record.*quick"):
        records.record(tmp_path / "out" / EID / "result.json", "granlammps reproduce x", folder=tmp_path / "rec")
    assert not list((tmp_path / "rec").glob("*"))


def test_full_run_is_recorded_with_command_commit_date_machine(tmp_path, stub):
    assert _reproduce(tmp_path, "--full", "--seed", "7", "--realizations", "4,0.6=15", "--record") == 0
    result = json.loads((tmp_path / "out" / EID / "result.json").read_text())
    path = tmp_path / "rec" / f"{EID}.json"
    doc = json.loads(path.read_text())
    rec = doc.pop("recorded")
    assert doc == result  # the result.json, whole
    assert rec["command"] == f"granlammps reproduce {EID} --full --seed 7 --realizations 4,0.6=15"
    assert rec["wall_s"] == result["wall_s"] and rec["machine"]["cores"] == os.cpu_count()
    assert rec["machine"]["ranks"] == 1
    # the commit of the package that ran: HEAD when it is the top of a git work tree (an editable install),
    # "unknown" for an installed copy (CI installs with `pip install .`)
    pkg = Path(granlammps.__file__).resolve().parents[1]
    top = subprocess.run(["git", "-C", str(pkg), "rev-parse", "--show-toplevel", "HEAD"], capture_output=True, text=True)
    lines = top.stdout.split()
    in_tree = top.returncode == 0 and len(lines) == 2 and Path(lines[0]).resolve() == pkg
    assert rec["commit"] == (lines[1] if in_tree else "unknown")
    age = datetime.now(timezone.utc) - datetime.fromisoformat(rec["finished_utc"])
    assert 0 <= age.total_seconds() < 60
    # atomic: no temporary file left; readable by others (a shipped file)
    assert [p.name for p in path.parent.iterdir()] == [path.name] and path.stat().st_mode & 0o777 == 0o644


def test_record_names_the_commit_the_run_started_from(tmp_path, stub, monkeypatch):
    # a long run keeps the code it imported: the record names the state at its start, and says so when
    # the tree has moved on by its end
    assert _reproduce(tmp_path, "--full") == 0
    monkeypatch.setattr(records, "git_state", lambda: ("b" * 40, False))
    path = records.record(tmp_path / "out" / EID / "result.json", "granlammps reproduce x --full",
                          folder=tmp_path / "rec", state=("a" * 40, True))
    rec = json.loads(path.read_text())["recorded"]
    assert rec["commit"] == "a" * 40 and rec["code_modified"] is True
    assert rec["code_changed_during_run"] == {"commit_at_end": "b" * 40, "code_modified_at_end": False}
    path = records.record(tmp_path / "out" / EID / "result.json", "granlammps reproduce x --full",
                          folder=tmp_path / "rec", state=("b" * 40, False))
    rec = json.loads(path.read_text())["recorded"]
    assert rec["commit"] == "b" * 40 and "code_changed_during_run" not in rec


def test_record_command_reruns_with_the_options_of_the_record(tmp_path, stub):
    assert _reproduce(tmp_path, "--full", "--seed", "7", "--realizations", "4,0.6=15", "--record") == 0
    first = records.load(EID, tmp_path / "rec")["recorded"]
    argv = ["record", EID, "--quiet", "--note", "a test", "--out", str(tmp_path / "again"),
            "--records", str(tmp_path / "rec")]
    assert cli.main(argv) == 0
    ctx = stub[-1]
    assert (ctx.mode, ctx.seed, ctx.realizations, ctx.progress) == ("full", 7, parse_realizations("4,0.6=15"), False)
    again = records.load(EID, tmp_path / "rec")["recorded"]
    assert again["command"] == first["command"] and again["finished_utc"] >= first["finished_utc"]
    assert again["note"] == "a test" and "note" not in first
    for bad in (["record"], ["record", EID, "--all"], ["record", "no-such-id"]):
        assert cli.main(bad + ["--records", str(tmp_path / "rec")]) == 2


def test_short_forms_round_to_three_digits_and_mark_timings():
    assert records.short(668.2544) == "668" and records.short(1.5493956e-10) == "1.55e-10"
    assert records.short(True) == "yes" and records.short(None) == "n/a" and records.short(3551) == "3551"
    assert records.short(list(range(10))) == "[0, …, 5, …, 9] (10 values)"
    assert records.short({"a": 0.12345, "b": 2}) == "{a: 0.123, b: 2}"
    assert records.short([[1, 2], [3, 4]]) is None  # nested arrays have no short form
    # a list read against the eps it was computed at
    doc = {"values": {"eps": [0.0, 0.5], "ratio": [1.0, 0.25]}}
    assert records.ours(doc) == "ratio = {0: 1, 0.5: 0.25}"
    # a wall time is a timing, never shown as an exact result
    assert records.item("wall_per_point_s", 12.3456) == "wall_per_point_s ≈ 12 s wall (timing)"
    assert records.ours({"values": {"wall_s": 12.3456}, "headline": ["wall_s"]}) == "wall_s ≈ 12 s wall (timing)"


def _one_record(tmp_path, value: float) -> Path:
    """A records folder holding only a copy of the shipped record of ``EID`` with A_simulated = value."""
    doc = records.load(EID)
    doc["values"]["A_simulated"] = value
    folder = tmp_path / "rec"
    folder.mkdir()
    (folder / f"{EID}.json").write_text(json.dumps(doc))
    return folder


def test_listing_table_and_coverage_come_from_the_records(tmp_path):
    folder = _one_record(tmp_path, 123.456)
    reg = registry()
    out = records.listing(folder)
    assert re.search(rf"^{EID}\s+recorded\s.*\n\s+ours: A_simulated = 123;", out, flags=re.M)
    others = [e for e in DESCRIPTIONS if e in reg and e != EID]
    assert all(re.search(rf"^{re.escape(e)}\s+implemented\s", out, flags=re.M) for e in others)
    row = next(r for r in records.table(folder).splitlines() if r.startswith(f"| `{EID}` |"))
    cells = [c.strip() for c in row.strip("|").split(" | ")]
    assert cells[2].startswith("A_simulated = 123;") and "A_theory = 271" in cells[3]
    assert cells[4].startswith("recorded ")
    n = sum(e in reg for e in DESCRIPTIONS)
    assert records.coverage(folder).startswith(f"{n} of the {len(DESCRIPTIONS)} catalog ids are implemented, "
                                               f"1 of them with recorded full-size results")


def test_sync_readme_rewrites_both_blocks(tmp_path):
    folder = _one_record(tmp_path, 200.0)
    readme = tmp_path / "README.md"
    readme.write_text("# x\n\nIt does <!-- coverage:start -->old<!-- coverage:end -->.\n\n"
                      "## Catalog\n\n<!-- catalog:start -->\nold\n<!-- catalog:end -->\n\nafter\n")
    assert records.sync_readme(readme, folder)
    text = readme.read_text()
    assert records.coverage_block(folder) in text and records.readme_block(folder) in text
    assert text.endswith("\n\nafter\n") and "old" not in text
    assert not records.sync_readme(readme, folder)


def test_every_shipped_record_is_a_full_run_with_the_command_that_reruns_it():
    shipped = records.load_all()
    assert shipped and Path(cli.RECORDS) == records.RECORDS  # the folder `reproduce --record` writes to
    for eid, doc in shipped.items():
        assert doc["id"] == eid and doc["mode"] == "full", eid
        rec = doc["recorded"]
        argv = shlex.split(rec["command"])
        opts = cli.build_parser().parse_args(argv[argv.index("granlammps") + 1:])
        assert (opts.command, opts.id, opts.full) == ("reproduce", eid, True), eid
        if opts.realizations is not None:
            assert parse_realizations(opts.realizations) and "realizations" in doc, eid
        assert rec["commit"] and rec["machine"]["cores"] >= 1 and rec["machine"]["ranks"] >= 1, eid
        assert records.ours(doc), f"{eid}: no value has a short form for the catalog"


def test_the_experiment_passes_progress_to_its_runs(tmp_path, capsys):
    # chain-solitary (quick, ~1 s a run) gives ctx.progress to granlammps.run: a bar when asked, none with False
    for progress, bar in ((True, True), (False, False)):
        reproduce.run_experiment(EID, "quick", out=tmp_path, progress=progress)
        assert ("chain bm6" in capsys.readouterr().err) == bar, progress
