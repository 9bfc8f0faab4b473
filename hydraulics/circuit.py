"""The two drive circuits, stepped once per simulation step.

The simulation hands a circuit the drive's position and velocity (and the
acceleration, for a second-order coupling) at the start of each step; the
circuit advances its pressures over the step with classical RK4, holding the
mechanics on the Taylor path x + v τ + ½ a τ², and returns the mean drive
force (or torque) over the step, which MuJoCo then applies as a constant
control during that step.
"""

from __future__ import annotations

import math

from . import reversal
from .chamber import Chamber
from .distributor import Distributor
from .orifice import Orifice
from .ported import ported_stepper
from .source import PulsatingSource
from .valve import ValveRamp

__all__ = ["Circuit", "LinearCircuit", "RotaryCircuit"]


class Circuit:
    """Common stepping for both motors.

    Subclasses define ``_fused_rates()``, returning
    ``rates(t, pos, vel, p1, p2) -> (dp1, dp2, q_supply, qa, qb)``, and the
    drive coefficients ``D1``, ``D2``: the drive is D1·p1 − D2·p2, a force in N
    (eq. 9: S1, S2) or a torque in N·m (eq. 23: D_m, D_m).

    Two ways to step: :meth:`step` (a method that keeps the attributes
    current), or the fast closure ``advance`` with a :meth:`sync` at the end,
    which the simulation uses once per MuJoCo step.  State: ``p1``, ``p2`` at
    the end of the last step; the flows ``q_supply``, ``qa``, ``qb`` at its
    start; ``cavitation``: a pressure has been held at the vapour floor;
    ``oil``: the volume drawn from the source so far, ∫ q_supply dt [m³].

    The distributor starts in "extend" (each circuit's own fused stepper);
    :meth:`set_valve` moves it (MODEL.md §7c: switching, retract, neutral) and
    swaps in the ported stepper of :mod:`hydraulics.ported`, which carries the
    pressures on.  Fetch ``advance`` again after it.
    """

    chamber1: Chamber
    chamber2: Chamber
    source: PulsatingSource
    D1: float
    D2: float
    p_cr: float
    tank_pressure: float
    supply = None   # MODEL.md §8: a hydraulics.supply.SupplyNode feeding p_G (attach_supply)

    def __init__(self) -> None:
        self.rates = self._fused_rates()
        self.reset()

    def reset(self, p1: float = 0.0, p2: float = 0.0) -> None:
        """All at rest, p1 = p2 = 0 (MODEL.md §3c)."""
        self.p1 = self.chamber1.floor(p1)
        self.p2 = self.chamber2.floor(p2)
        self.q_supply = 0.0
        self.qa = 0.0
        self.qb = 0.0
        self.cavitation = False
        self.oil = 0.0
        self.valve: ValveRamp | None = None
        if self.supply is None:
            self.advance, self.sync = self._stepper()
        else:
            self.supply.reset()
            self.q_pump = 0.0
            self.advance, self.sync = self._supplied(self.extend_conductances)

    def attach_supply(self, node) -> None:
        """Feed the circuit from the §8 supply node: its p_s is p_G from now on (at rest)."""
        self.supply = node
        self.reset()

    def _supplied(self, cond, constant: bool | None = None):
        """The stepper of :mod:`hydraulics.supplied` with the conductances ``cond(t)``."""
        from .supplied import supplied_stepper  # it builds circuits: imported late

        if constant is None:   # extend: constant but for the rotary distributor's opening
            constant = not isinstance(self, RotaryCircuit)
        return supplied_stepper(self, cond, constant)

    def extend_conductances(self, t: float) -> tuple[float, ...]:  # pragma: no cover
        """The five path conductances of the extend position at time t (valve.PATHS order)."""
        raise NotImplementedError

    def retract_conductances(self) -> tuple[float, ...]:  # pragma: no cover
        """The five path conductances of the retract position (MODEL.md §7c)."""
        raise NotImplementedError

    def conductances(self, t: float) -> tuple[float, ...]:
        """Where the distributor is at time t: extend, or the ramp last set."""
        return self.extend_conductances(t) if self.valve is None else self.valve.conductances(t)

    def set_valve(self, ramp: ValveRamp) -> None:
        """Move the distributor along ``ramp`` from now on (the pressures carry on)."""
        self.sync()
        self.valve = ramp
        if self.supply is None:
            self.advance, self.sync = ported_stepper(self, ramp)
        else:
            self.advance, self.sync = self._supplied(ramp.conductances,
                                                     ramp.g_from == ramp.g_to)

    def settle(self, t: float) -> bool:
        """Once the distributor's ramp has ended, step its end position on the fast
        stepper for a standing valve; True if it swapped (fetch ``advance`` again)."""
        v = self.valve
        if v is None or v.g_from == v.g_to or not v.settled(t):
            return False
        self.set_valve(ValveRamp.steady(v.g_to, v.label))
        return True

    def reverse(self, t: float, switch_time: float) -> None:
        """§7c: start the switch extend → retract at ``t``."""
        self.set_valve(reversal.switching(self.conductances(t), self.retract_conductances(),
                                          t, switch_time))

    def _fused_rates(self):  # pragma: no cover - abstract
        """Return ``rates(t, pos, vel, p1, p2) -> (dp1, dp2, q_supply, qa, qb)``."""
        raise NotImplementedError

    def drive(self, p1, p2):
        """The drive force (torque) D1·p1 − D2·p2; works on arrays too."""
        return self.D1 * p1 - self.D2 * p2

    def step(self, t: float, dt: float, pos: float, vel: float, acc: float = 0.0) -> float:
        """Advance the pressures from t to t + dt; return the mean drive over the step."""
        force = self.advance(t, dt, pos, vel, acc)[0]
        self.sync()
        return force

    def _stepper(self):
        """``advance(t, dt, pos, vel, acc) -> (mean drive, p1, p2, q_supply)`` and ``sync()``.

        ``advance`` integrates the pressures over [t, t + dt] with classical RK4
        (pressures floored at each stage) and returns the step-mean drive by
        Simpson's rule on the stage pressures (the drive is linear in p),
        with p1, p2 and the supply flow at the step's start, for recording.
        Its state lives in the closure; ``sync()`` writes it back to the object.
        """
        rates = self.rates
        pv1, pv2 = self.chamber1.p_vap, self.chamber2.p_vap
        D1, D2 = self.D1, self.D2
        p1, p2, cav, oil = self.p1, self.p2, self.cavitation, self.oil
        qs = qa = qb = 0.0

        def advance(t, dt, pos, vel, acc):
            nonlocal p1, p2, cav, qs, qa, qb, oil
            h = 0.5 * dt
            pos_h = pos + vel * h + 0.5 * acc * h * h
            vel_h = vel + acc * h
            th = t + h
            a1, b1, qs, qa, qb = rates(t, pos, vel, p1, p2)
            p1b, p2b = p1 + h * a1, p2 + h * b1
            if p1b < pv1:
                p1b = pv1
            if p2b < pv2:
                p2b = pv2
            a2, b2, s2, _, _ = rates(th, pos_h, vel_h, p1b, p2b)
            p1c, p2c = p1 + h * a2, p2 + h * b2
            if p1c < pv1:
                p1c = pv1
            if p2c < pv2:
                p2c = pv2
            a3, b3, s3, _, _ = rates(th, pos_h, vel_h, p1c, p2c)
            p1d, p2d = p1 + dt * a3, p2 + dt * b3
            if p1d < pv1:
                p1d = pv1
            if p2d < pv2:
                p2d = pv2
            a4, b4, s4, _, _ = rates(t + dt, pos + vel * dt + 0.5 * acc * dt * dt,
                                     vel + acc * dt, p1d, p2d)
            n1 = p1 + dt * (a1 + 2.0 * (a2 + a3) + a4) / 6.0
            n2 = p2 + dt * (b1 + 2.0 * (b2 + b3) + b4) / 6.0
            if n1 <= pv1:
                n1, cav = pv1, True
            if n2 <= pv2:
                n2, cav = pv2, True
            oil += dt * (qs + 2.0 * (s2 + s3) + s4) / 6.0
            force = (D1 * (p1 + 2.0 * (p1b + p1c) + n1) - D2 * (p2 + 2.0 * (p2b + p2c) + n2)) / 6.0
            start1, start2 = p1, p2
            p1, p2 = n1, n2
            return force, start1, start2, qs

        def sync():
            self.p1, self.p2, self.cavitation = p1, p2, cav
            self.q_supply, self.qa, self.qb = qs, qa, qb
            self.oil = oil

        return advance, sync


