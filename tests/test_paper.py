"""What the paper reports (MODEL.md §6), shown by the MuJoCo simulation.

The paper's scope is the ram up to the end position: these trials run with
``control.mode = "ram"`` (the cycle beyond it is tests/test_cycle*.py).
"""

import math

import numpy as np
import pytest

from rammer_mj import load_config as _load_config
from rammer_mj import run_trial


def load_config(overrides=None):
    return _load_config(overrides={"control.mode": "ram", **(overrides or {})})


@pytest.fixture(scope="module")
def linear():
    return run_trial(load_config())


@pytest.fixture(scope="module")
def rotary():
    return run_trial(load_config(overrides={"motor": "rotary"}))


def _steady(r):
    t = r["t"]
    t_ram = r.summary["t_ram"]
    return (t >= 0.3 * t_ram) & (t <= t_ram)


@pytest.mark.parametrize("elevation", [0.0, 45.0])
def test_shell_starts_only_after_the_clearance_is_taken_up(elevation):
    """§6 item 1."""
    r = run_trial(load_config(overrides={"mechanics.elevation_deg": elevation}))
    t_engage = r.summary["t_engage"]
    assert t_engage is not None and r.rammed
    before = r["t"] < t_engage
    # at elevation the shell settles microns into the soft retainer; nothing more
    assert np.abs(r["x_shell"][before]).max() < 2e-5
    assert np.abs(r["v_shell"][before]).max() < 1e-3
    # the rammer has travelled the clearance when the linkage engages
    k = np.searchsorted(r["t"], t_engage)
    dx = r.config["mechanics.clearance"]
    assert r["x_rammer"][k] - r["x_shell"][k] == pytest.approx(dx, abs=2e-4)
    assert r["force_link"][before].max() == 0.0


def test_engagement_flicks_the_shell_ahead_and_the_rammer_catches_it(linear):
    """§6 item 2: the shell runs ahead of the rammer (linkage opens), then is caught again."""
    open_ = linear["x_rammer"] - linear["x_shell"] - linear.config["mechanics.clearance"] < 0
    t = linear["t"]
    after = t > linear.summary["t_engage"] + 0.01
    assert np.any(open_ & after)                            # flicked ahead
    assert linear["v_shell"].max() > linear.summary["v_shell_end"] * 1.1
    last_open = t[open_ & after].max()
    assert last_open < linear.summary["t_ram"]              # caught before the end position


def test_linear_input_pressure_is_below_output_in_steady_motion(linear):
    """§6 item 3: the differential piston makes p1 < p2."""
    s = _steady(linear)
    assert np.mean(linear["p1"][s]) < np.mean(linear["p2"][s])
    assert linear.summary["p1_mean_steady"] < linear.summary["p2_mean_steady"]
    assert np.all(linear["p1"][s] < linear["p2"][s])


def _pulsation_frequency(motor, col, **over):
    """Peak of the spectrum of what the source pulsation adds to a pressure.

    The same ram with and without the pulsation; their difference holds the
    pulsation's effect and none of the ram's own transients.
    """
    base = {"motor": motor, **over}
    r = run_trial(load_config(overrides=base))
    flat = run_trial(load_config(overrides={**base, "source.pressure_amplitude": 0.0}))
    n_common = min(len(r["t"]), len(flat["t"]))
    t = r["t"][:n_common]
    s = t > 0.1
    p = r[col][:n_common][s] - flat[col][:n_common][s]
    n = 2 ** 17  # zero-padding: a fine frequency grid
    spec = np.abs(np.fft.rfft((p - p.mean()) * np.hanning(len(p)), n))
    f = np.fft.rfftfreq(n, t[1] - t[0])
    return f[np.argmax(spec)]


@pytest.mark.parametrize("motor", ["linear", "rotary"])
@pytest.mark.parametrize("col", ["p1", "p2"])
def test_pressures_pulse_at_the_source_frequency(motor, col):
    """§6 item 4: the pressures pulse with the source's 15 Hz."""
    # within the resolution 1/T of a ~0.9 s record
    assert _pulsation_frequency(motor, col) == pytest.approx(15.0, abs=1.0)


@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_pulsation_follows_the_source_setting(motor):
    f = _pulsation_frequency(motor, "p1", **{"source.pulsation_frequency": 25.0})
    assert f == pytest.approx(25.0, abs=1.0)


def test_offload_steady_motion_is_the_damping_law():
    """§6 item 7: no shell, constant speed: F_RAM = F_D = b_D·v (how b_D was measured)."""
    cfg = load_config(overrides={"source.pressure_amplitude": 0.0})
    r = run_trial(cfg, offload=True)
    assert r.summary["reason"] == "stroke stop"
    t, v, f = r["t"], r["v_rammer"], r["force_ram"]
    steady = (t > 0.4) & (r["x_rammer"] < cfg["linear.stroke"] - 0.05)
    b_D = cfg["linear.damping"]
    assert f[steady] == pytest.approx(b_D * v[steady], rel=5e-3)
    # and the speed is the analytic root of p_G·A_r = (R1 A_r³ + R2 S2³) v² + b_D v
    D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
    S2 = math.pi * (D * D - d * d) / 4
    A_r = math.pi * d * d / 4
    a = cfg["linear.R1"] * A_r**3 + cfg["linear.R2"] * S2**3
    v_star = (-b_D + math.sqrt(b_D**2 + 4 * a * cfg["source.pressure_mean"] * A_r)) / (2 * a)
    assert np.mean(v[steady]) == pytest.approx(v_star, rel=2e-3)


def test_supply_flow_and_ram_figures_at_the_defaults(linear, rotary):
    """§6 items 5, 6 and MODEL.md's orientation figures (loose: the reference is the judge)."""
    assert linear.summary["q_supply_mean"] == pytest.approx(3e-3, rel=0.1)
    assert rotary.summary["q_supply_mean"] == pytest.approx(0.55e-3, rel=0.15)
    assert rotary.summary["p1_mean_steady"] < linear.summary["p1_mean_steady"]
    assert rotary.summary["p2_mean_steady"] < linear.summary["p2_mean_steady"]
    assert rotary.summary["v_shell_end"] == pytest.approx(linear.summary["v_shell_end"], rel=0.1)
    for r in (linear, rotary):
        assert r.summary["verdict"] == "within"
