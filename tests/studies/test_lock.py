"""One process at a time in a study folder (issue 9 §5): the second says who holds it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rammer_mj import ConfigError
from rammer_mj.studies import read_rows
from rammer_mj.studies.lock import LOCK_NAME, FolderLock

ROOT = Path(__file__).resolve().parents[2]
SWEEP = [sys.executable, "-m", "rammer_mj.cli", "sweep", "--vary",
         "mechanics.elevation_deg=0:70:2", "--set", "solver.duration=0.3", "--workers", "1",
         "--quiet", "--no-plot"]
# Long enough (about 4 s) that a second process started meanwhile finds the first still there.
SLOW = [*SWEEP[:7], "solver.duration=0.85", "--set", "solver.timestep=1e-4", *SWEEP[8:]]


def _rows(path: Path) -> int:
    try:
        return max(0, path.read_text(encoding="utf-8").count("\n") - 1)
    except FileNotFoundError:
        return 0


def _wait_rows(path: Path, n: int, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + 60
    while _rows(path) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no rows written"
        time.sleep(0.005)


def test_the_lock_names_its_holder_and_is_gone_after(tmp_path):
    with FolderLock(tmp_path):
        with pytest.raises(ConfigError) as err:
            FolderLock(tmp_path).acquire()
        msg = str(err.value)
        assert f"is in use by process {os.getpid()} on " in msg and "running since" in msg
        assert "\n" not in msg
    assert not (tmp_path / LOCK_NAME).exists()
    FolderLock(tmp_path).acquire()     # free again (and this one is released at exit)


def test_a_second_resume_on_the_same_folder_is_refused_naming_the_first(tmp_path):
    out = tmp_path / "s"
    first = subprocess.Popen([*SLOW, "--out", str(out)], cwd=ROOT, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        _wait_rows(out / "results.csv", 2, first)
        second = subprocess.run([*SLOW, "--resume", "--out", str(out)], cwd=ROOT,
                                capture_output=True, text=True, timeout=60)
    finally:
        _, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert second.returncode == 2
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and f"is in use by process {first.pid} on " in lines[0]
    assert "rammer-mj sweep" in lines[0] and "wait for it to finish" in lines[0]
    rows = read_rows(out / "results.csv")
    assert [r["index"] for r in rows] == list(range(36))        # every trial exactly once


def test_a_killed_holder_leaves_no_lock(tmp_path):
    out = tmp_path / "s"
    first = subprocess.Popen([*SWEEP, "--out", str(out)], cwd=ROOT, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    _wait_rows(out / "results.csv", 2, first)
    first.send_signal(signal.SIGKILL)
    first.communicate(timeout=60)
    assert (out / LOCK_NAME).exists()             # the file stays; the kernel's lock does not
    res = subprocess.run([*SWEEP, "--resume", "--out", str(out)], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert [r["index"] for r in read_rows(out / "results.csv")] == list(range(36))
    assert not (out / LOCK_NAME).exists()
