"""Physics checks of the reference's cycle (MODEL.md §7, CYCLE.md), on its own output.

No snapshots and no MuJoCo: every check is an analytic oracle (the band's
energy balance and holding threshold, the retract speed's root, the sealed
chambers of the closed centre, the hydraulic spring's period), a
conservation law (oil), or a rule of CYCLE.md evaluated on the series.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from rammer_mj.config import Config
from rammer_mj.reference import GRAVITY, run_reference

M_S, M_R, K_E, ETA, F, L_RAM = 43.5, 15.0, 7.5e5, 0.3, 0.15, 1.65
D, d = 0.05, 0.045
S1, S2 = math.pi * D * D / 4, math.pi * (D * D - d * d) / 4
R1, R2, B_D, P_CR = 2.2e11, 1.14e12, 1380.0, 5e3


def cfg(**kw) -> Config:
    return Config({k.replace("__", "."): v for k, v in kw.items()})


def events(r, text):
    return [t for t, what in r.extra["events"] if what == text]


def orifice(dp, g):
    """MODEL.md §3's regularised orifice, written out again (g = 1/√R)."""
    return g * dp / (dp * dp + P_CR * P_CR) ** 0.25


def orifice_drop(Q, R):
    """Δp with q(Δp, R) = Q."""
    if Q == 0.0:
        return 0.0
    hi = 2.0 * R * Q * abs(Q) + 10.0 * P_CR * math.copysign(1.0, Q)
    return brentq(lambda dp: orifice(dp, 1 / math.sqrt(R)) - Q, 0.0, hi, xtol=1e-12, rtol=1e-15)


def hermite(t, x, v, t_star):
    """Cubic Hermite interpolation of x (with derivative v) at t_star."""
    n = int(np.searchsorted(t, t_star)) - 1
    dt = t[n + 1] - t[n]
    s = (t_star - t[n]) / dt
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * x[n] + h10 * dt * v[n] + h01 * x[n + 1] + h11 * dt * v[n + 1]


def d5(v, dt):
    """Five-point central derivative at the interior samples [2:-2]."""
    return (-v[4:] + 8 * v[3:-1] - 8 * v[1:-3] + v[:-4]) / (12 * dt)


def weights(j_deg):
    j = math.radians(j_deg)
    return M_S * GRAVITY * math.sin(j), F * M_S * GRAVITY * math.cos(j)


@pytest.fixture(scope="module")
def default_cycles():
    return {motor: run_reference(cfg(motor=motor)) for motor in ("linear", "rotary")}


# -- both motors at the defaults -----------------------------------------------------------

@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_default_cycle_seats_reverses_and_returns(default_cycles, motor):
    r = default_cycles[motor]
    s = r.summary
    assert s["reason"] == "cycle complete" and s["outcome"] == "seated" and s["rammed"]
    assert s["reverse_cause"] == "pressure switch" and s["warnings"] == [] and not s["suspect"]
    assert s["t_engage"] < s["t_ram"] < s["t_reverse"] < s["cycle_time"] < s["t_end"]
    assert s["t_end"] == pytest.approx(s["cycle_time"] + 0.1, abs=1e-12)
    # the band: swaged to s_max, its peak force k_e s_max, the pull it takes η k_e s_max
    assert 5e-3 < s["s_max"] < 30e-3
    assert s["f_band_max"] == pytest.approx(K_E * s["s_max"], rel=1e-9)
    assert s["f_retention"] == pytest.approx(ETA * K_E * s["s_max"], rel=1e-12)
    assert s["retention_margin"] is None                   # j = 0: nothing pulls it out
    assert r["x_shell"][-1] == pytest.approx(L_RAM + s["s_max"], abs=1e-12)
    assert f"{s['s_max'] * 1e3:.1f} mm deep" in s["outcome_detail"]
    # the drive held the shell before the reversal: f_held is the rack force then
    n = int(round(s["t_reverse"] / 1e-4))
    assert s["f_held"] == pytest.approx(r["force_ram"][n], rel=2e-3)
    # stalled against the seated shell: p1 at the switch pressure, p2 with it (regenerative)
    # or drained (rotary): F_RAM ≈ p1 (S1 − S2), or D_m p1 / i
    area = S1 - S2 if motor == "linear" else 3.9e-5 / (2 * math.pi) / 0.022
    assert 0.9 * 3.51e6 * area < s["f_held"] < 1.1 * 4.1e6 * area
    # the whole trial's peaks are at least the ram window's
    assert s["p1_max_cycle"] >= s["p1_max"] and s["p2_max_cycle"] >= s["p2_max"]
    assert s["f_link_max"] == pytest.approx(r["force_link"].max(), rel=1e-4)
    # oil per cycle: the exact integral against the series' trapezoid (issue 8: within 10 %)
    assert s["oil_cycle"] == pytest.approx(np.trapezoid(r["q_supply"], r["t"]), rel=1e-4)
    # the rammer is home: linear on its back stop, rotary within the home position
    if motor == "linear":
        assert r["x_rammer"][-1] == 0.0 and r.extra["impacts"][-1][1] == "back"
    else:
        assert 0.0 < r["x_rammer"][-1] <= 0.15
    late = r["t"] >= s["cycle_time"]
    assert np.all(np.abs(r["v_rammer"][late]) < 1e-3) and np.all(r["v_shell"][late] == 0.0)


