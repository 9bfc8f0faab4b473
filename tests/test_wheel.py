"""A wheel built from the tree installs in a fresh venv and runs from another folder."""

import json
import os
import shutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    dist = tmp_path_factory.mktemp("dist")
    # a copy of the tree, so the build leaves no build/ or egg-info behind in it
    src = tmp_path_factory.mktemp("src") / "rammer-mj"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".venv", ".git", "__pycache__", "*.egg-info", "build", "dist", "rammer-runs",
        "test-artifacts", ".pytest_cache", ".ruff_cache"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                    "-w", str(dist), str(src)], check=True, capture_output=True, timeout=300)
    (whl,) = dist.glob("rammer_mj-*.whl")
    return whl


def test_wheel_carries_the_model_and_the_three_packages(wheel):
    import zipfile

    names = zipfile.ZipFile(wheel).namelist()
    assert "rammer_mj/models/rammer.xml" in names
    for pkg in ("rammer_mj/__init__.py", "hydraulics/__init__.py", "viewer/__init__.py"):
        assert pkg in names
    assert not any(n.startswith("tests/") for n in names)


def test_wheel_installs_in_a_fresh_venv_and_runs_a_trial(wheel, tmp_path):
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    py = env_dir / "bin" / "python"
    # Dependencies come from the package index (pip's cache makes this quick).
    subprocess.run([str(py), "-m", "pip", "install", "-q", str(wheel)], check=True,
                   timeout=900, env={**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"})
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = elsewhere / "run"
    p = subprocess.run([str(env_dir / "bin" / "rammer-mj"), "trial", "--quiet", "--out", str(out)],
                       cwd=elsewhere, capture_output=True, text=True, timeout=300,
                       env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["rammed"] and s["verdict"] == "within"
    where = subprocess.run([str(py), "-c", "import rammer_mj; print(rammer_mj.MODEL_PATH)"],
                           cwd=elsewhere, capture_output=True, text=True, check=True).stdout
    assert str(env_dir) in where and str(ROOT) not in where
