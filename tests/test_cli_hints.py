"""The command line names the usual slips (issue 10 §2): --set KEY VALUE, --out ''."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "rammer_mj.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=120)


@pytest.mark.parametrize("command", [["trial"], ["compare"], ["static-force"],
                                     ["sweep", "--vary", "mechanics.elevation_deg=0,1"]])
def test_set_key_space_value_says_key_equals_value_is_needed(tmp_path, command):
    p = _cli(*command, "--set", "mechanics.elevation_deg", "45", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert "'mechanics.elevation_deg' has no '='" in lines[0]
    assert "--set mechanics.elevation_deg=<value>" in lines[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", [["trial"], ["compare"], ["static-force"],
                                     ["sweep", "--vary", "mechanics.elevation_deg=0,1"]])
def test_an_empty_out_is_an_error_not_the_current_folder(tmp_path, command):
    p = _cli(*command, "--out", "", cwd=tmp_path)
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "an empty folder name" in p.stderr
    assert list(tmp_path.iterdir()) == []