@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_distributor_column_follows_the_switches(default_cycles, motor):
    r = default_cycles[motor]
    s, t, words = r.summary, r["t"], r["distributor"]
    t_rev, t_sw = s["t_reverse"], 0.04
    assert set(np.unique(words)) == ({"extend", "switching", "retract"} |
                                     ({"neutral"} if motor == "rotary" else set()))
    assert np.all(words[t < t_rev] == "extend")
    assert np.all(words[(t > t_rev) & (t < t_rev + t_sw)] == "switching")
    after = t > t_rev + t_sw
    if motor == "linear":
        assert np.all(words[after] == "retract")      # it stays in retract at the back stop
    else:
        (t_home,) = events(r, "distributor to neutral")
        assert np.all(words[after & (t < t_home)] == "retract")
        assert np.all(words[t > t_home] == "neutral")
        x_home = hermite(t, r["x_rammer"], r["v_rammer"], t_home)
        assert x_home == pytest.approx(0.15, abs=1e-9)   # the first time x_r ≤ home


def test_ram_mode_is_the_cycle_up_to_the_end_position(default_cycles):
    """control.mode = "ram" is the cycle's trajectory cut at t_ram (CYCLE.md "Modes")."""
    c = default_cycles["linear"]
    r = run_reference(cfg(control__mode="ram"))
    for key in ("t_ram", "v_shell_end", "v_rammer_end", "t_engage"):
        assert r.summary[key] == pytest.approx(c.summary[key], rel=1e-9, abs=1e-12), key
    n = len(r["t"])
    for col in ("x_rammer", "v_rammer", "v_shell", "p1", "p2"):
        np.testing.assert_allclose(r[col], c[col][:n], rtol=1e-7, atol=1e-6)
    assert np.all(r["force_band"] == 0.0) and np.all(r["distributor"] == "extend")
    assert r.summary["outcome"] is None and r.summary["s_max"] is None


# -- the band in the cone (§7a) ------------------------------------------------------------

FLICK = {0.0: 1.5, 45.0: 1.55, 75.0: 1.6}   # reverse_position: the shell flies on free


@pytest.fixture(scope="module")
def flicks():
    return {j: run_reference(cfg(mechanics__elevation_deg=j, control__reverse_position=x,
                                 solver__duration=2.0))
            for j, x in FLICK.items()}


@pytest.mark.parametrize("j", list(FLICK))
def test_free_flight_energy_balance_into_the_cone(flicks, j):
    """½ m v_a² = ½ k_e s_p² + m g (sin j + f cos j) s_p for a free shell (MODEL.md §7a)."""
    r = flicks[j]
    s = r.summary
    assert s["reverse_cause"] == "position switch" and s["t_reverse"] < s["t_ram"]
    assert not s["engaged_at_end"] and s["gap_at_end"] > 1e-4
    (t_stop,) = [t for t in events(r, "shell stops") if t > s["t_ram"]]
    assert not [t for t in events(r, "linkage engages") if s["t_ram"] - 0.1 < t < t_stop]
    G, F_mu = weights(j)
    v_a, s_p = s["v_shell_end"], s["s_max"]
    lhs = 0.5 * M_S * v_a ** 2
    rhs = 0.5 * K_E * s_p ** 2 + (G + F_mu) * s_p
    assert lhs == pytest.approx(rhs, rel=1e-6)
    # and the flick itself: the position switch reverses at x_r = reverse_position
    x = hermite(r["t"], r["x_rammer"], r["v_rammer"], s["t_reverse"])
    assert x == pytest.approx(FLICK[j], abs=1e-9)


