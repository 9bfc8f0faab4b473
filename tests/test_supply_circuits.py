"""The §8 circuits alone (no MuJoCo): the differential cylinder and a drive fed by the
supply node — steady speeds against their analytic roots, oil conservation."""

import math

import pytest

from hydraulics import DifferentialCircuit, LinearCircuit, RotaryCircuit, circuit_from_config
from hydraulics.differential import steady_speed
from rammer_mj import load_config

CONSTANT = {"source.pressure_amplitude": 0.0}


def _march(circuit, m, b, load, t_end, dt=1e-4):
    """A rigid rammer of mass m on the drive: m v̇ = F_RAM − b v − load (semi-implicit)."""
    x = v = 0.0
    t = 0.0
    while t < t_end - 1e-12:
        f = circuit.step(t, dt, x, v)
        v += dt * (f - b * v - load) / m
        x += dt * v
        t += dt
    return x, v


def test_differential_circuit_steady_speed_is_the_analytic_root():
    cfg = load_config(overrides={**CONSTANT, "linear.circuit": "differential"})
    c = circuit_from_config(cfg)
    assert isinstance(c, DifferentialCircuit)
    b, load = cfg["linear.damping"], 500.0
    x, v = _march(c, 15.0, b, load, 0.6)
    v_star = steady_speed(cfg["source.pressure_mean"], c.S1, c.S2, cfg["linear.R1"],
                          cfg["linear.R2"], load, b)
    assert v == pytest.approx(v_star, rel=2e-3)
    # in steady motion the pump delivers S1 v (no regeneration), the rod side drains S2 v
    assert c.q_supply == pytest.approx(c.S1 * v, rel=2e-3)
    assert c.qb == pytest.approx(c.S2 * v, rel=2e-3)
    # ... while the regenerative circuit draws only (S1 − S2) v, and is faster
    r = LinearCircuit.from_config(load_config(overrides=CONSTANT))
    _, v_r = _march(r, 15.0, b, load, 0.6)
    assert v_r > v and r.q_supply == pytest.approx((r.S1 - r.S2) * v_r, rel=2e-3)


def test_differential_cap_side_conserves_oil_on_a_prescribed_path():
    """b_L = 0: C01 Δp1 = ∫Q_G dt − S1 Δx, to rounding (RK4 weights on both sides)."""
    cfg = load_config(overrides={"linear.circuit": "differential",
                                 "linear.liquid_compressibility": 0.0})
    c = circuit_from_config(cfg)
    v, dt = 0.8, 1e-4
    for n in range(3000):
        c.step(n * dt, dt, v * n * dt, v)
    lhs = cfg["linear.C01"] * c.p1
    rhs = c.oil - c.S1 * v * 3000 * dt
    assert lhs == pytest.approx(rhs, abs=1e-12 * c.oil)


def _node_cfg(**kw):
    return load_config(overrides={"source.kind": "pump", **kw})


@pytest.mark.parametrize("circuit", ["regenerative", "differential"])
def test_supplied_drive_conserves_oil_in_the_node_and_the_cap_side(circuit):
    cfg = _node_cfg(**{"linear.circuit": circuit, "linear.liquid_compressibility": 0.0})
    c = circuit_from_config(cfg)
    node = c.supply
    ps0, v, dt, n = node.p, 1.0, 1e-4, 4000
    for k in range(n):
        out = c.advance(k * dt, dt, v * k * dt, v, 0.0)
    c.sync()
    assert len(out) == 6 and out[4] > 0.0
    assert node.v_load == pytest.approx(c.oil, rel=1e-15)
    moved = node.v_pump + node.v_load
    books = node.v_pump - node.v_load - node.v_relief
    assert node.stored_volume(node.p) - node.stored_volume(ps0) == pytest.approx(
        books, abs=1e-7 * moved)
    if circuit == "differential":   # all of the node's outflow enters the cap side
        assert cfg["linear.C01"] * c.p1 == pytest.approx(c.oil - c.S1 * v * n * dt,
                                                         abs=1e-12 * c.oil)


@pytest.mark.parametrize("motor, circuit", [("linear", "regenerative"),
                                            ("linear", "differential"), ("rotary", None)])
