"""A test that needs an optional package fails in CI instead of passing empty (issue 14 §5)."""

import os
import re
import subprocess
import tomllib
from pathlib import Path

import pytest
from conftest import in_ci, need

ROOT = Path(__file__).resolve().parent.parent
# import names whose distribution is called otherwise
MISSING = "no_such_package_rammer_mj"
DISTRIBUTION = {"distributed": "dask", "pyarrow.parquet": "pyarrow", "PIL": "pillow"}


def _extras() -> set[str]:
    doc = tomllib.loads((ROOT / "pyproject.toml").read_text())
    names = set()
    for reqs in [doc["project"]["dependencies"], *doc["project"]["optional-dependencies"].values()]:
        names |= {re.split(r"[\[<>=~! ]", r, maxsplit=1)[0].lower() for r in reqs}
    return names


def test_every_package_a_test_needs_is_installed_by_the_test_setup():
    """tools/test.sh installs .[test,dask,study]: whatever a test asks need() for is there."""
    needed = set()
    for path in (ROOT / "tests").rglob("test_*.py"):
        needed |= set(re.findall(r'\bneed\("([\w.]+)"\)', path.read_text(encoding="utf-8")))
    assert "psutil" in needed
    missing = {m for m in needed
               if DISTRIBUTION.get(m, m.split(".")[0]).lower() not in _extras()}
    assert not missing, f"needed by tests but in no extra of pyproject.toml: {missing}"


def test_no_test_skips_by_hand():
    """Skips go through conftest's need()/unavailable(), which fail in CI."""
    bad = []
    for path in (ROOT / "tests").rglob("*.py"):
        if path.name in ("conftest.py", Path(__file__).name):
            continue
        text = path.read_text(encoding="utf-8")
        for pat in ("importorskip", "pytest.skip(", "mark.skipif", "mark.skip("):
            if pat in text:
                bad.append(f"{path.relative_to(ROOT)}: {pat}")
    assert not bad, bad


@pytest.mark.parametrize("ci, outcome", [("true", "fail"), ("", "skip"), ("0", "skip")])
def test_a_missing_package_fails_in_ci_and_skips_elsewhere(monkeypatch, ci, outcome):
    monkeypatch.setenv("CI", ci)
    assert in_ci() == (outcome == "fail")
    expected = pytest.fail.Exception if outcome == "fail" else pytest.skip.Exception
    with pytest.raises(expected):
        need(MISSING)


def test_ci_run_sets_ci_itself():
    """.ci/run run by hand must behave as in CI: it exports CI=true before the tests."""
    script = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    # the script up to its exec line, then print what the tests would see
    body = script.split("exec bash tools/test.sh")[0] + 'echo "CI=$CI"\n'
    res = subprocess.run(["bash", "-c", body], cwd=ROOT / ".ci", env=env, capture_output=True,
                         text=True, timeout=30)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "CI=true"
    assert script.rstrip().endswith("exec bash tools/test.sh")
