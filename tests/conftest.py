"""Shared test helpers: an optional package is a skip on a developer's machine, a failure in CI.

CI (``.ci/run``, which sets ``CI=true`` itself) installs every extra (tools/test.sh), so a
package or program missing there is a broken setup: the tests that need it must fail, not
pass as an empty skip.  Use :func:`need` for a package, :func:`unavailable` for anything
else a test cannot run without (a browser).
"""

import importlib
import os

import pytest


def in_ci() -> bool:
    """True when the CI variable is set to anything but '', 0, false or no."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def unavailable(reason: str, *, what: str = "these tests") -> None:
    """Skip with ``reason``; in CI fail instead (CI must run ``what``)."""
    if in_ci():
        pytest.fail(f"{reason}: CI must run {what}", pytrace=False)
    pytest.skip(reason)


def need(module: str):
    """Import an optional dependency; skip without it, except in CI, where it must be there."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        unavailable(f"{module} is not installed ({exc})")