class LinearCircuit(Circuit):
    """The regenerative (differential) linear motor of MODEL.md §3a.

    The source feeds the cap side through R1 (Q_G, eq. 13 read as the source
    flow); the rod side returns its oil to the cap side through R2 (Q_2,
    eq. 14), so Q_1 = Q_G + Q_2 (eq. 12) enters the cap side.
    """

    def __init__(self, *, piston_diameter: float, rod_diameter: float, stroke: float,
                 R1: float, R2: float, C01: float, C02: float, compressibility: float,
                 source: PulsatingSource, p_cr: float, p_vap: float,
                 Z1: float = 0.0, Z2: float = 0.0):
        if not 0 < rod_diameter < piston_diameter:
            raise ValueError("need 0 < rod_diameter < piston_diameter")
        self.S1 = math.pi * piston_diameter ** 2 / 4.0                       # eq. 9
        self.S2 = math.pi * (piston_diameter ** 2 - rod_diameter ** 2) / 4.0  # eq. 9
        self.D1, self.D2 = self.S1, self.S2    # F_RAM = p1 S1 − p2 S2 (eq. 9)
        self.stroke = stroke
        self.source = source
        self.p_cr = p_cr
        self.tank_pressure = 0.0               # §7c: the cap side drains to the tank, p_T = 0
        self.orifice1 = Orifice(R1, p_cr)
        self.orifice2 = Orifice(R2, p_cr)
        # eq. 10: C1 = C01 + b_L S1 x;  eq. 11: C2 = C02 + b_L S2 (h − x)
        self.chamber1 = Chamber(C01, compressibility * self.S1, 0.0, +1.0, Z1, p_vap)
        self.chamber2 = Chamber(C02, compressibility * self.S2, stroke, -1.0, Z2, p_vap)
        super().__init__()

    def _stepper(self):
        """Circuit._stepper with eqs. 10–15 written out in each RK4 stage.

        The linear motor is the cheaper MuJoCo model, so the hydraulics weigh
        more against it: calling ``rates`` four times a step cost 6 % of a
        trial's instructions (callgrind), which put the trial over 1.5× bare
        MuJoCo.  Same arithmetic in the same order as the generic stepper on
        ``rates``; a test holds the two equal to the last bit.
        """
        src, o1, o2, c1, c2 = self.source, self.orifice1, self.orifice2, self.chamber1, \
            self.chamber2
        p_mean, p_amp, w = src.p_mean, src.p_amp, 2.0 * math.pi * src.frequency
        k1, k2 = 1.0 / math.sqrt(o1.R), 1.0 / math.sqrt(o2.R)
        pcr2 = o1.p_cr * o1.p_cr
        S1, S2 = self.S1, self.S2
        C01, bl1, C02, bl2, hs = c1.C0, c1.bLS, c2.C0, c2.bLS, c2.l0
        Z1, Z2, pv1, pv2 = c1.Z, c2.Z, c1.p_vap, c2.p_vap
        sqrt, sin = math.sqrt, math.sin
        p1, p2, cav, oil = self.p1, self.p2, self.cavitation, self.oil
        qs = qa = qb = 0.0

        def advance(t, dt, x, v, acc):
            nonlocal p1, p2, cav, qs, qa, qb, oil
            h = 0.5 * dt
            xh, vh = x + v * h + 0.5 * acc * h * h, v + acc * h
            x1, v1 = x + v * dt + 0.5 * acc * dt * dt, v + acc * dt
            g_h = p_mean + p_amp * sin(w * (t + h))                   # eq. 15, mid-step
            C1h = C01 + bl1 * xh
            C1h = C1h if C1h > C01 else C01
            C2h = C02 + bl2 * (hs - xh)
            C2h = C2h if C2h > C02 else C02
            # stage 1 at t (its flows are the step's record)
            C1 = C01 + bl1 * x
            C1 = C1 if C1 > C01 else C01
            C2 = C02 + bl2 * (hs - x)
            C2 = C2 if C2 > C02 else C02
            d = p_mean + p_amp * sin(w * t) - p1
            qs = k1 * d / sqrt(sqrt(d * d + pcr2))                    # eq. 13
            d = p2 - p1
            qb = k2 * d / sqrt(sqrt(d * d + pcr2))                    # eq. 14
            qa = qs + qb                                              # eq. 12
            a1 = (qa - S1 * v - Z1 * p1) / C1                         # eq. 10
            b1 = (S2 * v - qb - Z2 * p2) / C2                         # eq. 11
            if p1 <= pv1 and a1 < 0.0:
                a1 = 0.0
            if p2 <= pv2 and b1 < 0.0:
                b1 = 0.0
            p1b, p2b = p1 + h * a1, p2 + h * b1
            if p1b < pv1:
                p1b = pv1
            if p2b < pv2:
                p2b = pv2
            # stage 2 at t + h
            d = g_h - p1b
            q_gb = k1 * d / sqrt(sqrt(d * d + pcr2))
            d = p2b - p1b
            q_2 = k2 * d / sqrt(sqrt(d * d + pcr2))
            a2 = (q_gb + q_2 - S1 * vh - Z1 * p1b) / C1h
            b2 = (S2 * vh - q_2 - Z2 * p2b) / C2h
            if p1b <= pv1 and a2 < 0.0:
                a2 = 0.0
            if p2b <= pv2 and b2 < 0.0:
                b2 = 0.0
            p1c, p2c = p1 + h * a2, p2 + h * b2
            if p1c < pv1:
                p1c = pv1
            if p2c < pv2:
                p2c = pv2
            # stage 3 at t + h
            d = g_h - p1c
            q_gc = k1 * d / sqrt(sqrt(d * d + pcr2))
            d = p2c - p1c
            q_2 = k2 * d / sqrt(sqrt(d * d + pcr2))
            a3 = (q_gc + q_2 - S1 * vh - Z1 * p1c) / C1h
            b3 = (S2 * vh - q_2 - Z2 * p2c) / C2h
            if p1c <= pv1 and a3 < 0.0:
                a3 = 0.0
            if p2c <= pv2 and b3 < 0.0:
                b3 = 0.0
            p1d, p2d = p1 + dt * a3, p2 + dt * b3
            if p1d < pv1:
                p1d = pv1
            if p2d < pv2:
                p2d = pv2
            # stage 4 at t + dt
            C1 = C01 + bl1 * x1
            C1 = C1 if C1 > C01 else C01
            C2 = C02 + bl2 * (hs - x1)
            C2 = C2 if C2 > C02 else C02
            d = p_mean + p_amp * sin(w * (t + dt)) - p1d
            q_g = k1 * d / sqrt(sqrt(d * d + pcr2))
            d = p2d - p1d
            q_2 = k2 * d / sqrt(sqrt(d * d + pcr2))
            a4 = (q_g + q_2 - S1 * v1 - Z1 * p1d) / C1
            b4 = (S2 * v1 - q_2 - Z2 * p2d) / C2
            if p1d <= pv1 and a4 < 0.0:
                a4 = 0.0
            if p2d <= pv2 and b4 < 0.0:
                b4 = 0.0
            n1 = p1 + dt * (a1 + 2.0 * (a2 + a3) + a4) / 6.0
            n2 = p2 + dt * (b1 + 2.0 * (b2 + b3) + b4) / 6.0
            if n1 <= pv1:
                n1, cav = pv1, True
            if n2 <= pv2:
                n2, cav = pv2, True
            oil += dt * (qs + 2.0 * (q_gb + q_gc) + q_g) / 6.0   # ∫ Q_G dt, RK4 weights
            force = (S1 * (p1 + 2.0 * (p1b + p1c) + n1) - S2 * (p2 + 2.0 * (p2b + p2c) + n2)) / 6.0
            start1, start2 = p1, p2
            p1, p2 = n1, n2
            return force, start1, start2, qs

        def sync():
            self.p1, self.p2, self.cavitation = p1, p2, cav
            self.q_supply, self.qa, self.qb = qs, qa, qb
            self.oil = oil

        return advance, sync

    def extend_conductances(self, t: float) -> tuple[float, ...]:
        return reversal.linear_extend(self.orifice1.R, self.orifice2.R)

    def retract_conductances(self) -> tuple[float, ...]:
        return reversal.linear_retract(self.orifice1.R, self.orifice2.R)

    @classmethod
    def from_config(cls, cfg) -> LinearCircuit:
        return cls(
            piston_diameter=cfg["linear.piston_diameter"], rod_diameter=cfg["linear.rod_diameter"],
            stroke=cfg["linear.stroke"], R1=cfg["linear.R1"], R2=cfg["linear.R2"],
            C01=cfg["linear.C01"], C02=cfg["linear.C02"],
            compressibility=cfg["linear.liquid_compressibility"],
            source=PulsatingSource(cfg["source.pressure_mean"], cfg["source.pressure_amplitude"],
                                   cfg["source.pulsation_frequency"]),
            p_cr=cfg["hydraulics.orifice_transition"], p_vap=cfg["hydraulics.vapour_pressure"],
            Z1=cfg["hydraulics.loss_Z1"], Z2=cfg["hydraulics.loss_Z2"])

    def _fused_rates(self):
        """The pressure equations as one closure over plain floats.

        The same laws as the parts (Orifice.flow, PulsatingSource.pressure,
        Chamber.rate; a test holds them equal), fused because this runs four
        times a step and Python method calls would cost more than MuJoCo's step.
        """
        src, o1, o2, c1, c2 = self.source, self.orifice1, self.orifice2, self.chamber1, \
            self.chamber2
        p_mean, p_amp, w = src.p_mean, src.p_amp, 2.0 * math.pi * src.frequency
        k1, k2 = 1.0 / math.sqrt(o1.R), 1.0 / math.sqrt(o2.R)
        pcr2 = o1.p_cr * o1.p_cr
        S1, S2 = self.S1, self.S2
        C01, b1, C02, b2, h = c1.C0, c1.bLS, c2.C0, c2.bLS, c2.l0
        Z1, Z2, pv1, pv2 = c1.Z, c2.Z, c1.p_vap, c2.p_vap
        sqrt, sin = math.sqrt, math.sin

        def rates(t, x, v, p1, p2):
            """(dp1/dt, dp2/dt, Q_G, Q_1, Q_2) — eqs. 10–15 with S2 in eq. 11."""
            d_g = p_mean + p_amp * sin(w * t) - p1                    # eq. 15
            q_g = k1 * d_g / sqrt(sqrt(d_g * d_g + pcr2))             # eq. 13 (source flow)
            d_2 = p2 - p1
            q_2 = k2 * d_2 / sqrt(sqrt(d_2 * d_2 + pcr2))             # eq. 14
            q_1 = q_g + q_2                                           # eq. 12
            C1 = C01 + b1 * x
            if C1 < C01:
                C1 = C01
            C2 = C02 + b2 * (h - x)
            if C2 < C02:
                C2 = C02
            dp1 = (q_1 - S1 * v - Z1 * p1) / C1                      # eq. 10
            dp2 = (S2 * v - q_2 - Z2 * p2) / C2                      # eq. 11
            if p1 <= pv1 and dp1 < 0.0:
                dp1 = 0.0
            if p2 <= pv2 and dp2 < 0.0:
                dp2 = 0.0
            return dp1, dp2, q_g, q_1, q_2

        return rates


