"""An optimisation problem: reading OPT.toml and refusing a bad one before anything runs.

::

    config = "base.toml"                 # optional, relative to this file
    [set]                                # optional overrides of the base configuration
    "control.mode" = "cycle"
    [variables]                          # design variables: key = [lower, upper], the key's units
    "mechanics.linkage_stiffness" = [5e4, 1e6]
    [cases]                              # a grid every design must meet (or [[case]] tables)
    motor = ["linear", "rotary"]
    "mechanics.elevation_deg" = [0, 75]
    [cases.monte_carlo]                  # optional: seeded draws, crossed with the grid
    samples = 4
    "mechanics.tray_friction" = "uniform(0.10, 0.20)"
    [[constraints]]                      # per case, on a summary key (SI)
    key = "outcome"
    equals = "seated"
    [[constraints]]
    key = "v_shell_end"
    table1 = true                        # inside Table 1's band ...
    margin = 0.1                         # ... by 0.1 m/s at each end
    [objective]                          # one ([[objectives]] twice: a Pareto front)
    minimize = "cycle_time"              # or a weighted sum {cycle_time = 1, oil_cycle = 0.5}
    over = "max"                         # the worst case (or "mean")
    [optimizer]                          # differential evolution's settings
    seed = 1
    [robustness]                         # the Monte Carlo at the optimum (see .robustness)

Every refusal is a :class:`~rammer_mj.config.ConfigError` whose one line names
the file, the section and the fix.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import Config, ConfigError, load_config, param
from ..studies.design import normalize
from ..studies.study import with_auto_step
from .cases import bad, keys_of, read_cases, read_robustness, table
from .quantities import CYCLE_ONLY, NUMERIC, ROW_KEYS, WORDS, label

__all__ = ["Constraint", "Objective", "Problem", "Variable", "load_problem"]

_TOP = ("config", "set", "variables", "cases", "case", "constraints", "objective", "objectives",
        "optimizer", "robustness")
_OPTIMIZER = {"seed": 0, "popsize": 5, "maxiter": 20, "tol": 0.01, "mutation": [0.5, 1.0],
              "recombination": 0.7, "init": "latinhypercube", "polish": True,
              "polish_xtol": 2e-3, "polish_maxiter": 40, "pareto_points": 4}


@dataclass(frozen=True)
class Variable:
    key: str
    lo: float
    hi: float


@dataclass(frozen=True)
class Constraint:
    """One condition every case must meet: ``key`` equals a word, or lies in [lo, hi]."""

    key: str
    equals: Any = None
    lo: float | None = None
    hi: float | None = None
    table1: bool = False
    margin: float = 0.0

    def text(self) -> str:
        if self.equals is not None:
            return f"{self.key} = {self.equals}"
        if self.table1:
            return f"{self.key} inside Table 1" + (f" by {self.margin:g} m/s" if self.margin
                                                    else "")
        name, unit, sc = label(self.key)
        u = f" {unit}" if unit else ""
        parts = []
        if self.lo is not None:
            parts.append(f"≥ {self.lo * sc:g}{u}")
        if self.hi is not None:
            parts.append(f"≤ {self.hi * sc:g}{u}")
        return f"{name} " + " and ".join(parts)


@dataclass(frozen=True)
class Objective:
    """Σ weight·(key in people's units), each taken over the cases by ``over``."""

    terms: tuple[tuple[str, float], ...]
    over: str = "max"

    def text(self) -> str:
        parts = []
        for k, w in self.terms:
            name, unit = label(k)[:2]
            parts.append(("" if w == 1 else f"{w:g}·") + name + (f" [{unit}]" if unit else ""))
        agg = "worst case" if self.over == "max" else "mean"
        return " + ".join(parts) + f" ({agg} over the cases)"

    @property
    def unit(self) -> str:
        return label(self.terms[0][0])[1] if len(self.terms) == 1 else ""


@dataclass
class Problem:
    """What to vary, where every design must work, what it must meet and what to minimise."""

    base: Config
    variables: list[Variable]
    cases: list[dict[str, Any]]
    constraints: list[Constraint]
    objectives: list[Objective]
    settings: dict[str, Any] = field(default_factory=lambda: dict(_OPTIMIZER))
    robustness: dict[str, Any] | None = None
    fill: dict[str, Any] = field(default_factory=dict)   # keys every trial states
    source: str = ""                                    # the problem file's text

    @property
    def keys(self) -> list[str]:
        return [v.key for v in self.variables]

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [(v.lo, v.hi) for v in self.variables]

    def design(self, x) -> dict[str, float]:
        return {v.key: float(xi) for v, xi in zip(self.variables, x, strict=True)}

    def trial(self, x, case: Mapping[str, Any]) -> dict[str, Any]:
        """The inputs of design ``x`` in ``case``: every key the store's study varies."""
        return {**self.fill, **self.design(x), **case}

    def base_x(self) -> list[float]:
        """The base configuration's design (the defaults, as the user's base sets them)."""
        return [float(self.base[v.key]) for v in self.variables]

    def config(self, x) -> Config:
        """The configuration of design ``x`` (the base, not a case): best.toml's."""
        given = {k: self.base[k] for k in self.base.given}
        return Config({**given, **self.design(x)})


def _variables(doc, where: str, base: Config) -> list[Variable]:
    out = []
    for key, b in keys_of(table(doc, "variables", where), f"{where} [variables]").items():
        w = f"{where} [variables] {key}"
        p = param(key)
        if p.kind not in ("float", "optional") or key == "solver.timestep":
            raise bad(w, f"is not a numeric key ({p.range_text()}); put it in [cases] or [set]",
                       key)
        if not (isinstance(b, list) and len(b) == 2 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in b)):
            d = p.default if isinstance(p.default, float) and p.default else 1.0
            raise bad(w, f"= {str(b)[:40]} is not [lower, upper]; write e.g. "
                       f"[{d * 0.5:g}, {d * 2:g}]", key)
        lo, hi = float(b[0]), float(b[1])
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise bad(w, "bounds must be finite numbers", key)
        if lo > hi:
            raise bad(w, f"bounds reversed ([{lo:g}, {hi:g}]); write [{hi:g}, {lo:g}]", key)
        if lo == hi:
            raise bad(w, f"lower = upper = {lo:g}; fix it under [set] instead", key)
        for v in (lo, hi):
            try:
                Config({**{k: base[k] for k in base.given}, key: v})
            except ConfigError as err:
                raise bad(w, f"bound {v:g} is outside what the key takes "
                           f"({str(err).removeprefix('config: ')})", key) from None
        out.append(Variable(key, lo, hi))
    if not out:
        raise bad(where, "no design variables; add [variables] with KEY = [lower, upper]")
    return out


