"""The MuJoCo trial against the independent reference: the cases and the error measures.

The accuracy bounds (issues 2 and 3), over the whole ram: max |Δv_shell| ≤ 1 %
and max |Δv_rammer| ≤ 2 % of the peak shell velocity, max |Δp| ≤ 2 % of the
peak pressure, t_ram within 2 ms, v_shell_end within 1 %.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .results import TrialResult

__all__ = ["BOUNDS", "CASES", "engine_errors", "within_bounds"]

BOUNDS = {"v_shell": 0.01, "v_rammer": 0.02, "p": 0.02, "t_ram": 2e-3, "v_end": 0.01}

# Configurations that exercise every mode the reference switches between.
CASES: dict[str, dict[str, Any]] = {
    "linear-default": {},
    "linear-60deg": {"mechanics.elevation_deg": 60.0},
    "linear-soft-rough": {"mechanics.linkage_stiffness": 5e4, "mechanics.tray_friction": 0.25},
    "linear-damped-no-weight-30deg": {"mechanics.linkage_damping": 500.0,
                                      "mechanics.rammer_weight": False,
                                      "mechanics.elevation_deg": 30.0},
    "linear-stiff-70deg": {"mechanics.linkage_stiffness": 1e6, "mechanics.elevation_deg": 70.0},
    "linear-damped-2000": {"mechanics.linkage_damping": 2000.0},
    "linear-very-stiff": {"mechanics.linkage_stiffness": 1e7},
    "linear-losses": {"hydraulics.loss_Z1": 1e-10, "hydraulics.loss_Z2": 1e-10},
    "linear-no-clearance-no-friction": {"mechanics.clearance": 0.0,
                                        "mechanics.tray_friction": 0.0},
    "linear-minus-5deg-long-ram": {"mechanics.elevation_deg": -5.0,
                                   "mechanics.ram_length": 1.72},
    "linear-surging-source-30deg": {"source.pressure_mean": 2e6, "source.pressure_amplitude": 2e6,
                                    "source.pulsation_frequency": 2.5,
                                    "mechanics.elevation_deg": 30.0},
    "rotary-default": {"motor": "rotary"},
    "rotary-instant-distributor": {"motor": "rotary", "rotary.opening_time": 0.0},
    "rotary-60deg": {"motor": "rotary", "mechanics.elevation_deg": 60.0},
    "rotary-soft": {"motor": "rotary", "mechanics.linkage_stiffness": 5e4},
    "rotary-damped-no-weight-30deg": {"motor": "rotary", "mechanics.linkage_damping": 500.0,
                                      "mechanics.rammer_weight": False,
                                      "mechanics.elevation_deg": 30.0},
}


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


def within_bounds(errors: dict[str, float]) -> bool:
    return all(errors[k] <= BOUNDS[k] for k in errors)