class RotaryCircuit(Circuit):
    """The rotary motor behind a three-position distributor (MODEL.md §3b).

    Inlet from the source through R1(t) (eq. 27), outlet to the tank through
    R2(t) (eq. 28 with p_T, as decided), constant capacities C1, C2.
    """

    def __init__(self, *, displacement: float, C1: float, C2: float,
                 distributor: Distributor, source: PulsatingSource, p_cr: float,
                 p_vap: float, tank_pressure: float = 0.0, Z1: float = 0.0, Z2: float = 0.0):
        self.Dm = displacement / (2.0 * math.pi)   # eq. 23: V_G / 2π
        self.D1 = self.D2 = self.Dm                # M_T = D_m (p1 − p2) (eq. 23)
        self.distributor = distributor
        self.source = source
        self.p_cr = p_cr
        self.tank_pressure = tank_pressure
        self.chamber1 = Chamber(C1, 0.0, 0.0, 1.0, Z1, p_vap)
        self.chamber2 = Chamber(C2, 0.0, 0.0, 1.0, Z2, p_vap)
        super().__init__()

    @classmethod
    def from_config(cls, cfg) -> RotaryCircuit:
        return cls(
            displacement=cfg["rotary.displacement"], C1=cfg["rotary.C1"], C2=cfg["rotary.C2"],
            distributor=Distributor(cfg["rotary.R1_start"], cfg["rotary.R2_start"],
                                    cfg["rotary.R1"], cfg["rotary.R2"], cfg["rotary.opening_time"]),
            source=PulsatingSource(cfg["source.pressure_mean"], cfg["source.pressure_amplitude"],
                                   cfg["source.pulsation_frequency"]),
            p_cr=cfg["hydraulics.orifice_transition"], p_vap=cfg["hydraulics.vapour_pressure"],
            tank_pressure=cfg["rotary.tank_pressure"],
            Z1=cfg["hydraulics.loss_Z1"], Z2=cfg["hydraulics.loss_Z2"])

    def extend_conductances(self, t: float) -> tuple[float, ...]:
        return reversal.rotary_extend(*self.distributor.conductances(t))

    def retract_conductances(self) -> tuple[float, ...]:
        return reversal.rotary_retract(self.distributor.R1_open, self.distributor.R2_open)

    def neutral(self, t: float, closing_time: float) -> None:
        """§7c: closed centre from ``t`` on, every path closing over ``closing_time``."""
        self.set_valve(reversal.neutral(self.conductances(t), t, closing_time))

    def _fused_rates(self):
        """The pressure equations as one closure (see LinearCircuit._fused_rates)."""
        src, dist, c1, c2 = self.source, self.distributor, self.chamber1, self.chamber2
        p_mean, p_amp, w = src.p_mean, src.p_amp, 2.0 * math.pi * src.frequency
        pcr2 = self.p_cr * self.p_cr
        Dm, p_T = self.Dm, self.tank_pressure
        C1, C2, Z1, Z2, pv1, pv2 = c1.C0, c2.C0, c1.Z, c2.Z, c1.p_vap, c2.p_vap
        g1s, g2s, dg1, dg2 = dist.g1_start, dist.g2_start, dist.g1_gain, dist.g2_gain
        t_open = dist.opening_time
        sqrt, sin = math.sqrt, math.sin

        def rates(t, phi, omega, p1, p2):
            """(dp1/dt, dp2/dt, Q_1, Q_1, Q_2) — eqs. 25–28."""
            # the distributor: conductance 1/√R linear in time over the opening
            s = 1.0 if t >= t_open else (t / t_open if t > 0.0 else 0.0)
            d1 = p_mean + p_amp * sin(w * t) - p1                     # eq. 15
            q_1 = (g1s + dg1 * s) * d1 / sqrt(sqrt(d1 * d1 + pcr2))    # eq. 27
            d2 = p2 - p_T
            q_2 = (g2s + dg2 * s) * d2 / sqrt(sqrt(d2 * d2 + pcr2))    # eq. 28 (to the tank)
            dp1 = (q_1 - Dm * omega - Z1 * p1) / C1                  # eq. 25
            dp2 = (Dm * omega - q_2 - Z2 * p2) / C2                  # eq. 26
            if p1 <= pv1 and dp1 < 0.0:
                dp1 = 0.0
            if p2 <= pv2 and dp2 < 0.0:
                dp2 = 0.0
            return dp1, dp2, q_1, q_1, q_2

        return rates
