"""The whole cycle in the MuJoCo trial (MODEL.md §7, CYCLE.md): seating, reversal, return.

Physics checks: the band's energy balance and holding condition (§7a oracles), the
default calibration at 75°, the control's switches (§7b), the return stroke and the
neutral brake (§7c), the outcome figures (§7d), and the ram mode that stays the
paper's ram bit for bit.
"""

import math

import numpy as np
import pytest

from rammer_mj import load_config, run_trial
from rammer_mj.model import GRAVITY

M_S, F, K_E, ETA = 43.5, 0.15, 7.5e5, 0.3     # the defaults (MODEL.md §5, §7a)


def _trial(**over):
    return run_trial(load_config(overrides={k.replace("__", "."): v for k, v in over.items()}))


def energy_depth(v_a, j_deg, m=M_S, f=F, k_e=K_E):
    """§7a: ½ m v_a² = ½ k_e s² + m g (sin j + f cos j) s, solved for s."""
    j = math.radians(j_deg)
    b = m * GRAVITY * (math.sin(j) + f * math.cos(j))
    return (-b + math.sqrt(b * b + k_e * m * v_a * v_a)) / k_e


def holds(s_p, j_deg, m=M_S, f=F, k_e=K_E, eta=ETA):
    """§7a: seated iff η k_e s_p + f m g cos j ≥ m g sin j."""
    j = math.radians(j_deg)
    return eta * k_e * s_p + f * m * GRAVITY * math.cos(j) >= m * GRAVITY * math.sin(j)


def threshold_velocity(j_deg, m=M_S, f=F, k_e=K_E, eta=ETA):
    """The arrival velocity whose energy-balance depth just holds the shell."""
    j = math.radians(j_deg)
    s = m * GRAVITY * (math.sin(j) - f * math.cos(j)) / (eta * k_e)
    return math.sqrt((k_e * s * s + 2 * m * GRAVITY * (math.sin(j) + f * math.cos(j)) * s) / m)


# ------------------------------------------------------------------ §7a oracles

@pytest.mark.parametrize("elevation, flick", [(0.0, 1.2), (45.0, 1.45), (75.0, 1.5)])
def test_a_free_shell_stops_at_the_energy_balance_depth(elevation, flick):
    """Flick ramming: the shell flies free into the cone and stops where its kinetic
    energy is spent on the band's hardening and on weight and friction.  The contract
    asks 1 %; the mid-step plastic set gives 0.01 %, and a plain one-step-late s_p would
    be 0.5 % off, so the test holds it to 0.1 %."""
    r = _trial(mechanics__elevation_deg=elevation, control__reverse_position=flick)
    s = r.summary
    assert s["reverse_cause"] == "position switch" and s["rammed"]
    assert s["engaged_at_end"] is False and s["gap_at_end"] > 0.05     # really free
    s_star = energy_depth(s["v_shell_end"], elevation)
    assert s["s_max"] == pytest.approx(s_star, rel=1e-3)
    assert s["f_retention"] == pytest.approx(ETA * K_E * s["s_max"], rel=1e-12)
    # plastic flow: while it went in, the band pushed back with k_e s over each step,
    # s taken at the step's middle (the series holds the step's start and its force)
    x, v, fb = r["x_shell"], r["v_shell"], r["force_band"]
    going_in = (x > r.config["mechanics.ram_length"] + 2e-4) & (v > 0.01)
    s_mid = x[going_in] - r.config["mechanics.ram_length"] + 0.5 * 1e-4 * v[going_in]
    assert going_in.sum() > 20
    assert fb[going_in] == pytest.approx(K_E * s_mid, rel=1e-3)
    assert s["outcome"] == ("seated" if holds(s["s_max"], elevation) else "fell back")


def _probe(elevation, flick):
    """The free shell's path after the flick, on a tray long enough not to reach the cone:
    its velocity as a function of position.  Up to L_ram nothing depends on L_ram, so this
    gives the arrival velocity for any end position on that path."""
    r = _trial(mechanics__elevation_deg=elevation, control__reverse_position=flick,
               mechanics__ram_length=1.727, solver__duration=2.0)
    t_rev = r.summary["t_reverse"]
    free = (r["t"] > t_rev) & (r["force_link"] == 0.0) & (r["v_shell"] > 0.05) & \
        (r["x_shell"] < 1.727)
    x, v = r["x_shell"][free], r["v_shell"][free]
    order = np.argsort(v)               # v falls monotonically in free flight
    return lambda v_a: float(np.interp(v_a, v[order], x[order]))


