"""The paper's design comparison (issue 3): rotary against linear motor."""

import csv
import json
import subprocess
import sys

import pytest

from rammer_mj import load_config
from rammer_mj.compare import claims, compare


@pytest.fixture(scope="module")
def report():
    return compare(load_config())


def test_at_the_defaults_the_paper_comparison_holds(report):
    by = {r["motor"]: r for r in report["rows"]}
    lin, rot = by["linear"], by["rotary"]
    assert lin["rammed"] and rot["rammed"]
    # lower pressures in the rotary motor (§6 item 5)
    assert rot["p1_mean_steady"] < lin["p1_mean_steady"]
    assert rot["p2_mean_steady"] < lin["p2_mean_steady"]
    # supply flow about 3e-3 against 0.5e-3 m³/s (§6 item 6)
    assert lin["q_supply_mean"] == pytest.approx(3e-3, rel=0.1)
    assert rot["q_supply_mean"] == pytest.approx(0.5e-3, rel=0.2)
    # the same velocities (within 10 %) after a similar time
    assert rot["v_shell_end"] == pytest.approx(lin["v_shell_end"], rel=0.1)
    assert rot["t_ram"] == pytest.approx(lin["t_ram"], rel=0.15)
    assert all(c.holds for c in report["claims"][0.0])


def test_claims_say_no_when_the_numbers_say_no():
    base = {"rammed": True, "t_ram": 0.9, "v_shell_end": 1.9, "p1_mean_steady": 1.8e6,
            "p2_mean_steady": 2.4e6, "q_supply_mean": 3e-3}
    rot = dict(base, t_ram=1.3, v_shell_end=1.4, p1_mean_steady=2.0e6, q_supply_mean=2.9e-3)
    verdicts = [c.holds for c in claims(base, rot)]
    assert verdicts == [False, False, False, False]
    assert not any(c.holds for c in claims(base, dict(rot, rammed=False)))


def test_compare_command_writes_files_that_parse(tmp_path):
    out = tmp_path / "cmp"
    p = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "compare", "--elevation", "0",
                        "30", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "§6.5" in p.stdout and "§6.6" in p.stdout and "L/s" in p.stdout and "m³/s" in p.stdout
    rows = list(csv.DictReader(open(out / "compare.csv")))
    assert {(r["motor"], float(r["elevation_deg"])) for r in rows} == {
        (m, j) for m in ("linear", "rotary") for j in (0.0, 30.0)}
    doc = json.loads((out / "compare.json").read_text())
    assert set(doc["claims"]) == {"0", "30"} and len(doc["claims"]["0"]) == 4
    assert (out / "compare.png").read_bytes()[:4] == b"\x89PNG"


def test_rotary_summary_has_the_linear_keys():
    from rammer_mj import run_trial

    lin = run_trial(load_config())
    rot = run_trial(load_config(overrides={"motor": "rotary"}))
    assert set(lin.summary) == set(rot.summary)


@pytest.mark.parametrize("setting,needle", [
    ("rotary.rotor_inertia=-1e-3", "rotary.rotor_inertia"),
    ("rotary.rotor_inertia=0", "rotary.rotor_inertia"),
    ("rotary.pinion_radius=0", "rotary.pinion_radius"),
    ("rotary.opening_time=-0.01", "rotary.opening_time"),
    ("rotary.R1_start=1e12", "rotary.R1_start"),
    ("rotary.R2_start=1e11", "rotary.R2_start"),
    ("rotary.displacement=0", "rotary.displacement"),
])
def test_bad_rotary_input_exits_2_with_one_line(tmp_path, setting, needle):
    p = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "compare", "--set", setting,
                        "--out", str(tmp_path / "o")], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and needle in p.stderr
    assert not (tmp_path / "o").exists()


def test_bad_elevation_list(tmp_path):
    p = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "compare", "--elevation", "0",
                        "90", "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 2 and "mechanics.elevation_deg" in p.stderr
    assert not (tmp_path / "o").exists()
