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

# The cycle's keys (MODEL.md §7d) a constraint can bound, beyond the ram's; their people's
# names and units are studies.labels' (column_label).
_MORE = ("cycle_time", "oil_cycle", "f_link_max", "f_band_max", "f_retention", "f_held",
         "retention_margin", "s_max", "t_reverse", "p1_max_cycle", "p2_max_cycle", "gap_at_end")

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
    return column_label(key)


def scale(key: str) -> float:
    return label(key)[2]