@pytest.mark.parametrize("j", [45.0, 75.0])
def test_seated_iff_the_hold_beats_the_weight(flicks, j):
    """Stays seated iff η k_e s_p + f m g cos j ≥ m g sin j (MODEL.md §7a), both sides:
    1e-6 above the critical η it never moves; 1e-6 below it starts out of the cone at once
    (with a net pull of 1e-6 of its weight it would take a minute to come out); 1 % below
    it is out and down the tray within the trial."""
    G, F_mu = weights(j)
    s_p = flicks[j].summary["s_max"]
    eta_crit = (G - F_mu) / (K_E * s_p)
    over = {"mechanics.elevation_deg": j, "control.reverse_position": FLICK[j],
            "solver.duration": 2.0}
    runs = {eps: run_reference(Config({**over, "seating.retention_ratio": eta_crit * (1 + eps)}))
            for eps in (1e-6, -1e-6, -1e-2)}
    for r in runs.values():   # the first swaging does not depend on η
        assert r.summary["s_max"] == pytest.approx(s_p, rel=1e-9)
    held, slips, lost = runs[1e-6], runs[-1e-6], runs[-1e-2]
    (t_stop,) = [t for t in events(held, "shell stops") if t > held.summary["t_ram"]]
    assert held.summary["outcome"] == "seated"
    assert not events(held, "shell starts sliding backward")
    assert np.all(held["x_shell"][held["t"] > t_stop] == L_RAM + s_p)
    assert events(slips, "shell starts sliding backward") == [t_stop]
    assert lost.summary["outcome"] == "fell back"
    assert held.summary["retention_margin"] == pytest.approx(1.0, abs=2e-6)
    assert held.summary["retention_margin"] >= 1.0 > slips.summary["retention_margin"]


@pytest.mark.parametrize("x_flick,side", [(1.478, "fell back"), (1.482, "seated")])
def test_default_threshold_at_75_degrees(x_flick, side):
    """MODEL.md §7a's calibration: at 75° a free shell slower than ≈ 0.297 m/s falls back
    (issue 8: below ≈ 0.25 it does), one faster stays (above ≈ 0.32 it does)."""
    G, F_mu = weights(75.0)
    s_crit = (G - F_mu) / (ETA * K_E)
    v_crit = math.sqrt((K_E * s_crit ** 2 + 2 * (G + F_mu) * s_crit) / M_S)
    assert v_crit == pytest.approx(0.297, abs=1e-3)
    r = run_reference(cfg(mechanics__elevation_deg=75.0, control__reverse_position=x_flick,
                          solver__duration=2.0))
    s = r.summary
    assert not s["engaged_at_end"]
    if side == "fell back":
        assert 0.2 < s["v_shell_end"] < 0.25 and s["outcome"] == "fell back"
    else:
        assert 0.32 < s["v_shell_end"] < 0.4 and s["outcome"] == "seated"


def test_pulled_out_against_the_hold_then_down_the_tray():
    """A weak band at 75°: the shell slides out with F_b = −η k_e s_p (CYCLE.md), then
    down the tray with friction alone, and ends on the retainer: fell back."""
    r = run_reference(cfg(mechanics__elevation_deg=75.0, seating__retention_ratio=0.03))
    s = r.summary
    assert s["reason"] == "cycle complete" and s["outcome"] == "fell back"
    (t_out,) = events(r, "shell leaves the cone")
    assert f"at {t_out:.2f} s" in s["outcome_detail"]
    G, F_mu = weights(75.0)
    hold = 0.03 * K_E * s["s_max"]
    t, dt = r["t"][2:-2], 1e-4
    a = d5(r["v_shell"], dt)
    ev = np.array([e for e, _ in r.extra["events"]])
    clear = np.min(np.abs(t[:, None] - ev[None, :]), axis=1) > 3 * dt
    v, x, free = r["v_shell"][2:-2], r["x_shell"][2:-2], r["force_link"][2:-2] == 0.0
    in_cone = clear & free & (v < 0) & (x > L_RAM)
    on_tray = clear & free & (v < 0) & (x < L_RAM)
    assert in_cone.sum() >= 3 and on_tray.sum() > 100
    np.testing.assert_allclose(M_S * a[in_cone], -G + F_mu + hold, rtol=1e-6)
    np.testing.assert_allclose(M_S * a[on_tray], -G + F_mu, rtol=1e-6)
    assert r["x_shell"][-1] <= L_RAM and np.all(r["x_shell"] >= 0.0)
    assert r["force_band"][-1] == 0.0


