"""rammer-mj compare --designs (MODEL.md §8): the original cylinder against the regenerative
one with a flow-limited pump, the flow limit where each fails, where the paper's remark holds."""

import json
import subprocess
import sys

import pytest

from rammer_mj import ConfigError, load_config
from rammer_mj.studies.designs import _threshold, compare_designs, good, parse_designs, write


def test_parse_designs():
    assert parse_designs("original, regenerative,rotary") == ("original", "regenerative",
                                                             "rotary")
    with pytest.raises(ConfigError, match="unknown design cylinder"):
        parse_designs("original,cylinder")


def test_threshold_is_where_every_larger_flow_is_good():
    assert _threshold([(1, False), (2, True), (3, False), (4, True), (5, True)]) == (3, 4)
    assert _threshold([(1, True), (2, True)]) == (None, 1)
    assert _threshold([(1, True), (2, False)]) == (2, None)


def test_good_needs_table1_the_design_velocity_and_a_seated_shell():
    row = {"rammed": True, "verdict": "within", "outcome": "seated", "v_shell_end": 1.0,
           "error": None}
    assert good(row, True) and good(row, True, 0.9) and not good(row, True, 1.1)
    assert not good({**row, "outcome": "fell back"}, True) and good({**row, "outcome": None}, False)
    assert not good({**row, "verdict": "below"}, False)


def test_the_original_design_fails_at_a_flow_where_the_regenerative_does_not(tmp_path):
    """Ram mode at 0°: Table 1's 0.3 m/s at the end position needs about (S1 − S2)·0.3
    = 0.48 L/s from the pump in the regenerative circuit, S1·0.3 = 0.59 L/s in the
    original; between them the paper's remark holds."""
    cfg = load_config(overrides={"control.mode": "ram", "solver.timestep": "auto"})
    flows = [0.5e-3, 0.75e-3, 3e-3]
    rep = compare_designs(cfg, ["original", "regenerative"], flows=flows, refine=0, workers=1)
    th = rep["thresholds"]
    assert th[(0.0, "regenerative")] == (None, 0.5e-3)
    assert th[(0.0, "original")] == (0.5e-3, 0.75e-3)
    by = {(r["design"], r["pump_flow"]): r for r in rep["sweep"]}
    slow = by[("original", 0.5e-3)]
    assert not slow["good"] and (not slow["rammed"] or slow["verdict"] == "below")
    # the same pump flow rams the regenerative cylinder faster: it needs S1 − S2, not S1
    assert by[("regenerative", 3e-3)]["t_ram"] < by[("original", 3e-3)]["t_ram"]
    # on eq. 15's unlimited source both are within Table 1, the regenerative faster
    rows = {r["design"]: r for r in rep["rows"]}
    assert rows["original"]["verdict"] == rows["regenerative"]["verdict"] == "within"
    assert rows["regenerative"]["v_shell_end"] > rows["original"]["v_shell_end"]
    out = write(rep, tmp_path / "d")
    doc = json.loads((out / "compare.json").read_text())
    assert "remark holds" in doc["remark"][0]
    assert (out / "compare.png").read_bytes()[:4] == b"\x89PNG"


def test_bad_design_input_is_one_line_exit_2(tmp_path):
    for args, needle in ((["--designs", "origin"], "unknown design origin"),
                         (["--designs", "original", "--flows", "0,1"], "L/s"),
                         (["--designs", "original", "--velocity", "-1"], "--velocity")):
        p = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "compare", *args, "--out",
                            str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
        assert p.returncode == 2, p.stderr
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], p.stderr
        assert not (tmp_path / "o").exists()
