"""Resume trusts nothing it reads (issue 9 §5): every row checked, study.json checked, durable.

Each corruption of a finished study's folder is one case: the bad line is
dropped, named in one line, its trial runs again, and the study ends with the
same table as before, byte for byte.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from rammer_mj.cli import main
from rammer_mj.studies import read_rows

VARY = ["--vary", "mechanics.elevation_deg=0,10,20,30"]
COMMON = ["--set", "solver.duration=0.05", "--workers", "1", "--quiet", "--no-plot"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("study") / "s"
    assert main(["sweep", *VARY, *COMMON, "--out", str(out)]) == 0
    return out


def _copy(src: Path, dst: Path) -> Path:
    dst.mkdir()
    for f in src.iterdir():
        (dst / f.name).write_bytes(f.read_bytes())
    return dst


def _lines(folder: Path) -> list[bytes]:
    return (folder / "results.csv").read_bytes().split(b"\n")


def _cell(line: bytes, column: str, header: bytes, value: bytes) -> bytes:
    cols = header.split(b",")
    cells = line.split(b",")
    cells[cols.index(column.encode())] = value
    return b",".join(cells)


# (name, how results.csv is spoilt: lines -> lines, the reason named)
def _edit(k: int, column: str, value: bytes):
    return lambda ls: [*ls[:k], _cell(ls[k], column, ls[0], value), *ls[k + 1:]]


CASES = [
    ("non-numeric index", _edit(2, "index", b"x1"), "'index' is 'x1', not a whole number"),
    ("float in an int cell", _edit(2, "steps", b"123.5"), "'steps' is '123.5', not a whole"),
    ("invalid UTF-8", lambda ls: [*ls[:2], b"1,10.0,\xff\xfe\xfd", *ls[3:]], "not valid UTF-8"),
    ("bool cell maybe", _edit(2, "rammed", b"maybe"), "'rammed' is 'maybe', not True/False"),
    ("a NUL byte", lambda ls: [*ls[:2], ls[2][:5] + b"\x00" + ls[2][5:], *ls[3:]],
     "holds a NUL byte"),
    ("an edited input", _edit(2, "mechanics.elevation_deg", b"15.0"),
     "trial 1's mechanics.elevation_deg is '15.0', study.json says '10.0'"),
    ("a verdict beside rammed=False", _edit(2, "verdict", b"within"),
     "'rammed' is False beside verdict 'within'"),
    ("an unknown verdict", _edit(2, "verdict", b"fine"), "'verdict' is 'fine', not one of"),
    ("a cell too few", lambda ls: [*ls[:2], ls[2].rsplit(b",", 1)[0], *ls[3:]], "cells, not"),
    ("an index beyond the study", _edit(2, "index", b"7"), "not a trial of this study (0–3)"),
    ("an error row with figures", _edit(2, "error", b"boom"), "an error row with"),
    ("a torn last line", lambda ls: [*ls[:4], ls[4][:30]], "cut short"),
    # the cycle's columns (issue 8): words, signs, and agreement with the ram's
    ("an unknown outcome", _edit(2, "outcome", b"stuck"), "'outcome' is 'stuck', not one of"),
    ("seated beside rammed=False", _edit(2, "outcome", b"seated"),
     "'outcome' is 'seated' beside rammed=False"),
    ("an unknown reason", _edit(2, "reason", b"gone"), "'reason' is 'gone', not one of"),
    ("a negative depth", _edit(2, "s_max", b"-0.001"), "'s_max' is -0.001, below 0"),
    ("not suspect beside warnings", _edit(2, "suspect", b"False"),
     "'suspect' is False beside warnings"),
    ("a cycle time of an unfinished cycle", _edit(2, "cycle_time", b"3.5"),
     "a 'cycle_time' beside reason 'duration exceeded'"),
    ("an empty oil cell", _edit(2, "oil_cycle", b""), "'oil_cycle' is empty"),
]


@pytest.mark.parametrize("spoil, why", [(c[1], c[2]) for c in CASES], ids=[c[0] for c in CASES])
def test_a_bad_row_is_dropped_named_and_run_again(finished, tmp_path, capsys, spoil, why):
    out = _copy(finished, tmp_path / "s")
    good = (out / "results.csv").read_bytes()
    (out / "results.csv").write_bytes(b"\n".join(spoil(_lines(out))))
    capsys.readouterr()
    rc = main(["sweep", "--resume", "--out", str(out), "--workers", "1", "--no-plot"])
    err = capsys.readouterr().err.splitlines()
    assert rc == 0, err
    notes = [s for s in err if s.startswith("rammer-mj sweep: results.csv: dropped")]
    assert len(notes) == 1, err
    assert "results.csv: dropped 1 bad line, their trials run again" in notes[0]
    assert why in notes[0], notes[0]
    assert any("resuming: 3 done, running 1" in s for s in err), err
    assert (out / "results.csv").read_bytes() == good          # the same table again


def test_a_duplicate_row_is_dropped_and_nothing_runs_again(finished, tmp_path, capsys):
    out = _copy(finished, tmp_path / "s")
    good = (out / "results.csv").read_bytes()
    ls = _lines(out)
    (out / "results.csv").write_bytes(b"\n".join([*ls[:3], ls[2], *ls[3:]]))
    capsys.readouterr()
    assert main(["sweep", "--resume", "--out", str(out), "--workers", "1", "--no-plot"]) == 0
    err = capsys.readouterr().err
    assert "trial 1 again (the first one is kept)" in err and "running 0" in err
    assert (out / "results.csv").read_bytes() == good


def test_a_spoilt_header_is_named_and_the_rows_read_by_position(finished, tmp_path, capsys):
    out = _copy(finished, tmp_path / "s")
    good = (out / "results.csv").read_bytes()
    ls = _lines(out)
    (out / "results.csv").write_bytes(b"\n".join([ls[0].replace(b"verdict", b"verdikt"),
                                                  *ls[1:]]))
    capsys.readouterr()
    assert main(["sweep", "--resume", "--out", str(out), "--workers", "1", "--no-plot"]) == 0
    err = capsys.readouterr().err
    assert "line 1: the header is not this study's columns" in err and "running 0" in err
    assert (out / "results.csv").read_bytes() == good


def test_many_bad_rows_are_one_line(finished, tmp_path, capsys):
    out = _copy(finished, tmp_path / "s")
    ls = _lines(out)
    (out / "results.csv").write_bytes(b"\n".join([ls[0], b"junk", b"more junk", b"\xff",
                                                  b"1,2,3", ls[1], b""]))
    capsys.readouterr()
    assert main(["sweep", "--resume", "--out", str(out), "--workers", "1", "--no-plot"]) == 0
    notes = [s for s in capsys.readouterr().err.splitlines()
             if s.startswith("rammer-mj sweep: results.csv: dropped")]
    assert len(notes) == 1 and "dropped 4 bad lines" in notes[0] and "and 1 more" in notes[0]
    assert len(read_rows(out / "results.csv")) == 4


# ---------------------------------------------------------------------------------------------
# study.json


@pytest.mark.parametrize("content, why", [
    (b"[]", "not a study (a JSON list, not an object)"),
    (b"{", "not valid JSON"),
    (b"\xff\xfe", "not valid JSON"),
    (b'{"format": "rammer-mj sweep 2", "base": {}, "trials": {}}', "'trials' is not a list"),
    (b'{"format": "x"}', "format 'x' is not"),
    (b'{"format": "rammer-mj sweep 2", "base": {"mechanics.elevaton": 1}, "trials": [{}]}',
     "did you mean mechanics.elevation_deg"),
    (b'{"format": "rammer-mj sweep 2", "base": {}, "trials": [{"motor": "diesel"}]}',
     "trial 0: motor = 'diesel' is not allowed"),
])
def test_a_bad_study_json_is_one_line_on_resume_alone(finished, tmp_path, capsys, content, why):
    out = _copy(finished, tmp_path / "s")
    (out / "study.json").write_bytes(content)
    before = (out / "results.csv").read_bytes()
    capsys.readouterr()
    assert main(["sweep", "--resume", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and why in err[0], err
    assert "repeat the sweep's --vary options with --resume" in err[0]
    assert (out / "results.csv").read_bytes() == before


def test_a_bad_study_json_is_rewritten_from_the_arguments(finished, tmp_path, capsys):
    out = _copy(finished, tmp_path / "s")
    good_json = (out / "study.json").read_bytes()
    (out / "study.json").write_bytes(b"[]")
    capsys.readouterr()
    assert main(["sweep", *VARY, *COMMON, "--resume", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "study.json could not be trusted" in err and "written anew" in err
    assert (out / "study.json").read_bytes() == good_json


def test_a_deleted_study_json_resumes_with_the_same_vary(finished, tmp_path, capsys):
    """Issue 9 §5: it said 'add --resume' although --resume was given."""
    out = _copy(finished, tmp_path / "s")
    good = (out / "results.csv").read_bytes()
    (out / "study.json").unlink()
    capsys.readouterr()
    rc = main(["sweep", *VARY, *[a for a in COMMON if a != "--quiet"], "--resume", "--out",
               str(out)])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "add --resume" not in err
    assert "study.json was missing: written anew" in err and "resuming: 4 done, running 0" in err
    assert (out / "results.csv").read_bytes() == good
    # ... and without the --vary options it says what to do
    (out / "study.json").unlink()
    assert main(["sweep", "--resume", "--out", str(out)]) == 2
    assert "repeat its --vary options with --resume" in capsys.readouterr().err


def test_a_finished_row_is_on_disk_before_the_next_trial(tmp_path, monkeypatch):
    """Each appended row is fsynced; every renamed file and its folder too."""
    synced: list[str] = []
    real = os.fsync

    def spy(fd):
        try:
            synced.append(os.path.basename(os.readlink(f"/proc/self/fd/{fd}")))
        except OSError:
            synced.append("?")
        return real(fd)

    import rammer_mj.simulation as simulation

    trials: list[int] = []
    real_run = simulation.run_trial

    def counting(cfg, *a, **kw):
        trials.append(synced.count("results.csv"))   # fsyncs of results.csv before this trial
        return real_run(cfg, *a, **kw)

    monkeypatch.setattr(os, "fsync", spy)
    monkeypatch.setattr(simulation, "run_trial", counting)
    out = tmp_path / "s"
    assert main(["sweep", *VARY, *COMMON, "--out", str(out)]) == 0
    assert trials == [0, 1, 2, 3]           # trial k starts after k rows were made durable
    assert "s" in synced                    # the folder, after the renames
    assert any(n.startswith(".results.csv.") for n in synced)   # a temp file before its rename


# ---------------------------------------------------------------------------------------------
# A study that grows (an optimiser's generations): nothing on disk is computed again


def test_a_growing_study_resumes_without_computing_anything_again(tmp_path, monkeypatch):
    import rammer_mj
    import rammer_mj.simulation as simulation
    from rammer_mj.studies import Pool, Store, Study
    from rammer_mj.studies.runner import run_trials

    real, calls = simulation.run_trial, []

    def counting(cfg, *a, **kw):
        calls.append(cfg["mechanics.elevation_deg"])
        return real(cfg, *a, **kw)

    monkeypatch.setattr(simulation, "run_trial", counting)
    base = rammer_mj.load_config(overrides={"solver.duration": 0.05})
    gen1 = [{"mechanics.elevation_deg": j} for j in (0.0, 10.0)]
    gen2 = [{"mechanics.elevation_deg": j} for j in (10.0, 20.0, 30.0)]
    out = tmp_path / "opt"
    store = Store(out, Study(base, list(gen1), "list"))
    store.open(resume=False)
    try:
        with Pool(workers=1) as pool:
            first = run_trials(store, gen1, pool) + run_trials(store, gen2, pool)
    finally:
        store.close()
    assert calls == [0.0, 10.0, 20.0, 30.0]                 # 10° once, though asked twice
    assert [r["mechanics.elevation_deg"] for r in first] == [0.0, 10.0, 10.0, 20.0, 30.0]
    # a new run of the same optimiser, as after an interrupt: the folder answers everything
    calls.clear()
    again = Store(out, Study(base, list(gen1), "list"))
    again.open(resume=True, grows=True)
    try:
        with Pool(workers=1) as pool:
            second = run_trials(again, gen1, pool) + run_trials(again, gen2, pool)
    finally:
        again.close()
    assert calls == [] and second == first
    assert [r["index"] for r in read_rows(out / "results.csv")] == [0, 1, 2, 3]
