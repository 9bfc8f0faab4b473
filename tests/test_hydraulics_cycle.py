"""The reversal's hydraulic parts alone (MODEL.md §7c): the distributor ramps, the linear
retract circuit, the rotary port swap and closed-centre neutral, the ported stepper."""

import math

import numpy as np
import pytest

from hydraulics import CLOSED, PATHS, LinearCircuit, RotaryCircuit, ValveRamp, reversal
from rammer_mj import load_config

FLAT = {"source.pressure_amplitude": 0.0}


def _linear(**over):
    return LinearCircuit.from_config(load_config(overrides={**FLAT, **over}))


def _rotary(**over):
    return RotaryCircuit.from_config(load_config(overrides={**FLAT, **over}))


# ---------------------------------------------------------------- the valve ramp

def test_ramp_moves_every_conductance_linearly_in_time():
    a, b = (1.0, 0.0, 2.0, 0.0, 4.0), (0.0, 3.0, 2.0, 1.0, 0.0)
    r = ValveRamp(a, b, t0=1.0, duration=0.04)
    assert r.conductances(0.5) == a and r.conductances(1.0) == a
    assert r.conductances(1.04) == b and r.conductances(7.0) == b
    for u in (0.1, 0.25, 0.5, 0.9):
        g = r.conductances(1.0 + 0.04 * u)
        assert g == pytest.approx([x + (y - x) * u for x, y in zip(a, b, strict=True)],
                                  rel=1e-12, abs=1e-15)
    assert not r.settled(1.039) and r.settled(1.04)


def test_instant_ramp_and_bad_input():
    r = ValveRamp((1, 0, 0, 0, 0), CLOSED, t0=2.0, duration=0.0)
    assert r.conductances(1.999) == (1.0, 0, 0, 0, 0) and r.conductances(2.0) == CLOSED
    with pytest.raises(ValueError):
        ValveRamp((1, 0, 0), CLOSED)
    with pytest.raises(ValueError):
        ValveRamp((1, 0, 0, 0, -1), CLOSED)
    with pytest.raises(ValueError):
        ValveRamp(CLOSED, CLOSED, duration=-1)
    assert len(PATHS) == 5


def test_linear_positions_are_the_paper_circuit_and_its_reverse():
    c = _linear()
    g1, g2 = 1 / math.sqrt(c.orifice1.R), 1 / math.sqrt(c.orifice2.R)
    # extend: source -> cap (R1), rod -> cap (R2); retract: source -> rod (R2), cap -> tank (R1)
    assert c.extend_conductances(0.3) == (g1, 0.0, 0.0, 0.0, g2)
    assert c.retract_conductances() == (0.0, g2, g1, 0.0, 0.0)


def test_switching_starts_from_the_extend_values_at_t_reverse():
    """The rotary distributor still opening at t_reverse: its extend paths fall from there."""
    c = _rotary()
    t_rev, t_sw = 0.01, 0.04            # a quarter of the 40 ms opening
    g_at = c.extend_conductances(t_rev)
    d = c.distributor
    assert g_at[0] == d.conductances(t_rev)[0] and g_at[3] == d.conductances(t_rev)[1]
    c.reverse(t_rev, t_sw)
    full = c.retract_conductances()
    assert full == (0.0, 1 / math.sqrt(d.R2_open), 1 / math.sqrt(d.R1_open), 0.0, 0.0)
    half = c.conductances(t_rev + t_sw / 2)
    assert half == pytest.approx([0.5 * (a + b) for a, b in zip(g_at, full, strict=True)])
    assert c.conductances(t_rev + t_sw) == full
    # neutral from mid-return: every path shuts over the opening time
    c.neutral(0.5, 0.04)
    assert c.conductances(0.5) == full and c.conductances(0.52) == pytest.approx(
        [0.5 * g for g in full]) and c.conductances(0.54) == CLOSED


# ---------------------------------------------------------------- the ported stepper

@pytest.mark.parametrize("make", [_linear, _rotary])
def test_ported_stepper_in_the_extend_position_is_the_extend_circuit(make):
    """Same physics, two codes: the fused extend stepper and the five-path one agree."""
    a, b = make(), make()
    b.set_valve(ValveRamp.steady(b.extend_conductances(1.0)))   # fully open
    dt = 1e-4
    for k in range(3000):
        t = 0.1 + k * dt                                           # past the rotary opening
        x, v = 0.2 + 0.8 * k * dt, 0.8 if make is _linear else 0.8 / 0.022
        fa, fb = a.advance(t, dt, x, v, 0.0), b.advance(t, dt, x, v, 0.0)
        assert fb[0] == pytest.approx(fa[0], rel=1e-9, abs=1e-9)
    a.sync()
    b.sync()
    assert (b.p1, b.p2) == pytest.approx((a.p1, a.p2), rel=1e-10)
    assert b.oil == pytest.approx(a.oil, rel=1e-10)


