"""Inspection physics: the paper's closed-form estimates, the fit and its intervals,
identifiability, the verdict, and the whole command on synthetic measurements of a known gun."""

import json

import numpy as np
import pytest

import rammer_mj
from rammer_mj.cli import main
from rammer_mj.inspection.parallel import evaluate, pool
from rammer_mj.inspection.sensors import measure, measured_csv, sensors_from_dict
from rammer_mj.inspection.spec import load_inspection
from rammer_mj.inspection.stage1 import stage1
from rammer_mj.inspection.verdict import judge

# A gun that is not the default one (every value differs from MODEL.md §5's).
TRUTH = {"linear.damping": 1650.0, "linear.R1": 2.6e11, "linear.R2": 1.0e12,
         "linear.C01": 2.6e-11, "linear.C02": 2.4e-12, "mechanics.linkage_stiffness": 1.6e5,
         "mechanics.clearance": 0.024, "mechanics.tray_friction": 0.19,
         "rotary.damping": 0.05, "rotary.R1": 8e12, "rotary.R2": 1.4e12, "rotary.C1": 9e-12,
         "rotary.C2": 5e-12}
NOISY = {"seed": 7, "rate": 1000.0,
         "p1": {"noise": 1.5e4, "resolution": 2e3, "range": [0.0, 6e6], "unit": "MPa"},
         "p2": {"noise": 1.5e4, "resolution": 2e3, "range": [0.0, 6e6], "unit": "MPa"},
         "x_rammer": {"noise": 2e-4, "resolution": 1e-4, "unit": "mm"},
         "q_supply": {"noise": 3e-5, "resolution": 1e-5, "lag": 0.03, "rate": 200.0,
                      "unit": "L/min"}}


def _toml_value(v):
    return json.dumps(v) if not isinstance(v, float) else repr(v)


