"""The hydraulic parts alone: orifice law, source, chamber, the two circuits."""

import math
import subprocess
import sys

import numpy as np
import pytest

from hydraulics import (
    Chamber,
    Distributor,
    LinearCircuit,
    Orifice,
    PulsatingSource,
    RotaryCircuit,
    orifice_flow,
)
from rammer_mj import load_config

R1, R2, P_CR = 2.2e11, 1.14e12, 5e3


def test_hydraulics_imports_neither_mujoco_nor_viser():
    code = ("import sys, hydraulics, hydraulics.circuit; "
            "bad = [m for m in ('mujoco', 'viser', 'rammer_mj') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("dp", [1e5, 1e6, 3.9e6, -2e6])
def test_orifice_is_the_square_root_law_far_from_zero(dp):
    exact = math.copysign(math.sqrt(abs(dp) / R1), dp)
    # (1 + (p_cr/Δp)²)^(-1/4) ≈ 1 − p_cr²/(4Δp²): under 1e-3 for |Δp| ≥ 1e5
    assert orifice_flow(dp, R1, P_CR) == pytest.approx(exact, rel=1e-3 * (1e5 / abs(dp)) ** 2)


def test_orifice_is_linear_with_finite_slope_at_zero_and_odd():
    o = Orifice(R1, P_CR)
    slope = 1 / (math.sqrt(R1) * math.sqrt(P_CR))
    assert o.conductance(0.0) == pytest.approx(slope, rel=1e-12)
    assert o.max_conductance == pytest.approx(slope, rel=1e-12)
    for dp in (1e-3, 1.0, 10.0):
        assert o.flow(dp) == pytest.approx(slope * dp, rel=1e-5)
    for dp in np.linspace(-5e6, 5e6, 41):
        assert o.flow(-dp) == -o.flow(dp)
    assert o.flow(0.0) == 0.0


def test_orifice_conductance_is_the_derivative():
    o = Orifice(R2, P_CR)
    for dp in (-1e6, -3e3, 0.0, 2e3, 5e4, 2e6):
        eps = 1e-3 * max(abs(dp), P_CR)
        fd = (o.flow(dp + eps) - o.flow(dp - eps)) / (2 * eps)
        assert o.conductance(dp) == pytest.approx(fd, rel=1e-6)


def test_source_pulsates_at_its_frequency():
    src = PulsatingSource(3.9e6, 0.2e6, 15.0)
    t = np.arange(0, 1, 1e-4)
    p = np.array([src.pressure(x) for x in t])
    assert p.mean() == pytest.approx(3.9e6, rel=1e-4)
    assert p.max() == pytest.approx(4.1e6, rel=1e-6)
    spec = np.abs(np.fft.rfft(p - p.mean()))
    assert np.fft.rfftfreq(len(t), 1e-4)[spec.argmax()] == pytest.approx(15.0)


def test_chamber_capacity_and_vapour_floor():
    cap = Chamber(2e-11, 6.8e-10 * 1.96e-3, 0.0, +1.0, p_vap=-1e5)
    rod = Chamber(2e-12, 6.8e-10 * 3.7e-4, 1.747, -1.0, p_vap=-1e5)
    assert cap.capacity(0.0) == 2e-11
    assert cap.capacity(1.0) == pytest.approx(2e-11 + 6.8e-10 * 1.96e-3)
    assert rod.capacity(1.747) == 2e-12
    assert rod.capacity(0.0) == pytest.approx(2e-12 + 6.8e-10 * 3.7e-4 * 1.747)
    assert cap.rate(-1e5, -1e-3, 0.5) == 0.0          # held at the floor
    assert cap.rate(-1e5, +1e-3, 0.5) > 0.0           # leaves it when filled
    assert cap.floor(-2e5) == -1e5
    assert cap.rate(1e6, 1e-3, 0.0) == pytest.approx(1e-3 / 2e-11)


def _steady(circuit, v, t_end=0.3, dt=1e-4, x0=0.5):
    """Run the circuit at constant speed until the pressures settle."""
    t = 0.0
    while t < t_end:
        force = circuit.step(t, dt, x0, v, 0.0)
        t += dt
    return force


def test_linear_offload_steady_state_is_the_analytic_quadratic():
    cfg = load_config(overrides={"source.pressure_amplitude": 0.0,
                                 "linear.liquid_compressibility": 0.0})
    c = LinearCircuit.from_config(cfg)
    A_r = c.S1 - c.S2
    b_D, p_G = cfg["linear.damping"], cfg["source.pressure_mean"]
    a = R1 * A_r**3 + R2 * c.S2**3
    v = (-b_D + math.sqrt(b_D**2 + 4 * a * p_G * A_r)) / (2 * a)
    assert v == pytest.approx(1.93, abs=0.01)          # MODEL.md's orientation figure
    force = _steady(c, v)
    # F_RAM = F_D = b_D·v: the paper's way of measuring b_D (§6 item 7)
    assert force == pytest.approx(b_D * v, rel=2e-3)
    # continuity: the source supplies the rod's volume only (regeneration)
    assert c.q_supply == pytest.approx(A_r * v, rel=1e-3)
    assert c.qb == pytest.approx(c.S2 * v, rel=1e-3)
    assert c.p1 < c.p2                                  # §6 item 3
    assert c.p1 == pytest.approx(p_G - R1 * (A_r * v) ** 2, rel=2e-3)


def test_linear_volume_balance_over_a_transient():
    """∫(Q_1 − S1 v) dt = C1 Δp1 and ∫(S2 v − Q_2) dt = C2 Δp2 with constant capacities."""
    cfg = load_config(overrides={"linear.liquid_compressibility": 0.0})
    c = LinearCircuit.from_config(cfg)
    dt, v, n = 1e-5, 1.0, 4000
    qa, qb = [], []
    for k in range(n):
        c.step(k * dt, dt, v * k * dt, v, 0.0)
        qa.append(c.qa)
        qb.append(c.qb)
    _, _, _, q1_end, q2_end = c.rates(n * dt, v * n * dt, v, c.p1, c.p2)
    qa.append(q1_end)
    qb.append(q2_end)
    T = n * dt
    assert c.p1 > 1e6  # a real transient, not a trivial one
    assert np.trapezoid(qa, dx=dt) - c.S1 * v * T == pytest.approx(cfg["linear.C01"] * c.p1,
                                                                    rel=1e-4)
    assert c.S2 * v * T - np.trapezoid(qb, dx=dt) == pytest.approx(cfg["linear.C02"] * c.p2,
                                                                    rel=1e-4)


def test_distributor_ramp_hits_both_ends_and_is_monotone():
    d = Distributor(2.8e13, 7.35e12, 9.33e12, 1.23e12, 0.040)
    assert d.resistances(0.0) == pytest.approx((2.8e13, 7.35e12))
    assert d.resistances(0.040) == pytest.approx((9.33e12, 1.23e12))
    assert d.resistances(1.0) == pytest.approx((9.33e12, 1.23e12))
    ts = np.linspace(0, 0.05, 201)
    r1 = np.array([d.resistances(t)[0] for t in ts])
    r2 = np.array([d.resistances(t)[1] for t in ts])
    assert np.all(np.diff(r1) <= 0) and np.all(np.diff(r2) <= 0)
    # area ∝ 1/√R grows linearly over the opening
    g = 1 / np.sqrt(r1[ts <= 0.04])
    assert np.allclose(np.diff(g, 2), 0, atol=1e-12 * g.max())
    assert Distributor(2.8e13, 7.35e12, 9.33e12, 1.23e12, 0.0).resistances(0.0) == \
        pytest.approx((9.33e12, 1.23e12))


def test_rotary_free_running_matches_the_analytic_balance():
    cfg = load_config(overrides={"source.pressure_amplitude": 0.0, "motor": "rotary"})
    c = RotaryCircuit.from_config(cfg)
    Dm, b, p_G = c.Dm, cfg["rotary.damping"], cfg["source.pressure_mean"]
    R1o, R2o = cfg["rotary.R1"], cfg["rotary.R2"]
    # D_m (p1 − p2) = b ω with p_G − p1 = R1 (D_m ω)², p2 = R2 (D_m ω)²
    a = (R1o + R2o) * Dm**3
    w = (-b + math.sqrt(b * b + 4 * a * Dm * p_G)) / (2 * a)
    torque = _steady(c, w, t_end=2.0)  # the inlet relaxes with a ~90 ms time constant
    assert torque == pytest.approx(b * w, rel=2e-3)
    assert c.q_supply == pytest.approx(Dm * w, rel=1e-3)
    assert c.p1 == pytest.approx(p_G - R1o * (Dm * w) ** 2, rel=1e-3)
    assert c.p2 == pytest.approx(R2o * (Dm * w) ** 2, rel=1e-2)


def test_pressures_never_go_below_the_vapour_floor():
    cfg = load_config(overrides={"source.pressure_mean": 2e5, "source.pressure_amplitude": 0.0})
    c = LinearCircuit.from_config(cfg)
    # a rod pulled out fast empties the cap side faster than the source fills it
    t, lowest = 0.0, 0.0
    for _ in range(2000):
        c.step(t, 1e-4, 0.3, 3.0, 0.0)
        t += 1e-4
        lowest = min(lowest, c.p1, c.p2)
    assert c.cavitation
    assert lowest >= cfg["hydraulics.vapour_pressure"]
    assert c.p1 == cfg["hydraulics.vapour_pressure"]


def test_fused_circuit_equations_are_the_parts_composed():
    """The circuits' fast closures compute exactly what the parts say (eqs. 10–15, 25–28)."""
    rng = np.random.default_rng(7)
    lin = LinearCircuit.from_config(load_config())
    rot = RotaryCircuit.from_config(load_config(overrides={"motor": "rotary"}))
    for _ in range(200):
        t, x, v = rng.uniform(0, 1), rng.uniform(0, 1.747), rng.uniform(-1, 3)
        p1, p2 = rng.uniform(-1e5, 4e6, 2)
        q_g = lin.orifice1.flow(lin.source.pressure(t) - p1)
        q_2 = lin.orifice2.flow(p2 - p1)
        expect = (lin.chamber1.rate(p1, q_g + q_2 - lin.S1 * v, x),
                  lin.chamber2.rate(p2, lin.S2 * v - q_2, x), q_g, q_g + q_2, q_2)
        assert lin.rates(t, x, v, p1, p2) == pytest.approx(expect, rel=1e-12, abs=1e-30)
        w = v / 0.022
        R1, R2 = rot.distributor.resistances(t * 0.08)
        q1 = Orifice(R1, P_CR).flow(rot.source.pressure(t * 0.08) - p1)
        q2 = Orifice(R2, P_CR).flow(p2 - rot.tank_pressure)
        expect = (rot.chamber1.rate(p1, q1 - rot.Dm * w, 0.0),
                  rot.chamber2.rate(p2, rot.Dm * w - q2, 0.0), q1, q1, q2)
        assert rot.rates(t * 0.08, 0.0, w, p1, p2) == pytest.approx(expect, rel=1e-9, abs=1e-30)


def test_the_linear_fast_stepper_is_the_generic_rk4_on_the_equations():
    """LinearCircuit's written-out RK4 gives exactly what Circuit's RK4 on rates() gives."""
    from hydraulics import Circuit

    rng = np.random.default_rng(3)
    for over in ({}, {"hydraulics.loss_Z1": 1e-10, "hydraulics.loss_Z2": 3e-11},
                 {"source.pressure_mean": 2e5, "source.pressure_amplitude": 2e5}):
        fast = LinearCircuit.from_config(load_config(overrides=over))
        slow = LinearCircuit.from_config(load_config(overrides=over))
        slow.advance, slow.sync = Circuit._stepper(slow)
        t, x, v = 0.0, 0.0, 0.0
        for _ in range(3000):
            acc = rng.uniform(-150, 250)  # drifts up to the speed clamp
            assert fast.advance(t, 1e-4, x, v, acc) == slow.advance(t, 1e-4, x, v, acc)
            t, x, v = t + 1e-4, min(max(x + v * 1e-4, -1e-6), 1.8), min(max(v + acc * 1e-4, -3), 4)
        fast.sync()
        slow.sync()
        assert (fast.p1, fast.p2, fast.cavitation, fast.qa) == (slow.p1, slow.p2,
                                                                 slow.cavitation, slow.qa)
    assert fast.cavitation  # the low-pressure case reached the vapour floor