def _arrive(elevation, flick, L):
    r = _trial(mechanics__elevation_deg=elevation, control__reverse_position=flick,
               mechanics__ram_length=L)
    return r.summary


@pytest.mark.parametrize("elevation, flick", [(45.0, 1.45), (75.0, 1.48)])
def test_seated_iff_the_band_holds_and_the_outcome_flips_at_the_threshold(elevation, flick):
    """Either side of the holding condition the outcome is the oracle's, and between
    seated and fell back lies a narrow band of arrival velocity around the threshold."""
    x_at = _probe(elevation, flick)
    v_th = threshold_velocity(elevation)
    for ratio in (0.8, 0.95, 1.05, 1.25):
        s = _arrive(elevation, flick, x_at(ratio * v_th))
        assert s["v_shell_end"] == pytest.approx(ratio * v_th, rel=0.01)
        assert holds(s["s_max"], elevation) == (ratio > 1)
        assert s["outcome"] == ("seated" if ratio > 1 else "fell back"), s["outcome_detail"]
        assert s["reason"] == "cycle complete"
    # bisection on the end position between 0.95 v_th and 1.05 v_th
    lo, hi = x_at(1.05 * v_th), x_at(0.95 * v_th)         # seated at lo, fell back at hi
    v_seated, v_fell = 1.05 * v_th, 0.95 * v_th
    for _ in range(5):
        mid = 0.5 * (lo + hi)
        s = _arrive(elevation, flick, mid)
        if s["outcome"] == "seated":
            lo, v_seated = mid, s["v_shell_end"]
        else:
            hi, v_fell = mid, s["v_shell_end"]
    assert v_fell < v_seated
    assert v_fell / v_th > 0.99 and v_seated / v_th < 1.01


def test_the_default_calibration_at_75_degrees():
    """MODEL.md §7a: at 75° a free shell arriving at 0.25 m/s falls back, one at 0.32 m/s
    stays (threshold ≈ 0.297 m/s, Table 1's lowest ramming velocity)."""
    assert threshold_velocity(75.0) == pytest.approx(0.297, abs=0.001)
    x_at = _probe(75.0, 1.48)
    slow = _arrive(75.0, 1.48, x_at(0.25))
    fast = _arrive(75.0, 1.48, x_at(0.32))
    assert slow["v_shell_end"] == pytest.approx(0.25, abs=0.005)
    assert fast["v_shell_end"] == pytest.approx(0.32, abs=0.005)
    assert slow["outcome"] == "fell back" and "fell back out of the cone" in slow["outcome_detail"]
    assert fast["outcome"] == "seated"
    assert fast["retention_margin"] > 1 > slow["retention_margin"]


# ------------------------------------------------------------------ the default cycles

@pytest.fixture(scope="module")
def cycles():
    out = {}
    for motor in ("linear", "rotary"):
        for j in (0.0, 70.0):
            out[motor, j] = _trial(motor=motor, mechanics__elevation_deg=j)
    return out


def _runs(words):
    """The distributor's positions in order, each once."""
    keep = np.r_[True, words[1:] != words[:-1]]
    return list(words[keep])


