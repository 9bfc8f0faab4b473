"""The supply parts of MODEL.md §8 alone: pump, accumulator, relief valve, supply node."""

import math

import numpy as np
import pytest

from hydraulics import Accumulator, CompensatedPump, ReliefValve, SupplyNode
from hydraulics.accumulator import ATMOSPHERE
from hydraulics.supply import PARAMETERS, RK4_REAL_LIMIT, defaults

Q_MAX, P_C, DP_C, F_P = 4.5e-3, 3.76e6, 0.6e6, 15.0


def node_with(*, q_max=Q_MAX, p_c=P_C, dp_c=DP_C, ripple=0.0, p_rv=4.5e6, R_rv=1e8,
              V0=0.5e-3, p0=3.0e6, n=1.4, C_line=1e-11, p_vap=-1e5):
    return SupplyNode(CompensatedPump(q_max, p_c, dp_c, ripple, F_P if ripple else 0.0),
                      ReliefValve(p_rv, R_rv), Accumulator(V0, p0, n), C_line, p_vap=p_vap)


def fit_sine(t, y, f):
    """(mean, amplitude, phase) of y ≈ m + A sin(2πf t + φ) by least squares."""
    w = 2 * math.pi * f
    X = np.column_stack([np.ones(t.size), np.sin(w * t), np.cos(w * t)])
    c, *_ = np.linalg.lstsq(X, y, rcond=None)
    return c[0], math.hypot(c[1], c[2]), math.atan2(c[2], c[1])


# -- pump -------------------------------------------------------------------------------

def test_compensator_characteristic_full_then_linear_then_zero():
    pump = CompensatedPump(Q_MAX, P_C, DP_C)
    # full stroke below the setting, zero at and beyond the cut-off p_c + Δp_c
    for p in (-1e5, 0.0, 1e6, P_C - 1.0, P_C):
        assert pump.flow(0.3, p) == Q_MAX
    for p in (P_C + DP_C, P_C + DP_C + 1.0, 2e7):
        assert pump.flow(0.3, p) == 0.0
    # a straight line in between: a quarter into the band gives three quarters
    for frac in (0.25, 0.5, 0.9):
        assert pump.flow(0.0, P_C + frac * DP_C) == pytest.approx((1 - frac) * Q_MAX, rel=1e-12)
    # continuous at both ends, never increasing with pressure
    ps = np.linspace(P_C - 2e5, P_C + DP_C + 2e5, 2001)
    q = np.array([pump.flow(0.0, p) for p in ps])
    assert np.all(np.diff(q) <= 0.0)
    assert np.max(np.abs(np.diff(q))) <= Q_MAX / DP_C * (ps[1] - ps[0]) * (1 + 1e-9)
    assert pump.cutoff_pressure == P_C + DP_C
    assert pump.pressure_for(0.68 * Q_MAX) == pytest.approx(P_C + 0.32 * DP_C, rel=1e-12)


def test_compensator_conductance_is_the_slope():
    pump = CompensatedPump(Q_MAX, P_C, DP_C, 0.3, F_P)
    for t in (0.0, 0.01, 0.02):
        for p in (P_C - 1e5, P_C + 1e5, P_C + 4e5, P_C + DP_C + 1e5):
            fd = -(pump.flow(t, p + 10.0) - pump.flow(t, p - 10.0)) / 20.0
            assert pump.conductance(t, p) == pytest.approx(fd, rel=1e-6, abs=1e-20)
    assert pump.max_conductance == pytest.approx(Q_MAX * 1.3 / DP_C, rel=1e-12)


@pytest.mark.parametrize("p, frac", [(1e6, 1.0), (P_C + 0.4 * DP_C, 0.6)])
def test_pump_ripple_is_a_sine_of_the_delivery_at_f_p(p, frac):
    a = 0.3
    pump = CompensatedPump(Q_MAX, P_C, DP_C, a, F_P)
    t = np.arange(0, 1.0, 1e-4)  # 15 whole periods
    q = np.array([pump.flow(tt, p) for tt in t])
    mean, amp, phase = fit_sine(t, q, F_P)
    assert mean == pytest.approx(frac * Q_MAX, rel=1e-9)
    assert amp == pytest.approx(a * frac * Q_MAX, rel=1e-9)
    assert phase == pytest.approx(0.0, abs=1e-9)
    assert q.max() == pytest.approx(frac * Q_MAX * (1 + a), rel=1e-6)
    assert q.min() == pytest.approx(frac * Q_MAX * (1 - a), rel=1e-6)
    assert pump.mean_flow(p) == pytest.approx(frac * Q_MAX, rel=1e-12)


