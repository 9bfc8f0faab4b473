"""The signals a trial records: their names, units and colours, one table for every display.

``ram.png``, the study plots and the browser viewer all take a signal's label,
its people's unit (with the factor from SI) and its colour from here, so the
same quantity looks the same wherever a user meets it.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SIGNALS", "Signal", "VERDICT_COLOURS", "OUTCOME_COLOURS", "signal"]


@dataclass(frozen=True)
class Signal:
    column: str      # the time-series column (SI units)
    label: str       # what people call it
    unit: str        # the unit people read (after ``scale``)
    scale: float     # people's unit per SI unit
    colour: str      # hex, matplotlib's tab10 where it has one

    def display(self, value: float) -> float:
        return value * self.scale


SIGNALS: dict[str, Signal] = {s.column: s for s in (
    Signal("t", "time", "s", 1.0, "#000000"),
    Signal("x_rammer", "rammer position x_r", "mm", 1e3, "#1f77b4"),
    Signal("x_shell", "shell position x_s", "mm", 1e3, "#2ca02c"),
    Signal("v_rammer", "rammer velocity v_r", "m/s", 1.0, "#1f77b4"),
    Signal("v_shell", "shell velocity v_s", "m/s", 1.0, "#2ca02c"),
    Signal("p1", "p1 (input)", "MPa", 1e-6, "#d62728"),
    Signal("p2", "p2 (output)", "MPa", 1e-6, "#9467bd"),
    Signal("p_s", "supply pressure p_s", "MPa", 1e-6, "#7f7f7f"),
    Signal("force_ram", "drive force F_RAM", "kN", 1e-3, "#17becf"),
    Signal("force_link", "linkage force", "kN", 1e-3, "#ff7f0e"),
    Signal("force_band", "band force in the cone", "kN", 1e-3, "#8c564b"),
    Signal("gap", "gap head to shell base", "mm", 1e3, "#bcbd22"),
    Signal("q_supply", "supply flow", "L/s", 1e3, "#e377c2"),
    Signal("phi", "rotor angle φ", "rad", 1.0, "#7f7f7f"),
    Signal("omega", "rotor speed ω", "rad/s", 1.0, "#7f7f7f"),
)}

# The Table 1 verdict and the cycle's outcome in colour: green a clean pass, amber a
# result to look at (marginal, or a run whose warnings make it suspect), red a failure.
GREEN, AMBER, RED, GREY = "#2ca02c", "#e69f00", "#d62728", "#7f7f7f"
VERDICT_COLOURS = {"within": GREEN, "marginal": AMBER, "suspect": AMBER, "below": RED,
                   "above": RED, "not rammed": RED}
OUTCOME_COLOURS = {"seated": GREEN, "fell back": RED, "not rammed": RED, None: GREY}


def signal(column: str) -> Signal:
    return SIGNALS[column]
