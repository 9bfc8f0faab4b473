"""What a trial ended with (MODEL.md §7d, CYCLE.md): the outcome, seating and cycle figures.

:func:`rammer_mj.results.make_result` calls :func:`outcome_keys` for the keys
both engines report beyond the paper's ram.  Everything here is computed from
the series and the few events an engine hands over, so the two engines share
the definitions, not the numbers.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .config import Config
from .model import GRAVITY
from .table1 import band

__all__ = ["OUTCOMES", "outcome_keys", "duration_warning", "peak_warning"]

OUTCOMES = ("seated", "fell back", "not rammed")


def _forces_along_tray(config: Config) -> tuple[float, float]:
    """(m_s g sin j, f m_s g cos j) [N]: the shell's weight along the tray and its friction."""
    m_s = config["ammunition.projectile_mass"]
    j = math.radians(config["mechanics.elevation_deg"])
    return m_s * GRAVITY * math.sin(j), config["mechanics.tray_friction"] * m_s * GRAVITY * \
        math.cos(j)


def _at(t: np.ndarray, col: np.ndarray, when: float | None) -> float | None:
    """The series value at the sample of time ``when`` (the step that starts there)."""
    if when is None or len(t) == 0:
        return None
    k = int(np.searchsorted(t, when - 1e-9 * max(1.0, abs(when))))
    return float(col[min(k, len(col) - 1)])


def _left_cone(t: np.ndarray, x_s: np.ndarray, L: float) -> float | None:
    """When the shell last slid back out of the cone (s from > 0 to ≤ 0), from the series."""
    inside = x_s > L
    out = np.nonzero(inside[:-1] & ~inside[1:])[0]
    if out.size == 0:
        return None
    k = int(out[-1])
    return float(t[k] + (t[k + 1] - t[k]) * (x_s[k] - L) / (x_s[k] - x_s[k + 1]))


def outcome_keys(config: Config, series: dict[str, np.ndarray], *, rammed: bool,
                 t_ram: float | None, x_rammer_end: float | None, oil: float | None,
                 cycle: dict[str, Any] | None, reason: str) -> dict[str, Any]:
    """The summary keys of CYCLE.md that the paper's ram does not have.

    ``cycle`` is None for a trial run with ram semantics (``control.mode = "ram"``):
    no band, no reversal, so the seating and cycle keys are None.  Otherwise it
    holds the engine's events: ``t_reverse``, ``reverse_cause``, ``cycle_time``,
    and optionally ``t_left_cone`` and ``x_shell_final`` (else read from the series).
    """
    t = series["t"]
    x_s, x_r = series["x_shell"], series["x_rammer"]
    L = config["mechanics.ram_length"]
    dx = config["mechanics.clearance"]
    k_e, eta = config["seating.engraving_stiffness"], config["seating.retention_ratio"]
    g_sin, f_tray = _forces_along_tray(config)
    out: dict[str, Any] = {"outcome": None, "outcome_detail": None, "s_max": None,
                           "f_band_max": None, "f_retention": None, "retention_margin": None,
                           "t_reverse": None, "reverse_cause": None, "f_held": None,
                           "cycle_time": None}
    # ∫ q_supply dt: the engine's own integral if it keeps one, else the series'
    out["oil_cycle"] = float(oil) if oil is not None else float(np.trapezoid(series["q_supply"], t))
    out["p1_max_cycle"] = float(np.max(series["p1"]))
    out["p2_max_cycle"] = float(np.max(series["p2"]))
    out["f_link_max"] = float(np.max(series["force_link"]))
    # which regime the ram ended in (issue 8): still pushing, or the shell coasting ahead
    out["engaged_at_end"] = out["gap_at_end"] = None
    if rammed and t_ram is not None:
        xr = x_rammer_end if x_rammer_end is not None else float(np.interp(t_ram, t, x_r))
        c = xr - L - dx
        out["engaged_at_end"] = bool(c > 0.0)
        out["gap_at_end"] = max(0.0, -c)
    if cycle is None:
        return out

    x_final = cycle.get("x_shell_final")
    x_final = float(x_s[-1]) if x_final is None else float(x_final)
    x_top = max(float(np.max(x_s)), x_final)
    out["f_band_max"] = float(np.max(series["force_band"])) if len(t) else 0.0
    out["t_reverse"] = cycle.get("t_reverse")
    out["reverse_cause"] = cycle.get("reverse_cause")
    out["f_held"] = _at(t, series["force_ram"], out["t_reverse"])
    out["cycle_time"] = cycle.get("cycle_time") if reason == "cycle complete" else None
    if not rammed:
        out["outcome"] = "not rammed"
        detail = f"stopped {(L - x_top) * 1e3:.0f} mm short of the end position"
        if np.any(x_r >= config["linear.stroke"] - 1e-4):
            detail += "; the rammer reached its front stop"
        out["outcome_detail"] = detail
        return out
    s_max = max(0.0, x_top - L)
    out["s_max"] = s_max
    out["f_retention"] = eta * k_e * s_max                     # F_retention = η k_e s_p (§7a)
    if g_sin > 0.0:
        out["retention_margin"] = (out["f_retention"] + f_tray) / g_sin   # §7d
    s_final = x_final - L
    if s_final > 0.0:
        out["outcome"] = "seated"
        out["outcome_detail"] = (f"seated {s_final * 1e3:.1f} mm deep, held by "
                                 f"{out['f_retention'] / 1e3:.2f} kN")
    else:
        out["outcome"] = "fell back"
        t_left = cycle.get("t_left_cone")
        if t_left is None:
            t_left = _left_cone(t, x_s, L)
        out["outcome_detail"] = ("fell back out of the cone at " f"{t_left:.2f} s"
                                 if t_left is not None and s_max > 0.0 else
                                 "fell back from the end position before it entered the cone")
    return out