@pytest.mark.parametrize("motor", ["linear", "rotary"])
@pytest.mark.parametrize("j", [0.0, 70.0])
def test_default_cycle_seats_reverses_on_pressure_and_returns(cycles, motor, j):
    r = cycles[motor, j]
    s, cfg, t = r.summary, r.config, r["t"]
    dt = cfg["solver.timestep"]
    assert s["reason"] == "cycle complete" and not s["suspect"], s["warnings"]
    assert s["outcome"] == "seated" and s["verdict"] == "within"
    assert s["reverse_cause"] == "pressure switch"
    # the pressure switch: p1 stayed at or above the setting for the delay, just before
    p_rev, delay = cfg["control.reverse_pressure"], cfg["control.reverse_delay"]
    k_rev = int(round(s["t_reverse"] / dt))
    k_up = int(np.nonzero(r["p1"][:k_rev] < p_rev)[0][-1]) + 1      # last crossing upward
    assert np.all(r["p1"][k_up:k_rev] >= p_rev)
    assert t[k_rev] - t[k_up] == pytest.approx(delay, abs=2.5 * dt)
    assert r["x_rammer"][k_up] > cfg["control.arm_position"]         # armed by then
    # the shell stays seated after the rammer has left it
    L = cfg["mechanics.ram_length"]
    after = t > s["t_reverse"] + 0.2
    assert np.all(r["x_shell"][after] > L + s["s_max"] - 1e-4)
    assert np.all(r["force_link"][after] == 0.0)
    assert s["f_retention"] == pytest.approx(ETA * K_E * s["s_max"])
    if j > 0:
        jr = math.radians(j)
        margin = (s["f_retention"] + F * M_S * GRAVITY * math.cos(jr)) / \
            (M_S * GRAVITY * math.sin(jr))
        assert s["retention_margin"] == pytest.approx(margin) and margin > 1
    else:
        assert s["retention_margin"] is None
    # the distributor's course and the switching time
    words = r["distributor"]
    expect = ["extend", "switching", "retract"] + (["neutral"] if motor == "rotary" else [])
    assert _runs(words) == expect
    sw = t[words == "switching"]
    assert sw[0] == pytest.approx(s["t_reverse"]) and \
        sw[-1] + dt - sw[0] == pytest.approx(cfg["control.switch_time"], abs=1.5 * dt)
    # home and at rest at the end, from cycle_time on
    end = t >= s["cycle_time"]
    home = 1e-3 if motor == "linear" else cfg["control.home_position"]
    assert np.all(r["x_rammer"][end] <= home)
    # at rest, or pressed into its back stop (MuJoCo's soft stop gives back its 0.1 mm of
    # penetration over ~20 ms, which is no motion of the rammer)
    on_stop = r["x_rammer"][end] <= 0.0
    assert np.all((np.abs(r["v_rammer"][end]) < 1e-3) | on_stop)
    assert np.all(np.abs(r["v_shell"][end]) < 1e-3)
    if motor == "linear":   # the rammer stopped on its stop at 0.6 m/s: it is there at once
        assert on_stop[0] and np.all(on_stop)
    assert s["t_end"] == pytest.approx(s["cycle_time"] + 0.1, abs=2 * dt)
    # peaks over the cycle cover the ram's
    assert s["p1_max_cycle"] >= s["p1_max"] and s["p2_max_cycle"] >= s["p2_max"]
    assert s["f_link_max"] == pytest.approx(r["force_link"].max())
    assert s["f_band_max"] == pytest.approx(r["force_band"].max()) and \
        s["f_band_max"] >= K_E * s["s_max"] * 0.97


def _retract_root(cfg, j_deg):
    """§7c, linear: (p_G − R2 S2² v²) S2 − R1 S1³ v² + w m_r g sin j = b_D v."""
    D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
    S1, S2 = math.pi * D * D / 4, math.pi * (D * D - d * d) / 4
    a = cfg["linear.R1"] * S1**3 + cfg["linear.R2"] * S2**3
    b = cfg["linear.damping"]
    c = cfg["source.pressure_mean"] * S2 + \
        cfg["mechanics.rammer_mass"] * GRAVITY * math.sin(math.radians(j_deg))
    return (-b + math.sqrt(b * b + 4 * a * c)) / (2 * a)


@pytest.mark.parametrize("j", [0.0, 70.0])
def test_linear_return_speed_cycle_time_oil_and_held_thrust(cycles, j):
    r = cycles["linear", j]
    s, cfg, t = r.summary, r.config, r["t"]
    steady = (r["distributor"] == "retract") & (r["x_rammer"] > 0.2) & (r["x_rammer"] < 1.4)
    v_ret = -float(np.mean(r["v_rammer"][steady]))
    assert v_ret == pytest.approx(_retract_root(cfg, j), rel=0.02)
    if j == 0:
        assert v_ret == pytest.approx(0.60, abs=0.01)               # MODEL.md §5
    # the cycle: reversal, the switch, the stroke back at that speed, and at rest
    x_top = float(r["x_rammer"].max())
    t_back = s["t_reverse"] + cfg["control.switch_time"] + x_top / v_ret
    assert s["cycle_time"] == pytest.approx(t_back, abs=0.15)
    # rammer on its back stop: it came in at the return speed (no neutral on this drive)
    k = int(np.nonzero((r["x_rammer"] < 1e-3) & (t > s["t_reverse"]))[0][0])
    assert -r["v_rammer"][k - 5] == pytest.approx(v_ret, rel=0.1)
    # oil: the summary's integral against the series, and against the displacement
    # (extend: the rod's cross-section, regenerative; retract: the annulus)
    q = np.trapezoid(r["q_supply"], t)
    assert s["oil_cycle"] == pytest.approx(q, rel=0.10)
    D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
    swept = (math.pi * d * d / 4 + math.pi * (D * D - d * d) / 4) * x_top
    assert s["oil_cycle"] == pytest.approx(swept, rel=0.05)
    # held thrust: the stalled regenerative piston, p_G on the rod's cross-section
    assert s["f_held"] == pytest.approx(cfg["source.pressure_mean"] * math.pi * d * d / 4, rel=0.06)
    assert s["t_reverse"] < s["cycle_time"] < cfg["solver.duration"]


