"""Reading ``--vary KEY=SPEC``: which values, or which distribution, a key takes.

SPEC is one of

- ``a:b:step`` — a range, end included (``0:70:5``);
- ``v1,v2,...`` — listed values (one is fine), typed by the key: numbers,
  ``true,false``, the key's words (``linear,rotary``; ``none`` for an optional
  key such as ``control.reverse_position``; ``auto`` for ``solver.timestep``);
- a distribution (Monte Carlo, with ``--samples N``): see :mod:`.distributions`.

Every value is checked against its key's range here, so a study with a value
no trial could take is refused before the first trial runs; each message names
the key, what is wrong and the fix.
"""

from __future__ import annotations

import math
import re
from typing import Any

from ..config import ConfigError, _coerce, param, parse_override
from .distributions import (
    Choice,
    Distribution,
    Normal,
    Uniform,
    parse_args,
    scipy_distribution,
    scipy_names,
    unknown,
)

__all__ = ["MAX_TRIALS", "VARY_FORMS", "check_value", "parse_vary", "vary_error"]

MAX_TRIALS = 1_000_000
VARY_FORMS = ("KEY=a:b:step (inclusive end), KEY=v1,v2,... or, with --samples, "
              "KEY=normal(mu,sd), uniform(a,b), choice(v1,v2,...) or a scipy.stats "
              "distribution such as truncnorm(a,b,loc=,scale=)")
_DIST_RE = re.compile(r"^\s*([A-Za-z_][\w]*)\s*\((.*)\)\s*$", re.S)
# "0-70", "0..70", "0 to 70": a range written the way people write one
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_LOOSE_RANGE = re.compile(rf"^\s*({_NUM})\s*(?:-|\.\.|–|to)\s*({_NUM})\s*$")


def vary_error(text: str, problem: str, fix: str, key: str | None = None) -> ConfigError:
    return ConfigError(f"--vary {text}: {problem}; {fix}", key)


def key_of(text: str, key: str):
    """The schema entry of ``key``; ConfigError naming the nearest key if unknown."""
    try:
        return param(key)
    except ConfigError as err:
        msg = str(err).removeprefix("config: ")
        raise ConfigError(f"--vary {text}: {msg}", key) from None


def _number(text: str, key: str, raw: str) -> float:
    raw = raw.strip()
    try:
        x = float(raw)
    except ValueError:
        m = _LOOSE_RANGE.match(raw)
        if m:
            a, b = float(m.group(1)), float(m.group(2))
            step = _nice_step(a, b)
            raise vary_error(text, f"{raw!r} is not a number", f"write a range as start:end:step "
                             f"(end included), e.g. {key}={a:g}:{b:g}:{step:g}", key) from None
        raise vary_error(text, f"{raw!r} is not a number",
                         f"{key} takes {param(key).range_text()}", key) from None
    if not math.isfinite(x):
        raise vary_error(text, f"{raw!r} is not finite", f"{key} takes {param(key).range_text()}",
                         key)
    return x


def _nice_step(a: float, b: float) -> float:
    span = abs(b - a) or 1.0
    step = 10.0 ** math.floor(math.log10(span / 10))
    for m in (1, 2, 5, 10):
        if span / (m * step) <= 15:
            return m * step * (1 if b >= a else -1)
    return step


def check_value(text: str, key: str, value: Any) -> Any:
    """``value`` if ``key`` can take it (type and range), else ConfigError naming the fix."""
    try:
        return _coerce(param(key), value)
    except ConfigError as err:
        msg = str(err).removeprefix("config: ")
        raise ConfigError(f"--vary {text}: {msg}", key) from None


def _value(text: str, key: str, raw: str) -> Any:
    """One listed value for ``key``, typed by the key's kind and checked against its range."""
    p = param(key)
    raw = raw.strip()
    if raw == "":
        raise vary_error(text, "an empty value", "write the values separated by commas, "
                         "e.g. 0.10,0.15,0.20", key)
    low = raw.lower()
    if p.kind == "optional" and low == "none":
        return None
    if low in p.words:
        return low
    if p.kind in ("float", "optional"):
        return check_value(text, key, _number(text, key, raw))
    if p.kind == "bool":
        if low in ("true", "false"):
            return low == "true"
        raise vary_error(text, f"{raw!r} is not true/false", f"write {key}=true,false", key)
    value = parse_override(f"{key}={raw}")[1]
    if value not in p.choices:
        near = [c for c in p.choices if c.startswith(str(value)[:2])]
        hint = f"did you mean {near[0]}? " if near else ""
        raise vary_error(text, f"{value!r} is not a {key}", f"{hint}use {p.range_text()}", key)
    return value