def test_pump_at_cut_off_is_quiet_and_full_ripple_touches_zero():
    pump = CompensatedPump(Q_MAX, P_C, DP_C, 1.0, F_P)
    t = np.arange(0, 0.2, 1e-4)
    assert all(pump.flow(tt, P_C + DP_C) == 0.0 for tt in t)
    q = np.array([pump.flow(tt, 0.0) for tt in t])
    assert q.min() >= 0.0 and q.min() < 1e-6 * Q_MAX


@pytest.mark.parametrize("kwargs, words", [
    ({"q_max": 0.0}, "q_max"), ({"q_max": -1e-3}, "q_max"), ({"q_max": math.nan}, "finite"),
    ({"dp_c": 0.0}, "Δp_c"), ({"p_c": -1.0}, "p_c"), ({"ripple": 1.2}, "a_p"),
    ({"ripple": -0.1}, "a_p"), ({"ripple": 0.2, "frequency": 0.0}, "frequency"),
    ({"q_max": True}, "number"), ({"q_max": "4e-3"}, "number"),
])
def test_pump_refuses_bad_parameters(kwargs, words):
    args = {"q_max": Q_MAX, "p_c": P_C, "dp_c": DP_C, "ripple": 0.0, "frequency": F_P} | kwargs
    with pytest.raises(ValueError, match=words):
        CompensatedPump(**args)


# -- accumulator ------------------------------------------------------------------------

@pytest.mark.parametrize("n", [1.0, 1.2, 1.4, 1.67])
def test_accumulator_capacity_is_the_derivative_of_its_gas_law(n):
    V0, p0 = 2e-3, 2.8e6
    acc = Accumulator(V0, p0, n)
    p0a = p0 + ATMOSPHERE
    for p in (2.9e6, 3.9e6, 5e6, 1.2e7):
        # the gas law p_a V^n = const, solved here independently of the class
        def v_gas(pp):
            return V0 * (p0a / (pp + ATMOSPHERE)) ** (1.0 / n)
        h = 1e2
        fd = -(v_gas(p + h) - v_gas(p - h)) / (2 * h)
        assert acc.capacity(p) == pytest.approx(fd, rel=1e-7)
        assert acc.gas_volume(p) == pytest.approx(v_gas(p), rel=1e-13)
        pa = p + ATMOSPHERE
        assert pa * acc.gas_volume(p) ** n == pytest.approx(p0a * V0 ** n, rel=1e-12)
        # the MODEL.md §8 form of the same capacity
        assert acc.capacity(p) == pytest.approx(
            V0 * p0a ** (1 / n) / (n * pa ** (1 / n + 1)), rel=1e-12)


def test_accumulator_is_empty_and_has_no_capacity_below_its_precharge():
    acc = Accumulator(1e-3, 3e6, 1.4)
    for p in (-1e5, 0.0, 1e6, 3e6):
        assert acc.capacity(p) == 0.0
        assert acc.oil_volume(p) == 0.0
        assert acc.gas_volume(p) == 1e-3
    # the oil volume is continuous at the precharge; the capacity jumps to V0/(n p_0a)
    assert acc.oil_volume(3e6 + 1.0) == pytest.approx(1e-3 / (1.4 * 3.1e6), rel=1e-5)
    assert acc.capacity(3e6 + 1e-3) == pytest.approx(1e-3 / (1.4 * 3.1e6), rel=1e-8)
    # above it the capacity falls with pressure (the gas stiffens)
    cs = [acc.capacity(p) for p in np.linspace(3.01e6, 2e7, 50)]
    assert all(a > b for a, b in zip(cs, cs[1:], strict=False))


