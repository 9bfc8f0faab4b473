"""The MuJoCo trial against the independent reference: the cases and the error measures.

Ram mode (``CASES``, issues 2 and 3), over the whole ram: max |Δv_shell| and
max |Δv_rammer| as a share of the peak shell velocity, max |Δp| of the peak
pressure, |Δt_ram|, |Δv_shell_end| relative.  General bounds (``BOUNDS``) 1 %,
2 %, 2 %, 2 ms, 1 %; each case with published figures is held to about twice
them (``case_bounds``, issue 14 §2), t_ram to 10 µs at most.

Cycle mode (``CYCLE_CASES``, issue 8: both motors, 0–75°, flick and pressure
switch, one that falls back, one with a soft linkage, one rough tray), over
the whole cycle on the common time grid: max |Δv_shell| and max |Δv_rammer|
≤ 1 % of that velocity's peak |v| in the reference, max |Δp| ≤ 2 % of the
peak pressure, s_max within 2 %, the same outcome, cycle time within 5 ms
(``CYCLE_BOUNDS``); each case with published figures at about twice them
(``cycle_case_bounds``).
The pointwise measures leave out the samples from one step before to
``IMPACT_WINDOW`` after each inelastic impact of the reference (the rammer on
a stop, the shell on its retainer): there the reference's velocity jumps, and
a soft MuJoCo stop that takes a few steps to arrest the body differs there by
a large share of the peak however good it is elsewhere.  The window is also
the tolerance on the impact's time: a body arrested earlier than one step before
the reference's impact, or still moving after the window, is caught by the
pointwise measures on either side of it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .results import TrialResult

__all__ = ["ACCURACY_MARGIN", "BOUNDS", "CASES", "CYCLE_BOUNDS", "CYCLE_CASES", "IMPACT_WINDOW",
           "PUBLISHED", "PUBLISHED_CYCLE", "SUPPLY_CASES", "SUPPLY_CYCLE_CASES", "T_RAM_MAX",
           "case_bounds", "cycle_case_bounds", "cycle_errors", "engine_errors",
           "reference_impacts", "supply_error", "within_bounds", "within_cycle_bounds"]

BOUNDS = {"v_shell": 0.01, "v_rammer": 0.02, "p": 0.02, "t_ram": 2e-3, "v_end": 0.01}

# Each case is held to about twice the figure the README publishes for it ("Accuracy and
# speed", as bench/accuracy_table.py prints it), so a regression of a few times is caught;
# a figure printed as 0 counts as one unit of its last digit.  t_ram (the in-step Hermite
# interpolation of the crossing) is held to T_RAM_MAX at most.  A case without a row below
# (a new one) is held to the general BOUNDS until its row is added: run
# bench/accuracy_table.py, paste its row here and into the README table.
ACCURACY_MARGIN = 2.0
T_RAM_MAX = 10e-6  # s
_RAM_COLUMNS = (("v_shell", 1e-2), ("v_rammer", 1e-2), ("p", 1e-2), ("t_ram", 1e-3),
                ("v_end", 1e-2))                    # the README's units: %, %, %, ms, %
_RAM_LAST_DIGIT = {"v_shell": 1e-5, "v_rammer": 1e-5, "p": 1e-5, "t_ram": 1e-7, "v_end": 1e-6}
# Δv_shell %, Δv_rammer %, Δp %, Δt_ram ms, Δv_end %   (README, measured 2026-12-20)
PUBLISHED: dict[str, tuple[float, ...]] = {
    "linear-default": (0.000, 0.002, 0.001, 0.0000, 0.0001),
    "linear-60deg": (0.015, 0.014, 0.001, 0.0000, 0.0000),
    "linear-soft-rough": (0.000, 0.001, 0.001, 0.0002, 0.0000),
    "linear-damped-no-weight-30deg": (0.035, 0.144, 0.025, 0.0010, 0.0001),
    "linear-stiff-70deg": (0.018, 0.017, 0.003, 0.0000, 0.0000),
    "linear-damped-2000": (0.311, 0.923, 0.167, 0.0010, 0.0006),
    "linear-very-stiff": (0.227, 0.635, 0.081, 0.0061, 0.0739),
    "linear-losses": (0.000, 0.002, 0.001, 0.0000, 0.0000),
    "linear-no-clearance-no-friction": (0.000, 0.001, 0.001, 0.0002, 0.0000),
    "linear-minus-5deg-long-ram": (0.000, 0.002, 0.001, 0.0005, 0.0001),
    "linear-surging-source-30deg": (0.020, 0.028, 0.012, 0.0013, 0.0022),
    "rotary-default": (0.001, 0.002, 0.001, 0.0000, 0.0005),
    "rotary-instant-distributor": (0.000, 0.001, 0.000, 0.0001, 0.0000),
    "rotary-60deg": (0.021, 0.020, 0.001, 0.0003, 0.0002),
    "rotary-soft": (0.000, 0.001, 0.001, 0.0000, 0.0001),
    "rotary-damped-no-weight-30deg": (0.008, 0.018, 0.002, 0.0028, 0.0000),
}


def _bounds(row, columns, last_digit, general) -> dict[str, float]:
    return {key: min(general[key], ACCURACY_MARGIN * max(value * unit, last_digit[key]))
            for (key, unit), value in zip(columns, row, strict=True)}


def case_bounds(name: str) -> dict[str, float]:
    """The bounds of ram case ``name``: ACCURACY_MARGIN × its published figures (see above)."""
    if name not in PUBLISHED:
        return dict(BOUNDS)
    out = _bounds(PUBLISHED[name], _RAM_COLUMNS, _RAM_LAST_DIGIT, BOUNDS)
    out["t_ram"] = min(out["t_ram"], T_RAM_MAX)
    return out

_RAM = {"control.mode": "ram"}

# Configurations that exercise every mode the reference switches between (ram mode: the
# trial ends at the end position, the paper's scope).
CASES: dict[str, dict[str, Any]] = {
    "linear-default": {**_RAM},
    "linear-60deg": {**_RAM, "mechanics.elevation_deg": 60.0},
    "linear-soft-rough": {**_RAM, "mechanics.linkage_stiffness": 5e4,
                          "mechanics.tray_friction": 0.25},
    "linear-damped-no-weight-30deg": {**_RAM, "mechanics.linkage_damping": 500.0,
                                      "mechanics.rammer_weight": False,
                                      "mechanics.elevation_deg": 30.0},
    "linear-stiff-70deg": {**_RAM, "mechanics.linkage_stiffness": 1e6,
                           "mechanics.elevation_deg": 70.0},
    "linear-damped-2000": {**_RAM, "mechanics.linkage_damping": 2000.0},
    "linear-very-stiff": {**_RAM, "mechanics.linkage_stiffness": 1e7},
    "linear-losses": {**_RAM, "hydraulics.loss_Z1": 1e-10, "hydraulics.loss_Z2": 1e-10},
    "linear-no-clearance-no-friction": {**_RAM, "mechanics.clearance": 0.0,
                                        "mechanics.tray_friction": 0.0},
    "linear-minus-5deg-long-ram": {**_RAM, "mechanics.elevation_deg": -5.0,
                                   "mechanics.ram_length": 1.72},
    "linear-surging-source-30deg": {**_RAM, "source.pressure_mean": 2e6,
                                    "source.pressure_amplitude": 2e6,
                                    "source.pulsation_frequency": 2.5,
                                    "mechanics.elevation_deg": 30.0},
    "rotary-default": {**_RAM, "motor": "rotary"},
    "rotary-instant-distributor": {**_RAM, "motor": "rotary", "rotary.opening_time": 0.0},
    "rotary-60deg": {**_RAM, "motor": "rotary", "mechanics.elevation_deg": 60.0},
    "rotary-soft": {**_RAM, "motor": "rotary", "mechanics.linkage_stiffness": 5e4},
    "rotary-damped-no-weight-30deg": {**_RAM, "motor": "rotary",
                                      "mechanics.linkage_damping": 500.0,
                                      "mechanics.rammer_weight": False,
                                      "mechanics.elevation_deg": 30.0},
}

# Whole cycles (control.mode = "cycle", the default): seating, reversal, return.
CYCLE_CASES: dict[str, dict[str, Any]] = {
    # pressure switch, seated, the rammer back on its stop / braked by neutral
    "linear-cycle-default": {},
    "rotary-cycle-default": {"motor": "rotary"},
    "linear-cycle-70deg": {"mechanics.elevation_deg": 70.0},
    "rotary-cycle-45deg": {"motor": "rotary", "mechanics.elevation_deg": 45.0},
    # flick ramming: the position switch reverses, the shell flies on into the cone
    "linear-flick-30deg": {"mechanics.elevation_deg": 30.0, "control.reverse_position": 1.5},
    "rotary-flick": {"motor": "rotary", "control.reverse_position": 1.4},
    # a weak band at 75°: the shell is pulled out by its weight and slides back down
    "linear-falls-back-75deg": {"mechanics.elevation_deg": 75.0,
                                "seating.retention_ratio": 0.03},
    # a soft linkage (the rammer reaches its front stop against the seated shell)
    "linear-soft-linkage-30deg": {"mechanics.linkage_stiffness": 5e4,
                                  "mechanics.elevation_deg": 30.0},
    # a rough tray at 60°
    "rotary-rough-tray-60deg": {"motor": "rotary", "mechanics.tray_friction": 0.3,
                                "mechanics.elevation_deg": 60.0},
    # a switch pressure the source never reaches: the timeout reverses
    "linear-timeout": {"control.reverse_pressure": 4.5e6},
}

# MODEL.md §8 (issue 13): the pump supply (source.kind = "pump") and the original
# differential cylinder, both circuits and both motors, against the same BOUNDS (ram mode)
# and CYCLE_BOUNDS (cycle mode).  Kept apart from CASES/CYCLE_CASES (tests/test_supply_engines.py).
_PUMP = {"source.kind": "pump"}
SUPPLY_CASES: dict[str, dict[str, Any]] = {
    "pump-linear-regenerative": {**_RAM, **_PUMP},
    "pump-linear-differential": {**_RAM, **_PUMP, "linear.circuit": "differential"},
    "pump-rotary": {**_RAM, **_PUMP, "motor": "rotary"},
    # a pump below the ram's demand: flow-limited, the accumulator emptied, p_s below p_c
    "pump-linear-flow-limited": {**_RAM, **_PUMP, "supply.pump_flow": 2e-3},
    "linear-differential": {**_RAM, "linear.circuit": "differential"},
}
SUPPLY_CYCLE_CASES: dict[str, dict[str, Any]] = {
    "pump-differential-cycle": {**_PUMP, "linear.circuit": "differential"},
    "pump-rotary-cycle": {**_PUMP, "motor": "rotary"},
}

CYCLE_BOUNDS = {"v_shell": 0.01, "v_rammer": 0.01, "p": 0.02, "s_max": 0.02, "outcome": 0.0,
                "cycle_time": 5e-3}
_CYCLE_COLUMNS = (("v_shell", 1e-2), ("v_rammer", 1e-2), ("p", 1e-2), ("s_max", 1e-2),
                  ("cycle_time", 1e-3))              # %, %, %, %, ms
_CYCLE_LAST_DIGIT = {"v_shell": 1e-5, "v_rammer": 1e-5, "p": 1e-5, "s_max": 1e-5,
                     "cycle_time": 1e-5}
# Δv_shell %, Δv_rammer %, Δp %, Δs_max %, Δcycle ms   (README, measured 2026-12-20)
PUBLISHED_CYCLE: dict[str, tuple[float, ...]] = {
    "linear-cycle-default": (0.179, 0.153, 0.154, 0.011, 0.08),
    "rotary-cycle-default": (0.297, 0.006, 0.004, 0.008, 0.06),
    "linear-cycle-70deg": (0.336, 0.176, 0.139, 0.006, 0.14),
    "rotary-cycle-45deg": (0.388, 0.026, 0.032, 0.007, 0.08),
    "linear-flick-30deg": (0.612, 0.515, 0.540, 0.141, 0.64),
    "rotary-flick": (0.222, 0.629, 0.392, 0.011, 0.35),
    "linear-falls-back-75deg": (0.295, 0.485, 0.193, 0.007, 0.18),
    "linear-soft-linkage-30deg": (0.224, 0.246, 0.077, 0.007, 0.04),
    "rotary-rough-tray-60deg": (0.304, 0.183, 0.219, 0.008, 0.16),
    "linear-timeout": (0.179, 0.168, 0.138, 0.013, 0.16),
}


def cycle_case_bounds(name: str) -> dict[str, float]:
    """The bounds of cycle case ``name``: ACCURACY_MARGIN × its published figures, the
    outcome exact; CYCLE_BOUNDS for a case without a row."""
    if name not in PUBLISHED_CYCLE:
        return dict(CYCLE_BOUNDS)
    return {**_bounds(PUBLISHED_CYCLE[name], _CYCLE_COLUMNS, _CYCLE_LAST_DIGIT, CYCLE_BOUNDS),
            "outcome": 0.0}

IMPACT_WINDOW = 5e-3  # s after an impact of the reference left out of the pointwise measures


def engine_errors(a: TrialResult, b: TrialResult) -> dict[str, float]:
    """Errors of trial ``a`` against reference ``b`` on their common time grid."""
    n = min(len(a["t"]), len(b["t"]))
    if abs(len(a["t"]) - len(b["t"])) > 1 or not np.allclose(a["t"][:n], b["t"][:n]):
        raise ValueError("the two trials are not on the same time grid")
    v_pk = float(np.abs(b["v_shell"]).max())
    p_pk = float(max(b["p1"].max(), b["p2"].max()))
    out = {
        "v_shell": float(np.abs(a["v_shell"][:n] - b["v_shell"][:n]).max()) / v_pk,
        "v_rammer": float(np.abs(a["v_rammer"][:n] - b["v_rammer"][:n]).max()) / v_pk,
        "p": float(max(np.abs(a["p1"][:n] - b["p1"][:n]).max(),
                       np.abs(a["p2"][:n] - b["p2"][:n]).max())) / p_pk,
    }
    sa, sb = a.summary, b.summary
    if sa["rammed"] and sb["rammed"]:
        out["t_ram"] = abs(sa["t_ram"] - sb["t_ram"])
        out["v_end"] = abs(sa["v_shell_end"] / sb["v_shell_end"] - 1)
    return out


def supply_error(a: TrialResult, b: TrialResult) -> float:
    """max |Δp_s| over the common grid, as a share of the reference's peak p_s (§8)."""
    n = min(len(a["t"]), len(b["t"]))
    return float(np.abs(a["p_s"][:n] - b["p_s"][:n]).max()) / float(b["p_s"].max())