@pytest.mark.parametrize("make", [_linear, _rotary])
@pytest.mark.parametrize("where", ["retract", "closed"])
def test_standing_valve_stepper_is_the_general_one(make, where):
    """The fused stepper of a standing retract (or closed) distributor and the general
    five-path stepper are the same equations."""
    from hydraulics.ported import _general_stepper, ported_stepper

    a, b = make(), make()
    a.reset(1.0e6, 3.0e6)
    b.reset(1.0e6, 3.0e6)
    g = a.retract_conductances() if where == "retract" else CLOSED
    ramp = ValveRamp.steady(g)
    fa, _ = ported_stepper(a, ramp)
    fb, _ = _general_stepper(b, ramp)
    assert fa.__code__ is not fb.__code__           # really the fused one
    dt, v = 1e-4, (-0.6 if make is _linear else -0.6 / 0.022)
    for k in range(2000):
        ra = fa(k * dt, dt, 1.5 + v * k * dt, v, 0.0)
        rb = fb(k * dt, dt, 1.5 + v * k * dt, v, 0.0)
        assert ra == pytest.approx(rb, rel=1e-11, abs=1e-12)


def _retract_speed(c, mass, damping, weight=0.0, ratio=1.0, t_end=2.0, dt=1e-4, x0=1.6):
    """Couple the circuit to a damped mass (x = ratio·q) and run it until steady."""
    q, w = x0 / ratio, 0.0
    for k in range(int(t_end / dt)):
        drive = c.advance(k * dt, dt, q, w, 0.0)[0]
        acc = (drive - damping * w - ratio * weight) / mass
        w += acc * dt
        q += w * dt
    c.sync()
    return w * ratio


def test_linear_retract_speed_is_the_analytic_root():
    """§7c steady retract: (p_G − R2 (S2 v)²) S2 − R1 (S1 v)² S1 = b_D v (+ weight)."""
    cfg = load_config(overrides=FLAT)
    c = LinearCircuit.from_config(cfg)
    c.set_valve(ValveRamp.steady(c.retract_conductances()))
    b_D, p_G, m_r = cfg["linear.damping"], cfg["source.pressure_mean"], cfg["mechanics.rammer_mass"]
    a = cfg["linear.R1"] * c.S1**3 + cfg["linear.R2"] * c.S2**3
    v_star = (-b_D + math.sqrt(b_D**2 + 4 * a * p_G * c.S2)) / (2 * a)
    assert v_star == pytest.approx(0.60, abs=0.005)             # MODEL.md §5's return speed
    v = _retract_speed(c, m_r, b_D)
    assert -v == pytest.approx(v_star, rel=2e-4)
    # the flows: the source fills the rod side, the cap side empties to the tank
    assert c.q_supply == pytest.approx(c.S2 * v_star, rel=1e-3)
    assert c.p1 == pytest.approx(cfg["linear.R1"] * (c.S1 * v_star) ** 2, rel=2e-3)
    assert c.p2 == pytest.approx(p_G - cfg["linear.R2"] * (c.S2 * v_star) ** 2, rel=1e-3)


def test_rotary_retract_speed_is_the_analytic_root():
    """Ports swapped: D_m (p_G − (R1 + R2) Q²) = b_DM ω with Q = D_m ω (0°, no pulsation)."""
    cfg = load_config(overrides={**FLAT, "motor": "rotary"})
    c = RotaryCircuit.from_config(cfg)
    c.set_valve(ValveRamp.steady(c.retract_conductances()))
    Dm, b, p_G = c.Dm, cfg["rotary.damping"], cfg["source.pressure_mean"]
    i = cfg["rotary.pinion_radius"]
    J = cfg["rotary.rotor_inertia"] + cfg["mechanics.rammer_mass"] * i * i
    R = cfg["rotary.R1"] + cfg["rotary.R2"]
    a = R * Dm**3                          # D_m R (D_m ω)² + b ω = D_m p_G
    w_star = (-b + math.sqrt(b * b + 4 * a * Dm * p_G)) / (2 * a)
    v = _retract_speed(c, J, b, ratio=i, t_end=1.0)
    assert -v == pytest.approx(i * w_star, rel=2e-4)
    assert -v == pytest.approx(1.99, abs=0.02)                  # the rotary returns fast


# ---------------------------------------------------------------- conservation

