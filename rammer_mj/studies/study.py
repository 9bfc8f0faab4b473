"""A study: a base configuration and its trials, and study.json, which records them.

``study.json`` is what ``--resume`` trusts a folder by, so reading one checks
everything in it (a JSON object of this format, a valid base configuration,
a list of trials whose keys and values are valid) and says in one line what
is wrong.  Before the first trial runs, :func:`check_trials` builds every
trial's configuration and checks its time step, so a study no trial could
run — a value out of range, a contradiction, a step every trial would refuse —
is refused as a whole, as ``trial`` would refuse it, and nothing is written.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..config import AUTO, Config, ConfigError, _coerce, param
from .design import SAMPLINGS, grid, monte_carlo, normalize
from .rows import row_columns
from .vary import parse_vary, vary_error

__all__ = ["FORMAT", "MODES", "Study", "StudyFileError", "base_inputs", "check_trials",
           "study_from_vary", "with_auto_step"]

FORMAT = "rammer-mj sweep 2"
_FORMATS = ("rammer-mj sweep 1", FORMAT)
MODES = ("grid", "monte-carlo", "list")


class StudyFileError(ConfigError):
    """study.json cannot be trusted (the message says why, in one line)."""


@dataclass
class Study:
    """A base configuration and its trials (inputs that differ from the base)."""

    base: Config
    trials: list[dict[str, Any]]
    mode: str = "grid"                     # "grid", "monte-carlo" or "list"
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        self.trials = [{k: normalize(k, v) for k, v in t.items()} for t in self.trials]
        if not self.trials:
            raise ConfigError("no trials; give at least one --vary value")

    @property
    def keys(self) -> list[str]:
        seen: dict[str, None] = {}
        for t in self.trials:
            for k in t:
                seen.setdefault(k, None)
        return list(seen)

    @property
    def columns(self) -> list[str]:
        return row_columns(self.keys)

    def base_inputs(self) -> dict[str, Any]:
        """The keys the base configuration sets (the rest are defaults or follow from them).

        A trial is these plus its own inputs, so what follows from a varied key
        follows it: ``control.reverse_pressure`` from ``source.pressure_mean``, the
        projectile mass from ``ammunition.preset``.
        """
        return base_inputs(self.base)

    def config(self, i: int) -> Config:
        """Trial ``i``'s configuration (its step still "auto" if the study's is)."""
        return Config({**self.base_inputs(), **self.trials[i]})

    def to_json(self) -> dict[str, Any]:
        return {"format": FORMAT, "mode": self.mode, **self.meta,
                "keys": self.keys, "base": self.base_inputs(), "trials": self.trials}

    def same(self, other: Study) -> bool:
        """The same trials on the same base (what --resume requires)."""
        def norm(s: Study):
            return json.loads(json.dumps({"base": s.base_inputs(), "trials": s.trials}))
        return norm(self) == norm(other)

    @classmethod
    def from_json(cls, doc: Any, where: str = "study.json") -> Study:
        """The study a study.json holds; StudyFileError (one line) if it is not a valid one."""
        def bad(why: str) -> StudyFileError:
            return StudyFileError(f"{where}: {why}")

        if not isinstance(doc, dict):
            raise bad(f"not a study (a JSON {type(doc).__name__}, not an object)")
        if doc.get("format") not in _FORMATS:
            raise bad(f"format {str(doc.get('format'))[:40]!r} is not {FORMAT!r}")
        base, trials, mode = doc.get("base"), doc.get("trials"), doc.get("mode", "list")
        if not isinstance(base, dict):
            raise bad("'base' is not a configuration")
        if not isinstance(trials, list) or not trials or \
                not all(isinstance(t, dict) for t in trials):
            raise bad("'trials' is not a list of trials")
        if mode not in MODES:
            raise bad(f"mode {str(mode)[:20]!r} is not one of {', '.join(MODES)}")
        try:
            cfg = Config(base)
        except ConfigError as err:
            raise bad(f"its base configuration: {str(err).removeprefix('config: ')}") from None
        for i, t in enumerate(trials):
            for k, v in t.items():
                try:
                    p = param(k)
                except ConfigError as err:
                    raise bad(f"trial {i}: {str(err).removeprefix('config: ')}") from None
                if v is None and p.kind != "optional":
                    raise bad(f"trial {i}: {k} is null")
                if v is not None:
                    try:
                        _coerce(p, v)
                    except ConfigError as err:
                        raise bad(f"trial {i}: {str(err).removeprefix('config: ')}") from None
        meta = {k: v for k, v in doc.items() if k not in ("format", "mode", "keys", "base",
                                                          "trials")}
        try:
            return cls(cfg, list(trials), mode, meta)
        except (ConfigError, TypeError, ValueError) as err:
            raise bad(f"its trials: {err}") from None


def base_inputs(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The keys a configuration sets: all of a plain mapping, a Config's given keys."""
    if isinstance(cfg, Config):
        return {k: cfg[k] for k in cfg.given}
    return dict(cfg)