def _constraint(c: Any, where: str) -> Constraint:
    if not isinstance(c, dict):
        raise bad(where, "must be a table with key = \"...\"")
    allowed = {"key", "equals", "min", "max", "table1", "margin"}
    extra = sorted(set(c) - allowed)
    if extra:
        raise bad(where, f"unknown field {extra[0]!r}; use {', '.join(sorted(allowed))}")
    key = c.get("key")
    if key not in ROW_KEYS or key in ("engine", "motor", "steps"):
        raise bad(where, f"key = {key!r} is not a summary key a constraint can use; use one "
                   f"of {', '.join(k for k in ROW_KEYS if k in NUMERIC or k in WORDS)}")
    forms = [f for f in ("equals", "min", "max", "table1") if f in c]
    if not forms:
        raise bad(where, f"{key}: say what it must meet (equals, min, max or table1 = true)")
    if "equals" in c:
        if len(forms) > 1:
            raise bad(where, f"{key}: equals stands alone (drop min/max/table1)")
        choices = WORDS.get(key, ())
        if key in NUMERIC:
            raise bad(where, f"{key} is a number; bound it with min = / max =")
        if choices is not None and c["equals"] not in choices:
            raise bad(where, f"{key} = {c['equals']!r} cannot happen; use one of "
                       f"{', '.join(map(str, choices))}")
        return Constraint(key, equals=c["equals"])
    if key not in NUMERIC:
        raise bad(where, f"{key} is not a number; require a value with equals = ...")

    def num(name: str) -> float | None:
        v = c.get(name)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise bad(where, f"{key}: {name} = {v!r} is not a number")
        return float(v)

    lo, hi, margin = num("min"), num("max"), num("margin") or 0.0
    if c.get("table1") not in (None, True, False):
        raise bad(where, f"{key}: table1 = {c['table1']!r}; write table1 = true")
    if c.get("table1"):
        if key != "v_shell_end":
            raise bad(where, f"table1 applies to v_shell_end (Table 1's ramming velocity), "
                       f"not {key}")
        if margin < 0:
            raise bad(where, f"margin = {margin:g}: give a margin ≥ 0 m/s inside the band")
    elif "margin" in c:
        raise bad(where, f"{key}: margin goes with table1 = true; fold it into min/max")
    if lo is not None and hi is not None and lo > hi:
        raise bad(where, f"{key}: min {lo:g} > max {hi:g}; swap them")
    return Constraint(key, lo=lo, hi=hi, table1=bool(c.get("table1")), margin=margin)


def _objective(o: Any, where: str) -> Objective:
    if not isinstance(o, dict):
        raise bad(where, "must be a table with minimize = \"...\"")
    extra = sorted(set(o) - {"minimize", "over"})
    if extra:
        raise bad(where, f"unknown field {extra[0]!r}; use minimize and over")
    m = o.get("minimize")
    if m is None:
        raise bad(where, "no objective; write minimize = \"cycle_time\" (or a weighted sum "
                   "{cycle_time = 1, oil_cycle = 0.5})")
    terms = {m: 1.0} if isinstance(m, str) else m
    if not isinstance(terms, dict) or not terms:
        raise bad(where, f"minimize = {str(m)[:40]}: give a key or a table of key = weight")
    out = []
    for k, w in terms.items():
        if k not in NUMERIC:
            raise bad(where, f"minimize {k!r}: not a numeric summary key; use one of "
                       f"{', '.join(NUMERIC)}")
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not 0 < abs(w) <= 1e3:
            raise bad(where, f"minimize {k} weight {w!r}: give a number, 0 < |w| ≤ 1000 "
                       "(per people's unit: s, L, kN, MPa)")
        out.append((k, float(w)))
    over = o.get("over", "max")
    if over not in ("max", "mean"):
        raise bad(where, f"over = {over!r}: use \"max\" (worst case) or \"mean\"")
    return Objective(tuple(out), over)