@pytest.mark.parametrize("j", [0.0, 70.0])
def test_rotary_neutral_brakes_the_motor_before_its_back_stop(cycles, j):
    """Closed centre from home_position on: the trapped oil stops the rammer short of its
    back stop, so it never strikes it (let alone faster than 0.1 m/s)."""
    r = cycles["rotary", j]
    s, cfg, t = r.summary, r.config, r["t"]
    words = r["distributor"]
    k_n = int(np.nonzero(words == "neutral")[0][0])
    x_home = cfg["control.home_position"]
    # neutral from the crossing of the home position, inside the step before sample k_n
    assert r["x_rammer"][k_n] <= x_home < r["x_rammer"][k_n - 1]
    assert r["v_rammer"][k_n] < -1.5                                   # came in fast
    after = slice(k_n, None)
    touch = np.nonzero(r["x_rammer"][after] <= 1e-4)[0]
    impact = 0.0 if touch.size == 0 else -float(r["v_rammer"][after][touch[0]])
    assert impact < 0.1
    assert r["x_rammer"][after].min() > 0.01                          # a clear stop short
    # the braking is hydraulic: the chamber that drains builds up pressure
    assert r["p1"][after].max() > cfg["source.pressure_mean"]
    # oil over the cycle: the supply's integral; the rotary's thrust is a fraction
    assert s["oil_cycle"] == pytest.approx(np.trapezoid(r["q_supply"], t), rel=0.10)
    Dm, i = cfg["rotary.displacement"] / (2 * math.pi), cfg["rotary.pinion_radius"]
    assert s["f_held"] == pytest.approx(Dm * cfg["source.pressure_mean"] / i, rel=0.1)
    assert s["cycle_time"] < cfg["solver.duration"]


# ------------------------------------------------------------------ the switches

def test_position_switch_reverses_at_the_flick_position():
    r = _trial(control__reverse_position=1.3, solver__duration=1.5)
    s = r.summary
    dt = r.config["solver.timestep"]
    k = int(round(s["t_reverse"] / dt))
    # decided at the step boundary where x_r first reached 1.3 m, made at the next one
    assert r["x_rammer"][k - 1] >= 1.3 > r["x_rammer"][k - 2]
    assert s["reverse_cause"] == "position switch"


def test_timeout_reverses_when_the_pressure_never_holds():
    """A switch set so high that p1 never stays above it for the delay: the timeout
    reverses hold_timeout after arming."""
    r = _trial(control__reverse_pressure=4.05e6, control__hold_timeout=0.7)
    s, cfg = r.summary, r.config
    dt = cfg["solver.timestep"]
    x = r["x_rammer"]
    k = int(np.nonzero(x >= cfg["control.arm_position"])[0][0])
    t_arm = r["t"][k - 1] + dt * (cfg["control.arm_position"] - x[k - 1]) / (x[k] - x[k - 1])
    assert s["reverse_cause"] == "timeout"
    assert s["t_reverse"] == pytest.approx(t_arm + 0.7, abs=1.5 * dt)
    assert s["outcome"] == "seated" and s["reason"] == "cycle complete"


def test_nothing_reverses_before_arming_and_an_unarmed_stall_is_stalled():
    """Arming beyond where the rammer gets: no reversal, and (not armed) the stalled rule."""
    r = _trial(mechanics__elevation_deg=75.0, source__pressure_mean=1.5e6,
               source__pressure_amplitude=0.0, motor="rotary", solver__duration=2.0)
    s = r.summary
    assert r["x_rammer"].max() < r.config["control.arm_position"]
    assert s["t_reverse"] is None and s["reverse_cause"] is None
    assert s["reason"] == "stalled" and s["outcome"] == "not rammed"
    assert "short of the end position" in s["outcome_detail"]
    assert set(r["distributor"]) == {"extend"}


@pytest.mark.parametrize("mode", ["ram", "cycle"])
def test_a_lightly_damped_ram_that_never_moves_the_shell_is_stalled(mode):
    """Issue 8's audit case: the rotary rammer engages and oscillates against a shell it
    cannot move; no forward progress for STALL_WINDOW ends it 'stalled', long before
    solver.duration, although the speeds never settle below 1e-4 m/s."""
    from rammer_mj.simulation import STALL_WINDOW

    r = _trial(motor="rotary", source__pressure_mean=1.5e5, source__pressure_amplitude=0.0,
               rotary__damping=0.002, control__mode=mode, solver__duration=3.0)
    s = r.summary
    assert s["t_engage"] is not None and s["reason"] == "stalled"
    assert s["t_end"] < 2.0
    late = r["t"] > s["t_end"] - STALL_WINDOW
    assert np.abs(r["v_rammer"][late]).max() > 1e-4                  # still oscillating
    assert np.ptp(r["x_shell"][late]) < 1e-3 and np.ptp(r["x_rammer"][late]) < 2e-3