def with_auto_step(base: Config, varied: Sequence[str] = ()) -> Config:
    """``base`` with solver.timestep = "auto" unless the user set the step (or varies it)."""
    if "solver.timestep" in base.given or "solver.timestep" in varied:
        return base
    return base.replace({"solver.timestep": AUTO})


def study_from_vary(base: Config, vary: Sequence[str], samples: int | None = None,
                    seed: int | None = None, sampling: str | None = None) -> Study:
    """The study of ``--vary`` options (a grid, or Monte Carlo with ``samples``)."""
    if not vary:
        raise ConfigError("nothing to vary; add --vary KEY=SPEC, "
                          "e.g. --vary mechanics.elevation_deg=0:70:5")
    parsed: dict[str, Any] = {}
    for text in vary:
        key, spec = parse_vary(text)
        if key in parsed:
            raise vary_error(text, f"{key} is varied twice", "give each key one --vary", key)
        if samples is None and not isinstance(spec, list):
            raise vary_error(text, f"{text.split('=', 1)[1].strip()} is a distribution",
                             "add --samples N (Monte Carlo), or list grid values a:b:step", key)
        if samples is not None and isinstance(spec, list) and len(spec) > 1:
            raise vary_error(text, "a grid in a Monte Carlo study",
                             "use a distribution, e.g. uniform(a,b) or choice(v1,v2,...), "
                             "or drop --samples for a grid", key)
        parsed[key] = spec
    if samples is None:
        if seed is not None:
            raise ConfigError("--seed applies to Monte Carlo; add --samples N, or drop --seed")
        if sampling is not None:
            raise ConfigError("--sampling applies to Monte Carlo; add --samples N, "
                              "or drop --sampling")
        return Study(base, grid(parsed), "grid", {"vary": list(vary)})
    seed = 0 if seed is None else seed
    sampling = sampling or "random"
    if sampling not in SAMPLINGS:
        raise ConfigError(f"--sampling {sampling}: use one of {', '.join(SAMPLINGS)}")
    meta = {"vary": list(vary), "samples": samples, "seed": seed}
    if sampling != "random":
        meta["sampling"] = sampling
    return Study(base, monte_carlo(parsed, samples, seed, sampling), "monte-carlo", meta)


def _inputs_text(trial: Mapping[str, Any]) -> str:
    parts = [f"{k}={'none' if v is None else (f'{v:g}' if isinstance(v, float) else v)}"
             for k, v in trial.items()]
    return " ".join(parts) or "the base configuration"


def check_trials(study: Study, todo: Sequence[int] | None = None,
                 fix: str = "change the --vary values or --set") -> None:
    """Refuse, before any trial runs, a study with a trial no engine would run.

    Each trial's configuration is built (ranges, contradictions between keys)
    and its time step checked (eq. 16, RK4, resolution; "auto" resolved): any
    refusal refuses the study, naming how many trials and the first one.
    """
    from ..stability import check_timestep

    todo = range(len(study.trials)) if todo is None else todo
    seen: dict[Config, str | None] = {}
    bad: list[tuple[int, str]] = []
    for i in todo:
        try:
            cfg = study.config(i)
            if cfg not in seen:
                try:
                    check_timestep(cfg)
                    seen[cfg] = None
                except ConfigError as err:
                    seen[cfg] = str(err)
            if seen[cfg] is not None:
                raise ConfigError(seen[cfg])
        except ConfigError as err:
            bad.append((i, str(err).removeprefix("config: ")))
    if not bad:
        return
    i, why = bad[0]
    if len(bad) == len(todo):
        if not study.trials[i] or all(b[1] == why for b in bad):
            raise ConfigError(f"every trial would refuse this: {why}")
    raise ConfigError(f"{len(bad)} of {len(todo)} trials cannot run, e.g. #{i} "
                      f"({_inputs_text(study.trials[i])}): {why}; {fix}")