def test_no_zeno_loop_in_the_band_stick_slip_with_the_pulsating_source():
    """A soft cone pushed by a strong pulsating drive: the band swages a little at every
    pulse (stick, slip, stick …) — a few events per pulse, no loop — and while it sticks
    the net push stays within the holding set (≤ k_e s_p + f m g cos j)."""
    r = run_reference(cfg(source__pressure_amplitude=1.5e6, control__reverse_delay=1.0,
                          control__hold_timeout=2.0, seating__engraving_stiffness=2e5,
                          linear__stroke=1.9, solver__duration=1.6))
    slips = events(r, "shell starts sliding forward")
    stops = events(r, "shell stops")
    assert len([t for t in slips if t > r.summary["t_ram"]]) >= 8
    assert r.extra["segments"] < 40 * 15 * 1.6   # a handful of switches per 15 Hz pulse
    _, F_mu = weights(0.0)
    t = r["t"]
    for a, b in zip(stops, [*slips[1:], np.inf][:len(stops)], strict=False):
        stuck = (t > a + 1e-4) & (t < b - 1e-4)
        if stuck.sum() < 3:
            continue
        s_p = r["x_shell"][stuck][0] - L_RAM
        assert np.all(r["v_shell"][stuck] == 0.0)
        assert np.all(r["force_link"][stuck] <= 2e5 * s_p + F_mu + 1e-6)
    assert np.all(np.diff(r["x_shell"]) >= -1e-15)   # it never backs out while pushed


# -- the return stroke (§7c) ---------------------------------------------------------------

@pytest.mark.parametrize("j", [0.0, 30.0])
def test_steady_linear_retract_speed_is_the_analytic_root(j):
    """Retract (§7c): source → rod side through R2, cap side → tank through R1.  Steady:
    S2 u = q(p_G − p2, R2), S1 u = q(p1, R1), p2 S2 − p1 S1 = b_D u − w m_r g sin j."""
    r = run_reference(cfg(source__pressure_amplitude=0.0, mechanics__elevation_deg=j))
    s = r.summary
    p_G, W = 3.9e6, M_R * GRAVITY * math.sin(math.radians(j))

    def excess(u):
        p1 = orifice_drop(S1 * u, R1)
        p2 = p_G - orifice_drop(S2 * u, R2)
        return p2 * S2 - p1 * S1 - B_D * u + W

    u = brentq(excess, 0.1, 2.0, xtol=1e-14)
    a = R1 * S1 ** 3 + R2 * S2 ** 3               # the paper's √ law, no laminar core
    u_sqrt = (-B_D + math.sqrt(B_D ** 2 + 4 * a * (p_G * S2 + W))) / (2 * a)
    mid = (r["t"] > s["t_reverse"] + 0.3) & (r["x_rammer"] > 0.3) & (r["x_rammer"] < 1.3)
    assert mid.sum() > 10000
    v = r["v_rammer"][mid]
    np.testing.assert_allclose(v, -u, rtol=1e-7)
    np.testing.assert_allclose(v, -u_sqrt, rtol=5e-4)
    if j == 0.0:
        assert u == pytest.approx(0.60, abs=0.01)     # MODEL.md §5: "about 0.6 m/s"
    np.testing.assert_allclose(r["q_supply"][mid], S2 * u, rtol=1e-7)