def test_a_stiff_large_supply_is_the_pressure_source(motor, circuit):
    """A huge accumulator and pump at a fixed cut-off: p_s stays put, and the chambers
    follow eq. 15 at that constant pressure on the same prescribed path."""
    over = {"motor": motor, **CONSTANT}
    if circuit:
        over["linear.circuit"] = circuit
    big = {"supply.pump_flow": 0.5, "supply.pump_ripple": 0.0, "supply.accumulator_volume": 5.0,
           "supply.accumulator_precharge": 3.0e6, "supply.compensator_pressure": 3.8e6,
           "supply.compensator_band": 1e5, "supply.relief_pressure": 4.5e6}
    fed = circuit_from_config(_node_cfg(**over, **big))
    p_s = fed.supply.p
    ideal = circuit_from_config(load_config(overrides={**over, "source.pressure_mean": p_s}))
    assert type(ideal) is type(fed)
    v, dt = (0.9 if motor == "linear" else 60.0), 1e-4
    for k in range(3000):
        a = fed.advance(k * dt, dt, v * k * dt, v, 0.0)
        b = ideal.advance(k * dt, dt, v * k * dt, v, 0.0)
    fed.sync()
    assert abs(fed.supply.p - p_s) < 2e3
    assert a[1] == pytest.approx(b[1], rel=1e-3) and a[2] == pytest.approx(b[2], rel=1e-3)
    assert a[3] == pytest.approx(b[3], rel=1e-3)


def test_the_flow_limit_is_the_pump_not_the_orifice():
    """A small pump: in steady motion the node delivers Q_max and p_s sits below p_c."""
    cfg = _node_cfg(**{"supply.pump_flow": 1.5e-3, "supply.pump_ripple": 0.0, **CONSTANT})
    c = circuit_from_config(cfg)
    b = cfg["linear.damping"]
    _, v = _march(c, 15.0, b, 0.0, 1.0)
    assert v == pytest.approx(1.5e-3 / (c.S1 - c.S2), rel=5e-3)
    assert c.supply.p < cfg["supply.compensator_pressure"]


def test_retract_and_neutral_draw_from_the_node():
    cfg = _node_cfg(motor="rotary")
    c = circuit_from_config(cfg)
    assert isinstance(c, RotaryCircuit)
    dt = 1e-4
    for k in range(2000):
        c.advance(k * dt, dt, 10.0 * k * dt, 10.0, 0.0)
    c.reverse(0.2, 0.04)
    adv = c.advance
    for k in range(2000, 3000):
        out = adv(k * dt, dt, 1.0, -10.0, 0.0)
    c.sync()
    # retract: the source feeds the outlet port (§7c Q_2in), drawn from the node
    assert out[3] > 0.0 and math.isclose(c.oil, c.supply.v_load, rel_tol=1e-15)
    c.neutral(0.3, 0.04)
    adv = c.advance
    for k in range(3000, 4000):
        out = adv(k * dt, dt, 0.5, 0.0, 0.0)
    assert out[3] == 0.0   # closed centre: no load, the node recovers toward cut-off
    assert out[4] > 4.0e6


def test_the_inlined_node_law_is_the_supply_nodes():
    """supplied.py inlines SupplyNode's laws for speed: a sealed drive (no load) steps p_s
    as the node alone does, through the precharge and the compensator band."""
    from hydraulics import CLOSED, SupplyNode, ValveRamp
    from hydraulics.supplied import supplied_stepper

    cfg = _node_cfg(motor="rotary")
    c = circuit_from_config(cfg)
    c.supply.p = 2.9e6                       # below the precharge: the accumulator empty
    advance, sync = supplied_stepper(c, ValveRamp.steady(CLOSED).conductances, True)
    alone = SupplyNode.from_config(cfg)
    alone.reset(2.9e6)
    dt = 1e-4
    for k in range(3000):
        out = advance(k * dt, dt, 0.0, 0.0, 0.0)
        assert out[4] == pytest.approx(alone.p, rel=1e-12, abs=1e-6)
        assert out[5] == pytest.approx(alone.pump.flow(k * dt, alone.p), rel=1e-12, abs=1e-18)
        alone.advance(k * dt, dt, 0.0)
    sync()
    assert c.supply.p == pytest.approx(alone.p, rel=1e-12)
    assert c.supply.v_pump == pytest.approx(alone.v_pump, rel=1e-12)
    assert 2.9e6 < alone.p < cfg["supply.compensator_pressure"] + cfg["supply.compensator_band"]
