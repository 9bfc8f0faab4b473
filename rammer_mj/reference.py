"""The independent reference solution of MODEL.md §2–§3 (stiff ODE, exact mode switches).

This module proves the MuJoCo path right, so it shares no code with it (not the
``hydraulics`` package, not the simulation): every equation is re-derived here
from MODEL.md, with the paper's equation numbers.

The model is piecewise smooth.  Stops, the one-way retainer, Coulomb friction,
the push-only linkage and the vapour-pressure floor switch the equations of
motion.  An implicit solver on a right-hand side with clamps or ``sign()`` can
converge to a wrong answer, so this solver never sees one: the run is a chain
of *segments*.  Inside a segment the mode of every part is fixed and the
right-hand side is smooth; ``solve_ivp(method="Radau")`` integrates it with
terminal events on the boundaries of the mode, the event is located by root
finding on the dense output, and the integration restarts in the new mode from
the event state.

Modes (one per part, fixed inside a segment):

- rammer: ``back`` (held on its back stop, x_r = 0), ``free``, ``front`` (held
  on its front stop, x_r = h).  Stops are hard and inelastic.
- shell: ``stuck`` (at rest: held by friction, or by the retainer at x_s = 0),
  ``fwd`` / ``bwd`` (sliding forward / backward, Coulomb friction opposing).
- linkage: ``gap`` (c ≤ 0), ``on`` (pushes, F_link = k c + c_RAM ċ > 0), ``sep``
  (c > 0 but the damper would pull: F_link = 0; only with c_RAM > 0).
- p1, p2: ``free`` or ``held`` at the vapour pressure (a cavity: the pressure
  stays on the floor until its free derivative turns positive).
- distributor (rotary only): ``opening`` (t < t_open, the R(t) law) or ``open``.
- ``quiet``: both speeds below 1e-4 m/s (bookkeeping for "stalled").

State vector y = [q, q̇, x_s, ẋ_s, p1, p2], where q is the motor coordinate:
q = x_r for the linear motor and q = φ_M (x_r = i φ_M) for the rotary one.

The equations (paper numbers; MODEL.md sections):

- eqs. 1–8 (§2): Lagrange's equations of the two bodies; with the push-only
  linkage F_link = k_RAM c + c_RAM ċ, c = x_r − x_s − δx, and the rammer's
  weight (w): m_r ẍ_r = F_RAM − F_link − b_D ẋ_r − w m_r g sin j,
  m_s ẍ_s = F_link − m_s g sin j ∓ f m_s g cos j (eq. 7 split into weight and
  Coulomb friction).
- eq. 9: F_RAM = p1 S1 − p2 S2.  Eqs. 10–14 (§3a): the regenerative circuit.
- eq. 15 (§3): p_G = p_mean + p_amp sin(2π f_p t).
- eqs. 17–24 (§2): the rotary motor with x_r = i φ_M, kinetic energy with the
  paper's I_M = I_rotor + m_r i², (I_rotor + m_r i²) φ̈ = M_T − b_DM φ̇
  − i (F_link + w m_r g sin j), M_T = D_m (p1 − p2), D_m = V_G / 2π (eq. 23).
- eqs. 25–28 (§3b): the rotary circuit with the distributor's R1(t), R2(t).
- §3c: vapour-pressure floor; §1: stops, retainer, end of the ram.

End conditions are those of the MuJoCo engine (rammer_mj.simulation): "end
position reached", "fell back", "stroke stop", "stalled", "duration exceeded".
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.integrate import solve_ivp

from .config import Config
from .results import TrialResult, make_result

__all__ = ["run_reference", "ReferenceSolverError"]

GRAVITY = 9.81  # m/s², the value of the MuJoCo model's gravity (0 0 -9.81)

# "stalled": both speeds below this for REST_TIME, counted from REST_AFTER on;
# before the linkage has engaged, not before NO_ENGAGE_STALL (the MuJoCo
# engine's rule, rammer_mj.simulation).
REST_SPEED = 1e-4
REST_TIME = 0.05
REST_AFTER = 0.05
NO_ENGAGE_STALL = 0.5

MAX_EVENTS = 20000          # Zeno guard: total mode switches in one run
ZENO_COUNT, ZENO_SPAN = 50, 1e-9  # Zeno guard: that many switches within that time (s)

# Absolute tolerances at rtol = 1e-9; they scale with rtol so that tightening
# rtol tightens the whole solution (convergence studies).
ATOL_X = 1e-12   # m
ATOL_V = 1e-10   # m/s
ATOL_P = 1e-3    # Pa
RTOL_REF = 1e-9

# Hysteresis of the linkage's contact/release switches (m, and m/s for the
# damper), see _Run._link_events.
LINK_BAND = 1e-13

# Longest step, so that no event function can cross zero twice unseen in one step.
MAX_STEP = 2e-3  # s

# y indices
Q, QD, XS, VS, P1, P2 = range(6)

# "fell back" needs the shell to have left the retainer by this much first; a
# shell that barely stirred and slides back just settles there (MuJoCo's soft
# retainer lets a resting shell sink in by microns, so it cannot tell less).
FALL_ARM = 5e-5  # m

REASONS = ("end position reached", "fell back", "stroke stop", "stalled", "duration exceeded")


class ReferenceSolverError(RuntimeError):
    """The reference could not be computed (solver failure or a Zeno loop of events)."""


@dataclass(frozen=True)
class Modes:
    rammer: str = "back"
    shell: str = "stuck"
    link: str = "gap"
    p1: str = "free"
    p2: str = "free"
    valve: str = "open"
    quiet: bool = True


def _orifice(dp: float, g: float, p_cr: float) -> float:
    """Regularised orifice (eqs. 13, 14, 27, 28; MODEL.md §3).

    q = Δp / (√R (Δp² + p_cr²)^¼) with g = 1/√R; for |Δp| ≫ p_cr this is the
    paper's sgn(Δp)·√(|Δp|/R), and it stays smooth through Δp = 0.
    """
    return g * dp / math.sqrt(math.sqrt(dp * dp + p_cr * p_cr))


def _d_orifice(dp: float, g: float, p_cr: float) -> float:
    """dq/dΔp of :func:`_orifice`: g (Δp²/2 + p_cr²) / (Δp² + p_cr²)^(5/4)."""
    s = dp * dp + p_cr * p_cr
    return g * (0.5 * dp * dp + p_cr * p_cr) / (s * math.sqrt(math.sqrt(s)))


class _Plant:
    """Parameters and the smooth physics of MODEL.md §2–§3, mode by mode."""

    def __init__(self, cfg: Config):
        self.rotary = cfg["motor"] == "rotary"
        # §2 mechanics
        self.m_r = cfg["mechanics.rammer_mass"]
        self.m_s = cfg["ammunition.projectile_mass"]
        self.dx = cfg["mechanics.clearance"]
        self.k = cfg["mechanics.linkage_stiffness"]
        self.c_link = cfg["mechanics.linkage_damping"]
        f = cfg["mechanics.tray_friction"]
        j = math.radians(cfg["mechanics.elevation_deg"])
        # weight along the tray and the Coulomb limit f·G·cos j (eq. 7 split in two)
        self.g_sin = GRAVITY * math.sin(j)
        self.w = 1.0 if cfg["mechanics.rammer_weight"] else 0.0
        self.W_r = self.w * self.m_r * self.g_sin  # rammer weight along the tray (§5 "w")
        self.G_s = self.m_s * self.g_sin           # shell weight along the tray
        self.F_mu = f * self.m_s * GRAVITY * math.cos(j)
        self.L_ram = cfg["mechanics.ram_length"]
        self.h = cfg["linear.stroke"]  # the stroke limits x_r for both motors
        # eq. 15 source
        self.p_mean = cfg["source.pressure_mean"]
        self.p_amp = cfg["source.pressure_amplitude"]
        self.w_p = 2.0 * math.pi * cfg["source.pulsation_frequency"]
        # §3c
        self.Z1 = cfg["hydraulics.loss_Z1"]
        self.Z2 = cfg["hydraulics.loss_Z2"]
        self.p_cr = cfg["hydraulics.orifice_transition"]
        self.p_vap = cfg["hydraulics.vapour_pressure"]
        if self.rotary:
            # §3b, eqs. 17–28
            self.i = cfg["rotary.pinion_radius"]
            self.ratio = self.i                     # x_r = i φ_M
            self.D_m = cfg["rotary.displacement"] / (2.0 * math.pi)  # eq. 23
            self.b_DM = cfg["rotary.damping"]       # eq. 21
            # the paper's I_M: rotor plus the rack and rammer reflected through i
            self.I_M = cfg["rotary.rotor_inertia"] + self.m_r * self.i ** 2
            self.C1 = cfg["rotary.C1"]
            self.C2 = cfg["rotary.C2"]
            self.g1_full = 1.0 / math.sqrt(cfg["rotary.R1"])
            self.g2_full = 1.0 / math.sqrt(cfg["rotary.R2"])
            self.g1_start = 1.0 / math.sqrt(cfg["rotary.R1_start"])
            self.g2_start = 1.0 / math.sqrt(cfg["rotary.R2_start"])
            self.t_open = cfg["rotary.opening_time"]
            self.p_T = cfg["rotary.tank_pressure"]
        else:
            # §3a, eqs. 8–14
            D = cfg["linear.piston_diameter"]
            d = cfg["linear.rod_diameter"]
            self.ratio = 1.0
            self.S1 = math.pi * D * D / 4.0
            self.S2 = math.pi * (D * D - d * d) / 4.0
            self.b_D = cfg["linear.damping"]        # eq. 6
            self.g1 = 1.0 / math.sqrt(cfg["linear.R1"])
            self.g2 = 1.0 / math.sqrt(cfg["linear.R2"])
            self.C01 = cfg["linear.C01"]
            self.C02 = cfg["linear.C02"]
            self.b_L = cfg["linear.liquid_compressibility"]
            self.t_open = 0.0
        # the front stop in the motor coordinate: stops are snapped and compared in q,
        # so that a rammer put on its stop is exactly on it
        self.q_front = self.h / self.ratio

    # -- hydraulics -------------------------------------------------------------------

    def p_source(self, t: float) -> float:
        """Eq. 15: p_G = p_mean + p_amp sin(2π f_p t)."""
        return self.p_mean + self.p_amp * math.sin(self.w_p * t)

    def conductances(self, t: float, valve: str) -> tuple[float, float]:
        """Rotary distributor (MODEL.md §3b): 1/√R grows linearly over the opening time.

        The law has a kink at t_open, hence its own mode (``opening`` / ``open``).
        """
        if valve == "opening":
            s = t / self.t_open
            return (self.g1_start + (self.g1_full - self.g1_start) * s,
                    self.g2_start + (self.g2_full - self.g2_start) * s)
        return self.g1_full, self.g2_full

    def flows(self, t: float, y, valve: str) -> tuple[float, float, float]:
        """(C1 dp1/dt, C2 dp2/dt, supply flow), pressures taken as free.

        Linear (eqs. 10–14, MODEL.md §3a): Q_G = q(p_G − p1, R1) source → cap
        side, Q_2 = q(p2 − p1, R2) rod side → cap side, Q_1 = Q_G + Q_2 (eq. 12),
        C1 dp1/dt = Q_1 − S1 ẋ_r − Z1 p1 (eq. 10), C2 dp2/dt = S2 ẋ_r − Q_2 − Z2 p2
        (eq. 11, with S2: MODEL.md's decision).  Supply = Q_G.

        Rotary (eqs. 25–28, MODEL.md §3b): Q_1 = q(p_G − p1, R1(t)),
        Q_2 = q(p2 − p_T, R2(t)), C1 dp1/dt = Q_1 − D_m φ̇ − Z1 p1 (eq. 25),
        C2 dp2/dt = D_m φ̇ − Q_2 − Z2 p2 (eq. 26).  Supply = Q_1.
        """
        qd, p1, p2 = y[QD], y[P1], y[P2]
        p_G = self.p_source(t)
        if self.rotary:
            g1, g2 = self.conductances(t, valve)
            Q1 = _orifice(p_G - p1, g1, self.p_cr)
            Q2 = _orifice(p2 - self.p_T, g2, self.p_cr)
            flow = self.D_m * qd
            return Q1 - flow - self.Z1 * p1, flow - Q2 - self.Z2 * p2, Q1
        QG = _orifice(p_G - p1, self.g1, self.p_cr)
        Q2 = _orifice(p2 - p1, self.g2, self.p_cr)
        return QG + Q2 - self.S1 * qd - self.Z1 * p1, self.S2 * qd - Q2 - self.Z2 * p2, QG

    def capacities(self, y) -> tuple[float, float]:
        """Linear: C1 = C01 + b_L S1 x_r, C2 = C02 + b_L S2 (h − x_r); rotary: constants."""
        if self.rotary:
            return self.C1, self.C2
        x_r = y[Q]
        return self.C01 + self.b_L * self.S1 * x_r, self.C02 + self.b_L * self.S2 * (self.h - x_r)

    def drive(self, y) -> float:
        """Generalised drive on q: F_RAM = p1 S1 − p2 S2 (eq. 9) or M_T = D_m (p1 − p2) (eq. 23)."""
        if self.rotary:
            return self.D_m * (y[P1] - y[P2])
        return y[P1] * self.S1 - y[P2] * self.S2

    # -- mechanics --------------------------------------------------------------------

    def compression(self, y) -> tuple[float, float]:
        """Linkage compression c = x_r − x_s − δx and its rate (MODEL.md §2)."""
        r = self.ratio
        return r * y[Q] - y[XS] - self.dx, r * y[QD] - y[VS]

    def link_band(self) -> tuple[float, float]:
        """Hysteresis of the linkage switches: (in c, in k c + c_RAM ċ)."""
        return LINK_BAND, self.k * LINK_BAND + self.c_link * LINK_BAND

    def link_trial(self, y) -> float:
        """k_RAM c + c_RAM ċ: the linkage force if it is pushing."""
        c, cd = self.compression(y)
        return self.k * c + self.c_link * cd

    def link_force(self, y, link: str) -> float:
        """F_link: pushes only (mode ``on``), never pulls."""
        return self.link_trial(y) if link == "on" else 0.0

    def rammer_load(self, y, link: str) -> float:
        """Generalised force on q from linkage and weight, rammer at rest (no damping)."""
        if self.rotary:  # M_T − i (F_link + w m_r g sin j)
            return self.drive(y) - self.i * (self.link_force(y, link) + self.W_r)
        return self.drive(y) - self.link_force(y, link) - self.W_r  # F_RAM − F_link − w m_r g sin j

    def shell_load(self, y, link: str) -> float:
        """Net force on the shell without friction: F_link − m_s g sin j."""
        return self.link_force(y, link) - self.G_s

    def rhs(self, t: float, y, m: Modes) -> list[float]:
        """dy/dt in the fixed modes ``m``: smooth, no sign(), no max()."""
        n1, n2, _ = self.flows(t, y, m.valve)
        C1, C2 = self.capacities(y)
        dp1 = n1 / C1 if m.p1 == "free" else 0.0
        dp2 = n2 / C2 if m.p2 == "free" else 0.0
        f_link = self.link_force(y, m.link)
        qd = y[QD]
        if m.rammer != "free":
            q_dot = q_acc = 0.0  # held on a stop: v = 0 and the stop takes the net force
        elif self.rotary:
            # (I_rotor + m_r i²) φ̈ = M_T − b_DM φ̇ − i (F_link + w m_r g sin j)   (eq. 24)
            q_dot = qd
            q_acc = (self.drive(y) - self.b_DM * qd - self.i * (f_link + self.W_r)) / self.I_M
        else:
            # m_r ẍ_r = F_RAM − F_link − b_D ẋ_r − w m_r g sin j                  (eq. 8)
            q_dot = qd
            q_acc = (self.drive(y) - f_link - self.b_D * qd - self.W_r) / self.m_r
        vs = y[VS]
        if m.shell == "fwd":
            # m_s ẍ_s = F_link − m_s g (sin j + f cos j)                             (eqs. 7, 8)
            s_acc = (f_link - self.G_s - self.F_mu) / self.m_s
        elif m.shell == "bwd":
            s_acc = (f_link - self.G_s + self.F_mu) / self.m_s
        else:
            vs = s_acc = 0.0  # at rest: friction (or the retainer) holds the net force
        return [q_dot, q_acc, vs, s_acc, dp1, dp2]

    def jac(self, t: float, y, m: Modes) -> np.ndarray:
        """∂(dy/dt)/∂y of :meth:`rhs` in the same modes (analytic, for Radau's Newton)."""
        J = np.zeros((6, 6))
        r = self.ratio
        p_G = self.p_source(t)
        p1, p2 = y[P1], y[P2]
        n1, n2, _ = self.flows(t, y, m.valve)
        C1, C2 = self.capacities(y)
        if self.rotary:
            g1, g2 = self.conductances(t, m.valve)
            a1 = _d_orifice(p_G - p1, g1, self.p_cr)   # ∂Q_1/∂(p_G − p1)
            a2 = _d_orifice(p2 - self.p_T, g2, self.p_cr)
            # ∂n1/∂(φ̇, p1, p2), ∂n2/∂(φ̇, p1, p2)
            dn1 = (-self.D_m, -a1 - self.Z1, 0.0)
            dn2 = (self.D_m, 0.0, -a2 - self.Z2)
            dC1 = dC2 = 0.0
        else:
            a1 = _d_orifice(p_G - p1, self.g1, self.p_cr)
            a2 = _d_orifice(p2 - p1, self.g2, self.p_cr)
            dn1 = (-self.S1, -a1 - a2 - self.Z1, a2)
            dn2 = (self.S2, a2, -a2 - self.Z2)
            dC1 = self.b_L * self.S1
            dC2 = -self.b_L * self.S2
        if m.p1 == "free":
            J[P1, QD], J[P1, P1], J[P1, P2] = (v / C1 for v in dn1)
            J[P1, Q] = -n1 * dC1 / C1 ** 2
        if m.p2 == "free":
            J[P2, QD], J[P2, P1], J[P2, P2] = (v / C2 for v in dn2)
            J[P2, Q] = -n2 * dC2 / C2 ** 2
        # ∂F_link/∂(q, q̇, x_s, ẋ_s)
        if m.link == "on":
            dF = (self.k * r, self.c_link * r, -self.k, -self.c_link)
        else:
            dF = (0.0, 0.0, 0.0, 0.0)
        if m.rammer == "free":
            J[Q, QD] = 1.0
            if self.rotary:
                inv = 1.0 / self.I_M
                J[QD, Q] = -self.i * dF[0] * inv
                J[QD, QD] = (-self.b_DM - self.i * dF[1]) * inv
                J[QD, XS] = -self.i * dF[2] * inv
                J[QD, VS] = -self.i * dF[3] * inv
                J[QD, P1] = self.D_m * inv
                J[QD, P2] = -self.D_m * inv
            else:
                inv = 1.0 / self.m_r
                J[QD, Q] = -dF[0] * inv
                J[QD, QD] = (-self.b_D - dF[1]) * inv
                J[QD, XS] = -dF[2] * inv
                J[QD, VS] = -dF[3] * inv
                J[QD, P1] = self.S1 * inv
                J[QD, P2] = -self.S2 * inv
        if m.shell in ("fwd", "bwd"):
            J[XS, VS] = 1.0
            inv = 1.0 / self.m_s
            J[VS, Q], J[VS, QD], J[VS, XS], J[VS, VS] = (v * inv for v in dF)
        return J

    def speed(self, y) -> float:
        """max(|v_r|, |v_s|), the "at rest" measure of the stalled rule."""
        return max(abs(self.ratio * y[QD]), abs(y[VS]))


def _event(fn, direction: int, tag: str):
    """A terminal event that never fires on an exact zero at a restart.

    solve_ivp counts g = 0 as being on both sides.  A restart state lies on
    the boundary it has just crossed (and a held mode can make g identically
    0), so an exact zero is moved to the side the mode lives on: the event
    then fires only on a real crossing in ``direction``.
    """
    def g(t, y):
        v = fn(t, y)
        return v if v != 0.0 else -direction * 1e-300
    g.terminal = True
    g.direction = direction
    g.tag = tag
    return g


@dataclass
class _Segment:
    t0: float
    t1: float
    sol: object  # scipy OdeSolution (dense output)
    modes: Modes
    y0: np.ndarray


@dataclass
class _State:
    """What the run remembers across segments."""

    offload: bool
    hit_front: bool = False
    xs_max: float = 0.0  # the farthest the shell has been (at switches: x_s peaks at v_s = 0)
    t_engage: float | None = None
    t_quiet: float | None = 0.0
    cavitation: bool = False
    log: list = field(default_factory=list)


class _Run:
    def __init__(self, cfg: Config, offload: bool, rtol: float):
        self.cfg = cfg
        self.P = _Plant(cfg)
        self.st = _State(offload=offload)
        self.rtol = rtol
        scale = rtol / RTOL_REF
        r = self.P.ratio
        self.atol = np.array([ATOL_X / r, ATOL_V / r, ATOL_X, ATOL_V, ATOL_P, ATOL_P]) * scale
        self.t_max = cfg["solver.duration"]

    # -- events of a mode ----------------------------------------------------------------

    def events(self, m: Modes) -> list:
        P, st = self.P, self.st
        r = P.ratio
        ev = []
        if m.rammer == "back":   # leaves when the drive beats load and weight
            ev.append(_event(lambda t, y: P.rammer_load(y, m.link), +1, "r_leave_back"))
        elif m.rammer == "front":
            ev.append(_event(lambda t, y: P.rammer_load(y, m.link), -1, "r_leave_front"))
        else:
            ev.append(_event(lambda t, y: r * y[Q], -1, "r_hit_back"))
            ev.append(_event(lambda t, y: r * (y[Q] - P.q_front), +1, "r_hit_front"))
        if not st.offload:
            ev += self._link_events(m)
            ev += self._shell_events(m)
        for k, idx in ((1, P1), (2, P2)):
            if getattr(m, f"p{k}") == "free":
                ev.append(_event(lambda t, y, i=idx: y[i] - P.p_vap, -1, f"p{k}_floor"))
            else:  # the cavity closes when the free derivative turns positive
                ev.append(_event(lambda t, y, i=k - 1: P.flows(t, y, m.valve)[i], +1,
                                 f"p{k}_release"))
        if m.valve == "opening":
            ev.append(_event(lambda t, y: t - P.t_open, +1, "valve_open"))
        if not st.offload:
            ev += self._quiet_events(m)
        return ev

    def _quiet_events(self, m: Modes) -> list:
        """Entering and leaving the "at rest" box |v_r|, |v_s| < REST_SPEED.

        The way out is watched on the four faces of the box, each linear in y:
        max(|v|) − tol is V-shaped at v = 0, and a velocity that passes through
        zero right after a restart on the face would dip under and come back
        inside one step, unseen.  The way in may use max(): a box crossed within
        one step is left as fast as it was entered.
        """
        P = self.P
        r = P.ratio
        if not m.quiet:
            return [_event(lambda t, y: P.speed(y) - REST_SPEED, -1, "quiet_in")]
        t_stall = self.stall_time()
        return [_event(lambda t, y: REST_SPEED - r * y[QD], -1, "quiet_out"),
                _event(lambda t, y: REST_SPEED + r * y[QD], -1, "quiet_out"),
                _event(lambda t, y: REST_SPEED - y[VS], -1, "quiet_out"),
                _event(lambda t, y: REST_SPEED + y[VS], -1, "quiet_out"),
                _event(lambda t, y: t - t_stall, +1, "stall")]

    def stall_time(self) -> float:
        t = max(self.st.t_quiet, REST_AFTER) + REST_TIME
        if self.st.t_engage is None:
            t = max(t, NO_ENGAGE_STALL)
        return t

    def _link_events(self, m: Modes) -> list:
        """Contact and release of the linkage, with a hysteresis of LINK_BAND.

        c = x_r − x_s − δx is a difference of two ~1 m numbers, so right after a
        restart on c = 0 its rounding (~1e-15 m) can cross zero the wrong way
        and fire the event back (a numerical Zeno loop).  Contact therefore
        fires at c = +band and the gap opens at c = −band (likewise for the
        damper force): 1e-13 m, far below the position tolerance.
        """
        P = self.P
        eps_c, eps_F = P.link_band()
        if m.link == "gap":
            return [_event(lambda t, y: P.compression(y)[0] - eps_c, +1, "l_contact")]
        gap = _event(lambda t, y: P.compression(y)[0] + eps_c, -1, "l_gap")
        if m.link == "sep":
            return [gap, _event(lambda t, y: P.link_trial(y) - eps_F, +1, "l_grip")]
        if P.c_link > 0.0:  # with c_RAM = 0, F = k c vanishes with c: one event
            return [gap, _event(lambda t, y: P.link_trial(y) + eps_F, -1, "l_release")]
        return [gap]

    def _shell_events(self, m: Modes) -> list:
        P = self.P
        net = lambda t, y: P.shell_load(y, m.link)  # noqa: E731
        if m.shell == "stuck":
            ev = [_event(lambda t, y: net(t, y) - P.F_mu, +1, "s_slip_fwd")]
            if self.y_start[XS] > 0.0:  # on the retainer it cannot go back
                ev.append(_event(lambda t, y: net(t, y) + P.F_mu, -1, "s_slip_bwd"))
            return ev
        if m.shell == "fwd":
            return [_event(lambda t, y: y[VS], -1, "s_stop"),
                    _event(lambda t, y: y[XS] - P.L_ram, +1, "s_end")]
        return [_event(lambda t, y: y[VS], +1, "s_stop"),
                _event(lambda t, y: y[XS], -1, "s_retainer")]

    # -- mode switches -------------------------------------------------------------------

    def note(self, t: float, text: str) -> None:
        self.st.log.append((float(t), text))

    def switch(self, t: float, y: np.ndarray, m: Modes, fired: set[str]):
        """New modes after the events ``fired`` at (t, y); returns (modes, y, end reason).

        A fired event is trusted (its function is ~0 at y, its side is known from
        its direction).  Every other part is checked against its own boundaries
        at y, which catches simultaneous crossings; the parts are visited until
        nothing changes, since e.g. an impact changes the linkage damper force.
        """
        P, st = self.P, self.st
        y = y.copy()
        st.xs_max = max(st.xs_max, float(y[XS]))
        if "s_end" in fired:
            self.note(t, "shell reaches the end position")
            return m, y, "end position reached"
        landed = False
        if "s_retainer" in fired:
            if st.xs_max > FALL_ARM:
                self.note(t, "shell falls back onto the retainer")
                return m, y, "fell back"
            landed = True  # it had barely left: it settles back, stuck
        if "stall" in fired:
            self.note(t, "rammer and shell at rest")
            return m, y, "stalled"
        fired0 = fired
        link_trusted = bool(fired & {"l_contact", "l_gap", "l_release", "l_grip"})
        self._restore_held(y, m)
        if landed:
            y[XS], y[VS] = 0.0, 0.0
            m = replace(m, shell="stuck")
            self.note(t, "shell settles back onto the retainer")
        for n_pass in range(8):
            before = m
            m, end = self._switch_rammer(t, y, m, fired)
            if end:
                return m, y, end
            if n_pass == 0 or not link_trusted:
                m = self._switch_link(t, y, m, fired, link_trusted)
            m, end = self._switch_shell(t, y, m, fired)
            if end:
                return m, y, end
            m = self._switch_pressures(t, y, m, fired)
            if m.valve == "opening" and ("valve_open" in fired or t >= P.t_open):
                m = replace(m, valve="open")
                self.note(t, "distributor fully open")
            fired = set()  # later passes: consistency checks only
            if m == before:
                break
        else:
            raise ReferenceSolverError(f"reference: modes do not settle at t = {t:.9g} s")
        if st.offload:
            return m, y, None
        if st.hit_front and m.shell == "stuck":
            # the rammer is on its front stop and the shell is at rest short of L_ram
            return m, y, "stroke stop"
        if fired0 & {"quiet_in", "quiet_out"}:
            quiet = "quiet_in" in fired0
        else:
            quiet = bool(P.speed(y) < REST_SPEED)
        if quiet and not m.quiet:
            st.t_quiet = t
        if quiet and t >= self.stall_time():  # e.g. the stall time moved back on engaging
            self.note(t, "rammer and shell at rest")
            return m, y, "stalled"
        return replace(m, quiet=quiet), y, None

    def _restore_held(self, y, m: Modes) -> None:
        """Put held parts back exactly where their mode holds them (no solver rounding)."""
        y0 = self.y_start
        if m.rammer != "free":
            y[Q], y[QD] = y0[Q], 0.0
        if m.shell == "stuck":
            y[XS], y[VS] = y0[XS], 0.0
        if m.p1 == "held":
            y[P1] = self.P.p_vap
        if m.p2 == "held":
            y[P2] = self.P.p_vap

    def _switch_rammer(self, t, y, m, fired):
        P, st = self.P, self.st
        if m.rammer == "free":
            stop = None
            if "r_hit_back" in fired or y[Q] < 0.0:
                stop, y[Q] = "back", 0.0
            elif "r_hit_front" in fired or y[Q] > P.q_front:
                stop, y[Q] = "front", P.q_front
            if stop is None:
                return m, None
            y[QD] = 0.0  # inelastic stop
            st.hit_front |= stop == "front"
            self.note(t, f"rammer hits its {stop} stop")
            if stop == "front" and st.offload:
                return m, "stroke stop"
            load = P.rammer_load(y, m.link)
            held = load <= 0.0 if stop == "back" else load >= 0.0
            return replace(m, rammer=stop if held else "free"), None
        load = P.rammer_load(y, m.link)
        leave = ("r_leave_back" in fired or load > 0.0) if m.rammer == "back" else \
            ("r_leave_front" in fired or load < 0.0)
        if leave:
            self.note(t, f"rammer leaves its {m.rammer} stop")
            return replace(m, rammer="free"), None
        return m, None

    def _switch_link(self, t, y, m, fired, trusted):
        P, st = self.P, self.st
        if st.offload:
            return m
        c, _ = P.compression(y)
        F = P.link_trial(y)
        eps_c, eps_F = P.link_band()
        new = m.link
        if trusted:
            if "l_contact" in fired or "l_grip" in fired:
                new = "on"
            elif "l_gap" in fired:
                new = "gap"
            elif "l_release" in fired:
                new = "sep" if c > 0.0 else "gap"
        elif m.link == "gap" and c > eps_c:
            new = "on" if F > 0.0 else "sep"
        elif m.link in ("sep", "on") and c < -eps_c:
            new = "gap"
        elif m.link == "sep" and F > eps_F:
            new = "on"
        elif m.link == "on" and F < -eps_F:
            new = "sep" if c > 0.0 else "gap"
        if new == m.link:
            return m
        if new == "on" and st.t_engage is None:
            st.t_engage = t
        self.note(t, {"on": "linkage engages", "gap": "linkage opens",
                      "sep": "linkage releases (damper would pull)"}[new])
        return replace(m, link=new)

    def _switch_shell(self, t, y, m, fired):
        P, st = self.P, self.st
        if st.offload:
            return m, None
        net = P.shell_load(y, m.link)
        if m.shell == "stuck":
            if "s_slip_fwd" in fired or net > P.F_mu:
                self.note(t, "shell starts sliding forward")
                return replace(m, shell="fwd"), None
            if y[XS] > 0.0 and ("s_slip_bwd" in fired or net < -P.F_mu):
                self.note(t, "shell starts sliding backward")
                return replace(m, shell="bwd"), None
            return m, None
        if m.shell == "bwd" and y[XS] < 0.0:
            y[XS], y[VS] = 0.0, 0.0
            if st.xs_max > FALL_ARM:
                self.note(t, "shell falls back onto the retainer")
                return m, "fell back"
            self.note(t, "shell settles back onto the retainer")
            return replace(m, shell="stuck"), None
        moving_on = y[VS] > 0.0 if m.shell == "fwd" else y[VS] < 0.0
        if "s_stop" not in fired and (moving_on or y[VS] == 0.0):
            return m, None
        y[VS] = 0.0
        net = P.shell_load(y, m.link)  # the damper term changes with v_s
        self.note(t, "shell stops")
        if st.hit_front:
            return replace(m, shell="stuck"), "stroke stop"
        # at rest: held if friction can take the net force, else slides the other way
        if net > P.F_mu:
            new = "fwd"
        elif net < -P.F_mu and y[XS] > 0.0:
            new = "bwd"
        else:
            new = "stuck"
        if new != "stuck":
            self.note(t, f"shell starts sliding {'forward' if new == 'fwd' else 'backward'}")
        return replace(m, shell=new), None

    def _switch_pressures(self, t, y, m, fired):
        P, st = self.P, self.st
        for k, idx in ((1, P1), (2, P2)):
            name = f"p{k}"
            mode = getattr(m, name)
            if mode == "free" and (f"{name}_floor" in fired or y[idx] < P.p_vap):
                y[idx] = P.p_vap
                st.cavitation = True
                if P.flows(t, y, m.valve)[k - 1] < 0.0:
                    m = replace(m, **{name: "held"})
                    self.note(t, f"{name} held at the vapour pressure")
            elif mode == "held" and (f"{name}_release" in fired
                                     or P.flows(t, y, m.valve)[k - 1] > 0.0):
                m = replace(m, **{name: "free"})
                self.note(t, f"{name} leaves the vapour pressure")
        return m

    # -- the chain of segments -----------------------------------------------------------

    def initial(self) -> tuple[Modes, np.ndarray]:
        """MODEL.md §3c: all at rest, p1 = p2 = 0, rammer on its back stop, shell stuck."""
        y = np.zeros(6)
        opening = self.P.rotary and self.P.t_open > 0.0
        m = Modes(valve="opening" if opening else "open", quiet=not self.st.offload)
        self.y_start = y
        m, y, _ = self.switch(0.0, y, m, set())
        return m, y

    def solve(self):
        P, st = self.P, self.st
        m, y = self.initial()
        t = 0.0
        segments: list[_Segment] = []
        end = None
        recent: list[float] = []
        while end is None:
            self.y_start = y
            evs = self.events(m)
            sol = solve_ivp(lambda tt, yy, m=m: P.rhs(tt, yy, m), (t, self.t_max), y,
                            method="Radau", rtol=self.rtol, atol=self.atol,
                            jac=lambda tt, yy, m=m: P.jac(tt, yy, m), events=evs,
                            dense_output=True, max_step=MAX_STEP)
            if sol.status < 0:
                raise ReferenceSolverError(f"reference: solve_ivp failed at t = {sol.t[-1]:.9g} s "
                                           f"in modes {m}: {sol.message}")
            t1 = float(sol.t[-1])
            segments.append(_Segment(t, t1, sol.sol, m, y.copy()))
            if sol.status == 0:
                end = "duration exceeded"
                if st.t_engage is None and not st.offload:
                    end = "stalled"  # the drive never took up the clearance (engine's rule)
                t, y = t1, sol.y[:, -1].copy()
                break
            fired = {e.tag for e, te in zip(evs, sol.t_events, strict=True)
                     if len(te) and te[-1] == t1}
            y = sol.y[:, -1]
            recent = (recent + [t1])[-ZENO_COUNT:]
            zeno = len(recent) == ZENO_COUNT and recent[-1] - recent[0] < ZENO_SPAN
            if zeno or len(segments) > MAX_EVENTS:
                raise ReferenceSolverError(
                    f"reference: Zeno loop of mode switches at t = {t1:.9g} s "
                    f"({len(segments)} segments; last events {sorted(fired)}, modes {m})")
            t = t1
            m, y, end = self.switch(t, np.asarray(y, dtype=float), m, fired)
            if end is None and t >= self.t_max:
                end = "duration exceeded"
        self.t_end, self.y_end, self.m_end = t, y, m
        return segments, end

    # -- output --------------------------------------------------------------------------

    def sample(self, segments: list[_Segment], dt: float) -> dict[str, np.ndarray]:
        """The solution on t_n = n Δt ≤ t_end, from each segment's dense output."""
        P = self.P
        t_end = self.t_end
        n_last = int(math.floor(t_end / dt + 1e-9))
        if n_last * dt > t_end + 1e-12:
            n_last -= 1
        grid = np.arange(n_last + 1) * dt
        rows = np.empty((grid.size, 6))
        modes: list[Modes] = [segments[0].modes] * grid.size
        lo = 0
        for k, seg in enumerate(segments):
            last = k == len(segments) - 1
            hi = grid.size if last else int(np.searchsorted(grid, seg.t1, side="left"))
            if hi <= lo:
                continue
            tt = np.minimum(grid[lo:hi], seg.t1)
            Y = np.atleast_2d(seg.sol(tt).T)
            m = seg.modes
            # held parts are exactly what the mode holds, not the solver's image of them
            if m.rammer != "free":
                Y[:, Q], Y[:, QD] = seg.y0[Q], 0.0
            if m.shell == "stuck":
                Y[:, XS], Y[:, VS] = seg.y0[XS], 0.0
            for mode, idx in ((m.p1, P1), (m.p2, P2)):
                if mode == "held":
                    Y[:, idx] = P.p_vap
            rows[lo:hi] = Y
            modes[lo:hi] = [m] * (hi - lo)
            lo = hi
        r = P.ratio
        # A free pressure ends its segment on the floor; the interpolant may dip
        # below it by rounding (~1e-8 Pa).  Only that is lifted: anything deeper
        # would be a fault and stays visible.
        tol = self.atol[P1]
        for idx in (P1, P2):
            p = rows[:, idx]
            p[(p < P.p_vap) & (p > P.p_vap - tol)] = P.p_vap
        f_ram = np.empty(grid.size)
        f_link = np.empty(grid.size)
        q_sup = np.empty(grid.size)
        for n in range(grid.size):
            y = rows[n]
            drive = P.drive(y)
            f_ram[n] = drive / P.i if P.rotary else drive
            # an event root leaves c within rounding of 0: that is no pull
            f_link[n] = max(P.link_force(y, modes[n].link), 0.0)
            q_sup[n] = P.flows(grid[n], y, modes[n].valve)[2]
        series = {
            "t": grid,
            "x_rammer": r * rows[:, Q],
            "v_rammer": r * rows[:, QD],
            "x_shell": rows[:, XS],
            "v_shell": rows[:, VS],
            "p1": rows[:, P1],
            "p2": rows[:, P2],
            "force_ram": f_ram,
            "force_link": f_link,
            "q_supply": q_sup,
        }
        if P.rotary:
            series["phi"] = rows[:, Q]
            series["omega"] = rows[:, QD]
        return series


def run_reference(config: Config, *, offload: bool = False, rtol: float = 1e-9,
                  sample_dt: float | None = None) -> TrialResult:
    """Solve one trial of MODEL.md §2–§3 independently of MuJoCo (the accuracy reference).

    ``config["motor"]`` picks the linear motor (eqs. 8–14) or the rotary motor
    with rack and pinion (eqs. 17–28); the source is eq. 15.  ``offload=True``
    is the paper's off-load condition (no shell: the linkage never engages; the
    run ends on the rammer's front stop, "stroke stop", or at solver.duration).

    Returns a :class:`~rammer_mj.results.TrialResult` (engine ``"reference"``)
    sampled on t_n = n·Δt (Δt = ``sample_dt`` or ``solver.timestep``) up to the
    end; ``t_ram`` and the end velocities are exact (event roots), and
    ``extra["events"]`` lists every mode switch as ``(t, description)``.
    Absolute tolerances are ~1e-12 m, 1e-10 m/s, 1e-3 Pa at rtol = 1e-9 and
    scale with ``rtol``.
    """
    if not 0.0 < rtol < 1e-3:
        raise ValueError(f"rtol = {rtol!r} must be in (0, 1e-3)")
    dt = config["solver.timestep"] if sample_dt is None else float(sample_dt)
    if not dt > 0.0:
        raise ValueError(f"sample_dt = {sample_dt!r} must be > 0")
    wall = time.perf_counter()
    run = _Run(config, offload, rtol)
    segments, reason = run.solve()
    series = run.sample(segments, dt)
    P, st = run.P, run.st
    assert reason in REASONS, reason
    rammed = reason == "end position reached"
    y_end = run.y_end
    extra = {
        "events": st.log,
        "segments": len(segments),
        "wall_time": time.perf_counter() - wall,
        "rtol": rtol,
    }
    return make_result(
        config, "reference", series, rammed=rammed,
        t_ram=run.t_end if rammed else None,
        v_shell_end=float(y_end[VS]) if rammed else None,
        v_rammer_end=float(P.ratio * y_end[QD]) if rammed else None,
        t_engage=st.t_engage, reason=reason, cavitation=st.cavitation,
        t_end=run.t_end, extra=extra)