def test_switching_ramp_and_supply_flow_of_the_linear_motor(default_cycles):
    """CYCLE.md: over switch_time the extend conductances fall linearly to 0 and the
    retract ones rise from 0; q_supply is the sum of the source's paths."""
    r = default_cycles["linear"]
    t, p1, p2 = r["t"], r["p1"], r["p2"]
    t_rev = r.summary["t_reverse"]
    g1, g2 = 1 / math.sqrt(R1), 1 / math.sqrt(R2)
    tau = np.clip((t - t_rev) / 0.04, 0.0, 1.0)
    p_G = 3.9e6 + 0.2e6 * np.sin(2 * math.pi * 15.0 * t)
    expect = orifice(p_G - p1, g1 * (1 - tau)) + orifice(p_G - p2, g2 * tau)
    np.testing.assert_allclose(r["q_supply"], expect, rtol=1e-9, atol=1e-15)
    assert np.any((tau > 0.2) & (tau < 0.8))


def test_oil_is_conserved_over_the_linear_cycle():
    """∫ q_supply dt − ∫ q_tank dt = the chambers' volume change + ∫ (C1 dp1 + C2 dp2)."""
    dt = 2e-5
    r = run_reference(cfg(source__pressure_amplitude=0.0), sample_dt=dt)
    s = r.summary
    assert not s["cavitation"] and s["reason"] == "cycle complete"
    t, x, p1, p2 = r["t"], r["x_rammer"], r["p1"], r["p2"]
    tau = np.clip((t - s["t_reverse"]) / 0.04, 0.0, 1.0)
    q_tank = orifice(p1, tau / math.sqrt(R1))           # cap side → tank, 0 in extend
    b_L, h = 6.8e-10, 1.747
    xm = 0.5 * (x[1:] + x[:-1])
    C1, C2 = 2e-11 + b_L * S1 * xm, 2e-12 + b_L * S2 * (h - xm)
    stored = np.concatenate(([0.0], np.cumsum(C1 * np.diff(p1) + C2 * np.diff(p2))))
    dV = (S1 - S2) * (x - x[0])
    cum = lambda q: np.concatenate(([0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * dt)))  # noqa: E731
    balance = cum(r["q_supply"]) - cum(q_tank) - dV - stored
    supply = cum(r["q_supply"])[-1]
    assert stored.max() > 5e-3 * supply                  # compressibility matters here
    assert np.max(np.abs(balance)) < 1e-6 * supply
    assert s["oil_cycle"] == pytest.approx(supply, rel=1e-6)


def test_rotary_neutral_seals_the_chambers_and_brakes_the_motor(default_cycles):
    """Closed centre (§7c): C1 Δp1 = −D_m Δφ and C2 Δp2 = +D_m Δφ while both are free; the
    motor oscillates on that hydraulic spring, k = D_m² (1/C1 + 1/C2), damped by b_DM, and
    never reaches the back stop (issue 8: no impact faster than 0.1 m/s)."""
    r = default_cycles["rotary"]
    (t_home,) = events(r, "distributor to neutral")
    (t_closed,) = events(r, "distributor closed (neutral)")
    assert t_closed == pytest.approx(t_home + 0.04, abs=1e-12)
    assert not [imp for imp in r.extra["impacts"] if imp[1] == "back" and imp[2] > 0.1]
    assert r["x_rammer"][r["t"] > t_home].min() > 0.0
    D_m, C1, C2, I_M = 3.9e-5 / (2 * math.pi), 8e-12, 6e-12, 1e-3 + M_R * 0.022 ** 2
    t = r["t"]
    held = [e for e, what in r.extra["events"] if "vapour" in what and e > t_closed]
    assert not held
    sealed = t > t_closed + 1e-4
    k0 = np.argmax(sealed)
    dphi = r["phi"][sealed] - r["phi"][k0]
    np.testing.assert_allclose(C1 * (r["p1"][sealed] - r["p1"][k0]), -D_m * dphi,
                               atol=1e-9 * D_m)
    np.testing.assert_allclose(C2 * (r["p2"][sealed] - r["p2"][k0]), D_m * dphi,
                               atol=1e-9 * D_m)
    assert np.all(r["q_supply"][sealed] == 0.0)
    # the damped period of the hydraulic spring, from the zero crossings of ω
    k = D_m ** 2 * (1 / C1 + 1 / C2)
    zeta = 0.04 / (2 * math.sqrt(k * I_M))
    period = 2 * math.pi / (math.sqrt(k / I_M) * math.sqrt(1 - zeta ** 2))
    w = r["omega"]
    idx = np.flatnonzero(sealed[:-1] & (w[:-1] < 0) & (w[1:] >= 0))
    crossings = t[idx] - w[idx] * (t[idx + 1] - t[idx]) / (w[idx + 1] - w[idx])
    assert len(crossings) >= 6
    assert np.diff(crossings)[1:].mean() == pytest.approx(period, rel=1e-3)