def test_accumulator_oil_volume_inverse_and_isothermal_limit():
    acc = Accumulator(2.5e-3, 2.5e6, 1.0)
    for p in (2.6e6, 4e6, 9e6):
        v = acc.oil_volume(p)
        assert acc.pressure_for_oil(v) == pytest.approx(p, rel=1e-12)
        # Boyle: p_a V_gas = p_0a V_0, C = V_0 p_0a / p_a²
        assert acc.capacity(p) == pytest.approx(2.5e-3 * 2.6e6 / (p + 1e5) ** 2, rel=1e-12)
    assert acc.delivered(4e6, 2.6e6) == pytest.approx(acc.oil_volume(4e6) - acc.oil_volume(2.6e6))
    assert Accumulator(0.0, 3e6).capacity(4e6) == 0.0   # V_0 = 0: no accumulator


@pytest.mark.parametrize("kwargs, words", [
    ({"volume": -1e-3}, "V_0"), ({"volume": math.inf}, "finite"),
    ({"precharge": 0.0}, "precharge"), ({"precharge": -2e5}, "precharge"),
    ({"exponent": 0.99}, "exponent"), ({"exponent": 1.7}, "exponent"),
    ({"exponent": math.nan}, "finite"),
])
def test_accumulator_refuses_bad_parameters(kwargs, words):
    args = {"volume": 1e-3, "precharge": 3e6, "exponent": 1.4} | kwargs
    with pytest.raises(ValueError, match=words):
        Accumulator(**args)


# -- relief valve -----------------------------------------------------------------------

def test_relief_valve_is_shut_below_cracking_and_linear_above():
    rv = ReliefValve(4.5e6, 1e8)
    for p in (0.0, 4e6, 4.5e6):
        assert rv.flow(p) == 0.0 and rv.conductance(p) == 0.0
    for dp in (1.0, 1e5, 4.5e5, 3e6):
        assert rv.flow(4.5e6 + dp) == pytest.approx(dp / 1e8, rel=1e-9)
        assert rv.conductance(4.5e6 + dp) == 1e-8
        assert rv.pressure_at(rv.flow(4.5e6 + dp)) == pytest.approx(4.5e6 + dp, rel=1e-12)
    with pytest.raises(ValueError, match="p_rv"):
        ReliefValve(0.0, 1e8)
    with pytest.raises(ValueError, match="R_rv"):
        ReliefValve(4.5e6, -1.0)


# -- the supply node --------------------------------------------------------------------

def test_relief_valve_caps_p_s_against_a_pump_larger_than_anything():
    # a compensator set far above the relief (50 MPa) and a pump of 60 L/s, no load
    q_big, a = 0.06, 0.5
    node = node_with(q_max=q_big, p_c=5e7, dp_c=1e6, ripple=a, p_rv=4.5e6, R_rv=1e8,
                     C_line=1e-11)
    node.reset(0.0)
    dt = 0.5 * node.rk4_step_limit()
    run = node.integrate(0.0, dt, int(round(2.0 / dt)), 0.0)
    p = run["p"]
    cap = node.relief.pressure_at(q_big * (1 + a))      # the relief passing the peak delivery
    assert p.max() <= cap * (1 + 1e-9)
    assert p.max() < 5e7 / 2                             # far below what the pump alone would reach
    # it settles where the relief takes the mean delivery: p_rv + Q_max R_rv
    late = run["t"] > 1.0
    mean, amp, _ = fit_sine(run["t"][late], p[late], F_P)
    assert mean == pytest.approx(4.5e6 + q_big * 1e8, rel=2e-3)
    assert np.mean(run["q_relief"][late]) == pytest.approx(q_big, rel=2e-3)


def _ram_like(t_draw, q_draw):
    """A load that draws q_draw until t_draw (p_s falls), pushes oil back for 0.2 s (the
    pump cuts off, the relief opens), then a ram-like flow with a ripple of its own."""
    def load(t, _p):
        if t < t_draw:
            return q_draw
        if t < t_draw + 0.2:
            return -3e-3
        return 3e-3 * (1 + 0.2 * math.sin(2 * math.pi * 9 * t))
    return load


def _oil_books(node, p_start):
    """(∫(Q_p − Q_load − Q_rv) dt, the stored oil's change, the throughput) [m³]."""
    net = node.v_pump - node.v_load - node.v_relief
    acc = node.accumulator
    stored = acc.oil_volume(node.p) - acc.oil_volume(p_start) + node.C_line * (node.p - p_start)
    return net, stored, node.v_pump + abs(node.v_load) + node.v_relief


