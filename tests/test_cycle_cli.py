"""The cycle's outputs as a user meets them: summary.json, timeseries.csv, the printed
summary, ram.png and `trial --strict` (issue 8: honest verdicts)."""

import csv
import json

import pytest

from rammer_mj.cli import EXIT_SUSPECT, build_parser, format_summary, main
from rammer_mj.plots import outcome_text, verdict_text
from rammer_mj.signals import AMBER, GREEN, RED

CYCLE_KEYS = {"outcome", "outcome_detail", "s_max", "f_band_max", "f_retention",
              "retention_margin", "t_reverse", "reverse_cause", "f_held", "cycle_time",
              "oil_cycle", "p1_max_cycle", "p2_max_cycle", "f_link_max", "engaged_at_end",
              "gap_at_end", "suspect", "table1_band"}


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cycle") / "run"
    assert main(["trial", "-q", "--every", "5", "--out", str(out)]) == 0
    return out


def test_a_default_trial_writes_the_cycle(default_run):
    s = json.loads((default_run / "summary.json").read_text())
    assert CYCLE_KEYS <= set(s)
    assert s["outcome"] == "seated" and s["reason"] == "cycle complete"
    assert s["suspect"] is False and s["warnings"] == []
    with open(default_run / "timeseries.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {"force_band", "distributor"} <= set(rows[0])
    words = [r["distributor"] for r in rows]
    assert words[0] == "extend" and words[-1] == "retract" and "switching" in words
    assert max(float(r["force_band"]) for r in rows) > 5e3
    png = (default_run / "ram.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 40_000


def test_the_printed_summary_names_the_run_and_puts_verdict_and_outcome_side_by_side(
        default_run):
    s = json.loads((default_run / "summary.json").read_text())
    text = format_summary(s)
    for needle in ("linear motor", "152mm round 43.5 kg", "tray friction f = 0.15",
                   "k_RAM = 200 kN/m", "supply 3.90 MPa", "elevation 0°",
                   "verdict            within", "outcome            seated",
                   "reversal           ", "pressure switch", "held thrust",
                   "rammer back and at rest", "oil", "linkage engaged"):
        assert needle in text, needle
    assert "SUSPECT" not in text


def _suspect_summary(tmp_path, *extra):
    out = tmp_path / "sus"
    code = main(["trial", "-q", "--no-plot", "--set", "control.mode=ram", "--set",
                 "mechanics.linkage_stiffness=200", *extra, "--out", str(out)])
    return code, json.loads((out / "summary.json").read_text())


def test_strict_makes_a_suspect_trial_exit_non_zero_and_still_writes_it(tmp_path, capsys):
    code, s = _suspect_summary(tmp_path, "--strict")
    assert code == EXIT_SUSPECT == 3
    assert s["suspect"] is True and s["warnings"]
    err = capsys.readouterr().err
    assert "suspect" in err and "exit status 3" in err and len(err.strip().splitlines()) == 1
    # without --strict the same trial exits 0; a clean one exits 0 with --strict
    assert _suspect_summary(tmp_path)[0] == 0
    assert main(["trial", "-q", "--no-plot", "--strict", "--set", "control.mode=ram",
                 "--out", str(tmp_path / "clean")]) == 0


def test_help_says_which_exit_status_strict_gives():
    sub = build_parser()._subparsers._group_actions[0].choices["trial"]
    text = sub.format_help()
    assert "--strict" in text and "3" in text and "suspect" in text


def test_a_suspect_run_is_never_a_clean_green_pass(tmp_path):
    _, s = _suspect_summary(tmp_path)
    assert s["verdict"] == "within"            # the velocity is inside the band ...
    words, colour = verdict_text(s)
    assert colour == AMBER != GREEN and "SUSPECT" in words   # ... but the run is suspect
    text = format_summary(s)
    line = next(ln for ln in text.splitlines() if ln.strip().startswith("verdict"))
    assert "SUSPECT" in line
    # the outcome, had it seated, would be amber too
    seated = dict(s, outcome="seated", outcome_detail="seated 1.0 mm deep", cycle_time=3.0,
                  oil_cycle=1e-3)
    assert outcome_text(seated)[1] == AMBER
    assert outcome_text(dict(seated, suspect=False))[1] == GREEN
    assert outcome_text(dict(seated, outcome="fell back"))[1] == RED
    assert outcome_text(dict(s, outcome=None)) is None
    assert verdict_text(dict(s, suspect=False))[1] == GREEN
    assert verdict_text(dict(s, verdict="above"))[1] == RED
