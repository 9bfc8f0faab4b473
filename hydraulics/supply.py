"""The supply node behind p_G: pump, accumulator, relief valve and line (MODEL.md §8).

Eq. 15 is an ideal pressure source.  Behind it on the gun are an axial piston
pump, a hydropneumatic accumulator and a regulating (relief) valve; with
``source.kind = "pump"`` the circuits draw their supply flow Q_load from this
node instead, and its pressure p_s is their p_G:

    dp_s/dt = (Q_p(t, p_s) − Q_load − Q_rv(p_s)) / (C_line + C_acc(p_s))     (§8)

The node is one more state in the circuit's RK4: a circuit calls
:meth:`SupplyNode.rate` (or the float closure of :meth:`SupplyNode.fused_rate`)
at each stage with its own stage Q_load.  :meth:`SupplyNode.advance` steps the
node alone (a given load flow), with the step's oil volumes for the
conservation check and the cycle's oil balance.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ._checks import ParameterError, real
from .accumulator import ATMOSPHERE, Accumulator
from .pump import CompensatedPump
from .relief import ReliefValve

__all__ = ["PARAMETERS", "ParameterError", "RK4_REAL_LIMIT", "SupplyNode", "defaults"]

# RK4 is stable for a real eigenvalue λ < 0 iff λΔt ≥ −2.7853 (the real root of
# 24 + 12z + 4z² + z³ = 0, where |1 + z + z²/2 + z³/6 + z⁴/24| = 1).
RK4_REAL_LIMIT = 2.785293563405282

LoadFlow = float | Callable[[float, float], float]

# The proposed §8 keys: (key, default, unit, source, meaning).  All "assumed": the
# paper names the parts but gives no values.  Chosen (docs/supply.md,
# bench/supply_defaults.py) so that the default linear ram sees eq. 15's mean and
# 15 Hz ripple within 5 %; the ripple frequency is source.pulsation_frequency.
PARAMETERS: tuple[tuple[str, float, str, str, str], ...] = (
    ("supply.pump_flow", 4.5e-3, "m³/s", "assumed",
     "pump full-stroke delivery Q_max (above the ram's 4.2e-3 m³/s start peak)"),
    ("supply.pump_ripple", 0.67, "", "assumed",
     "relative flow ripple a_p at source.pulsation_frequency (gives eq. 15's ±0.2 MPa)"),
    ("supply.compensator_pressure", 3.76e6, "Pa", "assumed",
     "compensator setting p_c: full delivery below it"),
    ("supply.compensator_band", 0.6e6, "Pa", "assumed",
     "compensator band Δp_c: zero delivery at the cut-off p_c + Δp_c"),
    ("supply.relief_pressure", 4.5e6, "Pa", "assumed", "relief valve cracking pressure p_rv"),
    ("supply.relief_resistance", 1e8, "Pa·s/m³", "assumed",
     "relief valve override R_rv (Q_max passes 0.45 MPa above cracking)"),
    ("supply.accumulator_volume", 0.5e-3, "m³", "assumed",
     "accumulator gas volume at precharge V_0 (0: none)"),
    ("supply.accumulator_precharge", 3.0e6, "Pa", "assumed", "accumulator precharge p_0 (gauge)"),
    ("supply.polytropic_exponent", 1.4, "", "assumed",
     "accumulator gas polytropic exponent n (1 isothermal … 1.67)"),
    ("supply.line_capacity", 1e-11, "m³/Pa", "assumed",
     "capacity of the supply line C_line (pipe and hose to the distributor)"),
)


# the parts' labels for their parameters (as in their messages) → config keys
_KEY_OF = {
    "pump q_max": "supply.pump_flow",
    "pump compensator setting p_c": "supply.compensator_pressure",
    "pump compensator band Δp_c": "supply.compensator_band",
    "pump ripple a_p": "supply.pump_ripple",
    "pump ripple frequency f_p": "source.pulsation_frequency",
    "relief cracking pressure p_rv": "supply.relief_pressure",
    "relief resistance R_rv": "supply.relief_resistance",
    "accumulator volume V_0": "supply.accumulator_volume",
    "accumulator precharge p_0": "supply.accumulator_precharge",
    "accumulator polytropic exponent n": "supply.polytropic_exponent",
    "supply line capacity C_line": "supply.line_capacity",
    "supply vapour pressure p_vap": "hydraulics.vapour_pressure",
}


def defaults() -> dict[str, float]:
    """The §8 defaults with the two keys the node shares with the rest of the model."""
    d = {key: value for key, value, *_ in PARAMETERS}
    d["source.pulsation_frequency"] = 15.0   # paper, eq. 15
    d["hydraulics.vapour_pressure"] = -1e5   # MODEL.md §5
    return d


class SupplyNode:
    """The supply pressure p_s as a state (MODEL.md §8).

    Parts: a :class:`~hydraulics.pump.CompensatedPump`, a
    :class:`~hydraulics.relief.ReliefValve`, an
    :class:`~hydraulics.accumulator.Accumulator` and the line's own capacity
    ``line_capacity`` C_line [m³/Pa] > 0 (pipe and hose between them and the
    distributor; it is all the node has below the precharge).  ``p_vap`` is
    the floor the pressure is held at (the oil cavitates), as in the chambers.

    Contradictions refused: a precharge at or above the relief setting or the
    pump's cut-off (the accumulator would never take oil), a vapour floor at or
    above the relief setting.

    State: ``p`` [Pa]; the oil volumes since :meth:`reset` ``v_pump``,
    ``v_load``, ``v_relief`` [m³]; ``cavitation`` (p has been held at p_vap).
    Starts at rest: the pressure the node settles at with no load.
    """

    def __init__(self, pump: CompensatedPump, relief: ReliefValve, accumulator: Accumulator,
                 line_capacity: float, *, p_vap: float = -1e5):
        self.pump, self.relief, self.accumulator = pump, relief, accumulator
        self.C_line = real("supply line capacity C_line", line_capacity, low=0.0,
                           low_open=True, unit="m³/Pa")
        self.p_vap = real("supply vapour pressure p_vap", p_vap, low=-ATMOSPHERE, unit="Pa")
        if self.p_vap >= relief.p_rv:
            raise ParameterError(f"supply vapour pressure {self.p_vap:g} Pa must lie below the "
                                 f"relief setting {relief.p_rv:g} Pa",
                                 "supply vapour pressure p_vap")
        if accumulator.V0 > 0.0:
            if accumulator.p0 >= relief.p_rv:
                raise ParameterError(
                    f"accumulator precharge p_0 = {accumulator.p0:g} Pa is not below the relief "
                    f"setting p_rv = {relief.p_rv:g} Pa: it would never take oil; lower p_0 "
                    f"(typically 0.6–0.9 of the working pressure)", "accumulator precharge p_0")
            if accumulator.p0 >= pump.cutoff_pressure:
                raise ParameterError(
                    f"accumulator precharge p_0 = {accumulator.p0:g} Pa is not below the pump's "
                    f"cut-off p_c + Δp_c = {pump.cutoff_pressure:g} Pa: it would never take oil; "
                    f"lower p_0 or raise p_c", "accumulator precharge p_0")
        self._rate = self.fused_rate()
        self.reset()

    @classmethod
    def from_config(cls, cfg) -> SupplyNode:
        """From a flat mapping with the ``supply.*`` keys of :data:`PARAMETERS`
        plus ``source.pulsation_frequency`` and ``hydraulics.vapour_pressure``.

        A bad value raises :class:`~hydraulics._checks.ParameterError` whose
        ``key`` is the config key and whose message starts with it.
        """
        try:
            return cls._build(cfg)
        except ParameterError as e:
            key = _KEY_OF.get(e.param)
            raise ParameterError(f"{key}: {e}" if key else str(e), e.param, key) from None

    @classmethod
    def _build(cls, cfg) -> SupplyNode:
        return cls(
            CompensatedPump(cfg["supply.pump_flow"], cfg["supply.compensator_pressure"],
                            cfg["supply.compensator_band"], cfg["supply.pump_ripple"],
                            cfg["source.pulsation_frequency"]),
            ReliefValve(cfg["supply.relief_pressure"], cfg["supply.relief_resistance"]),
            Accumulator(cfg["supply.accumulator_volume"], cfg["supply.accumulator_precharge"],
                        cfg["supply.polytropic_exponent"]),
            cfg["supply.line_capacity"], p_vap=cfg["hydraulics.vapour_pressure"])

    # -- the laws -----------------------------------------------------------------------

    def capacity(self, p: float) -> float:
        """C_line + C_acc(p) [m³/Pa]."""
        return self.C_line + self.accumulator.capacity(p)

    def stored_volume(self, p: float) -> float:
        """Oil stored at p relative to p = 0 gauge [m³]: C_line·p + V_oil(p)."""
        return self.C_line * p + self.accumulator.oil_volume(p)

    def flows(self, t: float, p: float) -> tuple[float, float]:
        """(Q_p, Q_rv) [m³/s] at time t and pressure p."""
        return self.pump.flow(t, p), self.relief.flow(p)

    def rate(self, t: float, p: float, q_load: float) -> float:
        """dp_s/dt [Pa/s] (MODEL.md §8), held at the vapour floor while it would fall."""
        q_p, q_rv = self.flows(t, p)
        dp = (q_p - q_load - q_rv) / self.capacity(p)
        if p <= self.p_vap and dp < 0.0:
            return 0.0
        return dp

    def fused_rate(self) -> Callable[[float, float, float], tuple[float, float, float]]:
        """``rate(t, p, q_load) -> (dp/dt, Q_p, Q_rv)`` as one closure over floats.

        The same laws as :meth:`rate` (a test holds them equal), for a circuit's
        fused RK4 stages, where method calls would cost more than the physics.
        """
        pump, acc = self.pump, self.accumulator
        q_max, p_top, dp_c = pump.q_max, pump.cutoff_pressure, pump.dp_c
        a_p, w = pump.ripple, 2.0 * math.pi * pump.frequency
        p_rv, R_rv = self.relief.p_rv, self.relief.R_rv
        V0, p0a, inv_n = acc.V0, acc.p0 + ATMOSPHERE, 1.0 / acc.n
        C_line, p_vap, sin = self.C_line, self.p_vap, math.sin

        def rate(t, p, q_load):
            s = (p_top - p) / dp_c                                   # compensator (§8)
            s = 0.0 if s <= 0.0 else (1.0 if s >= 1.0 else s)
            q_p = q_max * (1.0 + a_p * sin(w * t)) * s               # Q_p with ripple (§8)
            q_rv = (p - p_rv) / R_rv if p > p_rv else 0.0            # relief (§8)
            pa = p + ATMOSPHERE
            C = C_line + (V0 * (p0a / pa) ** inv_n * inv_n / pa if pa > p0a else 0.0)  # C_acc
            dp = (q_p - q_load - q_rv) / C
            if p <= p_vap and dp < 0.0:
                dp = 0.0
            return dp, q_p, q_rv

        return rate

    def steady_pressure(self, q_load: float) -> float:
        """The ripple-free equilibrium: Q_max·clip(p) = q_load + Q_rv(p), by bisection.

        The net inflow falls monotonically with p, so the root is unique; raises
        ValueError when the pump cannot meet ``q_load`` at any pressure.
        """
        q_load = real("supply load flow", q_load, unit="m³/s")

        def net(p):
            return self.pump.mean_flow(p) - q_load - self.relief.flow(p)

        lo = self.p_vap
        if net(lo) < 0.0:
            raise ValueError(f"load flow {q_load:g} m³/s exceeds the pump's "
                             f"{self.pump.mean_flow(lo):g} m³/s: no steady supply pressure")
        hi = max(self.pump.cutoff_pressure, self.relief.p_rv) + \
            max(0.0, -q_load) * self.relief.R_rv + 1.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if net(mid) > 0.0:
                lo = mid
            else:
                hi = mid
            if hi - lo <= 1e-9 * max(1.0, abs(hi)):
                break
        return 0.5 * (lo + hi)

    # -- stepping -----------------------------------------------------------------------

    def reset(self, p: float | None = None) -> None:
        """Back to rest at ``p`` (default: the no-load equilibrium), volumes zeroed."""
        self.p = self.steady_pressure(0.0) if p is None else max(float(p), self.p_vap)
        self.v_pump = self.v_load = self.v_relief = 0.0
        self.cavitation = False

    def advance(self, t: float, dt: float, q_load: LoadFlow) -> float:
        """Step p_s from t to t + dt with classical RK4; return the new p_s.

        ``q_load`` is a constant flow [m³/s] or ``q_load(t, p_s)``, evaluated at
        the four stages.  The oil volumes of the step (pump, load, relief) are
        added with the same RK4 weights, so that stored_volume(p) changes by
        v_pump − v_load − v_relief up to the integration error.
        """
        f = self._rate
        load = q_load if callable(q_load) else (lambda _t, _p, q=float(q_load): q)
        p, pv, h = self.p, self.p_vap, 0.5 * dt
        k, qp, ql, qr = [], [], [], []
        for tau, frac in ((0.0, 0.0), (h, h), (h, h), (dt, dt)):
            ps = p if not k else p + frac * k[-1]
            if ps < pv:
                ps = pv
            q = load(t + tau, ps)
            dp, q_p, q_rv = f(t + tau, ps, q)
            k.append(dp)
            qp.append(q_p)
            ql.append(q)
            qr.append(q_rv)
        new = p + dt * (k[0] + 2.0 * (k[1] + k[2]) + k[3]) / 6.0
        if new <= pv:
            new, self.cavitation = pv, True
        w = dt / 6.0
        self.v_pump += w * (qp[0] + 2.0 * (qp[1] + qp[2]) + qp[3])
        self.v_load += w * (ql[0] + 2.0 * (ql[1] + ql[2]) + ql[3])
        self.v_relief += w * (qr[0] + 2.0 * (qr[1] + qr[2]) + qr[3])
        self.p = new
        return new

    def integrate(self, t0: float, dt: float, n: int, q_load: LoadFlow) -> dict[str, np.ndarray]:
        """``n`` steps of :meth:`advance` from t0; the series at each step's start and end.

        Returns arrays ``t`` (n + 1), ``p`` (n + 1) and the flows ``q_pump``,
        ``q_relief``, ``q_load`` at the n + 1 instants.
        """
        load = q_load if callable(q_load) else (lambda _t, _p, q=float(q_load): q)
        t = t0 + dt * np.arange(n + 1)
        p = np.empty(n + 1)
        q_p, q_rv, q_l = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
        for i in range(n + 1):
            p[i] = self.p
            q_l[i] = load(t[i], self.p)
            q_p[i], q_rv[i] = self.flows(t[i], self.p)
            if i < n:
                self.advance(t[i], dt, load)
        return {"t": t, "p": p, "q_pump": q_p, "q_relief": q_rv, "q_load": q_l}

    # -- stiffness (MODEL.md §4 with the node as one more state) ------------------------

    def conductance(self, p: float) -> float:
        """G(p) = −∂(Q_p − Q_rv)/∂p at the ripple's peak [m³/(s·Pa)]."""
        pump = self.pump
        g = pump.max_conductance if pump.p_c < p < pump.cutoff_pressure else 0.0
        return g + self.relief.conductance(p)

    def eigenvalue(self, p: float, g_load: float = 0.0) -> float:
        """λ = −(G(p) + g_load)/(C_line + C_acc(p)) [1/s]: the node's own relaxation.

        ``g_load`` is the load's conductance ∂Q_load/∂p_s with the far side held
        (the circuit's inlet orifice).  The term −Q_net·C'(p)/C² of the full
        derivative is left out: it vanishes at equilibrium and is ~10 1/s at a
        full ram's imbalance.
        """
        return -(self.conductance(p) + g_load) / self.capacity(p)

    def _pressures(self) -> np.ndarray:
        """Pressures that bracket the stiffest state: the grid and both sides of each kink."""
        pump, rv, acc = self.pump, self.relief, self.accumulator
        # no load that draws oil can push p_s past where the relief passes the pump's
        # peak delivery; a back-flow as large as that is covered too
        top = rv.pressure_at(pump.q_max * (1.0 + pump.ripple))
        kinks = [self.p_vap, pump.p_c, pump.cutoff_pressure, acc.p0, rv.p_rv, top]
        eps = 1e-6 * max(abs(top), 1.0)
        pts = [k + s * eps for k in kinks for s in (-1.0, 1.0)]
        grid = np.concatenate([np.linspace(self.p_vap, top, 401), pts])
        return np.unique(np.clip(grid, self.p_vap, top))

    def coupled_eigenvalues(self, p: float, g_load: float, c_load: float) -> np.ndarray:
        """Eigenvalues of the node coupled through a load orifice to one chamber.

        States (p_s, p_1): C_s ṗ_s = −(G + g) p_s + g p_1, C_1 ṗ_1 = g p_s − g p_1,
        g the orifice's conductance (use its laminar-core maximum), C_1 the
        chamber's capacity (use its smallest).  Real and ≤ 0: the matrix is
        −C⁻¹·(a symmetric positive semi-definite one).
        """
        Cs = self.capacity(p)
        G = self.conductance(p)
        A = np.array([[-(G + g_load) / Cs, g_load / Cs],
                      [g_load / c_load, -g_load / c_load]])
        return np.linalg.eigvals(A).real

    def stiffest(self, g_load: float = 0.0, c_load: float | None = None) -> tuple[float, float]:
        """(λ_min, p): the most negative eigenvalue over the node's pressure range.

        Alone (``c_load=None``: the load a conductance to a held pressure) or
        coupled to the chamber it feeds (see :meth:`coupled_eigenvalues`).
        """
        best, at = 0.0, self.p
        for p in self._pressures():
            if c_load is None:
                lam = self.eigenvalue(p, g_load)
            else:
                lam = float(self.coupled_eigenvalues(p, g_load, c_load).min())
            if lam < best:
                best, at = lam, float(p)
        return best, at

    def rk4_step_limit(self, g_load: float = 0.0, c_load: float | None = None) -> float:
        """The largest RK4 step [s] that keeps the node (and its load chamber) stable."""
        lam, _ = self.stiffest(g_load, c_load)
        return math.inf if lam == 0.0 else RK4_REAL_LIMIT / -lam

    def check_step(self, dt: float, g_load: float = 0.0, c_load: float | None = None) -> float:
        """Refuse a step RK4 cannot take here: ValueError naming the step needed."""
        lim = self.rk4_step_limit(g_load, c_load)
        if dt > lim:
            lam, p = self.stiffest(g_load, c_load)
            raise ValueError(
                f"time step {dt:g} s is unstable for RK4 on the supply node (eigenvalue "
                f"{lam:.4g} 1/s at p_s = {p / 1e6:.3g} MPa, C = {self.capacity(p):.3g} m³/Pa); "
                f"use a step ≤ {lim:.3g} s or a larger line capacity / accumulator")
        return lim
