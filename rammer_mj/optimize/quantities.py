"""The summary keys an optimisation may constrain or minimise, and their people's units.

Objectives are summed in people's units (a weight per s, L, kN, MPa), so a
weighted sum such as ``cycle_time + 0.5·oil_cycle`` reads as "seconds plus half
a litre" and its size stays well below the offset that ranks every infeasible
design after every feasible one (:mod:`.evaluate`).  Files keep SI.
"""

from __future__ import annotations

from ..studies.labels import column_label
from ..studies.rows import SUMMARY_COLUMNS

__all__ = ["CYCLE_ONLY", "NUMERIC", "ROW_KEYS", "WORDS", "label", "scale"]

# Every summary key a trial's row carries in an optimisation's store.
ROW_KEYS = SUMMARY_COLUMNS

# (people's name, unit, scale from SI) beyond studies.labels' table.
_MORE = {
    "cycle_time": ("cycle time", "s", 1.0),
    "oil_cycle": ("oil per cycle", "L", 1e3),
    "f_link_max": ("peak linkage force", "kN", 1e-3),
    "f_band_max": ("peak band force", "kN", 1e-3),
    "f_retention": ("retention force", "kN", 1e-3),
    "f_held": ("held thrust", "kN", 1e-3),
    "retention_margin": ("retention margin", "", 1.0),
    "s_max": ("seating depth", "mm", 1e3),
    "t_reverse": ("reversal at", "s", 1.0),
    "p1_max_cycle": ("peak p1 over the cycle", "MPa", 1e-6),
    "p2_max_cycle": ("peak p2 over the cycle", "MPa", 1e-6),
    "gap_at_end": ("gap at the end position", "mm", 1e3),
}

# Keys with a number a constraint can bound and an objective can sum.
NUMERIC = ("t_ram", "v_shell_end", "v_rammer_end", "t_engage", "p1_max", "p2_max",
           "p1_mean_steady", "p2_mean_steady", "q_supply_mean", "v_shell_max", "t_end",
           *_MORE)
# Keys that hold a word (or true/false) a constraint can require.
WORDS = {"outcome": ("seated", "fell back", "not rammed"),
         "verdict": ("within", "marginal", "below", "above", "not rammed"),
         "rammed": (True, False), "cavitation": (True, False), "suspect": (True, False),
         "engaged_at_end": (True, False),
         "reverse_cause": ("pressure switch", "position switch", "timeout"), "reason": None}
# None in a trial run with ram semantics (control.mode = "ram"): no band, no reversal.
CYCLE_ONLY = ("outcome", "s_max", "f_band_max", "f_retention", "retention_margin",
              "t_reverse", "reverse_cause", "f_held", "cycle_time")


def label(key: str) -> tuple[str, str, float]:
    """(people's name, unit, scale from SI) of a summary key."""
    return _MORE.get(key) or column_label(key)


def scale(key: str) -> float:
    return label(key)[2]
