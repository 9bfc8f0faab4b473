"""The paper's design comparison (issues 3, 8, 10): rotary against linear motor."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from rammer_mj import load_config, run_trial
from rammer_mj.compare import claims, compare
from rammer_mj.studies.claims import claims_lines
from rammer_mj.studies.compare import ROW_KEYS, cycle_lines, table_lines
from rammer_mj.studies.held import held_lines, slow_margin
from rammer_mj.studies.plot_compare import compare_figure

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def report():
    return compare(load_config(), workers=2)


def test_at_the_defaults_the_paper_comparison_holds_on_the_steady_figures(report):
    by = {r["motor"]: r for r in report["rows"]}
    lin, rot = by["linear"], by["rotary"]
    assert lin["rammed"] and rot["rammed"]
    # lower steady pressures in the rotary motor (§6 item 5)
    assert rot["p1_mean_steady"] < lin["p1_mean_steady"]
    assert rot["p2_mean_steady"] < lin["p2_mean_steady"]
    # supply flow about 3e-3 against 0.5e-3 m³/s (§6 item 6)
    assert lin["q_supply_mean"] == pytest.approx(3e-3, rel=0.1)
    assert rot["q_supply_mean"] == pytest.approx(0.5e-3, rel=0.2)
    # the same velocities (within 10 %) after a similar time
    assert rot["v_shell_end"] == pytest.approx(lin["v_shell_end"], rel=0.1)
    assert rot["t_ram"] == pytest.approx(lin["t_ram"], rel=0.15)
    held = {c.short: c.holds for c in report["claims"][0.0]}
    assert held == {"time": True, "velocity": True, "steady p1/p2": True,
                    "peak p1/p2": rot["p1_max"] < lin["p1_max"] and rot["p2_max"] < lin["p2_max"],
                    "oil": True}


def test_lower_pressures_is_judged_on_peaks_as_well_and_says_both(report):
    """Issue 8: the rotary motor's peak p1 (distributor opening) is above the linear's."""
    by = {r["motor"]: r for r in report["rows"]}
    assert by["rotary"]["p1_max"] > by["linear"]["p1_max"]       # the physics at the defaults
    steady, peak = [c for c in report["claims"][0.0] if "pressures" in c.claim]
    assert steady.holds and not peak.holds
    assert "steady p1" in steady.detail and "peak p1" in peak.detail
    assert f"{by['rotary']['p1_max'] / 1e6:.2f}" in peak.detail


def test_claims_say_no_when_the_numbers_say_no():
    base = {"rammed": True, "t_ram": 0.9, "v_shell_end": 1.9, "p1_mean_steady": 1.8e6,
            "p2_mean_steady": 2.4e6, "p1_max": 3.0e6, "p2_max": 3.3e6, "q_supply_mean": 3e-3}
    rot = dict(base, t_ram=1.3, v_shell_end=1.4, p1_mean_steady=2.0e6, p1_max=3.5e6,
               q_supply_mean=2.9e-3)
    assert [c.holds for c in claims(base, rot)] == [False] * 5
    assert not any(c.holds for c in claims(base, dict(rot, rammed=False)))
    # peaks lower, steady higher: the two pressure claims part
    rot2 = dict(base, p1_mean_steady=1.9e6, p1_max=2.0e6, p2_max=1.0e6)
    steady, peak = claims(base, rot2)[2:4]
    assert not steady.holds and peak.holds


def test_parallel_and_serial_give_the_same_comparison():
    cfg = load_config(overrides={"control.mode": "ram"})
    a = compare(cfg, [0.0, 45.0], workers=2)
    b = compare(cfg, [0.0, 45.0], workers=1)
    assert a["rows"] == b["rows"]
    for key, r in a["results"].items():
        assert (r["v_shell"] == b["results"][key]["v_shell"]).all()


def _fake_rows(elevations):
    rows = []
    for j in elevations:
        for m, v in (("linear", 1.9), ("rotary", 1.9 - j / 100)):
            rows.append({"motor": m, "elevation_deg": j, "rammed": True, "reason": "x",
                         "t_ram": 0.9 + j / 100, "v_shell_end": v, "v_rammer_end": v,
                         "p1_mean_steady": 1.8e6, "p2_mean_steady": 2.4e6, "p1_max": 3e6,
                         "p2_max": 3.3e6, "q_supply_mean": 3e-3, "cavitation": False,
                         "verdict": "within", "timestep": 1e-4})
    return rows


def test_the_table_is_one_line_per_elevation_however_many():
    for elevations in ([0.0], [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0]):
        lines = table_lines(_fake_rows(elevations), elevations)
        assert len(lines) == 2 + len(elevations)            # two heading lines
        assert max(len(s) for s in lines) <= 115
        for j, line in zip(elevations, lines[2:], strict=True):
            assert line.strip().startswith(f"{j:g}°")


def test_the_claims_are_one_line_per_elevation(report):
    by = {0.0: report["claims"][0.0], 30.0: report["claims"][0.0]}
    lines = claims_lines(by)
    assert len(lines) == 1 + 2 and max(len(s) for s in lines) <= 100
    assert [s.split()[0] for s in lines[1:]] == ["0°", "30°"]
    n = sum(c.holds for c in report["claims"][0.0])
    assert lines[1].split()[1] == f"{n}/5"


def test_compare_png_one_colour_per_elevation_and_the_legend_outside_the_axes():
    cfg = load_config(overrides={"solver.duration": 0.3})
    elevations = [0.0, 20.0, 40.0, 60.0]
    cols = [[run_trial(cfg.replace({"motor": m, "mechanics.elevation_deg": j}))
             for j in elevations] for m in ("linear", "rotary")]
    fig = compare_figure(cols)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legend = fig.legends[0].get_window_extent(renderer)
    for ax in fig.axes:
        solid = {tuple(ln.get_color()) for ln in ax.get_lines() if ln.get_linestyle() == "-"}
        assert len(solid) == len(elevations)                   # one colour per elevation
        assert not legend.overlaps(ax.get_window_extent(renderer))
        assert ax.get_xlim()[0] == 0.0                          # time from 0
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert [f"{j:g}°" for j in elevations] == labels[:len(elevations)]


def test_compare_command_writes_files_that_parse(tmp_path):
    out = tmp_path / "cmp"
    p = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "compare", "--elevation", "0",
                        "30", "--set", "control.mode=ram", "--out", str(out)],
                       capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    assert "§6.5" in p.stdout and "§6.6" in p.stdout and "L/s" in p.stdout
    lines = p.stdout.splitlines()
    assert sum(1 for s in lines if s.strip().startswith("0°")) == 2     # table + claims
    assert sum(1 for s in lines if s.strip().startswith("30°")) == 2
    rows = list(csv.DictReader(open(out / "compare.csv")))
    assert {(r["motor"], float(r["elevation_deg"])) for r in rows} == {
        (m, j) for m in ("linear", "rotary") for j in (0.0, 30.0)}
    assert {float(r["timestep"]) for r in rows} == {1e-4}
    doc = json.loads((out / "compare.json").read_text())
    assert set(doc["claims"]) == {"0", "30"} and len(doc["claims"]["0"]) == 5
    assert (out / "compare.png").read_bytes()[:4] == b"\x89PNG"


@pytest.fixture(scope="module")
def singles():
    """The default cycle of each motor, run on its own (not through compare)."""
    return {m: run_trial(load_config(overrides={"motor": m})).summary
            for m in ("linear", "rotary")}


def test_rotary_summary_has_the_linear_keys(singles):
    assert set(singles["linear"]) == set(singles["rotary"])


def test_compare_rows_carry_the_cycle_keys_and_agree_with_single_trials(report, singles):
    cycle = ("outcome", "s_max", "f_retention", "retention_margin", "f_held", "t_reverse",
             "reverse_cause", "cycle_time", "oil_cycle", "suspect")
    assert set(cycle) <= set(ROW_KEYS)
    for row in report["rows"]:
        s = singles[row["motor"]]
        for k in ROW_KEYS:
            if k == "warnings":
                assert row[k] == (" | ".join(s["warnings"]) or None)
            elif k != "timestep":
                assert row[k] == s[k], k
        assert row["outcome"] == "seated" and row["cycle_time"] > 0 and row["oil_cycle"] > 0
    lines = cycle_lines(report["rows"], [0.0])
    assert "seated" in lines[2] and f"{singles['rotary']['f_held'] / 1e3:.2f}" in lines[2]


def test_the_held_thrust_fraction_is_said_with_its_figure(report, singles):
    """Issue 8: the rotary motor's held thrust is a fraction of the linear's; say so."""
    h = report["held"][0.0]
    frac = singles["rotary"]["f_held"] / singles["linear"]["f_held"]
    assert h["fraction"] == pytest.approx(frac) and frac < 0.25
    text = "\n".join(held_lines(report["held"]))
    assert f"the rotary motor's is {frac:.0%}\n  of the linear's" in text
    assert h["slow_margin_linear"] is None            # at 0° nothing pulls the shell out


def test_the_slow_shell_margin_is_the_band_law_with_the_held_thrust():
    """§7a with s_p = F_held/k_e: (η F_held + f m g cos j) / (m g sin j)."""
    import math

    s = run_trial(load_config(overrides={"motor": "rotary", "mechanics.elevation_deg": 75.0,
                                         "control.mode": "ram"})).summary
    assert slow_margin(s) is None                     # a ram has no reversal, no held thrust
    s = dict(s, f_held=1120.0)
    g, m, j = 9.81, 43.5, math.radians(75.0)
    want = (0.3 * 1120.0 + 0.15 * m * g * math.cos(j)) / (m * g * math.sin(j))
    assert slow_margin(s) == pytest.approx(want, rel=2e-3)
    assert slow_margin(s) < 1.0 < slow_margin(dict(s, f_held=6000.0))


@pytest.mark.parametrize("setting,needle", [
    ("rotary.rotor_inertia=-1e-3", "rotary.rotor_inertia"),
    ("rotary.rotor_inertia=0", "rotary.rotor_inertia"),
    ("rotary.pinion_radius=0", "rotary.pinion_radius"),
    ("rotary.opening_time=-0.01", "rotary.opening_time"),
    ("rotary.R1_start=1e12", "rotary.R1_start"),
    ("rotary.R2_start=1e11", "rotary.R2_start"),
    ("rotary.displacement=0", "rotary.displacement"),
    ("rotary.damping=300", "solver.timestep"),    # only the rotary trial refuses its step
])
def test_bad_rotary_input_exits_2_with_one_line(tmp_path, setting, needle):
    p = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "compare", "--set", setting,
                        "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       timeout=60, cwd=ROOT)
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and needle in p.stderr
    assert not (tmp_path / "o").exists()


def test_bad_elevation_list(tmp_path):
    p = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "compare", "--elevation", "0",
                        "90", "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       timeout=60, cwd=ROOT)
    assert p.returncode == 2 and "mechanics.elevation_deg" in p.stderr
    assert not (tmp_path / "o").exists()
