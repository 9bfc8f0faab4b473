"""Which time steps a configuration can take: eq. 16, RK4 stability, resolution.

Three checks, each with a message naming the key and the largest step allowed:

1. eq. 16, the paper's criterion Δt ≤ 1/(π f_max), f_max the highest natural
   frequency of the undamped linearised system: masses, linkage, and the
   hydraulic springs S²/C of the chambers at their stiffest (MODEL.md §4).
2. RK4 stability of the whole linearised system — mechanics, the explicit
   joint and linkage damping, and the pressure equations with the orifices'
   laminar-core conductance and the losses Z — at its stiffest state.  Both
   MuJoCo's RK4 and the hydraulics' RK4 are explicit: an eigenvalue λ with
   |R(λΔt)| > 1, R the RK4 stability polynomial, grows without bound.
3. The source pulsation needs at least 20 steps a period to be seen at all
   (at f_p = 1/Δt the RK4 stages sample the sine at its zeros).
4. The engaged linkage needs at least 8 steps a half-period: its kink (the
   clearance closing) lands inside a step, and a stiff linkage passes eq. 16
   long before it is resolved (k = 1e9 N/m: 3 steps, 25 % error).
5. The coupled step itself (:mod:`rammer_mj.coupled_step`): the simulation is a
   partitioned scheme — the circuit's RK4 on the predicted drive path beside
   MuJoCo's RK4 step with the constraints — whose stability region is smaller
   than RK4's on the whole system where a hydraulic spring S²/C acts on a small
   mass or rotor inertia (a 0.35 m piston, a large rotary displacement, a rotor
   of 1e-10 kg·m²: checks 1–2 pass them at 0.1 ms and the trial diverges).  Its
   step map is linearised (MuJoCo's step by finite differences, the chambers at
   the operating points a cycle passes through) and must have spectral radius ≤ 1.
6. With the pump supply (``source.kind = "pump"``, MODEL.md §8) the supply node p_s
   is one more stiff state: its own relaxation (compensator, relief, capacity
   C_line + C_acc) coupled through the source path's laminar-core conductance to the
   chamber it feeds (extend: R1 to the cap side / inlet; retract: R2 to the rod side /
   outlet), scanned over the node's whole pressure range (the accumulator empty is
   the stiffest).  RK4 needs λΔt ≥ −2.785 for each such real eigenvalue
   (:meth:`hydraulics.supply.SupplyNode.rk4_step_limit`).

Between 8 and 30 steps a half-period the ram runs with a warning: a few per
cent less accurate (k = 1e8 N/m at 0.1 ms: 10 steps, 2 %).

``solver.timestep = "auto"`` takes the largest step these limits allow with a
margin, capped where the accuracy benchmark shows the error negligible
(:func:`auto_timestep`); :func:`resolve_timestep` turns it into a number before
a configuration reaches an engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .config import AUTO, Config, ConfigError
from .coupled_step import CoupledStep

__all__ = ["StepLimits", "auto_timestep", "check_timestep", "linearised_system",
           "resolve_timestep", "step_limits", "supply_step_limit"]

# solver.timestep = "auto" (issue 10 §3).  bench/bench_sweep.py measures what it costs:
# on every validation case (rammer_mj.validation.CASES) the auto-step trial's summary
# figures are within 0.07 % of the 1e-4 s trial's, and within the accuracy bounds of the
# reference engine (0.23 % of peak velocity pointwise at worst), about 3× faster.
AUTO_STEP_MAX = 3.5e-4        # s
AUTO_MARGIN = 0.9             # of the eq. 16 and RK4 limits
AUTO_STEPS_PER_PULSATION = 100
AUTO_STEPS_PER_CONTACT = 60
AUTO_STEPS_PER_DAMPING = 30

STEPS_PER_PULSATION = 20
STEPS_PER_CONTACT = 30   # steps over half a period of the engaged linkage: below, a warning
MIN_STEPS_PER_CONTACT = 8  # below this the contact is not resolved at all: refused


@dataclass(frozen=True)
class StepLimits:
    """The time steps a configuration can take; every field carries its unit in its name."""

    f_max_hz: float            # highest natural frequency of the undamped linearised system
    dt_eq16_s: float           # 1/(π f_max)  (eq. 16)
    dt_rk4_s: float            # largest step with every |R(λΔt)| ≤ 1
    dt_pulsation_s: float      # 1/(20 f_p)
    dt_contact_s: float        # half-period of the engaged linkage / 8 (refused beyond)
    dt_contact_good_s: float   # half-period / 30 (a warning beyond)
    dt_coupled_s: float        # the coupled step's stability (check 5), up to the others
    dt_auto_s: float           # what solver.timestep = "auto" takes (see auto_timestep)
    warnings: tuple[str, ...] = field(default=())
    coupled_binding: str = ""  # the operating point that sets dt_coupled_s, if it binds
    dt_supply_s: float = math.inf  # the §8 supply node's RK4 limit (check 6; ∞ without a pump)

    @property
    def dt_max_s(self) -> float:
        """The largest step that is not refused."""
        return min(self.dt_eq16_s, self.dt_rk4_s, self.dt_pulsation_s, self.dt_contact_s,
                   self.dt_coupled_s, self.dt_supply_s)

    # The names before units were spelt out (kept for callers of the public API).
    f_max = property(lambda self: self.f_max_hz)
    dt_eq16 = property(lambda self: self.dt_eq16_s)
    dt_rk4 = property(lambda self: self.dt_rk4_s)
    dt_pulsation = property(lambda self: self.dt_pulsation_s)
    dt_contact = property(lambda self: self.dt_contact_s)
    dt_contact_good = property(lambda self: self.dt_contact_good_s)
    dt_coupled = property(lambda self: self.dt_coupled_s)
    dt_max = property(lambda self: self.dt_max_s)

    def __repr__(self) -> str:
        def ms(x: float) -> str:
            return "∞" if math.isinf(x) else f"{x * 1e3:.4g} ms"
        return (f"StepLimits(f_max {self.f_max_hz:.4g} Hz; Δt ≤ {ms(self.dt_eq16_s)} (eq. 16), "
                f"{ms(self.dt_rk4_s)} (RK4), {ms(self.dt_pulsation_s)} (pulsation), "
                f"{ms(self.dt_contact_s)} (linkage; ≤ {ms(self.dt_contact_good_s)} without a "
                f"warning), {ms(self.dt_coupled_s)} (coupled step"
                + (f", at {self.coupled_binding}" if self.coupled_binding else "")
                + f"); auto {ms(self.dt_auto_s)}"
                + (f"; {len(self.warnings)} warning(s)" if self.warnings else "") + ")")


def linearised_system(cfg: Config, *, damped: bool = True) -> np.ndarray:
    """The state matrix A of ẏ = A y, linearised at the stiffest state.

    States: drive position and velocity (x_r, v_r — or φ, ω for the rotary
    motor), x_s, v_s, p1, p2.  The linkage is engaged; capacities are at their
    smallest; each orifice at its laminar-core conductance (its largest).
    ``damped=False`` drops damping and the pressure equations' own relaxation
    but keeps the hydraulic springs: the undamped system of eq. 16.
    """
    from hydraulics import LinearCircuit, RotaryCircuit

    k = cfg["mechanics.linkage_stiffness"]
    c = cfg["mechanics.linkage_damping"] if damped else 0.0
    m_r, m_s = cfg["mechanics.rammer_mass"], cfg["ammunition.projectile_mass"]
    A = np.zeros((6, 6))
    A[0, 1] = A[2, 3] = 1.0
    if cfg["motor"] == "rotary":
        circ = RotaryCircuit.from_config(cfg)
        i = cfg["rotary.pinion_radius"]
        J = cfg["rotary.rotor_inertia"] + m_r * i * i              # eq. 24
        b = cfg["rotary.damping"] if damped else 0.0
        D1 = D2 = circ.Dm                                           # eqs. 23, 25, 26
        gr = i                                                      # x_r = i·φ
        C1, C2 = circ.chamber1.capacity(0.0), circ.chamber2.capacity(0.0)
        g1, g2 = (1.0 / math.sqrt(R * circ.p_cr) for R in circ.distributor.resistances(1e9))
        G = np.array([[g1, 0.0], [0.0, g2]])                          # inlet, outlet to tank
    else:
        circ = LinearCircuit.from_config(cfg)
        J, b, gr = m_r, (cfg["linear.damping"] if damped else 0.0), 1.0
        D1, D2 = circ.S1, circ.S2                                   # eqs. 9, 10, 11
        h = cfg["linear.stroke"]
        C1, C2 = circ.chamber1.capacity(0.0), circ.chamber2.capacity(h)
        g1, g2 = circ.orifice1.max_conductance, circ.orifice2.max_conductance
        G = np.array([[g1 + g2, -g2], [-g2, g2]])                     # source, rod → cap side
    Z = np.diag([circ.chamber1.Z, circ.chamber2.Z])
    # drive: J q̈ = D1 p1 − D2 p2 − b q̇ − gr (k (gr q − x_s) + c (gr q̇ − v_s))
    A[1, 0] = -gr * gr * k / J
    A[1, 1] = -(b + gr * gr * c) / J
    A[1, 2] = gr * k / J
    A[1, 3] = gr * c / J
    A[1, 4], A[1, 5] = D1 / J, -D2 / J
    # shell: m_s ẍ_s = k (gr q − x_s) + c (gr q̇ − v_s)
    A[3, 0], A[3, 1], A[3, 2], A[3, 3] = gr * k / m_s, gr * c / m_s, -k / m_s, -c / m_s
    # chambers: C ṗ = ∓ D q̇ − (G + Z) p
    A[4, 1], A[5, 1] = -D1 / C1, D2 / C2
    if damped:
        A[4:, 4:] = -np.diag([1 / C1, 1 / C2]) @ (G + Z)
    return A


def _rk4_gain(z: complex) -> float:
    return abs(1 + z * (1 + z * (0.5 + z * (1 / 6 + z / 24))))


def _largest_stable_step(eig: np.ndarray) -> float:
    # plain complex arithmetic: six eigenvalues, where numpy's per-call cost would dominate
    lams = [complex(x) for x in eig if abs(x) > 1e-12]
    if not lams:
        return math.inf

    def stable(dt: float) -> bool:
        return all(_rk4_gain(lam * dt) <= 1.0 + 1e-12 for lam in lams)

    lo, hi = 0.0, 2.83 / max(abs(x) for x in lams)   # RK4's region lies within |z| < 2.83
    if stable(hi):
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def step_limits(cfg: Config) -> StepLimits:
    """The limits for ``cfg`` (see the module docstring)."""
    A = linearised_system(cfg, damped=False)
    # ẍ = K x on the positions (drive, shell); the chambers are springs: p = (dp/dq)·q
    K = np.array([[A[1, 0] + A[1, 4] * A[4, 1] + A[1, 5] * A[5, 1], A[1, 2]],
                  [A[3, 0], A[3, 2]]])
    w2 = -np.linalg.eigvals(K).real
    f_max = math.sqrt(max(float(w2.max()), 0.0)) / (2 * math.pi)
    dt16 = 1.0 / (math.pi * f_max) if f_max > 0 else math.inf
    dt_rk4 = _largest_stable_step(np.linalg.eigvals(linearised_system(cfg)))
    f_p = cfg["source.pulsation_frequency"]
    amp = cfg["source.pressure_amplitude"]
    dt_pulse = 1.0 / (STEPS_PER_PULSATION * f_p) if f_p > 0 and amp > 0 else math.inf
    # half a period of the engaged linkage alone (its kink lands inside a step)
    m_r, m_s = cfg["mechanics.rammer_mass"], cfg["ammunition.projectile_mass"]
    if cfg["motor"] == "rotary":
        i = cfg["rotary.pinion_radius"]
        m_r = (cfg["rotary.rotor_inertia"] + m_r * i * i) / (i * i)
    w_link = math.sqrt(cfg["mechanics.linkage_stiffness"] * (1 / m_r + 1 / m_s))
    half = math.pi / w_link
    dt_contact, dt_good = half / MIN_STEPS_PER_CONTACT, half / STEPS_PER_CONTACT
    c_link = cfg["mechanics.linkage_damping"]
    tau_damp = 1.0 / (c_link * (1 / m_r + 1 / m_s)) if c_link > 0 else math.inf
    # 5. the coupled step, searched below every other limit (one evaluation if it does not
    # bind there), and at the step asked for
    coupled = CoupledStep(cfg)
    dt_coupled = coupled.largest_stable(min(dt16, dt_rk4, dt_pulse, dt_contact))
    dt = cfg["solver.timestep"]
    if dt != AUTO and dt < dt_coupled and not coupled.stable(dt):
        dt_coupled = coupled.largest_stable(dt)
    binding = ""
    if dt_coupled < min(dt16, dt_rk4, dt_pulse, dt_contact):
        radii = coupled.radii(dt_coupled * 1.03)
        binding = coupled.points[int(np.argmax(radii))].label
    dt_supply = supply_step_limit(cfg)
    dt_auto = _auto_step(dt16, dt_rk4, f_p, amp, half, tau_damp, dt_coupled)
    if AUTO_MARGIN * dt_supply < dt_auto:
        dt_auto = _round_down(AUTO_MARGIN * dt_supply)
    if not coupled.stable(dt_auto):
        dt_auto = _round_down(AUTO_MARGIN * coupled.largest_stable(dt_auto))
    warnings = []
    if dt == AUTO:
        dt = dt_auto
    if dt_good < dt <= dt_contact:
        warnings.append(
            f"solver.timestep = {dt:g} s resolves the engaged linkage (half-period "
            f"{half * 1e3:.3g} ms) in only {half / dt:.0f} steps; expect errors of a few %; "
            f"solver.timestep ≤ {dt_good:.2g} s resolves it")
    return StepLimits(float(f_max), float(dt16), float(dt_rk4), float(dt_pulse),
                      float(dt_contact), float(dt_good), float(dt_coupled), float(dt_auto),
                      tuple(warnings), binding, float(dt_supply))


def supply_step_limit(cfg: Config) -> float:
    """Check 6: the largest RK4 step for the §8 supply node and the chambers it feeds [s].

    ∞ for eq. 15's source.  Each source path (extend and retract) at its laminar-core
    conductance 1/√(R p_cr), its largest, into the chamber's smallest capacity.
    """
    if cfg["source.kind"] != "pump":
        return math.inf
    from hydraulics.supply import SupplyNode

    node = SupplyNode.from_config(cfg)
    p_cr = cfg["hydraulics.orifice_transition"]
    if cfg["motor"] == "rotary":
        paths = ((cfg["rotary.R1"], cfg["rotary.C1"]), (cfg["rotary.R2"], cfg["rotary.C2"]))
    else:
        paths = ((cfg["linear.R1"], cfg["linear.C01"]), (cfg["linear.R2"], cfg["linear.C02"]))
    return min(node.rk4_step_limit(1.0 / math.sqrt(R * p_cr), C) for R, C in paths)


def _auto_step(dt16: float, dt_rk4: float, f_p: float, amp: float, half: float,
               tau_damp: float, dt_coupled: float) -> float:
    """The step "auto" takes: the smallest of the limits below, to two significant digits down.

    - AUTO_MARGIN of the eq. 16, RK4 and coupled-step limits: the linearisation is taken at
      the stiffest states, but it is a linearisation;
    - AUTO_STEPS_PER_CONTACT steps a half-period of the engaged linkage (twice what runs
      without a warning: at 30 a very stiff linkage's end velocity is 0.5 % off);
    - AUTO_STEPS_PER_DAMPING steps of the linkage damper's time constant m/c_RAM (the
      damper letting go is an event inside a step: c_RAM = 2000 N·s/m at 0.33 ms is 1.2 %
      off the reference pointwise, at 0.18 ms 0.4 %);
    - AUTO_STEPS_PER_PULSATION steps a period of the source pulsation;
    - AUTO_STEP_MAX, where the accuracy benchmark shows the error negligible.
    """
    limits = [AUTO_STEP_MAX, AUTO_MARGIN * dt16, AUTO_MARGIN * dt_rk4,
              AUTO_MARGIN * dt_coupled,
              half / AUTO_STEPS_PER_CONTACT, tau_damp / AUTO_STEPS_PER_DAMPING]
    if f_p > 0 and amp > 0:
        limits.append(1.0 / (AUTO_STEPS_PER_PULSATION * f_p))
    return _round_down(min(limits))


def _round_down(dt: float) -> float:
    """To two significant digits, down: 3.364e-4 -> 3.3e-4."""
    if not (dt > 0 and math.isfinite(dt)):
        return dt
    exp = math.floor(math.log10(dt)) - 1
    return float(f"{math.floor(dt / 10.0**exp + 1e-9)}e{exp}")


def auto_timestep(cfg: Config) -> float:
    """The step ``solver.timestep = "auto"`` resolves to for ``cfg`` [s]."""
    return step_limits(cfg).dt_auto_s


def resolve_timestep(cfg: Config) -> Config:
    """``cfg`` with an "auto" step replaced by its number (``cfg`` itself otherwise).

    Engines take a number; every entry point that runs a trial resolves first.  The
    resolved Config remembers it was "auto" (``cfg.timestep_auto``; its ``to_dict()``
    says ``timestep_auto = true`` beside the step).
    """
    if cfg["solver.timestep"] != AUTO:
        return cfg
    dt = auto_timestep(cfg)
    try:
        return cfg.with_resolved_timestep(dt)
    except ConfigError as err:  # e.g. a duration shorter than 10 of the steps "auto" found
        raise ConfigError(f"{err} (solver.timestep = \"auto\" resolved to {dt:.3g} s)",
                          err.key) from None


def check_timestep(cfg: Config) -> StepLimits:
    """Refuse a step that breaks eq. 16, RK4 stability or the pulsation's resolution.

    An "auto" step is checked as the number it resolves to.
    """
    lim = step_limits(cfg)
    dt = cfg["solver.timestep"]
    if dt == AUTO:
        resolve_timestep(cfg)   # refuses what the resolved step makes invalid
        dt = lim.dt_auto_s
    if dt > lim.dt_eq16:
        raise ConfigError(
            f"config: solver.timestep = {dt:g} s breaks eq. 16 (Δt ≤ 1/(π f_max), "
            f"f_max = {lim.f_max:.4g} Hz); use solver.timestep ≤ {lim.dt_eq16:.3g} s",
            "solver.timestep")
    if dt > lim.dt_rk4:
        raise ConfigError(
            f"config: solver.timestep = {dt:g} s is unstable for RK4 (the stiffest damping or "
            f"orifice relaxation needs a shorter step); use solver.timestep ≤ {lim.dt_rk4:.3g} s",
            "solver.timestep")
    if dt > lim.dt_pulsation:
        raise ConfigError(
            f"config: solver.timestep = {dt:g} s gives the {cfg['source.pulsation_frequency']:g} "
            f"Hz source pulsation fewer than {STEPS_PER_PULSATION} steps a period; use "
            f"solver.timestep ≤ {lim.dt_pulsation:.3g} s", "solver.timestep")
    if dt > lim.dt_contact:
        raise ConfigError(
            f"config: solver.timestep = {dt:g} s does not resolve the engaged linkage "
            f"({MIN_STEPS_PER_CONTACT * lim.dt_contact * 1e3:.3g} ms half-period, "
            f"mechanics.linkage_stiffness = {cfg['mechanics.linkage_stiffness']:g} N/m); "
            f"use solver.timestep ≤ {lim.dt_contact:.3g} s", "solver.timestep")
    if dt > lim.dt_coupled:
        raise ConfigError(
            f"config: solver.timestep = {dt:g} s makes the coupled hydraulic-mechanical step "
            f"unstable (the chambers' hydraulic spring against the drive's mass or rotor "
            f"inertia, at {lim.coupled_binding or 'an operating point'}); use "
            f"solver.timestep ≤ {_round_down(lim.dt_coupled):.3g} s", "solver.timestep")
    if dt > lim.dt_supply_s:
        raise ConfigError(
            f"config: solver.timestep = {dt:g} s is unstable for RK4 on the pump supply node "
            f"(supply.line_capacity, supply.accumulator_volume and the relief/compensator "
            f"set its stiffness, MODEL.md §8); use solver.timestep ≤ "
            f"{_round_down(lim.dt_supply_s):.3g} s or a larger supply.line_capacity",
            "solver.timestep")
    return lim
