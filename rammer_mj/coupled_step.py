"""The coupled step's own stability: MuJoCo's RK4 step with the hydraulics' RK4 beside it.

The simulation is a partitioned scheme (rammer_mj.simulation): each step the
circuit integrates its pressures with RK4 along the predicted drive path
x + v τ + ½ a τ² (a from the last two step velocities) and hands MuJoCo the
step-mean drive force, which MuJoCo holds constant through its own RK4 step
(constraints, soft limits, joint damping and the rack's tendon equality
included).  That scheme is not RK4 on the whole system: its stability region
is smaller, most of all where a hydraulic spring S²/C acts on a small mass or
rotor inertia with little damping.  So the check linearises the scheme itself:

- MuJoCo's step: finite differences of ``mj_step`` about a state in mid-stroke
  with the linkage engaged (MuJoCo's transition derivatives do not support
  RK4), with a tight solver tolerance so the differences are exact;
- the circuit: the chambers' pressure equations linearised at each operating
  point the cycle passes through — the orifices' laminar core (at rest,
  reversing), steady extension off-load (the largest pressure drops, the least
  damping), steady retraction and the rotary closed centre in a cycle;
- the map z_{n+1} = M z_n of z = (qpos, qvel, p1, p2, v_drive of the last step),
  stable when its spectral radius ρ lets no disturbance grow by more than GROWTH over
  the trial's steps: ρ^(t_max/Δt) ≤ GROWTH.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .model import GRAVITY

__all__ = ["CoupledStep", "GROWTH", "OperatingPoint", "operating_points"]

GROWTH = 1.1   # the most a disturbance may grow over a whole trial


def _orifice_conductance(R: float, p_cr: float, dp: float) -> float:
    """dq/dΔp of q = Δp / (√R (Δp² + p_cr²)^¼) (MODEL.md §3)."""
    s = dp * dp + p_cr * p_cr
    return (s - 0.5 * dp * dp) / (math.sqrt(R) * s * math.sqrt(math.sqrt(s)))


@dataclass(frozen=True)
class OperatingPoint:
    label: str
    G: np.ndarray          # 2×2: ∂(net inflow)/∂(p1, p2) through the orifices, negated


def _root(f, lo: float, hi: float) -> float:
    """The root of a decreasing f on [lo, hi] (lo if f(lo) ≤ 0)."""
    if f(lo) <= 0.0:
        return lo
    if f(hi) >= 0.0:
        return hi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) > 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


def operating_points(cfg) -> list[OperatingPoint]:
    """The orifice linearisations a trial passes through (see the module docstring)."""
    p_cr = cfg["hydraulics.orifice_transition"]
    pG = cfg["source.pressure_mean"]
    j = math.radians(cfg["mechanics.elevation_deg"])
    W = cfg["mechanics.rammer_mass"] * GRAVITY * math.sin(j) if cfg["mechanics.rammer_weight"] \
        else 0.0
    cycle = cfg["control.mode"] == "cycle"
    g = lambda R, dp: _orifice_conductance(R, p_cr, dp)  # noqa: E731
    pts = []
    if cfg["motor"] == "rotary":
        R1, R2, pT = cfg["rotary.R1"], cfg["rotary.R2"], cfg["rotary.tank_pressure"]
        Dm, b, i = cfg["rotary.displacement"] / (2 * math.pi), cfg["rotary.damping"], \
            cfg["rotary.pinion_radius"]
        q_max = math.sqrt(max(pG - pT, 0.0) / (R1 + R2))

        def torque(q, load):  # eq. 23 at a steady flow q through both ports
            return Dm * (pG - pT - (R1 + R2) * q * q) - b * q / Dm - i * load
        pts.append(OperatingPoint("laminar core", np.diag([g(R1, 0.0), g(R2, 0.0)])))
        q = _root(lambda q: torque(q, W), 0.0, q_max)
        pts.append(OperatingPoint("steady extension, off-load",
                                  np.diag([g(R1, R1 * q * q), g(R2, R2 * q * q)])))
        if cycle:
            q = _root(lambda q: torque(q, -W), 0.0, q_max)  # the weight helps the return
            pts.append(OperatingPoint("steady retraction",
                                      np.diag([g(R1, R1 * q * q), g(R2, R2 * q * q)])))
            pts.append(OperatingPoint("closed centre (neutral)", np.zeros((2, 2))))
        return pts
    D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
    S1, S2 = math.pi * D * D / 4, math.pi * (D * D - d * d) / 4
    R1, R2, b = cfg["linear.R1"], cfg["linear.R2"], cfg["linear.damping"]

    def regen(gG, g2):  # §3a: source → cap side (R1), rod side → cap side (R2)
        return np.array([[gG + g2, -g2], [-g2, g2]])
    pts.append(OperatingPoint("laminar core", regen(g(R1, 0.0), g(R2, 0.0))))

    def extend(v):  # eqs. 9, 13, 14 in steady extension
        p1 = pG - R1 * ((S1 - S2) * v) ** 2
        p2 = p1 + R2 * (S2 * v) ** 2
        return p1 * S1 - p2 * S2 - b * v - W
    v = _root(extend, 0.0, math.sqrt(pG / R1) / (S1 - S2))
    pts.append(OperatingPoint("steady extension, off-load",
                              regen(g(R1, R1 * ((S1 - S2) * v) ** 2), g(R2, R2 * (S2 * v) ** 2))))
    if cycle:
        def retract(v):  # §7c: source → rod side (R2), cap side → tank (R1)
            return (pG - R2 * (S2 * v) ** 2) * S2 - R1 * (S1 * v) ** 2 * S1 - b * v + W
        v = _root(retract, 0.0, math.sqrt(pG / R2) / S2)
        pts.append(OperatingPoint("steady retraction",
                                  np.diag([g(R1, R1 * (S1 * v) ** 2), g(R2, R2 * (S2 * v) ** 2)])))
    return pts


class CoupledStep:
    """The linearised coupled step of one configuration; ``radius(dt)``, ``largest_stable()``."""

    def __init__(self, cfg, model: mujoco.MjModel | None = None):
        from .model import Handles, build_model

        self.cfg = cfg
        if model is None:  # the step is set per evaluation: any number builds the model
            model = build_model(cfg.replace({"solver.timestep": 1e-4, "solver.duration": 1.0})
                                if isinstance(cfg["solver.timestep"], str) else cfg)
        m = model
        self.m = m
        self._opt = (m.opt.timestep, m.opt.tolerance, m.opt.iterations)
        self.d = mujoco.MjData(m)
        hd = Handles(m)
        rotary = cfg["motor"] == "rotary"
        self.iv = hd.rotor_dof if rotary else hd.rammer_dof
        ratio = cfg["rotary.pinion_radius"] if rotary else 1.0
        nv = m.nv
        # mid-stroke, linkage engaged by 1 mm, both bodies moving at a ram's speed
        x0 = np.zeros(2 * nv)
        x_r, v = 0.5 * cfg["mechanics.ram_length"], 1.5
        x0[hd.rammer_qpos], x0[nv + hd.rammer_dof] = x_r, v
        x0[hd.shell_qpos] = max(x_r - cfg["mechanics.clearance"] - 1e-3, 0.0)
        x0[nv + hd.shell_dof] = v
        if rotary:
            x0[hd.rotor_qpos], x0[nv + hd.rotor_dof] = x_r / ratio, v / ratio
        self.x0 = x0
        self.link, self.c_link = hd.linkage, cfg["mechanics.linkage_damping"]
        # the chambers (eqs. 10, 11, 25, 26) at their smallest capacities
        if rotary:
            Dm = cfg["rotary.displacement"] / (2 * math.pi)
            D1 = D2 = Dm
            C1, C2 = cfg["rotary.C1"], cfg["rotary.C2"]
        else:
            D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
            D1, D2 = math.pi * D * D / 4, math.pi * (D * D - d * d) / 4
            C1, C2 = cfg["linear.C01"], cfg["linear.C02"]
        self.drive = np.array([D1, -D2])
        self.p_of_v = np.array([-D1 / C1, D2 / C2])
        Cinv = np.diag([1.0 / C1, 1.0 / C2])
        Z = np.diag([cfg["hydraulics.loss_Z1"], cfg["hydraulics.loss_Z2"]])
        self.points = operating_points(cfg)
        self.App = [-Cinv @ (p.G + Z) for p in self.points]

    def _mechanics(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """∂x_{n+1}/∂x_n and ∂x_{n+1}/∂u of one mj_step (central differences)."""
        m, d = self.m, self.d
        nv = m.nv
        m.opt.timestep, m.opt.tolerance, m.opt.iterations = dt, 1e-14, 100
        saved = float(m.tendon_damping[self.link])
        m.tendon_damping[self.link] = self.c_link
        try:
            def step(x, u):
                mujoco.mj_resetData(m, d)
                d.qpos[:], d.qvel[:], d.ctrl[0] = x[:nv], x[nv:], u
                mujoco.mj_step(m, d)
                return np.concatenate([d.qpos, d.qvel])
            n = 2 * nv
            Phi = np.empty((n, n))
            for k in range(n):
                e = np.zeros(n)
                e[k] = 1e-6 * max(1.0, abs(self.x0[k]))
                Phi[:, k] = (step(self.x0 + e, 0.0) - step(self.x0 - e, 0.0)) / (2 * e[k])
            Gam = (step(self.x0, 1.0) - step(self.x0, -1.0)) / 2.0
        finally:
            m.opt.timestep, m.opt.tolerance, m.opt.iterations = self._opt
            m.tendon_damping[self.link] = saved
        return Phi, Gam

    def radii(self, dt: float) -> list[float]:
        """Spectral radius of the step map at each operating point."""
        Phi, Gam = self._mechanics(dt)
        nv = self.m.nv
        n = 2 * nv + 3
        h = 0.5 * dt
        # the circuit's step as linear maps of its inputs X = (p1, p2, v, v_last), 2×4 each
        # (hydraulics.circuit: RK4 on x + v τ + ½ a τ², a = (v − v_last)/Δt, Simpson force)
        pI = np.hstack([np.eye(2), np.zeros((2, 2))])
        vI = np.array([0.0, 0.0, 1.0, 0.0])
        aI = (vI - np.array([0.0, 0.0, 0.0, 1.0])) / dt
        bv = self.p_of_v[:, None]
        # X from the state z = (qpos, qvel, p1, p2, v_last)
        S = np.zeros((4, n))
        S[0, 2 * nv], S[1, 2 * nv + 1], S[2, nv + self.iv], S[3, n - 1] = 1.0, 1.0, 1.0, 1.0
        out = []
        for App in self.App:
            k1 = App @ pI + bv * vI
            pb = pI + h * k1
            k2 = App @ pb + bv * (vI + h * aI)
            pc = pI + h * k2
            k3 = App @ pc + bv * (vI + h * aI)
            pd = pI + dt * k3
            k4 = App @ pd + bv * (vI + dt * aI)
            pn = pI + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            u = self.drive @ (pI + 2 * pb + 2 * pc + pn) / 6       # the step-mean drive
            M = np.zeros((n, n))
            M[:2 * nv, :2 * nv] = Phi
            M[:2 * nv] += np.outer(Gam, u @ S)
            M[2 * nv:2 * nv + 2] = pn @ S
            M[n - 1, nv + self.iv] = 1.0
            out.append(float(np.abs(np.linalg.eigvals(M)).max()))
        return out

    def stable(self, dt: float) -> bool:
        """No mode grows by more than GROWTH over the whole trial (solver.duration).

        The positions give eigenvalues of exactly 1 (nothing pulls the bodies back), and an
        undamped hydraulic spring (the rotary closed centre with little b_DM) sits on the
        unit circle within the finite differences' rounding; what matters for the trial is
        whether a disturbance grows in the steps it takes.
        """
        n = max(self.cfg["solver.duration"] / dt, 1.0)
        return max(self.radii(dt)) <= 1.0 + math.log(GROWTH) / n

    def largest_stable(self, hi: float, lo: float | None = None) -> float:
        """The largest stable step up to ``hi``: ``hi`` itself if it is stable (the usual
        case: one evaluation), else by bisection on a log scale down to ``lo`` (default
        hi/10⁴; about 15 evaluations), ``lo`` if nothing above it is stable."""
        if self.stable(hi):
            return hi
        a, b = (hi * 1e-4 if lo is None else lo), hi
        while b / a > 1.03:
            mid = math.sqrt(a * b)
            a, b = (mid, b) if self.stable(mid) else (a, mid)
        return a