def _clean(x: float) -> float:
    """Round a grid value to 12 significant digits (0.1 + 2·0.1 is 0.3)."""
    return float(f"{x:.12g}")


def _range(text: str, key: str, spec: str) -> list[float]:
    p = param(key)
    parts = spec.split(":")
    if p.kind not in ("float", "optional"):
        example = ",".join(str(c) for c in p.choices) if p.choices else "true,false"
        raise vary_error(text, f"a:b:step needs a numeric key, and {key} takes "
                         f"{p.range_text()}", f"list the values: {key}={example}", key)
    if len(parts) != 3:
        raise vary_error(text, f"{spec!r} is not a:b:step",
                         f"write start:end:step (end included), e.g. {key}=0:70:5", key)
    a, b, step = (_number(text, key, s) for s in parts)
    if step != 0 and not math.isfinite((b - a) / step):
        raise vary_error(text, f"{a:g}:{b:g}:{step:g} has too many values", "use a larger step",
                         key)
    if step == 0 or (b - a) / step < 0:
        good = (abs(step) or 1.0) * (1 if b >= a else -1)
        raise vary_error(text, f"step {step:g} does not go from {a:g} to {b:g}",
                         f"give the step the sign of end - start, e.g. {key}={a:g}:{b:g}:{good:g}",
                         key)
    n = int(math.floor((b - a) / step + 1e-9)) + 1
    if n > MAX_TRIALS:
        raise vary_error(text, f"{n} values", "use a larger step", key)
    values = [_clean(a + i * step) for i in range(n)]
    for v in (values[0], values[-1]):   # a range is inside the key's range if its ends are
        check_value(text, key, v)
    return values


def _distribution(text: str, key: str, name: str, args: str) -> Distribution:
    p = param(key)
    numeric = p.kind in ("float", "optional")
    if name == "choice":
        return Choice(tuple(_value(text, key, s) for s in args.split(",")))
    legacy = name in ("normal", "uniform")
    if not legacy and name not in scipy_names():
        raise vary_error(text, f"unknown distribution {name!r}", unknown(name), key)
    if not numeric:
        raise vary_error(text, f"{name}() needs a numeric key, and {key} takes {p.range_text()}",
                         f"use {key}=choice({','.join(map(str, p.choices)) or 'true,false'})",
                         key)
    try:
        pos, kw = parse_args(args)
    except ValueError as err:
        raise vary_error(text, str(err), "give the positional parameters first", key) from None
    nums = [_number(text, key, s) for s in pos]
    kwnums = [(k, _number(text, key, v)) for k, v in kw]
    if legacy:
        if kwnums or len(nums) != 2:
            form = "normal(mu,sd)" if name == "normal" else "uniform(a,b)"
            n = len(nums) + len(kwnums)
            raise vary_error(text, f"{name}() takes 2 numbers, not {n}", f"write {form}", key)
        x, y = nums
        if name == "normal":
            if y < 0:
                raise vary_error(text, f"the standard deviation {y:g} is negative", "use sd ≥ 0",
                                 key)
            return Normal(x, y)
        if y < x:
            raise vary_error(text, f"uniform({x:g},{y:g}) has its bounds reversed",
                             f"write uniform({y:g},{x:g})", key)
        return Uniform(x, y)
    try:
        return scipy_distribution(name, nums, kwnums)
    except ValueError as err:
        raise vary_error(text, str(err).split(";")[0], str(err).split(";", 1)[-1].strip(),
                         key) from None


def parse_vary(text: str) -> tuple[str, list[Any] | Distribution]:
    """``"KEY=SPEC"`` -> ``(key, [values])`` for a grid or ``(key, Distribution)``.

    Unknown keys, bad syntax, unknown distributions and values outside the
    key's range raise :class:`ConfigError` (one line naming the fix).
    """
    if "=" not in text:
        raise ConfigError(f"--vary {text}: no '='; write {VARY_FORMS}, "
                          "e.g. --vary mechanics.elevation_deg=0:70:5")
    key, spec = (s.strip() for s in text.split("=", 1))
    if not key:
        raise vary_error(text, "no key before '='", "see `rammer-mj keys` for the keys")
    key_of(text, key)
    if not spec:
        raise vary_error(text, "no values after '='", f"write {VARY_FORMS}", key)
    m = _DIST_RE.match(spec)
    if m:
        return key, _distribution(text, key, m.group(1).lower(), m.group(2))
    if "(" in spec or ")" in spec:
        raise vary_error(text, f"{spec!r} is not a distribution",
                         "write normal(mu,sd), uniform(a,b), choice(v1,v2,...) or a scipy.stats "
                         "name with its parameters", key)
    if ":" in spec:
        return key, _range(text, key, spec)
    return key, [_value(text, key, s) for s in spec.split(",")]