def peak_warning(config: Config, v_shell_max: float, v_shell_end: float | None,
                 rammed: bool) -> list[str]:
    """Table 1's maximum passed on the way although the end velocity keeps within it."""
    hi = band(config["ammunition.kind"]).outer[1]
    if rammed and v_shell_end is not None and v_shell_end <= hi < v_shell_max:
        return [f"peak shell velocity {v_shell_max:.2f} m/s before the end position is above "
                f"Table 1's {hi:g} m/s"]
    return []


def duration_warning(config: Config, series: dict[str, np.ndarray], *, rammed: bool,
                     cycle: dict[str, Any] | None, reason: str) -> list[str]:
    """'duration exceeded' says where the bodies got to and what to change."""
    if reason != "duration exceeded" or len(series["t"]) == 0:
        return []
    t_max = config["solver.duration"]
    L = config["mechanics.ram_length"]
    x_s = series["x_shell"]
    x_final = float(x_s[-1])
    if cycle is not None and cycle.get("x_shell_final") is not None:
        x_final = float(cycle["x_shell_final"])
    if cycle is None or not rammed:
        x_top = max(float(np.max(x_s)), x_final)
        what = "the ram did not reach the end position" if cycle is None else \
            "the cycle did not complete"
        return [f"{what} within solver.duration = {t_max:g} s: the shell got to "
                f"{x_top * 1e3:.0f} mm of {L * 1e3:.0f} mm (now at "
                f"{max(x_final, 0.0) * 1e3:.0f} mm); "
                "raise solver.duration"]
    s = x_final - L
    where = f"{s * 1e3:.1f} mm into the cone" if s > 0 else \
        f"{-s * 1e3:.0f} mm behind the end position"
    dist = str(series["distributor"][-1])
    return [f"the cycle did not complete within solver.duration = {t_max:g} s (shell {where}, "
            f"rammer at {float(series['x_rammer'][-1]) * 1e3:.0f} mm, distributor {dist}); "
            "the outcome is judged on that state; raise solver.duration"]
