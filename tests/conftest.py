"""Shared test helpers."""

import importlib
import os

import pytest


def need(module: str):
    """Import an optional dependency; skip without it, except in CI, where it must be there.

    CI installs every extra (tools/test.sh), so a missing one there is a broken
    setup and must fail, not pass as a skip.
    """
    if os.environ.get("CI", "").lower() not in ("", "0", "false", "no"):
        return importlib.import_module(module)
    return pytest.importorskip(module)