def within_bounds(errors: dict[str, float], name: str | None = None) -> bool:
    """Every measure within the bounds of case ``name`` (None: the general BOUNDS)."""
    bounds = BOUNDS if name is None else case_bounds(name)
    return all(errors[k] <= bounds[k] for k in errors)


def reference_impacts(b: TrialResult) -> list[float]:
    """Times of the reference's inelastic impacts: the rammer on a stop, the shell on its
    retainer after it had moved."""
    times = [t for t, _, _ in b.extra.get("impacts", [])]
    times += [t for t, what in b.extra.get("events", []) if what == "shell lands on the retainer"]
    return sorted(times)


def _impact_mask(t: np.ndarray, impacts: list[float], dt: float) -> np.ndarray:
    keep = np.ones(t.size, dtype=bool)
    for ti in impacts:
        keep &= ~((t >= ti - dt) & (t <= ti + IMPACT_WINDOW))
    return keep


def cycle_errors(a: TrialResult, b: TrialResult) -> dict[str, float]:
    """Errors of cycle trial ``a`` against the reference cycle ``b`` (see the module docstring).

    ``outcome`` is 0 when both give the same outcome, else 1; ``s_max`` and
    ``cycle_time`` are 0 when neither has one, inf when only one does.
    """
    n = min(len(a["t"]), len(b["t"]))
    if not np.allclose(a["t"][:n], b["t"][:n]):
        raise ValueError("the two trials are not on the same time grid")
    t = b["t"][:n]
    dt = float(t[1] - t[0]) if n > 1 else 0.0
    keep = _impact_mask(t, reference_impacts(b), dt)

    def err(col: str, scale: float) -> float:
        d = np.abs(a[col][:n] - b[col][:n])[keep]
        return float(d.max()) / scale if d.size else 0.0

    p_pk = float(max(b["p1"].max(), b["p2"].max()))
    sa, sb = a.summary, b.summary
    out = {
        "v_shell": err("v_shell", float(np.abs(b["v_shell"]).max())),
        "v_rammer": err("v_rammer", float(np.abs(b["v_rammer"]).max())),
        "p": max(err("p1", p_pk), err("p2", p_pk)),
        "outcome": 0.0 if sa.get("outcome") == sb["outcome"] else 1.0,
    }
    if sb["s_max"] is None or sa.get("s_max") is None:
        out["s_max"] = 0.0 if sb["s_max"] is None and sa.get("s_max") is None else math.inf
    else:
        out["s_max"] = abs(sa["s_max"] / sb["s_max"] - 1) if sb["s_max"] > 0 else \
            abs(sa["s_max"] - sb["s_max"])
    ca, cb = sa.get("cycle_time"), sb["cycle_time"]
    out["cycle_time"] = (0.0 if ca is None and cb is None else
                         math.inf if ca is None or cb is None else abs(ca - cb))
    return out


def within_cycle_bounds(errors: dict[str, float], name: str | None = None) -> bool:
    """True when every measure is within the bounds of cycle case ``name`` (None:
    CYCLE_BOUNDS)."""
    bounds = CYCLE_BOUNDS if name is None else cycle_case_bounds(name)
    return all(errors[k] <= bounds[k] for k in errors)
