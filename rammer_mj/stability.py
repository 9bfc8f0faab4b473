"""The time-step criterion (eq. 16) and the hydraulic relaxation limit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import Config, ConfigError

__all__ = ["StepLimits", "step_limits", "check_timestep"]

# Classical RK4 is stable for real negative λΔt down to about −2.785.
_RK4_REAL_LIMIT = 2.785


@dataclass(frozen=True)
class StepLimits:
    f_max: float          # Hz, highest natural frequency of the undamped linearised system
    dt_eq16: float        # s, 1/(π f_max)  (eq. 16)
    relax_rate: float     # 1/s, fastest pressure relaxation through an orifice's laminar core
    dt_relax: float       # s, RK4's real-axis limit for that rate

    @property
    def dt_max(self) -> float:
        return min(self.dt_eq16, self.dt_relax)


def step_limits(cfg: Config) -> StepLimits:
    """f_max of the undamped linearised system and the largest stable step.

    Mechanics plus the hydraulic springs S²/C of each chamber, taken at their
    stiffest (smallest capacity), with the linkage engaged (eq. 16, MODEL.md §4).
    The orifices make no oscillation, but their laminar core relaxes a
    chamber at G_max/C, which the explicit RK4 of the hydraulics must resolve.
    """
    k = cfg["mechanics.linkage_stiffness"]
    m_r, m_s = cfg["mechanics.rammer_mass"], cfg["ammunition.projectile_mass"]
    p_cr = cfg["hydraulics.orifice_transition"]
    if cfg["motor"] == "rotary":
        i = cfg["rotary.pinion_radius"]
        Dm = cfg["rotary.displacement"] / (2 * math.pi)
        C1, C2 = cfg["rotary.C1"], cfg["rotary.C2"]
        J = cfg["rotary.rotor_inertia"] + m_r * i * i
        k_h = Dm * Dm * (1 / C1 + 1 / C2)                   # N·m/rad
        M = np.diag([J, m_s])
        K = np.array([[k_h + k * i * i, -k * i], [-k * i, k]])
        g1 = 1 / math.sqrt(cfg["rotary.R1"] * p_cr)
        g2 = 1 / math.sqrt(cfg["rotary.R2"] * p_cr)
        relax = max(g1 / C1, g2 / C2)
    else:
        D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
        S1, S2 = math.pi * D * D / 4, math.pi * (D * D - d * d) / 4
        C1, C2 = cfg["linear.C01"], cfg["linear.C02"]      # smallest capacities
        k_h = S1 * S1 / C1 + S2 * S2 / C2
        M = np.diag([m_r, m_s])
        K = np.array([[k_h + k, -k], [-k, k]])
        g1 = 1 / math.sqrt(cfg["linear.R1"] * p_cr)
        g2 = 1 / math.sqrt(cfg["linear.R2"] * p_cr)
        relax = max((g1 + g2) / C1, g2 / C2)
    w2 = np.linalg.eigvals(np.linalg.solve(M, K)).real
    f_max = math.sqrt(max(float(w2.max()), 0.0)) / (2 * math.pi)
    dt16 = 1.0 / (math.pi * f_max) if f_max > 0 else math.inf
    return StepLimits(f_max, dt16, relax, _RK4_REAL_LIMIT / relax)


def check_timestep(cfg: Config) -> StepLimits:
    """Refuse a step that breaks eq. 16 or the hydraulic relaxation limit."""
    lim = step_limits(cfg)
    dt = cfg["solver.timestep"]
    if dt > lim.dt_eq16:
        raise ConfigError(
            f"config: solver.timestep = {dt:g} s breaks eq. 16 (Δt ≤ 1/(π f_max), "
            f"f_max = {lim.f_max:.4g} Hz); use solver.timestep ≤ {lim.dt_eq16:.3g} s",
            "solver.timestep")
    if dt > lim.dt_relax:
        raise ConfigError(
            f"config: solver.timestep = {dt:g} s is unstable for the orifices' laminar core "
            f"(relaxation {lim.relax_rate:.4g} 1/s); use solver.timestep ≤ {lim.dt_relax:.3g} s "
            "or a larger hydraulics.orifice_transition",
            "solver.timestep")
    return lim