def test_supply_node_conserves_oil():
    node = node_with(ripple=0.4)
    p_start = node.p
    run = node.integrate(0.0, 1e-4, 8000, _ram_like(0.08, 4.8e-3))
    p = run["p"]
    # every regime but an empty accumulator: full stroke, the band, cut-off, relief open
    assert node.accumulator.p0 < p.min() < P_C and p.max() > node.relief.p_rv
    assert run["q_pump"].min() == 0.0 and run["q_relief"].max() > 0.0
    net, stored, through = _oil_books(node, p_start)
    # the accumulator's oil change plus the line's compression is what flowed in
    assert abs(net - stored) <= 1e-7 * through
    # the books are the time integrals of the recorded flows (trapezoid, O(dt²))
    for key, v in (("q_pump", node.v_pump), ("q_relief", node.v_relief),
                   ("q_load", node.v_load)):
        assert np.trapezoid(run[key], run["t"]) == pytest.approx(v, rel=2e-3)


def test_emptying_the_accumulator_costs_oil_only_at_the_crossing_and_converges():
    # p_s falls through the precharge, where C drops to C_line: the p-form's RK4 is
    # only first order across that jump; the defect shrinks with Δt and the pressure
    # forgets it (the compensator and relief pull it back to their equilibrium)
    runs = {}
    for dt in (1e-4, 2.5e-5):
        node = node_with(ripple=0.4)
        p_start = node.p
        run = node.integrate(0.0, dt, int(round(0.8 / dt)), _ram_like(0.08, 6e-3))
        assert run["p"].min() < node.accumulator.p0 and not node.cavitation
        net, stored, through = _oil_books(node, p_start)
        runs[dt] = (abs(net - stored) / through, node.p)
    assert runs[2.5e-5][0] < runs[1e-4][0] / 3 and runs[1e-4][0] < 5e-3
    assert runs[1e-4][1] == pytest.approx(runs[2.5e-5][1], rel=1e-6)


@pytest.mark.parametrize("q_load", [0.0, 1e-3, 3.06e-3, 4.4e-3])
def test_steady_state_under_a_constant_load_is_the_compensator_root(q_load):
    node = node_with()
    exact = P_C + DP_C * (1 - q_load / Q_MAX)      # Q_max (p_c + Δp_c − p)/Δp_c = Q_load
    assert node.steady_pressure(q_load) == pytest.approx(exact, rel=1e-9)
    node.reset(3.2e6)
    node.integrate(0.0, 1e-4, 10000, q_load)
    assert node.p == pytest.approx(exact, rel=1e-7)


def test_steady_state_with_the_relief_open():
    # back-flow into the node: the pump is shut, the relief takes it all
    node = node_with()
    q = -1e-3
    node.reset(4.4e6)
    node.integrate(0.0, 1e-4, 10000, q)
    assert node.p == pytest.approx(4.5e6 - q * 1e8, rel=1e-7)
    assert node.steady_pressure(q) == pytest.approx(4.5e6 - q * 1e8, rel=1e-9)
    # a relief set inside the compensator band: both share the delivery
    node = node_with(p_rv=4.0e6, p0=3.0e6)
    g_c, g_rv = Q_MAX / DP_C, 1e-8
    exact = (g_c * (P_C + DP_C) - 1e-3 + g_rv * 4.0e6) / (g_c + g_rv)
    node.integrate(0.0, 1e-4, 10000, 1e-3)
    assert node.p == pytest.approx(exact, rel=1e-7)
    assert node.steady_pressure(1e-3) == pytest.approx(exact, rel=1e-9)


def test_pressure_ripple_is_the_linear_response_of_the_node():
    # small ripple, so the node is linear: |δp| = a_p Q_L / |G + iωC|, lag atan(ωC/G)
    a, q = 0.05, 3e-3
    node = node_with(ripple=a)
    p_bar = node.steady_pressure(q)
    node.reset(p_bar)
    run = node.integrate(0.0, 1e-4, 20000, q)
    late = run["t"] > 1.0
    mean, amp, phase = fit_sine(run["t"][late], run["p"][late], F_P)
    G, C, w = Q_MAX / DP_C, node.capacity(p_bar), 2 * math.pi * F_P
    assert amp == pytest.approx(a * q / math.hypot(G, w * C), rel=0.01)
    assert phase == pytest.approx(-math.atan2(w * C, G), abs=0.02)
    assert mean == pytest.approx(p_bar, abs=0.02 * amp)


