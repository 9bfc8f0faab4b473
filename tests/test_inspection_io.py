"""Inspection input and the measurement model: sensors, measured CSVs, every bad input."""

import math

import numpy as np
import pytest

from rammer_mj.cli import main
from rammer_mj.config import ConfigError
from rammer_mj.inspection.sensors import (
    lag_filter,
    load_sensors,
    measure,
    measured_csv,
    sensors_from_dict,
)
from rammer_mj.inspection.traces import read_trace

# --------------------------------------------------------------------------------------------
# The measurement model


def test_lag_filter_is_exact_for_a_step_and_a_ramp():
    # τ ẏ = u − y, y(0) = 0: a step gives 1 − e^(−t/τ), a ramp t − τ(1 − e^(−t/τ))
    tau = 0.03
    t = np.arange(0, 0.5, 1e-3)
    assert np.allclose(lag_filter(t, np.ones_like(t), tau)[1:], 1 - np.exp(-t[1:] / tau),
                       atol=1e-12)
    assert np.allclose(lag_filter(t, t, tau), t - tau * (1 - np.exp(-t / tau)), atol=1e-12)
    assert np.array_equal(lag_filter(t, t, 0.0), t)


def test_noise_quantisation_range_and_seed():
    t = np.arange(0, 10.0, 1e-3)
    series = {"t": t, "p1": np.full_like(t, 2.0e6), "p2": np.linspace(0, 8e6, len(t))}
    s = sensors_from_dict({"seed": 4, "p1": {"noise": 2e4, "resolution": 0.0},
                           "p2": {"noise": 0.0, "resolution": 5e4, "range": [0.0, 6e6],
                                  "rate": 100.0}})
    a = measure(series, s)
    b = measure(series, s)
    c = measure(series, s, seed=5)
    assert np.array_equal(a["p1"][1], b["p1"][1]) and not np.array_equal(a["p1"][1], c["p1"][1])
    # Gaussian noise of the given σ (10 001 samples: the sample sd within 3 %)
    assert np.std(a["p1"][1]) == pytest.approx(2e4, rel=0.03)
    assert abs(np.mean(a["p1"][1]) - 2e6) < 4 * 2e4 / math.sqrt(len(a["p1"][1]))
    # the slower sensor: its own rate, readings on the 50 kPa grid, clipped to 6 MPa
    tp, yp = a["p2"]
    assert np.allclose(np.diff(tp), 0.01)
    assert np.allclose(yp / 5e4, np.round(yp / 5e4)) and yp.max() == 6e6
    assert np.sum(yp == 6e6) > 20  # the saturated end
    # readings on either limit carry no information (the ramp starts at the lower one)
    assert s["p2"].saturated(yp).sum() == np.sum(yp >= 6e6 - 2.5e4) + np.sum(yp <= 2.5e4)
    # each signal's noise is its own stream: adding a sensor leaves the others' noise
    s2 = sensors_from_dict({"seed": 4, "p1": {"noise": 2e4}, "q_supply": {"noise": 1e-5}})
    series["q_supply"] = np.zeros_like(t)
    assert np.array_equal(measure(series, s2)["p1"][1], a["p1"][1])


def test_measured_csv_reads_back_in_si(tmp_path):
    t = np.arange(0, 0.5, 1e-4)
    series = {"t": t, "p1": 1e6 + 1e5 * np.sin(30 * t), "x_rammer": 1.5 * t,
              "q_supply": np.full_like(t, 3e-3)}
    s = sensors_from_dict({"rate": 1000.0, "p1": {"unit": "bar"}, "x_rammer": {"unit": "mm"},
                           "q_supply": {"unit": "L/min", "rate": 200.0, "lag": 0.02}})
    readings = measure(series, s)
    path = tmp_path / "m.csv"
    path.write_text(measured_csv(readings, s, "a comment\nanother"))
    trace = read_trace(path, where="test")
    assert set(trace.channels) == {"p1", "x_rammer", "q_supply"}
    for name, (ts, ys) in readings.items():
        ch = trace.channels[name]
        assert np.allclose(ch.t, ts) and np.allclose(ch.y, ys, rtol=1e-6, atol=1e-12)
    assert trace.channels["q_supply"].rate == pytest.approx(200.0)
    assert trace.channels["p1"].unit == "bar" and trace.channels["q_supply"].unit == "L/min"
    # the flow meter lags: it starts at 0, not at the 3 L/s it measures
    assert trace.channels["q_supply"].y[0] == 0.0
    assert trace.channels["q_supply"].y[-1] == pytest.approx(3e-3, rel=1e-6)


