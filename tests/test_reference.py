"""Physics checks of the independent reference solution (rammer_mj.reference).

No snapshots: every check is a line of MODEL.md (§2 mechanics, §3 hydraulics)
or an analytic steady state, evaluated on the reference's own output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import rammer_mj.reference.chain as chain
from rammer_mj.config import Config
from rammer_mj.reference import GRAVITY, ReferenceSolverError, run_reference
from rammer_mj.results import COLUMNS


def cfg(**kw) -> Config:
    """A ram-mode configuration (the paper's scope: the trial ends at the end position)."""
    return Config({"control.mode": "ram", **{k.replace("__", "."): v for k, v in kw.items()}})


@pytest.fixture(scope="module")
def default_runs():
    return {motor: run_reference(cfg(motor=motor)) for motor in ("linear", "rotary")}


def events(result, text):
    return [t for t, what in result.extra["events"] if what == text]


def hermite(t, x, v, t_star):
    """Cubic Hermite interpolation of x (with derivative v) at t_star."""
    n = int(np.searchsorted(t, t_star)) - 1
    dt = t[n + 1] - t[n]
    s = (t_star - t[n]) / dt
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * x[n] + h10 * dt * v[n] + h01 * x[n + 1] + h11 * dt * v[n + 1]


def d5(v, dt):
    """Five-point central derivative (error O(dt⁴)) at the interior samples [2:-2]."""
    return (-v[4:] + 8 * v[3:-1] - 8 * v[1:-3] + v[:-4]) / (12 * dt)


def away_from_events(result, t, margin):
    ev = np.array([e for e, _ in result.extra["events"]])
    return np.min(np.abs(t[:, None] - ev[None, :]), axis=1) > margin


def orifice_drop(Q, R, p_cr):
    """Δp with q(Δp, R) = Q for the regularised orifice of MODEL.md §3."""
    if Q == 0.0:
        return 0.0
    q = lambda dp: dp / (math.sqrt(R) * (dp * dp + p_cr * p_cr) ** 0.25) - Q  # noqa: E731
    hi = 2.0 * R * Q * abs(Q) + 10.0 * p_cr * math.copysign(1.0, Q)
    return brentq(q, 0.0, hi, xtol=1e-12, rtol=1e-15)


# -- both motors at the defaults ---------------------------------------------------------

ORIENTATION = {  # MODEL.md, end of §6: t_ram, v_shell_end, p1, p2 (MPa), supply
    "linear": (0.89, 1.9, 1.8, 2.4, 3.1e-3),
    "rotary": (0.96, 1.9, 1.1, 0.4, 0.55e-3),
}


@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_defaults_ram_near_orientation_figures(default_runs, motor):
    r = default_runs[motor]
    s = r.summary
    assert s["reason"] == "end position reached" and s["rammed"]
    assert not s["cavitation"]
    t_ram, v_end, p1, p2, q = ORIENTATION[motor]
    assert s["t_ram"] == pytest.approx(t_ram, rel=0.1)
    assert s["v_shell_end"] == pytest.approx(v_end, rel=0.1)
    assert s["p1_mean_steady"] / 1e6 == pytest.approx(p1, rel=0.1)
    assert s["p2_mean_steady"] / 1e6 == pytest.approx(p2, rel=0.1)
    assert s["q_supply_mean"] == pytest.approx(q, rel=0.1)
    # t_ram is the event root: the shell is at L_ram then, and short of it before
    assert r["x_shell"][-1] < 1.65 and r["t"][-1] <= s["t_ram"] < r["t"][-1] + 1e-4
    assert events(r, "shell reaches the end position") == [s["t_ram"]]


def test_series_layout(default_runs):
    for motor, r in default_runs.items():
        assert all(c in r.series for c in COLUMNS)
        t = r["t"]
        n = np.arange(t.size)
        assert np.array_equal(t, n * 1e-4)
        assert t[-1] <= r.summary["t_end"] < t[-1] + 1e-4
        if motor == "rotary":
            i = 0.022
            np.testing.assert_allclose(r["x_rammer"], i * r["phi"], rtol=0, atol=1e-15)
            np.testing.assert_allclose(r["v_rammer"], i * r["omega"], rtol=0, atol=1e-15)
            M_T = 3.9e-5 / (2 * math.pi) * (r["p1"] - r["p2"])
            np.testing.assert_allclose(r["force_ram"], M_T / i, rtol=1e-12)
        else:
            S1, S2 = math.pi * 0.05**2 / 4, math.pi * (0.05**2 - 0.045**2) / 4
            np.testing.assert_allclose(r["force_ram"], r["p1"] * S1 - r["p2"] * S2,
                                       rtol=1e-12, atol=1e-9)
        assert np.all(r["force_link"] >= 0.0)


def test_linear_p1_below_p2_in_steady_motion(default_runs):
    """Paper §3 / MODEL.md §6.3: the differential piston makes p1 < p2."""
    r = default_runs["linear"]
    s = r.summary
    assert s["p1_mean_steady"] < s["p2_mean_steady"]
    steady = r["t"] >= 0.3 * s["t_ram"]
    assert np.all(r["p1"][steady] < r["p2"][steady])


# -- off-load steady motion (paper: how b_D was measured) -------------------------------

def test_offload_linear_steady_velocity():
    """No shell, constant p_G: Q_G = A_r v, Q_2 = S2 v, F_RAM = b_D v (eqs. 8–14)."""
    c = cfg(source__pressure_amplitude=0.0)
    r = run_reference(c, offload=True)
    assert r.summary["reason"] == "stroke stop" and not r.rammed
    assert np.all(r["x_shell"] == 0.0) and np.all(r["force_link"] == 0.0)
    D, d = 0.05, 0.045
    S1, S2 = math.pi * D * D / 4, math.pi * (D * D - d * d) / 4
    A_r = S1 - S2
    R1, R2, b_D, p_G = 2.2e11, 1.14e12, 1380.0, 3.9e6
    # p_G A_r = (R1 A_r³ + R2 S2³) v² + b_D v
    a = R1 * A_r**3 + R2 * S2**3
    v_sqrt = (-b_D + math.sqrt(b_D**2 + 4 * a * p_G * A_r)) / (2 * a)

    # the same steady state with the regularised orifice, solved exactly
    def force_excess(v):
        p1 = p_G - orifice_drop(A_r * v, R1, 5e3)
        p2 = p1 + orifice_drop(S2 * v, R2, 5e3)
        return p1 * S1 - p2 * S2 - b_D * v

    v_reg = brentq(force_excess, 0.1 * v_sqrt, 2 * v_sqrt, xtol=1e-14)
    mid = (r["x_rammer"] > 0.5) & (r["x_rammer"] < 1.5)
    v = r["v_rammer"][mid]
    assert mid.sum() > 1000
    np.testing.assert_allclose(v, v_sqrt, rtol=5e-4)       # paper's √ law
    np.testing.assert_allclose(v, v_reg, rtol=1e-7)        # model's own orifice
    np.testing.assert_allclose(r["force_ram"][mid], b_D * v, rtol=1e-6)
    np.testing.assert_allclose(r["q_supply"][mid], A_r * v, rtol=1e-7)


def test_offload_rotary_steady_speed():
    """No shell, constant p_G, distributor open: D_m (p1 − p2) = b_DM ω (eqs. 21–28).

    The inlet's C1 against its orifice conductance settles in ~0.08 s, so the
    stroke is lengthened to 6 m and the steady state is taken from x_r = 3 m on.
    """
    c = cfg(motor="rotary", source__pressure_amplitude=0.0, linear__stroke=6.0,
            solver__duration=5.0)
    r = run_reference(c, offload=True)
    assert r.summary["reason"] == "stroke stop" and not r.rammed
    D_m, b_DM, R1, R2, p_G = 3.9e-5 / (2 * math.pi), 0.04, 9.33e12, 1.23e12, 3.9e6
    # D_m (p_G − p_T − (R1 + R2) (D_m ω)²) = b_DM ω, p_T = 0
    a = D_m**3 * (R1 + R2)
    w_sqrt = (-b_DM + math.sqrt(b_DM**2 + 4 * a * D_m * p_G)) / (2 * a)
    mid = r["x_rammer"] > 3.0
    omega, p1, p2 = r["omega"][mid], r["p1"][mid], r["p2"][mid]
    assert mid.sum() > 1000
    np.testing.assert_allclose(omega, w_sqrt, rtol=5e-4)
    Q = D_m * omega
    np.testing.assert_allclose(p_G - p1, R1 * Q**2, rtol=5e-4)   # eq. 27
    np.testing.assert_allclose(p2 - 0.0, R2 * Q**2, rtol=5e-4)   # eq. 28 (to the tank)
    # the model's regularised orifice, exactly
    np.testing.assert_allclose(p_G - p1, [orifice_drop(q, R1, 5e3) for q in Q], rtol=1e-7)
    np.testing.assert_allclose(p2, [orifice_drop(q, R2, 5e3) for q in Q], rtol=1e-7)
    M_T = r["force_ram"][mid] * 0.022
    np.testing.assert_allclose(M_T, b_DM * omega, rtol=1e-6)
    np.testing.assert_allclose(r["q_supply"][mid], Q, rtol=1e-7)


# -- the clearance, the linkage and the tray ---------------------------------------------

@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_shell_still_until_clearance_taken_up(default_runs, motor):
    """Paper §3: the shell starts only after the rammer has taken up δx."""
    r = default_runs[motor]
    t_eng = r.summary["t_engage"]
    assert t_eng is not None and events(r, "linkage engages")[0] == t_eng
    before = r["t"] < t_eng
    assert before.sum() > 100
    assert np.all(r["x_shell"][before] == 0.0) and np.all(r["v_shell"][before] == 0.0)
    assert np.all(r["force_link"][before] == 0.0)
    x_r = hermite(r["t"], r["x_rammer"], r["v_rammer"], t_eng)
    assert x_r == pytest.approx(0.020, abs=1e-9)  # Hermite error ~1e-10 m at Δt = 1e-4 s


@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_equations_of_motion_hold_between_events(motor):
    """Sliding shell: m_s a_s = F_link − m_s g (sin j + f cos j) (eqs. 7, 8); the rammer's
    eq. 8 / eq. 24 alike, from 5-point differences of the sampled velocities."""
    j = math.radians(30.0)
    r = run_reference(cfg(motor=motor, mechanics__elevation_deg=30.0))
    assert r.summary["reason"] == "end position reached"
    dt = 1e-4
    t = r["t"][2:-2]
    ok = away_from_events(r, t, 3 * dt)
    F = r["force_link"][2:-2]
    m_s, f, m_r = 43.5, 0.15, 15.0
    sliding = ok & (r["v_shell"][2:-2] > 0.0)
    assert sliding.sum() > 5000
    res_s = m_s * d5(r["v_shell"], dt) - (F - m_s * GRAVITY * (math.sin(j) + f * math.cos(j)))
    assert np.max(np.abs(res_s[sliding])) < 2e-3       # N, against forces of ~3 kN
    v_r = r["v_rammer"][2:-2]
    a_r = d5(r["v_rammer"], dt)
    free = ok & (r["x_rammer"][2:-2] > 0.0) & (r["x_rammer"][2:-2] < 1.747)
    drive, weight = r["force_ram"][2:-2], m_r * GRAVITY * math.sin(j)
    if motor == "linear":
        res_r = m_r * a_r - (drive - F - 1380.0 * v_r - weight)
    else:  # eq. 24 divided by i: (I_rotor + m_r i²)/i² a_r = M_T/i − b_DM v_r/i² − F − W
        i = 0.022
        res_r = (1e-3 + m_r * i * i) / i**2 * a_r - (drive - 0.04 * v_r / i**2 - F - weight)
    assert np.max(np.abs(res_r[free])) < 5e-3


def test_stick_slip_and_holding_by_friction():
    """A weak drive at 20°: the shell slips once, friction stops it and then holds it."""
    j, f, m_s, m_r = math.radians(20.0), 0.5, 43.5, 15.0
    c = cfg(mechanics__elevation_deg=20.0, mechanics__tray_friction=f,
            source__pressure_mean=2e5, source__pressure_amplitude=0.0)
    r = run_reference(c)
    s = r.summary
    assert s["reason"] == "stalled" and not s["rammed"]
    (t_slip,) = events(r, "shell starts sliding forward")
    (t_stop,) = events(r, "shell stops")
    assert s["t_engage"] < t_slip < t_stop
    G_s, F_mu = m_s * GRAVITY * math.sin(j), f * m_s * GRAVITY * math.cos(j)
    t = r["t"]
    # slip exactly when the linkage force reaches the static limit (shell still at 0)
    x_r = hermite(t, r["x_rammer"], r["v_rammer"], t_slip)
    assert 2e5 * (x_r - 0.020) == pytest.approx(G_s + F_mu, abs=1e-4)
    # at rest before and after: friction holds the net force, the shell does not move
    stuck = (t < t_slip) | (t >= t_stop)
    assert np.all(r["v_shell"][stuck] == 0.0)
    assert np.all(r["x_shell"][t < t_slip] == 0.0)
    x_held = r["x_shell"][t >= t_stop]
    assert x_held[0] > 0.0 and np.all(x_held == x_held[0])
    net = r["force_link"] - G_s
    assert np.all(np.abs(net[t >= t_stop]) <= F_mu * (1 + 1e-12))
    assert np.all(net[t < t_slip] <= F_mu * (1 + 1e-12))
    # in between it slides
    assert np.all(r["v_shell"][(t > t_slip) & (t < t_stop)] > 0.0)
    # stalled: the rammer rests against the shell, eq. 8 in equilibrium
    end = t > s["t_end"] - 0.01
    balance = r["force_ram"][end] - r["force_link"][end] - m_r * GRAVITY * math.sin(j)
    assert np.max(np.abs(balance)) < 0.5
    assert np.max(np.abs(r["v_rammer"][t > s["t_end"] - 0.05])) < 1e-4


def test_retainer_holds_shell_back():
    """75°, almost no pressure: the retainer takes the shell's weight, nothing slides back."""
    j, m_s = math.radians(75.0), 43.5
    c = cfg(mechanics__elevation_deg=75.0, source__pressure_mean=1e5,
            source__pressure_amplitude=0.0)
    r = run_reference(c)
    assert r.summary["reason"] == "stalled"
    assert r.summary["t_engage"] is not None
    assert np.all(r["x_shell"] == 0.0) and np.all(r["v_shell"] == 0.0)
    net = r["force_link"] - m_s * GRAVITY * math.sin(j)
    assert np.all(net < -100.0)  # pushed backward, held by the one-way retainer
    assert np.all(r["x_rammer"] >= 0.0)


# -- vapour-pressure floor ---------------------------------------------------------------

@pytest.mark.parametrize("motor,extra", [
    ("linear", {"mechanics.rammer_mass": 300.0}),
    ("rotary", {}),
])
def test_vapour_floor_never_crossed(motor, extra):
    """A source dipping to 0 at 5 Hz under a moving rammer cavitates; p stays on the floor."""
    c = Config({"control.mode": "ram", "motor": motor, "source.pressure_mean": 2e6,
                "source.pressure_amplitude": 2e6,
                "source.pulsation_frequency": 5.0, **extra})
    r = run_reference(c, offload=True)
    p_vap = -1e5
    assert r.summary["cavitation"]
    for col in ("p1", "p2"):
        assert np.min(r[col]) >= p_vap
    held = events(r, "p1 held at the vapour pressure") + events(r, "p2 held at the vapour pressure")
    assert held
    # between "held" and "leaves", the held pressure is exactly the floor
    t = r["t"]
    for name in ("p1", "p2"):
        on = events(r, f"{name} held at the vapour pressure")
        off = events(r, f"{name} leaves the vapour pressure") + [np.inf]
        for t_on, t_off in zip(on, off, strict=False):
            inside = (t > t_on) & (t < t_off)
            assert inside.sum() > 10
            assert np.all(r[name][inside] == p_vap)


def test_no_cavitation_at_defaults(default_runs):
    for r in default_runs.values():
        assert not r.summary["cavitation"]
        assert min(r["p1"].min(), r["p2"].min()) > -1e5


# -- end conditions ----------------------------------------------------------------------

def test_stroke_stop_after_the_rammer_hits_its_front_stop():
    """Soft linkage at 60°: the rammer reaches h, stays there, the shell stops short."""
    c = cfg(mechanics__linkage_stiffness=300.0, mechanics__elevation_deg=60.0,
            mechanics__tray_friction=0.5)
    r = run_reference(c)
    s = r.summary
    assert s["reason"] == "stroke stop" and not s["rammed"]
    (t_hit,) = events(r, "rammer hits its front stop")
    after = r["t"] >= t_hit
    assert np.all(r["x_rammer"][after] == pytest.approx(1.747, abs=1e-15))
    assert np.all(r["v_rammer"][after] == 0.0)        # inelastic stop, held there
    assert np.all(r["x_rammer"] <= 1.747 + 1e-15)
    assert events(r, "shell stops")[-1] == s["t_end"]
    assert r["x_shell"].max() < 1.65


def test_fell_back():
    c = Config({"control.mode": "ram", "motor": "rotary", "mechanics.elevation_deg": 75.0,
                "source.pressure_mean": 1.5e6, "source.pressure_amplitude": 1.5e6,
                "source.pulsation_frequency": 1.0})
    r = run_reference(c)
    assert r.summary["reason"] == "fell back" and not r.rammed
    assert events(r, "shell falls back onto the retainer") == [r.summary["t_end"]]
    assert r["x_shell"].max() > 0.1 and np.all(r["x_shell"] >= 0.0)


@pytest.mark.parametrize("offload", [False, True])
def test_duration_exceeded(offload):
    r = run_reference(cfg(solver__duration=0.3), offload=offload)
    assert r.summary["reason"] == "duration exceeded" and r.summary["t_end"] == 0.3
    assert r["t"][-1] == pytest.approx(0.3) and not r.rammed


def test_stalled_if_never_engaged_by_the_end():
    """A drive too weak to lift the rammer off its back stop at 75°: no progress of 1 mm in
    0.5 s from the start is "stalled" at exactly 0.5 s (CYCLE.md's rule)."""
    r = run_reference(cfg(mechanics__elevation_deg=75.0, source__pressure_mean=5e4,
                          source__pressure_amplitude=0.0, solver__duration=0.8))
    assert r.summary["reason"] == "stalled" and r.summary["t_engage"] is None
    assert r.summary["t_end"] == pytest.approx(0.5, abs=1e-12)
    assert np.all(r["x_rammer"] == 0.0) and np.all(r["v_rammer"] == 0.0)


# -- numerics ----------------------------------------------------------------------------

@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_converged_in_rtol(default_runs, motor):
    tight = run_reference(cfg(motor=motor), rtol=1e-11).summary
    base = default_runs[motor].summary
    assert abs(tight["t_ram"] - base["t_ram"]) < 1e-6
    assert tight["v_shell_end"] == pytest.approx(base["v_shell_end"], rel=1e-6)
    assert tight["v_rammer_end"] == pytest.approx(base["v_rammer_end"], rel=1e-6)


def test_zeno_guard_raises(monkeypatch):
    monkeypatch.setattr(chain, "MAX_EVENTS", 3)
    with pytest.raises(ReferenceSolverError, match="Zeno"):
        run_reference(cfg(motor="rotary"))
