"""A trial's row carries every summary key a study needs (issue 8 item 6, issue 13's pump)."""

from rammer_mj import load_config, run_trial
from rammer_mj.studies import SUMMARY_COLUMNS
from rammer_mj.studies.trial import run_row

SHORT = {"solver.duration": 0.05}


def test_a_row_is_the_trials_summary_less_config():
    base = load_config(overrides=SHORT)
    row = run_row({**SHORT}, {"mechanics.elevation_deg": 30.0})
    s = run_trial(base.replace({"mechanics.elevation_deg": 30.0})).summary
    assert set(SUMMARY_COLUMNS) <= set(row)
    for k in SUMMARY_COLUMNS:
        assert row[k] == s.get(k), k
    assert row["suspect"] is True and row["warnings"]      # cut short: duration exceeded
    assert row["p_s_min"] is None                          # a pressure source has no node


def test_a_pump_row_carries_the_supply_node():
    row = run_row({**SHORT, "source.kind": "pump"}, {})
    assert row["error"] is None, row["error"]
    assert row["p_s_min"] > 0 and row["q_pump_mean"] > 0 and row["p_s_mean_steady"] > 0


def test_the_sweep_table_never_shows_a_suspect_row_as_a_clean_verdict():
    from rammer_mj.studies.report import table_lines
    base = {"index": 0, "verdict": "within", "outcome": "seated", "t_ram": 0.9,
            "v_shell_end": 1.9, "s_max": 0.015, "p1_max": 3e6, "error": "", "warnings": ""}
    clean = dict(base, suspect=False)
    warned = dict(base, index=1, suspect=True, warnings="rammer on its front stop")
    lines = table_lines([clean, warned], [])
    assert "SUSPECT" not in lines[1] and "within" in lines[1]
    assert "within SUSPECT" in lines[2] and "front stop" in lines[2]