def test_columns_and_units_from_the_inspection_file(tmp_path):
    path = tmp_path / "daq.csv"
    lines = ["time_ms,P_cap,stroke [mm],oil_temp"]
    lines += [f"{k},{20 + k / 10:.1f},{k * 1.5:.1f},40" for k in range(30)]
    path.write_text("\n".join(lines) + "\n")
    trace = read_trace(path, where="test", columns={"t": "time_ms", "p1": "P_cap",
                                                    "x_rammer": "stroke"},
                       units={"t": "ms", "p1": "bar"}, ignore=["oil_temp"], t_start=0.005)
    assert trace.t[0] == pytest.approx(0.005)
    assert trace.channels["p1"].y[0] == pytest.approx(20.5e5)
    assert trace.channels["x_rammer"].y[-1] == pytest.approx(29 * 1.5e-3)


# --------------------------------------------------------------------------------------------
# Bad input: one line naming the key or column and the fix, exit 2, nothing written

def _csv(rows=40, header="t [s],p1 [MPa],x_rammer [mm]", bad=None):
    lines = [header]
    for k in range(rows):
        cells = [f"{k * 1e-3:.3f}", f"{1 + k * 0.01:.3f}", f"{k * 0.5:.2f}"]
        lines.append(",".join(cells[:len(header.split(","))]))
    if bad is not None:
        line, text = bad
        lines[line] = text
    return "\n".join(lines) + "\n"


_RUN = ('[[run]]\nkind = "offload"\nfile = "run.csv"\nelevation_deg = {elev}\n'
        '{extra}')
_FIT = '[fit]\nparameters = ["linear.damping"]\n[verdict]\nelevations = []\n'

BAD = [
    # (what, csv text, run extra, fit section, elevation, text the message must contain)
    ("missing column", _csv(), '[run.columns]\np2 = "P_rod"\n', _FIT, 0,
     "no column 'P_rod' for p2"),
    ("unknown column", _csv(header="t [s],p_1 [MPa],x_rammer [mm]"), "", _FIT, 0,
     "unknown column 'p_1 [MPa]'"),
    ("unknown unit", _csv(header="t [s],p1 [psi],x_rammer [mm]"), "", _FIT, 0,
     "'psi' is not a pressure unit"),
    ("unit of another signal", _csv(header="t [s],p1 [mm],x_rammer [mm]"), "", _FIT, 0,
     "'mm' is a position unit, not a pressure unit"),
    ("no unit", _csv(header="t [s],p1,x_rammer [mm]"), "", _FIT, 0, "has no unit"),
    ("time not increasing", _csv(bad=(11, "0.009,1.1,5")), "", _FIT, 0,
     "line 12: time 0.009 s is not after the row before"),
    ("NaN cell", _csv(bad=(5, "0.004,nan,2")), "", _FIT, 0,
     "line 6, column 'p1 [MPa]': 'nan' is not a measured value"),
    ("text cell", _csv(bad=(5, "0.004,high,2")), "", _FIT, 0, "'high' is not a number"),
    ("too few samples", _csv(rows=8), "", _FIT, 0, "has only 8 samples"),
    ("elevation out of range", _csv(), "", _FIT, 80, "elevation_deg = 80 is out of range"),
    ("fit key not a parameter", _csv(), "", '[fit]\nparameters = ["linear.R3"]\n', 0,
     "linear.R3 is not a parameter; did you mean linear.R"),
    ("a setting is not a parameter", _csv(), "", '[fit]\nparameters = ["solver.timestep"]\n', 0,
     "solver.timestep is a setting, not a parameter"),
    ("bounds exclude the start", _csv(), "",
     '[fit]\nparameters = ["linear.damping"]\n[fit.start]\n"linear.damping" = 1500.0\n'
     '[fit.bounds]\n"linear.damping" = [100.0, 1000.0]\n', 0,
     "fit.bounds.linear.damping = [100, 1000] exclude the start 1500"),
    ("bounds below the key's range", _csv(), "",
     '[fit]\nparameters = ["linear.damping"]\n[fit.bounds]\n"linear.damping" = [-1.0, 1e4]\n',
     0, "the lower bound -1 is outside what the key allows"),
    ("shell key without a shell", _csv(), "", '[fit]\nparameters = ["k_RAM"]\n', 0,
     "acts only when a shell is rammed"),
    ("unknown run key", _csv(), 'elevation = 3\n', _FIT, 0,
     "unknown key elevation; did you mean elevation_deg?"),
    ("unknown kind", _csv(), "", _FIT, 0, None),  # patched below: kind = "offlaod"
    ("shell signal off load", _csv(header="t [s],p1 [MPa],x_shell [mm]"), "", _FIT, 0,
     "an off-load run has no shell"),
]