def _volume_balance(c, path, dt=1e-5, n=6000):
    """Step along a prescribed motion; return per-chamber ∫(valve flow) and the changes."""
    t = np.arange(n + 1) * dt
    qa, qb, qs, pos, vel = [], [], [], [], []
    p0 = (c.p1, c.p2)
    for k in range(n):
        x, v = path(t[k])
        c.advance(t[k], dt, x, v, 0.0)
        c.sync()
        qa.append(c.qa)
        qb.append(c.qb)
        qs.append(c.q_supply)
        pos.append(x)
        vel.append(v)
    # the flows at the end of the last step close the trapezoid
    x, v = path(t[n])
    c.advance(t[n], dt, x, v, 0.0)
    c.sync()
    qa.append(c.qa)
    qb.append(c.qb)
    qs.append(c.q_supply)
    vel.append(v)
    return t, np.array(qa), np.array(qb), np.array(qs), np.array(vel), p0


@pytest.mark.parametrize("make,D", [(_linear, "S"), (_rotary, "Dm")])
def test_each_chamber_conserves_oil_through_switching_retract_and_neutral(make, D):
    """C1 Δp1 = ∫(Q_a − D1 v) dt and C2 Δp2 = ∫(D2 v − Q_b) dt through every move of the
    distributor (rigid oil columns: constant capacities), and the source's oil is the
    stepper's own RK4 integral of the supply flow."""
    c = make(**({"linear.liquid_compressibility": 0.0} if make is _linear else {}))
    c.reset(2.0e6, 2.5e6)
    c.reverse(0.005, 0.02)                 # switching 5–25 ms, then retract
    if make is _rotary:
        c.neutral(0.035, 0.02)             # closing 35–55 ms, then sealed
    D1, D2 = (c.S1, c.S2) if D == "S" else (c.Dm, c.Dm)
    speed = -0.5 if D == "S" else -0.5 / 0.022

    def path(t):                          # returning at constant speed
        return 1.0 + speed * t, speed

    t, qa, qb, qs, v, (p1_0, p2_0) = _volume_balance(c, path)
    C1, C2 = c.chamber1.capacity(0.0), c.chamber2.capacity(0.0)
    in1 = np.trapezoid(qa - D1 * v, t)
    in2 = np.trapezoid(D2 * v - qb, t)
    scale = np.trapezoid(np.abs(qa) + np.abs(D1 * v), t)
    assert C1 * (c.p1 - p1_0) == pytest.approx(in1, abs=2e-4 * scale)
    assert C2 * (c.p2 - p2_0) == pytest.approx(in2, abs=2e-4 * scale)
    assert c.oil == pytest.approx(np.trapezoid(qs, t), rel=1e-3)
    assert not c.cavitation


def test_closed_centre_is_a_hydraulic_spring():
    """Neutral, all paths shut: the trapped oil's pressure follows the motor alone,
    C Δp = ∓D_m Δφ, and a motor at rest keeps its pressures."""
    c = _rotary()
    c.reset(3.0e6, 3.0e6)
    c.set_valve(ValveRamp.steady(CLOSED, "neutral"))
    dt = 1e-4
    for k in range(100):
        c.advance(k * dt, dt, 0.0, 0.0, 0.0)
    c.sync()
    assert (c.p1, c.p2) == (3.0e6, 3.0e6)
    w = -2.0                                       # turning back at 2 rad/s for 10 ms
    for k in range(100):
        c.advance(k * dt, dt, w * k * dt, w, 0.0)
    c.sync()
    dphi = w * 100 * dt
    assert c.p1 - 3.0e6 == pytest.approx(-c.Dm * dphi / c.chamber1.C0, rel=1e-9)
    assert c.p2 - 3.0e6 == pytest.approx(c.Dm * dphi / c.chamber2.C0, rel=1e-9)
    assert c.q_supply == 0.0 and c.oil == 0.0


def test_extend_steppers_count_the_oil_drawn():
    """Both fused extend steppers integrate Q_G (linear) / Q_1 (rotary) with the RK4 weights."""
    for c in (_linear(), _rotary()):
        dt, qs = 1e-4, []
        for k in range(4000):
            c.advance(k * dt, dt, 0.5 * k * dt, 0.5 if isinstance(c, LinearCircuit) else 20.0,
                      0.0)
            c.sync()
            qs.append(c.q_supply)
        c.advance(4000 * dt, dt, 0.5 * 4000 * dt, 0.5, 0.0)
        c.sync()
        qs.append(c.q_supply)
        assert c.oil > 0
        assert c.oil == pytest.approx(np.trapezoid(qs, dx=dt), rel=2e-3)


def test_reversal_helpers_name_their_ramps():
    assert reversal.switching(CLOSED, CLOSED, 1.0, 0.04).label == "switching"
    assert reversal.neutral(CLOSED, 1.0, 0.04).label == "neutral"
