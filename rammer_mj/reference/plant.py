"""The plant's smooth physics, mode by mode: MODEL.md §2, §3, §7a, §7c.

Nothing here switches: every function evaluates the equations of the modes it
is given (:class:`~rammer_mj.reference.modes.Modes`), and inside a segment
those are fixed, so the right-hand side is smooth (no sign(), max() or clamp).
State vector y = [q, q̇, x_s, ẋ_s, p1, p2]; q = x_r for the linear motor and
q = φ_M (x_r = i φ_M) for the rotary one.

The equations (paper numbers; MODEL.md sections):

- eqs. 1–8 (§2): m_r ẍ_r = F_RAM − F_link − b_D ẋ_r − w m_r g sin j and
  m_s ẍ_s = F_link − m_s g sin j ∓ f m_s g cos j − F_b (eq. 7 split into the
  weight and Coulomb friction; F_b the band in the cone, §7a), the push-only
  linkage F_link = k_RAM c + c_RAM ċ, c = x_r − x_s − δx.
- eqs. 17–24: (I_rotor + m_r i²) φ̈ = M_T − b_DM φ̇ − i (F_link + w m_r g sin j),
  M_T = D_m (p1 − p2), D_m = V_G / 2π (eq. 23).
- eq. 9: F_RAM = p1 S1 − p2 S2; eqs. 10–14 (§3a) and §7c: the chambers with
  the four distributor paths of :mod:`.valve`; eqs. 25–28 (§3b) likewise.
- eq. 15: p_G = p_mean + p_amp sin(2π f_p t).
- §7a: F_b = k_e s while swaged (s = s_p), k_e s_p re-entering, −η k_e s_p
  pulled out, anything in [−η k_e s_p, k_e s_p] at rest.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Config
from .supply import PS, Supply

__all__ = ["GRAVITY", "Plant", "orifice", "d_orifice", "Q", "QD", "XS", "VS", "P1", "P2", "PS"]

GRAVITY = 9.81  # m/s², the value of the MuJoCo model's gravity (0 0 -9.81)

# y indices
Q, QD, XS, VS, P1, P2 = range(6)

# pressure nodes of the flow paths: source, tank, chamber 1, chamber 2
_G, _T, _N1, _N2 = range(4)


def orifice(dp, g: float, p_cr: float):
    """Regularised orifice (eqs. 13, 14, 27, 28; MODEL.md §3).

    q = Δp / (√R (Δp² + p_cr²)^¼) with g = 1/√R; for |Δp| ≫ p_cr this is the
    paper's sgn(Δp)·√(|Δp|/R), and it stays smooth through Δp = 0.  Works on
    floats and numpy arrays alike.
    """
    return g * dp / (dp * dp + p_cr * p_cr) ** 0.25


def d_orifice(dp, g: float, p_cr: float):
    """dq/dΔp of :func:`orifice`: g (Δp²/2 + p_cr²) / (Δp² + p_cr²)^(5/4)."""
    s = dp * dp + p_cr * p_cr
    return g * (0.5 * dp * dp + p_cr * p_cr) / (s * s ** 0.25)


class Plant:
    """Parameters and the smooth physics of MODEL.md §2–§3, §7a, §7c."""

    def __init__(self, cfg: Config):
        self.rotary = cfg["motor"] == "rotary"
        # §2 mechanics
        self.m_r = cfg["mechanics.rammer_mass"]
        self.m_s = cfg["ammunition.projectile_mass"]
        self.dx = cfg["mechanics.clearance"]
        self.k = cfg["mechanics.linkage_stiffness"]
        self.c_link = cfg["mechanics.linkage_damping"]
        self.f = cfg["mechanics.tray_friction"]
        self.j = math.radians(cfg["mechanics.elevation_deg"])
        # weight along the tray and the Coulomb limit f·G·cos j (eq. 7 split in two)
        self.g_sin = GRAVITY * math.sin(self.j)
        self.w = 1.0 if cfg["mechanics.rammer_weight"] else 0.0
        self.W_r = self.w * self.m_r * self.g_sin  # rammer weight along the tray (§5 "w")
        self.G_s = self.m_s * self.g_sin           # shell weight along the tray
        self.F_mu = self.f * self.m_s * GRAVITY * math.cos(self.j)
        self.L_ram = cfg["mechanics.ram_length"]
        self.h = cfg["linear.stroke"]  # the stroke limits x_r for both motors
        # §7a: the band in the forcing cone
        self.k_e = cfg["seating.engraving_stiffness"]
        self.eta = cfg["seating.retention_ratio"]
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
            self.g1 = 1.0 / math.sqrt(cfg["rotary.R1"])
            self.g2 = 1.0 / math.sqrt(cfg["rotary.R2"])
            self.g1_start = 1.0 / math.sqrt(cfg["rotary.R1_start"])
            self.g2_start = 1.0 / math.sqrt(cfg["rotary.R2_start"])
            self.t_open = cfg["rotary.opening_time"]
            self.p_T = cfg["rotary.tank_pressure"]
            # the chambers' volume rates per unit q̇: D_m into 2, out of 1 (eqs. 25, 26)
            self.A1, self.A2 = self.D_m, self.D_m
            # paths EXT1..RET2 as (from, to) nodes (see .valve)
            self.paths = ((_G, _N1), (_N2, _T), (_N1, _T), (_G, _N2))
        else:
            # §3a, eqs. 8–14
            D = cfg["linear.piston_diameter"]
            d = cfg["linear.rod_diameter"]
            self.ratio = 1.0
            self.S1 = math.pi * D * D / 4.0
            self.S2 = math.pi * (D * D - d * d) / 4.0
            self.A1, self.A2 = self.S1, self.S2
            self.b_D = cfg["linear.damping"]        # eq. 6
            self.g1 = 1.0 / math.sqrt(cfg["linear.R1"])
            self.g2 = 1.0 / math.sqrt(cfg["linear.R2"])
            self.C01 = cfg["linear.C01"]
            self.C02 = cfg["linear.C02"]
            self.b_L = cfg["linear.liquid_compressibility"]
            self.t_open = 0.0
            self.p_T = 0.0  # CYCLE.md: the cap side drains to the tank at p_T = 0
            if cfg["linear.circuit"] == "differential":
                # §8, the original cylinder: EXT2 is rod side → tank through R2
                self.paths = ((_G, _N1), (_N2, _T), (_N1, _T), (_G, _N2))
            else:
                self.paths = ((_G, _N1), (_N2, _N1), (_N1, _T), (_G, _N2))
        # the front stop in the motor coordinate: stops are snapped and compared in q,
        # so that a rammer put on its stop is exactly on it
        self.q_front = self.h / self.ratio
        # §8: the supply node p_s = y[PS] in place of eq. 15 (source.kind = "pump")
        self.supply = Supply(cfg) if cfg["source.kind"] == "pump" else None
        self.n_y = 7 if self.supply is not None else 6

    # -- hydraulics -------------------------------------------------------------------

    def p_source(self, t):
        """Eq. 15: p_G = p_mean + p_amp sin(2π f_p t) (float or array t)."""
        if isinstance(t, np.ndarray):
            return self.p_mean + self.p_amp * np.sin(self.w_p * t)
        return self.p_mean + self.p_amp * math.sin(self.w_p * t)

    def path_flows(self, t, p1, p2, g, ps=None):
        """Flow through each of the four distributor paths (eqs. 13, 14, 27, 28; §7c).

        ``ps``: the supply node's pressure (§8), else eq. 15's p_G(t)."""
        nodes = (self.p_source(t) if ps is None else ps, self.p_T, p1, p2)
        p_cr = self.p_cr
        # a closed path (a float 0) is skipped: most states have two of the four open
        return [0.0 if (isinstance(gk, float) and gk == 0.0)
                else orifice(nodes[a] - nodes[b], gk, p_cr)
                for (a, b), gk in zip(self.paths, g, strict=True)]

    def flows(self, t, y, valve):
        """(C1 dp1/dt, C2 dp2/dt, supply flow, tank flow), pressures taken as free.

        Linear (eqs. 10–14, §7c): C1 dp1/dt = Q_G + Q_2 − Q_1out − S1 ẋ_r − Z1 p1,
        C2 dp2/dt = S2 ẋ_r − Q_2 + Q_2in − Z2 p2 (eq. 11 with S2: MODEL.md's
        decision).  Rotary (eqs. 25–28, §7c): C1 dp1/dt = Q_1 − Q_1out − D_m φ̇
        − Z1 p1, C2 dp2/dt = D_m φ̇ − Q_2 + Q_2in − Z2 p2.  Supply = the flow out of
        the source (Q_G or Q_1, plus Q_2in); tank = the flow into the tank.
        """
        qd, p1, p2 = y[QD], y[P1], y[P2]
        q = self.path_flows(t, p1, p2, valve.at(t), None if self.supply is None else y[PS])
        n1 = n2 = 0.0
        supply = tank = 0.0
        for (a, b), qk in zip(self.paths, q, strict=True):
            if a == _N1:
                n1 = n1 - qk
            elif a == _N2:
                n2 = n2 - qk
            elif a == _G:
                supply = supply + qk
            if b == _N1:
                n1 = n1 + qk
            elif b == _N2:
                n2 = n2 + qk
            elif b == _T:
                tank = tank + qk
        n1 = n1 - self.A1 * qd - self.Z1 * p1
        n2 = n2 + self.A2 * qd - self.Z2 * p2
        return n1, n2, supply, tank

    def supply_net(self, t, y, m):
        """§8: C dp_s/dt of the free node, Q_p − Q_load − Q_rv, in the modes ``m``."""
        q_load = self.flows(t, y, m.valve)[2]
        return self.supply.net(t, y[PS], q_load, m)

    def capacities(self, y):
        """Linear: C1 = C01 + b_L S1 x_r, C2 = C02 + b_L S2 (h − x_r); rotary: constants."""
        if self.rotary:
            return self.C1, self.C2
        x_r = y[Q]
        return self.C01 + self.b_L * self.S1 * x_r, self.C02 + self.b_L * self.S2 * (self.h - x_r)

    def drive(self, y):
        """Generalised drive on q: F_RAM = p1 S1 − p2 S2 (eq. 9) or M_T = D_m (p1 − p2) (eq. 23)."""
        if self.rotary:
            return self.D_m * (y[P1] - y[P2])
        return y[P1] * self.S1 - y[P2] * self.S2

    def rack_force(self, y):
        """The drive at the rack [N]: F_RAM, or M_T / i (CYCLE.md ``f_held``, ``force_ram``)."""
        d = self.drive(y)
        return d / self.i if self.rotary else d

    # -- mechanics --------------------------------------------------------------------

    def compression(self, y):
        """Linkage compression c = x_r − x_s − δx and its rate (MODEL.md §2)."""
        r = self.ratio
        return r * y[Q] - y[XS] - self.dx, r * y[QD] - y[VS]

    def link_trial(self, y):
        """k_RAM c + c_RAM ċ: the linkage force if it is pushing."""
        c, cd = self.compression(y)
        return self.k * c + self.c_link * cd

    def link_force(self, y, link: str):
        """F_link: pushes only (mode ``on``), never pulls."""
        return self.link_trial(y) if link == "on" else 0.0

    def rammer_load(self, y, link: str) -> float:
        """Generalised force on q from linkage and weight, rammer at rest (no damping)."""
        if self.rotary:  # M_T − i (F_link + w m_r g sin j)
            return self.drive(y) - self.i * (self.link_force(y, link) + self.W_r)
        return self.drive(y) - self.link_force(y, link) - self.W_r  # F_RAM − F_link − w m_r g sin j

    def shell_load(self, y, link: str) -> float:
        """Net force on the shell without friction and band: F_link − m_s g sin j."""
        return self.link_force(y, link) - self.G_s

    def band_limits(self, m) -> tuple[float, float]:
        """§7a: the band's force set at rest, [−F_hold, +k_e s_p], as (F_hold, k_e s_p).

        (0, 0) outside the cone (s ≤ 0), where the band does not act.
        """
        if m.band == "none":
            return 0.0, 0.0
        top = self.k_e * m.s_p
        return self.eta * top, top

    def band_moving(self, y, m):
        """F_b of a sliding shell (CYCLE.md's rule), positive toward the breech.

        plastic flow (forward, s = s_p): k_e s; re-entering (forward, s < s_p):
        k_e s_p; pulled out (backward): −η k_e s_p; outside the cone: 0.
        """
        if m.band == "none" or m.shell == "stuck":
            return 0.0
        if m.band == "plastic":
            return self.k_e * (y[XS] - self.L_ram)
        hold, top = self.band_limits(m)
        return top if m.shell == "fwd" else -hold

    def band_force(self, y, m):
        """F_b for the series: the sliding law, or at rest the force that holds the shell.

        At rest in the cone the split of the holding force between the tray's
        friction and the band is statically indeterminate (both are set-valued);
        this engine gives the band all of it, within its set [−F_hold, k_e s_p],
        and the tray none, as the MuJoCo engine reads its band force back.
        """
        if m.band == "none":
            return 0.0 * y[XS]
        if m.shell != "stuck":
            return self.band_moving(y, m)
        hold, top = self.band_limits(m)
        return np.clip(self.shell_load(y, m.link), -hold, top)

    def rhs(self, t: float, y, m) -> list[float]:
        """dy/dt in the fixed modes ``m``: smooth, no sign(), no max()."""
        n1, n2, _, _ = self.flows(t, y, m.valve)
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
            # m_s ẍ_s = F_link − m_s g (sin j + f cos j) − F_b                    (eqs. 7, 8; §7a)
            s_acc = (f_link - self.G_s - self.F_mu - self.band_moving(y, m)) / self.m_s
        elif m.shell == "bwd":
            s_acc = (f_link - self.G_s + self.F_mu - self.band_moving(y, m)) / self.m_s
        else:
            vs = s_acc = 0.0  # at rest: friction, band or retainer hold the net force
        if self.supply is None:
            return [q_dot, q_acc, vs, s_acc, dp1, dp2]
        # §8: dp_s/dt = (Q_p − Q_load − Q_rv)/(C_line + C_acc), Q_load the source paths' flow
        _, _, q_load, _ = self.flows(t, y, m.valve)
        return [q_dot, q_acc, vs, s_acc, dp1, dp2, self.supply.rate(t, y[PS], q_load, m)]

    def jac(self, t: float, y, m) -> np.ndarray:
        """∂(dy/dt)/∂y of :meth:`rhs` in the same modes (analytic, for Radau's Newton)."""
        J = np.zeros((self.n_y, self.n_y))
        r = self.ratio
        p1, p2 = y[P1], y[P2]
        g = m.valve.at(t)
        S = self.supply
        nodes = (self.p_source(t) if S is None else y[PS], self.p_T, p1, p2)
        # ∂n/∂p of the chambers from the paths: a path a → b with slope s = ∂q/∂Δp
        # adds −s to ∂n_a/∂p_a, +s to ∂n_a/∂p_b, +s to ∂n_b/∂p_a, −s to ∂n_b/∂p_b
        dn = np.zeros((4, 4))
        for (a, b), gk in zip(self.paths, g, strict=True):
            if gk == 0.0:
                continue
            s = d_orifice(nodes[a] - nodes[b], gk, self.p_cr)
            dn[a, a] -= s
            dn[a, b] += s
            dn[b, a] += s
            dn[b, b] -= s
        n1, n2, q_load, _ = self.flows(t, y, m.valve)
        C1, C2 = self.capacities(y)
        if S is not None:
            # §8: the node and its couplings through the source paths (n_G = −Q_load)
            if m.p1 == "free":
                J[P1, PS] = dn[_N1, _G] / C1
            if m.p2 == "free":
                J[P2, PS] = dn[_N2, _G] / C2
            if m.ps == "free":
                ps = y[PS]
                C = S.capacity(ps, m.acc)
                net = S.net(t, ps, q_load, m)
                dq_rv = 1.0 / S.R_rv if m.relief == "open" else 0.0
                J[PS, PS] = (S.dq_pump(t, m.pump) - dq_rv + dn[_G, _G]) / C \
                    - net * S.dcapacity(ps, m.acc) / (C * C)
                J[PS, P1] = dn[_G, _N1] / C
                J[PS, P2] = dn[_G, _N2] / C
        if self.rotary:
            dC1 = dC2 = 0.0
        else:
            dC1 = self.b_L * self.S1
            dC2 = -self.b_L * self.S2
        if m.p1 == "free":
            J[P1, QD] = -self.A1 / C1
            J[P1, P1] = (dn[_N1, _N1] - self.Z1) / C1
            J[P1, P2] = dn[_N1, _N2] / C1
            J[P1, Q] = -n1 * dC1 / C1 ** 2
        if m.p2 == "free":
            J[P2, QD] = self.A2 / C2
            J[P2, P1] = dn[_N2, _N1] / C2
            J[P2, P2] = (dn[_N2, _N2] - self.Z2) / C2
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
            if m.band == "plastic":
                J[VS, XS] -= self.k_e * inv   # F_b = k_e (x_s − L_ram)
        return J

    def speed(self, y) -> float:
        """max(|v_r|, |v_s|), the "at rest" measure of the cycle-complete rule."""
        return max(abs(self.ratio * y[QD]), abs(y[VS]))
