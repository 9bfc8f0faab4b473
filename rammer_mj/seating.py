"""The driving band in the forcing cone (MODEL.md §7a), as MuJoCo applies it each step.

    s   = x_s − L_ram            penetration (the band acts only for s > 0)
    s_p = max over the past of s  plastic set
    F_hold = η k_e s_p           retention force

The band's axial force on the shell, F_b (positive toward the breech), lies in
the set [−F_hold, +k_e s_p]: like Coulomb friction with different limits in
the two directions.  MuJoCo realises that set exactly with a constant applied
force at the middle of the set and a joint frictionloss of its half-width
(on top of the tray's f m_s g cos j):

    qfrc_applied = −(k_e s_p − F_hold)/2        (along +x, i.e. toward the chamber)
    frictionloss = f m_s g cos j + (k_e s_p + F_hold)/2

Pushed deeper, the band flows plastically with F_b = k_e s and s_p follows s.
A constant force over the step must then do the work ∫ k_e s ds of the step,
which is k_e·(s0 + s1)/2·Δs: the step uses s_p = max(s_p, s0 + v0·Δt/2), the
predicted mid-step depth (the naive s_p of the step's start lags by half a step
and gets the energy balance wrong by Δs/s_max, several per cent).
"""

from __future__ import annotations

import numpy as np

__all__ = ["step_set", "band_force", "REST_SPEED_BAND"]

# |v_s| below this counts as "at rest in the cone" when the band force is read back:
# MuJoCo's soft frictional constraint lets a held body creep at well under 1e-4 m/s.
REST_SPEED_BAND = 1e-4  # m/s


def step_set(s: float, v: float, dt: float, s_p: float, k_e: float, eta: float,
             f_tray: float) -> tuple[float, float, float]:
    """(s_p used this step, applied force along +x, frictionloss) for a step in the cone."""
    s_mid = s + 0.5 * dt * v
    sp = s_p if s_p >= s_mid else s_mid
    push = k_e * sp
    hold = eta * push
    return sp, -0.5 * (push - hold), f_tray + 0.5 * (push + hold)


def band_force(v_shell: np.ndarray, f_link: np.ndarray, sp_step: np.ndarray, *, k_e: float,
               eta: float, g_sin: float, m_s: float) -> np.ndarray:
    """F_b [N] at the steps in the cone (CYCLE.md's rule), from what each step applied.

    Moving in: the push-in limit k_e·s_p of the step (= k_e s while swaged).
    Moving out: −F_hold.  At rest: whatever holds the shell within the set,
    the net of the other forces along the tray (linkage push less the shell's
    weight); the tray friction, set-valued as well at rest, is given none of it.
    """
    push = k_e * sp_step
    hold = eta * push
    rest = np.clip(f_link - m_s * g_sin, -hold, push)
    return np.where(v_shell > REST_SPEED_BAND, push,
                    np.where(v_shell < -REST_SPEED_BAND, -hold, rest))