def test_a_load_beyond_the_pump_empties_the_node_to_the_vapour_floor():
    node = node_with()
    with pytest.raises(ValueError, match="exceeds"):
        node.steady_pressure(1.2 * Q_MAX)
    node.integrate(0.0, 1e-4, 5000, 1.2 * Q_MAX)
    assert node.p == node.p_vap and node.cavitation


def test_fused_rate_is_the_parts():
    node = node_with(ripple=0.4)
    fused = node.fused_rate()
    for t in (0.0, 0.013, 0.05):
        for p in (-1e5, 1e6, 3.0e6, 3.0e6 + 1.0, 3.9e6, 4.36e6, 4.5e6, 5e6):
            for q in (-1e-3, 0.0, 3e-3):
                dp, qp, qrv = fused(t, p, q)
                assert (qp, qrv) == pytest.approx(node.flows(t, p), rel=1e-14, abs=1e-30)
                assert dp == pytest.approx(node.rate(t, p, q), rel=1e-13, abs=1e-30)


# -- stiffness --------------------------------------------------------------------------

def test_rk4_real_limit_is_where_the_stability_polynomial_reaches_one():
    z = -RK4_REAL_LIMIT
    assert abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) == pytest.approx(1.0, abs=1e-12)
    for zz in (z * 0.999, z * 0.5):
        assert abs(1 + zz + zz**2 / 2 + zz**3 / 6 + zz**4 / 24) < 1.0
    zz = z * 1.001
    assert abs(1 + zz + zz**2 / 2 + zz**3 / 6 + zz**4 / 24) > 1.0


def test_a_small_disturbance_decays_at_the_nodes_eigenvalue():
    node = node_with()
    q = 3e-3
    p_bar = node.steady_pressure(q)
    delta = 1e3
    node.reset(p_bar + delta)
    run = node.integrate(0.0, 1e-5, 400, q)
    rate = np.polyfit(run["t"], np.log(run["p"] - p_bar), 1)[0]
    assert rate == pytest.approx(node.eigenvalue(p_bar), rel=2e-3)


def _grows(step, dt, n=400):
    """True if the disturbance has grown after n steps."""
    x0 = step(None, dt)
    x = x0
    for _ in range(n):
        x = step(x, dt)
    return abs(x) > abs(x0)


def test_the_rk4_step_limit_is_where_the_node_goes_unstable():
    # no accumulator, a small line: the relief valve over C_line is stiff
    node = node_with(V0=0.0, C_line=1e-13, p_c=5e7, dp_c=1e6, q_max=1e-2)
    p_bar = node.steady_pressure(0.0)                   # relief passing the whole delivery
    lam, p_at = node.stiffest()
    assert lam == pytest.approx(-1e-8 / 1e-13, rel=1e-9)
    dt_max = node.rk4_step_limit()

    def step(x, dt):
        if x is None:
            node.reset(p_bar + 1e3)
        else:
            node.advance(0.0, dt, 0.0)
        return node.p - p_bar

    assert not _grows(step, 0.98 * dt_max)
    assert _grows(step, 1.02 * dt_max)
    node.check_step(0.98 * dt_max)
    with pytest.raises(ValueError, match=f"≤ {dt_max:.3g} s"):
        node.check_step(1.02 * dt_max)