# ------------------------------------------------------------------ ram mode

@pytest.mark.parametrize("over", [{}, {"motor": "rotary"}, {"mechanics.elevation_deg": 60.0,
                                                            "mechanics.linkage_damping": 500.0}])
def test_a_cycle_up_to_the_end_position_is_the_ram_bit_for_bit(over):
    ram = run_trial(load_config(overrides={**over, "control.mode": "ram"}))
    cyc = run_trial(load_config(overrides=over))
    n = len(ram["t"])
    assert cyc.summary["t_reverse"] > ram.summary["t_ram"]
    for col in ram.series:
        assert np.array_equal(ram[col], cyc[col][:n]), col
    for key in ("t_ram", "v_shell_end", "v_rammer_end", "t_engage", "p1_max", "p2_max",
                "p1_mean_steady", "p2_mean_steady", "q_supply_mean", "v_shell_max", "verdict",
                "engaged_at_end", "gap_at_end"):
        assert ram.summary[key] == cyc.summary[key], key


def test_ram_mode_has_no_band_no_reversal_and_none_for_the_cycle_keys():
    r = _trial(control__mode="ram")
    s = r.summary
    assert s["reason"] == "end position reached" and s["rammed"]
    for key in ("outcome", "outcome_detail", "s_max", "f_band_max", "f_retention",
                "retention_margin", "t_reverse", "reverse_cause", "f_held", "cycle_time"):
        assert s[key] is None, key
    assert np.all(r["force_band"] == 0.0) and set(r["distributor"]) == {"extend"}
    assert s["oil_cycle"] == pytest.approx(np.trapezoid(r["q_supply"], r["t"]), rel=0.02)
    assert s["engaged_at_end"] is True and s["gap_at_end"] == 0.0
    assert s["table1_band"] == [0.3, 3.0] and s["suspect"] is False


# ------------------------------------------------------------------ the ram's own result

def test_gap_at_the_end_position_when_the_shell_coasts_ahead():
    """A soft, rough linkage: the shell reaches the end position ahead of the rammer head."""
    r = _trial(mechanics__linkage_stiffness=5e4, mechanics__tray_friction=0.25,
               control__mode="ram")
    s = r.summary
    assert s["engaged_at_end"] is False
    # the gap at t_ram from the last samples: head face δx behind the rammer's x_r
    gap = r["x_shell"][-1] - r["x_rammer"][-1] + r.config["mechanics.clearance"]
    assert s["gap_at_end"] == pytest.approx(gap, abs=3e-4) and s["gap_at_end"] > 0.005


def test_peak_above_table1_is_reported_even_when_the_end_velocity_is_inside():
    """A separate-loading charge (Table 1: at most 1–1.4 m/s): the flick reaches 3 m/s,
    the end velocity is inside the band; a warning says so and the run is suspect."""
    r = _trial(mechanics__linkage_stiffness=5e4, mechanics__tray_friction=0.25,
               ammunition__kind="charge", control__mode="ram")
    s = r.summary
    assert s["v_shell_end"] <= 1.4 < s["v_shell_max"]
    assert any(w.startswith(f"peak shell velocity {s['v_shell_max']:.2f} m/s") and "1.4 m/s" in w
               for w in s["warnings"])
    assert s["suspect"] and s["table1_band"] == [0.3, 1.4]
    clean = _trial(control__mode="ram").summary
    assert not any("peak shell velocity" in w for w in clean["warnings"])


@pytest.mark.parametrize("mode, needle", [("ram", "the shell got to"),
                                          ("cycle", "did not complete")])
def test_duration_exceeded_says_where_and_what_to_raise(mode, needle):
    r = _trial(control__mode=mode, solver__duration=0.5 if mode == "ram" else 1.5)
    s = r.summary
    assert s["reason"] == "duration exceeded" and s["suspect"]
    w = [w for w in s["warnings"] if needle in w]
    assert len(w) == 1 and "raise solver.duration" in w[0] and " mm" in w[0]
    if mode == "cycle":       # rammed and seated, judged on the final state
        assert s["outcome"] == "seated" and s["cycle_time"] is None
