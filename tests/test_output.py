"""Writing into an existing --out (issue 9 §6): a folder is replaced as a whole, never mixed."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import rammer_mj.output as output
from rammer_mj import ConfigError, load_config, run_trial
from rammer_mj.cli import main

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def two_trials():
    short = {"solver.duration": 0.05, "control.mode": "ram"}
    a = run_trial(load_config(overrides={**short, "mechanics.elevation_deg": 0.0}))
    b = run_trial(load_config(overrides={**short, "mechanics.elevation_deg": 60.0}))
    return a, b


def _elevation(folder: Path) -> float:
    return json.loads((folder / "summary.json").read_text())["config"]["mechanics"][
        "elevation_deg"]


def test_no_plot_into_an_old_trial_folder_leaves_no_old_ram_png(tmp_path):
    out = tmp_path / "run"
    assert main(["trial", "-q", "--set", "solver.duration=0.05", "--out", str(out)]) == 0
    assert (out / "ram.png").exists()
    assert main(["trial", "-q", "--no-plot", "--set", "solver.duration=0.05", "--set",
                 "mechanics.elevation_deg=60", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "timeseries.csv"]
    assert _elevation(out) == 60.0
    assert not [p for p in tmp_path.iterdir() if p.name != "run"]     # no temporary folder


def test_an_interrupted_write_leaves_the_old_folder_whole(tmp_path, two_trials, monkeypatch):
    a, b = two_trials
    out = tmp_path / "run"
    a.write(out, plot=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real, calls = output.write_atomic, []

    def failing(path, content):
        calls.append(path)
        if len(calls) == 2:          # the second file of the new folder
            raise KeyboardInterrupt
        return real(path, content)

    monkeypatch.setattr(output, "write_atomic", failing)
    with pytest.raises(KeyboardInterrupt):
        b.write(out, plot=False)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two-renames"])
def test_a_folder_is_replaced_in_one_step_either_way(tmp_path, two_trials, monkeypatch,
                                                     exchange):
    a, b = two_trials
    if not exchange:
        monkeypatch.setattr(output, "_exchange", lambda x, y: False)
    out = tmp_path / "run"
    a.write(out)
    os.chmod(out, 0o750)
    b.write(out, plot=False)
    assert _elevation(out) == 60.0 and not (out / "ram.png").exists()
    assert (out.stat().st_mode & 0o777) == 0o750               # the folder keeps its mode
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_an_empty_existing_folder_is_filled_in_place(tmp_path, two_trials):
    out = tmp_path / "empty"
    out.mkdir()
    inode = out.stat().st_ino
    two_trials[0].write(out, plot=False)
    assert out.stat().st_ino == inode and _elevation(out) == 0.0


@pytest.mark.parametrize("foreign", ["notes.txt", "data/", "results.csv"])
def test_a_folder_that_is_not_an_earlier_trial_is_refused_before_the_run(tmp_path, foreign):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    if foreign.endswith("/"):
        (out / foreign).mkdir()
    else:
        (out / foreign).write_text("keep me")
    p = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "trial", "-q", "--out", str(out)],
                       cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and f"it holds {foreign}" in lines[0], p.stderr
    assert "give a new or empty folder" in lines[0]
    assert (out / "summary.json").read_text() == "{}"            # nothing touched


def test_each_command_replaces_only_its_own_output(tmp_path):
    with pytest.raises(ConfigError, match="not an earlier compare output"):
        out = tmp_path / "t"
        out.mkdir()
        (out / "summary.json").write_text("{}")
        output.check_out_dir(out, kind="compare")
    assert output.check_out_dir(tmp_path / "new", kind="compare") == tmp_path / "new"
    with pytest.raises(ConfigError, match="an empty folder name"):
        output.check_out_dir("")


def test_a_written_file_is_flushed_to_disk_before_its_rename(tmp_path, monkeypatch):
    order = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: (order.append("fsync"), real_fsync(fd))[1])
    monkeypatch.setattr(os, "replace", lambda a, b: (order.append("rename"), real_replace(a, b))[1])
    output.write_atomic(tmp_path / "x.txt", "data")
    assert order == ["fsync", "rename", "fsync"]     # the file, then the folder's entry
    assert (tmp_path / "x.txt").read_text() == "data"