def _sensors_toml(tree) -> str:
    lines = [f"{k} = {_toml_value(v)}" for k, v in tree.items() if not isinstance(v, dict)]
    for name, table in tree.items():
        if isinstance(table, dict):
            lines.append(f"[{name}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _record(tmp_path, name, cfg, sensors_tree, *, offload, t_start=0.0):
    """Simulate the "real" gun (MuJoCo at ``cfg``'s step) and write what the sensors read."""
    sensors = sensors_from_dict(sensors_tree)
    result = rammer_mj.run_trial(cfg, offload=offload)
    readings = measure(result.series, sensors)
    if t_start:
        readings = {k: (t[t >= t_start], y[t >= t_start]) for k, (t, y) in readings.items()}
    (tmp_path / f"{name}.csv").write_text(measured_csv(readings, sensors))
    (tmp_path / f"{name}.toml").write_text(_sensors_toml(sensors_tree))
    return result


def _truth(motor="linear", **extra):
    return rammer_mj.load_config(overrides={**TRUTH, "motor": motor, "control.mode": "ram",
                                            **extra})


def _base_toml(tmp_path, cfg, keys) -> str:
    """A base configuration file that knows the gun's values of ``keys``."""
    lines = [f'motor = "{cfg["motor"]}"']
    for k in keys:
        lines.append(f'"{k}" = {cfg[k]!r}')
    (tmp_path / "base.toml").write_text("\n".join(lines) + "\n")
    return "base.toml"


@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_stage1_recovers_bD_R1_R2_from_noise_free_runs(tmp_path, motor):
    # noise-free sensors at 1 kHz; the flow meter still lags (stage 1 corrects for it)
    clean = {"rate": 1000.0, "p1": {}, "p2": {}, "x_rammer": {"unit": "mm"},
             "q_supply": {"lag": 0.03, "rate": 200.0, "unit": "L/min"}}
    truth = _truth(motor, **{"solver.timestep": 2e-4})
    _record(tmp_path, "off", truth, clean, offload=True)
    _record(tmp_path, "ram", truth.replace({"mechanics.elevation_deg": 30.0}), clean,
            offload=False)
    insp = load_inspection({"set": {"motor": motor}, "run": [
        {"kind": "offload", "file": "off.csv", "elevation_deg": 0.0, "sensors": "off.toml"},
        {"kind": "ram", "file": "ram.csv", "elevation_deg": 30.0, "sensors": "ram.toml"}]},
        base_dir=tmp_path)
    est = stage1(insp)
    for key in (f"{motor}.damping", f"{motor}.R1", f"{motor}.R2"):
        assert est[key].value == pytest.approx(TRUTH[key], rel=0.005), key
    # the capacities from the first pressure rise, where 1 kHz shows it
    cap1 = "linear.C01" if motor == "linear" else "rotary.C1"
    assert est[cap1].value == pytest.approx(TRUTH[cap1], rel=0.05)


@pytest.fixture(scope="module")
def ram_run(tmp_path_factory):
    """A noisy, lagged, quantised ram at 20° of the known gun (MuJoCo at 1e-4 s)."""
    d = tmp_path_factory.mktemp("ram")
    truth = _truth(**{"mechanics.elevation_deg": 20.0})
    _record(d, "ram", truth, NOISY, offload=False)
    # the inspector knows the hydraulics (e.g. from an off-load run): the base has them
    base = _base_toml(d, truth, ["linear.damping", "linear.R1", "linear.R2", "linear.C01",
                                 "linear.C02"])
    return d, base


def test_fit_recovers_kRAM_clearance_and_friction_inside_their_intervals(ram_run):
    d, base = ram_run
    doc = rammer_mj.inspect({
        "config": base,
        "run": [{"kind": "ram", "file": "ram.csv", "elevation_deg": 20.0, "sensors": "ram.toml"}],
        "fit": {"parameters": ["k_RAM", "dx", "f"]}, "verdict": {"elevations": []}},
        base_dir=d, workers=1)
    assert doc["fit"]["success"]
    # the residuals are the noise, no more: weighted RMS² near 1
    assert 0.8 < doc["fit"]["residual_scale"] < 1.25
    for key in ("mechanics.linkage_stiffness", "mechanics.clearance", "mechanics.tray_friction"):
        p = doc["parameters"][key]
        assert p["value"] == pytest.approx(TRUTH[key], rel=0.05), key
        lo, hi = p["ci95"]
        assert lo < TRUTH[key] < hi, (key, p)
        assert p["identifiable"] and p["start"] != TRUTH[key]
    c = np.array(doc["correlation"]["matrix"])
    assert np.allclose(c, c.T) and np.allclose(np.diag(c), 1.0) and np.all(np.abs(c) <= 1 + 1e-9)
    # each signal's residual in units of its noise
    for sig in ("p1", "p2", "x_rammer", "q_supply"):
        assert 0.8 < doc["residual_rms"]["ram"][sig]["rms_over_sigma"] < 1.25
        assert doc["residual_rms"]["ram"][sig]["noise_source"] == "sensors file"


def test_unidentifiable_capacity_is_reported_with_the_sensor_that_would_settle_it(tmp_path):
    # C01 shows in the first ~0.1 s of pressure (its time constant C1/G is ~30 ms) and in the
    # response to the 15 Hz pulsation.  On a steady supply, with the pressures logged at
    # 50 Hz from 0.2 s on, nothing in the record depends on it.  (The pressures at 50 Hz from
    # the start are not enough to hide it: 50 Hz resolves a 30 ms time constant.)
    steady = {"source.pressure_amplitude": 0.0}
    truth = _truth(**steady, **{"solver.timestep": 2e-4})
    slow = {"seed": 3, "rate": 50.0,
            "p1": {"noise": 1.5e4, "resolution": 2e3, "range": [0.0, 6e6], "unit": "MPa"},
            "p2": {"noise": 1.5e4, "resolution": 2e3, "range": [0.0, 6e6], "unit": "MPa"}}
    _record(tmp_path, "late", truth, slow, offload=True, t_start=0.2)
    base = _base_toml(tmp_path, truth, ["source.pressure_amplitude", "linear.damping",
                                        "linear.R2", "linear.C02"])
    spec = {"config": base, "fit": {"parameters": ["R1", "C01"]}, "verdict": {"elevations": []},
            "run": [{"kind": "offload", "file": "late.csv", "elevation_deg": 0.0,
                     "sensors": "late.toml", "t_end": 0.7}]}
    doc = rammer_mj.inspect(spec, base_dir=tmp_path, workers=1)
    c01 = doc["parameters"]["linear.C01"]
    assert not c01["identifiable"]
    flags = [f for f in doc["identifiability"] if f["parameter"] == "linear.C01"]
    assert flags and flags[0]["severity"] == "warning"
    assert flags[0]["sensor"] is not None and "at 1000 Hz" in flags[0]["sensor"]
    assert any("C01" in w for w in doc["warnings"])
    # R1 is still determined (the steady flow balance holds at any rate)
    assert doc["parameters"]["linear.R1"]["identifiable"]
    # the same gun with the pressures at 1 kHz from the distributor opening: settled
    fast = {**slow, "rate": 1000.0}
    _record(tmp_path, "fast", truth, fast, offload=True)
    spec["run"] = [{"kind": "offload", "file": "fast.csv", "elevation_deg": 0.0,
                    "sensors": "fast.toml", "t_end": 0.7}]
    doc = rammer_mj.inspect(spec, base_dir=tmp_path, workers=1)
    c01 = doc["parameters"]["linear.C01"]
    assert c01["identifiable"] and c01["ci95"][0] < TRUTH["linear.C01"] < c01["ci95"][1]


def _pred(v_by_elevation, outcome=None, margin=None):
    """A prediction as verdict.predict gives it: nominal first, then the draws."""
    trials = []
    for vs in v_by_elevation:
        trials.append([{"rammed": True, "v_shell_end": v, "reason": "end position reached",
                        "outcome": outcome, "retention_margin": margin, "warnings": [],
                        "error": None} for v in vs])
    return {"elevations": [0.0, 60.0][:len(v_by_elevation)], "sets": [], "trials": trials}


def test_verdict_judges_velocity_with_confidence_and_uses_the_seating_outcome_when_present(
        tmp_path):
    (tmp_path / "r.csv").write_text("t [s],p1 [MPa]\n" + "".join(
        f"{k * 1e-3},{1.0}\n" for k in range(30)))
    insp = load_inspection({"run": [{"kind": "offload", "file": "r.csv", "elevation_deg": 0.0}]},
                           base_dir=tmp_path)
    rng = np.random.default_rng(0)
    # well inside 0.3–3 m/s at both elevations: pass on velocity; no seating in the summaries
    ok = _pred([1.9 + 0.02 * rng.standard_normal(33), 1.5 + 0.02 * rng.standard_normal(33)])
    v = judge(insp, ok)
    assert v["criteria"]["velocity"]["status"] == "pass"
    assert v["criteria"]["seated"]["status"] == "not judged" and v["status"] == "incomplete"
    # at 60° the spread reaches below 0.3 m/s: P(inside) < 0.95 although the nominal is inside
    low = _pred([1.9 + 0.02 * rng.standard_normal(33),
                 np.concatenate(([0.4], 0.4 + 0.08 * rng.standard_normal(32)))])
    v = judge(insp, low)
    assert v["status"] == "fail" and "60°" in v["reason"] and v["elevations"][1]["p_inside"] < 0.95
    assert v["elevations"][1]["verdict"] == "within"
    # with the seating cycle's summary keys: seated everywhere passes, one fall-back fails
    seated = _pred([[1.9] * 33, [1.5] * 33], outcome="seated", margin=1.8)
    v = judge(insp, seated)
    assert v["status"] == "pass" and v["seating_modelled"]
    fell = _pred([[1.9] * 33, [1.5] * 33], outcome="seated", margin=1.8)
    fell["trials"][1][1]["outcome"] = "fell back"
    assert judge(insp, fell)["status"] == "pass"    # 31 of 32 draws seated: ≥ 95 %
    for t in fell["trials"][1][2:5]:
        t["outcome"] = "fell back"
    v = judge(insp, fell)                           # 28 of 32: < 95 %
    assert v["status"] == "fail" and "not seated at 60°" in v["reason"]
    assert v["elevations"][1]["seated_share"] == pytest.approx(28 / 32)
    insp.acceptance.confidence = 0.75
    assert judge(insp, fell)["status"] == "pass"
    fell["trials"][1][0]["outcome"] = "fell back"   # the nominal gun falls back
    assert judge(insp, fell)["status"] == "fail"


def test_evaluate_gives_the_same_in_a_pool_as_in_process():
    items = list(range(7))
    with pool(2) as ex:
        assert evaluate(abs, [-i for i in items], ex) == items
    assert evaluate(abs, [-i for i in items]) == items


def test_inspect_command_writes_the_record(ram_run, capsys):
    d, base = ram_run
    (d / "insp.toml").write_text(
        f'title = "test gun"\nconfig = "{base}"\n'
        '[[run]]\nkind = "ram"\nfile = "ram.csv"\nelevation_deg = 20.0\nsensors = "ram.toml"\n'
        '[fit]\nparameters = ["f"]\n[verdict]\nelevations = [0, 60]\nsamples = 4\n')
    out = d / "out"
    assert main(["inspect", str(d / "insp.toml"), "--out", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    assert "mechanics.tray_friction" in printed and "verdict" in printed
    names = sorted(p.name for p in out.iterdir())
    assert names == ["fit_1_ram.png", "fitted.toml", "inspection.json", "report.html",
                     "verdict.png"]
    doc = json.loads((out / "inspection.json").read_text())
    p = doc["parameters"]["mechanics.tray_friction"]
    assert {"value", "ci95", "start", "stage1"} <= set(p)
    assert p["value"] == pytest.approx(0.19, rel=0.05)
    # fitted.toml is a configuration the trial command takes, with the fitted value
    fitted = rammer_mj.load_config(out / "fitted.toml")
    assert fitted["mechanics.tray_friction"] == pytest.approx(p["value"], rel=1e-12)
    assert fitted["linear.R1"] == TRUTH["linear.R1"]
    html = (out / "report.html").read_text()
    assert html.count("<img") == 2 and "@page { size: A4" in html
    v = doc["verdict"]
    assert [r["elevation_deg"] for r in v["elevations"]] == [0, 60]
    assert all(r["draws"] == 4 for r in v["elevations"])
    if v["seating_modelled"]:
        assert doc["status"] in ("pass", "fail")
    else:  # before the seating cycle: the velocity is judged, the inspection is incomplete
        assert doc["status"] == "incomplete" and v["criteria"]["velocity"]["status"] == "pass"
        assert "INCOMPLETE" in html and "INCOMPLETE" in printed
    for png in ("fit_1_ram.png", "verdict.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _simulates_the_cycle() -> bool:
    cfg = rammer_mj.load_config(overrides={"control.mode": "cycle", "solver.duration": 0.01})
    return "outcome" in rammer_mj.run_trial(cfg).summary


def test_a_cycle_run_fits_the_band_or_is_refused_in_words(tmp_path):
    # With the seating cycle (MODEL.md §7) in the build, a measured cycle identifies the
    # band's hardening k_e; without it, a cycle run is refused before any work.
    truth = _truth(**{"control.mode": "cycle", "mechanics.elevation_deg": 30.0,
                      "seating.engraving_stiffness": 9e5})
    spec = {"config": "base.toml", "fit": {"parameters": ["k_e"]}, "verdict": {"elevations": []},
            "run": [{"kind": "cycle", "file": "cycle.csv", "elevation_deg": 30.0,
                     "sensors": "cycle.toml"}]}
    if not _simulates_the_cycle():
        (tmp_path / "cycle.csv").write_text("t [s],p1 [MPa]\n" + "".join(
            f"{k * 1e-3},{1.0}\n" for k in range(30)))
        (tmp_path / "cycle.toml").write_text("[p1]\n")
        _base_toml(tmp_path, truth, [])
        with pytest.raises(rammer_mj.ConfigError, match="kind = \"cycle\" needs the seating"):
            rammer_mj.inspect(spec, base_dir=tmp_path, workers=1)
        return
    sensors = {**NOISY, "x_shell": {"noise": 5e-4, "resolution": 1e-4, "unit": "mm"}}
    _record(tmp_path, "cycle", truth, sensors, offload=False)
    _base_toml(tmp_path, truth, [k for k in TRUTH if k.startswith(("linear.", "mechanics."))])
    doc = rammer_mj.inspect(spec, base_dir=tmp_path, workers=1)
    p = doc["parameters"]["seating.engraving_stiffness"]
    assert p["value"] == pytest.approx(9e5, rel=0.1)
    assert p["ci95"][0] < 9e5 < p["ci95"][1]