def test_the_coupled_step_limit_holds_for_the_node_and_its_load_chamber():
    # the node, relief open, feeds one dead-end chamber through a linear conductance g
    # (an orifice's laminar core); both rest at the relief's equilibrium
    node = node_with(V0=0.0, C_line=1e-12, p_c=5e7, dp_c=1e6, q_max=1e-2)
    g, c1 = 3e-8, 2e-12
    p_bar = node.steady_pressure(0.0)
    eig = node.coupled_eigenvalues(p_bar, g, c1)
    assert np.all(eig <= 1e-9)
    # the chamber makes the node stiffer; the range's stiffest is at least this point's
    assert eig.min() < node.eigenvalue(p_bar, g)
    assert node.stiffest(g, c1)[0] <= eig.min() * (1 - 1e-12)
    assert node.rk4_step_limit(g, c1) <= RK4_REAL_LIMIT / -eig.min()
    dt_max = RK4_REAL_LIMIT / -eig.min()
    state = {}

    def rhs(y):
        q = g * (y[0] - y[1])
        return np.array([node.rate(0.0, y[0], q), q / c1])

    def step(x, dt):
        if x is None:
            state["y"] = np.array([p_bar + 1e3, p_bar - 1e3])
        else:
            y = state["y"]
            k1 = rhs(y)
            k2 = rhs(y + 0.5 * dt * k1)
            k3 = rhs(y + 0.5 * dt * k2)
            k4 = rhs(y + dt * k3)
            state["y"] = y + dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        return np.max(np.abs(state["y"] - p_bar))

    assert not _grows(step, 0.98 * dt_max)
    assert _grows(step, 1.02 * dt_max)


# -- bad combinations and the defaults --------------------------------------------------

@pytest.mark.parametrize("kwargs, words", [
    ({"p0": 4.6e6}, "precharge .* relief"),
    ({"p0": 4.5e6}, "precharge .* relief"),
    ({"p0": 4.4e6}, "precharge .* cut-off"),
    ({"C_line": 0.0}, "C_line"), ({"C_line": -1e-11}, "C_line"),
    ({"p_vap": 5e6}, "vapour"), ({"p_vap": -2e5}, "vapour"),
])
def test_supply_node_refuses_contradictions(kwargs, words):
    with pytest.raises(ValueError, match=words):
        node_with(**kwargs)


@pytest.mark.parametrize("key, value, words", [
    ("supply.pump_ripple", 1.5, "must be ≤ 1"),
    ("supply.polytropic_exponent", 2.0, "exponent"),
    ("supply.accumulator_volume", -1e-3, "V_0"),
    ("supply.accumulator_precharge", 4.6e6, "relief"),
    ("supply.line_capacity", 0.0, "C_line"),
    ("source.pulsation_frequency", 0.0, "frequency"),
    ("hydraulics.vapour_pressure", 5e6, "below the relief"),
])
def test_from_config_names_the_key_of_a_bad_value(key, value, words):
    from hydraulics.supply import ParameterError

    with pytest.raises(ParameterError, match=words) as err:
        SupplyNode.from_config(defaults() | {key: value})
    assert err.value.key == key and str(err.value).startswith(f"{key}: ")


def test_no_accumulator_needs_no_precharge_check():
    node = node_with(V0=0.0, p0=9e6)
    assert node.capacity(4e6) == node.C_line


def test_default_supply_reproduces_eq15_for_the_default_ram():
    """MODEL.md §8: mean p_s and its 15 Hz ripple within 5 % of eq. 15 (open loop)."""
    import rammer_mj

    ram = rammer_mj.run_trial(rammer_mj.load_config(overrides={"control.mode": "ram"}))
    t, q = np.asarray(ram["t"]), np.asarray(ram["q_supply"])
    node = SupplyNode.from_config(defaults())
    assert node.pump.q_max > q.max()                    # the flow limit is above the demand
    run = node.integrate(0.0, float(t[1] - t[0]), t.size - 1,
                         lambda tt, _p: float(np.interp(tt, t, q)))
    win = run["t"] >= 0.3 * t[-1]
    tt = run["t"][win]
    w = 2 * math.pi * F_P
    X = np.column_stack([np.ones(tt.size), tt - tt.mean(), np.sin(w * tt), np.cos(w * tt)])
    c, *_ = np.linalg.lstsq(X, run["p"][win], rcond=None)
    assert c[0] == pytest.approx(3.9e6, rel=0.05)
    assert math.hypot(c[2], c[3]) == pytest.approx(0.2e6, rel=0.05)
    assert run["q_relief"].max() == 0.0                 # the relief is a safety valve only
    assert run["p"].min() > node.accumulator.p0         # the accumulator never runs empty
    assert node.rk4_step_limit(1 / math.sqrt(2.2e11 * 5e3), 2e-11) > 1e-4


def test_defaults_are_documented_as_assumed():
    assert {src for *_, src, _doc in PARAMETERS} == {"assumed"}
    assert all(key.startswith("supply.") for key, *_ in PARAMETERS)