@pytest.mark.parametrize("what,text,extra,fit,elev,expect", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, what, text, extra,
                                                          fit, elev, expect):
    (tmp_path / "run.csv").write_text(text)
    toml = _RUN.format(elev=elev, extra=extra) + fit
    if what == "unknown kind":
        toml = toml.replace('kind = "offload"', 'kind = "offlaod"')
        expect = "kind = 'offlaod'; use one of \"offload\", \"ram\", \"cycle\""
    (tmp_path / "insp.toml").write_text(toml)
    out = tmp_path / "out"
    assert main(["inspect", str(tmp_path / "insp.toml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("rammer-mj inspect: inspection "), err
    assert expect in err, err
    assert "Traceback" not in err
    assert not out.exists()


def test_bad_sensors_file(tmp_path):
    bad = {
        "unknown key": ('[p1]\nnoize = 1e4\n', "unknown key p1.noize; did you mean p1.noise?"),
        "unknown signal": ('[p3]\nnoise = 1e4\n', "[p3] is not a signal that can be measured"),
        "negative noise": ('[p1]\nnoise = -1.0\n', "p1.noise = -1.0 is out of range"),
        "bad range": ('[p1]\nrange = [6e6, 0.0]\n', "p1.range = [6000000.0, 0.0] must be"),
        "bad unit": ('[q_supply]\nunit = "gpm"\n', "'gpm' is not a flow unit"),
    }
    for what, (text, expect) in bad.items():
        (tmp_path / "s.toml").write_text(text)
        with pytest.raises(ConfigError) as info:
            load_sensors(tmp_path / "s.toml")
        assert expect in str(info.value), (what, str(info.value))
        assert "\n" not in str(info.value)


def test_trial_measure_refuses_a_bad_sensors_file_before_the_trial(tmp_path, capsys):
    (tmp_path / "s.toml").write_text('rate = 0.0\n[p1]\n')
    out = tmp_path / "run"
    assert main(["trial", "--measure", str(tmp_path / "s.toml"), "--out", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert "rate = 0.0 is out of range" in err and err.count("\n") == 1
    assert not out.exists()


def test_trial_measure_writes_measured_csv(tmp_path, capsys):
    (tmp_path / "s.toml").write_text('seed = 2\nrate = 500.0\n[p1]\nnoise = 1e4\nunit = "MPa"\n'
                                     '[x_rammer]\nunit = "mm"\n[q_supply]\nlag = 0.03\n'
                                     'rate = 100.0\nunit = "L/min"\n')
    out = tmp_path / "run"
    assert main(["trial", "--set", "control.mode=ram", "--set", "solver.duration=0.3",
                 "--set", "solver.timestep=2e-4", "--measure", str(tmp_path / "s.toml"),
                 "--no-plot", "--out", str(out)]) == 0
    assert "measured.csv" in capsys.readouterr().out
    trace = read_trace(out / "measured.csv", where="test")
    assert set(trace.channels) == {"p1", "x_rammer", "q_supply"}
    assert trace.channels["p1"].unit == "MPa" and trace.channels["p1"].rate == pytest.approx(500)
    assert trace.channels["q_supply"].rate == pytest.approx(100)
    # the rammer moves forward, the cap-side pressure rises off its start
    assert trace.channels["x_rammer"].y[-1] > 0.2 and trace.channels["p1"].y.max() > 1e6


def test_noise_estimated_from_the_data():
    from rammer_mj.inspection.problems import estimate_sigma
    from rammer_mj.inspection.traces import Channel

    rng = np.random.default_rng(1)
    t = np.arange(0, 1.0, 1e-3)
    smooth = 2e6 + 2e5 * np.sin(2 * np.pi * 15 * t) + 1e6 * (1 - np.exp(-t / 0.02))
    noisy = smooth + rng.normal(0, 1.5e4, t.size)
    # the second differences of a densely sampled signal are its noise
    assert estimate_sigma(Channel("p1", t, noisy, "Pa", "p1")) == pytest.approx(1.5e4, rel=0.1)
    # noise-free but quantised readings: no error below the step's Δ/√12
    step = np.round(smooth / 2e3) * 2e3
    assert estimate_sigma(Channel("p1", t, step, "Pa", "p1")) >= 2e3 / math.sqrt(12) * 0.999