# -- control (§7b) --------------------------------------------------------------------------

def test_pressure_switch_reverses_after_its_delay(default_cycles):
    r = default_cycles["linear"]
    s = r.summary
    t_up = events(r, "p1 reaches the switch pressure: delay starts")[-1]
    assert s["t_reverse"] == pytest.approx(t_up + 0.02, abs=1e-12)
    t = r["t"]
    window = (t > t_up) & (t <= s["t_reverse"])
    assert np.all(r["p1"][window] >= 3.51e6)
    (t_arm,) = events(r, "switch armed")
    assert hermite(t, r["x_rammer"], r["v_rammer"], t_arm) == pytest.approx(0.8, abs=1e-9)
    assert t_arm < t_up


def test_pressure_switch_delay_restarts_at_every_dip_then_the_timeout():
    """p_rev at the source's mean: p1 crosses it every half-period (33 ms) of the 15 Hz
    ripple, a 40 ms delay never runs out, and the timeout reverses."""
    r = run_reference(cfg(control__reverse_pressure=3.9e6, control__reverse_delay=0.04,
                          solver__duration=2.5))
    s = r.summary
    starts = events(r, "p1 reaches the switch pressure: delay starts")
    stops = events(r, "p1 falls below the switch pressure: delay cancelled")
    assert len(starts) >= 6 and len(stops) == len(starts)
    for a, b in zip(starts, stops, strict=False):
        assert 0.0 < b - a < 0.04
    (t_arm,) = events(r, "switch armed")
    assert s["reverse_cause"] == "timeout"
    assert s["t_reverse"] == pytest.approx(t_arm + 1.0, abs=1e-12)


def test_stalled_rule_in_ram_mode_and_none_once_armed():
    """CYCLE.md: stalled when no 1 mm of progress for 0.5 s — in ram mode always, in cycle
    mode only before arming (then the timeout reverses)."""
    over = {"mechanics.elevation_deg": 75.0, "source.pressure_mean": 1e5,
            "source.pressure_amplitude": 0.0, "control.arm_position": 0.005,
            "control.reverse_pressure": 2e5, "solver.duration": 4.0}
    ram = run_reference(Config({**over, "control.mode": "ram"}))
    assert ram.summary["reason"] == "stalled"
    t, x = ram["t"], ram["x_rammer"]
    # the last first passage of x_r through a whole millimetre (x_s never moves)
    assert np.all(ram["x_shell"] == 0.0)
    levels = np.floor(np.maximum.accumulate(x) / 1e-3 + 1e-9)
    t_mark = t[np.flatnonzero(np.diff(levels) > 0)[-1] + 1]
    assert ram.summary["t_end"] == pytest.approx(t_mark + 0.5, abs=1.5e-4)
    cyc = run_reference(Config(over))
    s = cyc.summary
    assert s["reason"] == "cycle complete" and s["outcome"] == "not rammed"
    assert s["reverse_cause"] == "timeout" and s["t_ram"] is None and s["s_max"] is None
    (t_arm,) = events(cyc, "switch armed")
    assert s["t_reverse"] == pytest.approx(t_arm + 1.0, abs=1e-12)
    assert "short of the end position" in s["outcome_detail"]


def test_duration_exceeded_says_so_and_judges_the_final_state():
    r = run_reference(cfg(solver__duration=1.5))
    s = r.summary
    assert s["reason"] == "duration exceeded" and s["outcome"] == "seated"
    assert s["cycle_time"] is None and s["suspect"]
    (w,) = s["warnings"]
    assert "did not complete within solver.duration = 1.5 s" in w and "mm into the cone" in w