def _settings(doc, where: str) -> dict[str, Any]:
    given = table(doc, "optimizer", where)
    out = dict(_OPTIMIZER)
    for k, v in given.items():
        if k not in out:
            raise bad(f"{where} [optimizer]", f"unknown setting {k!r}; use "
                       f"{', '.join(_OPTIMIZER)}")
        d = out[k]
        ok = (isinstance(v, bool) if isinstance(d, bool) else
              isinstance(v, int) and not isinstance(v, bool) and v >= (0 if k == "seed" else 1)
              if isinstance(d, int) else
              isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v < 10
              if isinstance(d, float) else
              v in ("latinhypercube", "sobol", "halton", "random") if k == "init" else
              (isinstance(v, (int, float)) and 0 <= v <= 2) or (
                  isinstance(v, list) and len(v) == 2 and 0 <= v[0] <= v[1] <= 2))
        if not ok:
            raise bad(f"{where} [optimizer]", f"{k} = {v!r} is not a valid {k} (default "
                       f"{d!r})")
        out[k] = v
    return out


def load_problem(path: str | Path) -> Problem:
    """The problem in ``path`` (see the module doc); ConfigError (one line) if it is bad."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such file; check the path") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"{p}: cannot read it ({getattr(err, 'strerror', None) or err})"
                          ) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{p}: not valid TOML ({err}); fix the syntax") from None
    return problem_from_dict(doc, str(p), p.parent, text)


def problem_from_dict(doc: Mapping[str, Any], where: str = "problem",
                      folder: Path | None = None, source: str = "") -> Problem:
    """The problem a parsed OPT.toml holds (``folder``: where ``config =`` is relative to)."""
    unknown = sorted(set(doc) - set(_TOP))
    if unknown:
        raise bad(where, f"unknown section or key {unknown[0]!r}; use {', '.join(_TOP)}")
    cfg_path = doc.get("config")
    if cfg_path is not None and not isinstance(cfg_path, str):
        raise bad(where, "config = must be the path of a configuration file")
    if cfg_path is not None and folder is not None:
        cfg_path = str(folder / cfg_path)
    try:
        base = load_config(cfg_path, keys_of(table(doc, "set", where), f"{where} [set]"))
    except ConfigError as err:
        raise bad(where, str(err), err.key) from None
    settings = _settings(doc, where)
    variables = _variables(doc, where, base)
    cases = read_cases(doc, where, settings["seed"])
    case_keys = {k for c in cases for k in c}
    clash = [v.key for v in variables if v.key in case_keys]
    if clash:
        raise bad(where, f"{clash[0]} is a design variable and a case key; keep it in one")
    cons = doc.get("constraints", [])
    if not isinstance(cons, list):
        raise bad(where, "constraints must be [[constraints]] tables")
    constraints = [_constraint(c, f"{where} [[constraints]] #{n}") for n, c in
                   enumerate(cons, 1)]
    if "objective" in doc and "objectives" in doc:
        raise bad(where, "give [objective] (one) or [[objectives]] (one or two), not both")
    objs = [doc["objective"]] if "objective" in doc else doc.get("objectives", [])
    if not isinstance(objs, list) or not objs:
        raise bad(where, "no objective; add [objective] with minimize = \"cycle_time\"")
    if len(objs) > 2:
        raise bad(where, f"{len(objs)} objectives; give one, or two for a Pareto front")
    objectives = [_objective(o, f"{where} [objective]") for o in objs]
    rob = read_robustness(doc, where, settings["seed"])
    clash = [k for k in (rob or {}).get("vary", {}) if k in {v.key for v in variables}]
    if clash:
        raise bad(where, f"[robustness] draws {clash[0]}, a design variable; draw tolerances "
                   "of the operating conditions")
    base = with_auto_step(base, [*case_keys, *(rob or {}).get("vary", {})])
    fill_keys = [k for k in (rob or {}).get("vary", {}) if k not in case_keys]
    fill = {k: normalize(k, base[k]) for k in fill_keys}
    prob = Problem(base, variables, cases, constraints, objectives, settings, rob, fill, source)
    _check_cycle_keys(prob, where)
    return prob


def _check_cycle_keys(prob: Problem, where: str) -> None:
    """A key that is None in ram mode cannot be constrained or minimised there."""
    used = [c.key for c in prob.constraints] + [k for o in prob.objectives for k, _ in o.terms]
    cyc = [k for k in used if k in CYCLE_ONLY]
    if not cyc:
        return
    for case in prob.cases:
        mode = case.get("control.mode", prob.base["control.mode"])
        if mode == "ram":
            raise bad(where, f"{cyc[0]} has no value when control.mode = \"ram\" (no band, no "
                       "reversal); set control.mode = \"cycle\", or use verdict/v_shell_end")
