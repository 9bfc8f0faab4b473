"""The operating cases of OPT.toml (a grid, a list, seeded draws) and the robustness draws.

``[cases]`` is a grid (each key a list of values, the product taken, the last key
fastest); ``[[case]]`` tables a list; ``[cases.monte_carlo]`` seeded draws
(``samples``, ``seed``, ``sampling`` and ``KEY = "distribution"``), crossed with
the grid.  They are made by the studies' own :func:`~rammer_mj.studies.grid` and
:func:`~rammer_mj.studies.monte_carlo`, so a value outside its key's range is
refused here as ``sweep`` refuses it.  ``[robustness]`` is read here too: the
draws of the Monte Carlo at the optimum (:mod:`.robustness`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..config import Config, ConfigError, _flatten, param
from ..studies.design import grid, monte_carlo, normalize
from ..studies.vary import MAX_TRIALS

__all__ = ["bad", "keys_of", "read_cases", "read_robustness", "table"]

_MC_SETTINGS = ("samples", "seed", "sampling")


def bad(where: str, why: str, key: str | None = None) -> ConfigError:
    return ConfigError(f"{where}: {why}", key)


def table(doc: Mapping[str, Any], name: str, where: str) -> dict[str, Any]:
    t = doc.get(name, {})
    if not isinstance(t, dict):
        raise bad(where, f"[{name}] must be a table")
    return t


def keys_of(tree: Mapping[str, Any], where: str) -> dict[str, Any]:
    """Flatten ``{"mechanics": {"clearance": ...}}`` and check each key exists."""
    try:
        flat = _flatten(tree)
        for k in flat:
            param(k)
    except ConfigError as err:
        raise bad(where, str(err).removeprefix("config: "), err.key) from None
    return flat


def _draws(spec: Mapping[str, Any], where: str, seed: int) -> list[dict[str, Any]]:
    spec = dict(spec)
    settings = {k: spec.pop(k) for k in _MC_SETTINGS if k in spec}
    vary = keys_of(spec, where)
    samples = settings.get("samples")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise bad(where, f"samples = {samples!r}: give a whole number ≥ 1")
    if not vary:
        raise bad(where, "nothing to draw; add KEY = \"uniform(a, b)\" (or another "
                   "distribution)")
    try:
        return list(monte_carlo(vary, samples, settings.get("seed", seed),
                                settings.get("sampling", "random")))
    except ConfigError as err:
        raise bad(where, str(err).replace("--vary ", "").replace("--samples", "samples")
                   .replace("--seed", "seed").replace("--sampling", "sampling"),
                   err.key) from None


def read_cases(doc, where: str, seed: int) -> list[dict[str, Any]]:
    if "cases" in doc and "case" in doc:
        raise bad(where, "give the cases as a [cases] grid or as [[case]] tables, not both")
    listed: list[dict[str, Any]] | None = None
    draws = None
    if "case" in doc:
        if not isinstance(doc["case"], list):
            raise bad(where, "[[case]] must be an array of tables")
        listed = []
        for n, c in enumerate(doc["case"], 1):
            flat = keys_of(c, f"{where} [[case]] #{n}")
            for k, v in flat.items():
                try:
                    flat[k] = normalize(k, Config({k: v})[k])
                except ConfigError as err:
                    raise bad(f"{where} [[case]] #{n}", str(err).removeprefix("config: "),
                               k) from None
            listed.append(flat)
    elif "cases" in doc:
        spec = dict(table(doc, "cases", where))
        mc = spec.pop("monte_carlo", None)
        if mc is not None:
            if not isinstance(mc, dict):
                raise bad(where, "[cases.monte_carlo] must be a table")
            draws = _draws(mc, f"{where} [cases.monte_carlo]", seed)
        flat = keys_of(spec, f"{where} [cases]")
        if flat:
            try:
                listed = grid({k: v if isinstance(v, list) else [v] for k, v in flat.items()})
            except ConfigError as err:
                raise bad(f"{where} [cases]", str(err).replace("grid: ", "").replace(
                    "--vary ", ""), err.key) from None
    cases = listed if listed is not None else [{}]
    if draws is not None:
        cases = [{**c, **d} for c in cases for d in draws]
    if not cases or (listed is None and draws is None):
        raise bad(where, "zero operating cases; add [cases] (e.g. \"mechanics.elevation_deg\""
                   " = [0, 75]) or [[case]] tables")
    if len(cases) > MAX_TRIALS:
        raise bad(where, f"{len(cases)} cases; use fewer")
    return cases


def read_robustness(doc, where: str, seed: int) -> dict[str, Any] | None:
    if "robustness" not in doc:
        return {"samples": 32, "seed": seed + 1, "sampling": "random", "vary": {}}
    t = dict(table(doc, "robustness", where))
    w = f"{where} [robustness]"
    out = {"samples": t.pop("samples", 32), "seed": t.pop("seed", seed + 1),
           "sampling": t.pop("sampling", "random")}
    if isinstance(out["samples"], bool) or not isinstance(out["samples"], int) or \
            out["samples"] < 0:
        raise bad(w, f"samples = {out['samples']!r}: give a whole number ≥ 0 (0: none)")
    out["vary"] = keys_of(t, w)
    if out["samples"]:
        try:
            monte_carlo(out["vary"], 2, out["seed"], out["sampling"])
        except ConfigError as err:
            raise bad(w, str(err).replace("--vary ", "").replace("--", ""), err.key) from None
    return out if out["samples"] else None
