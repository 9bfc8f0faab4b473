"""The package metadata: no deprecated license table, every package in the wheel."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_the_license_is_an_spdx_string_for_a_setuptools_that_reads_it():
    doc = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert doc["project"]["license"] == "MIT"      # a table is deprecated (setuptools ≥ 77)
    req = [r for r in doc["build-system"]["requires"] if r.startswith("setuptools")]
    assert req == ["setuptools>=77"]


def test_every_python_package_of_the_tree_is_listed():
    doc = tomllib.loads((ROOT / "pyproject.toml").read_text())
    listed = set(doc["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts)
             for top in ("rammer_mj", "hydraulics", "viewer")
             for p in (ROOT / top).rglob("__init__.py")}
    assert found <= listed, found - listed
