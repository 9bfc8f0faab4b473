"""The two engines' summaries, key by key (issue 14 §3; CYCLE.md "Summary keys").

The reference computes its summary from its own dense solution (exact peaks,
exact time averages, event roots), the MuJoCo trial through
``results.make_result`` from its series, so each figure a user reads is
checked by an independent computation.  Tolerances are per key, about three
times the worst difference measured on the ram-mode validation cases (which
is given beside each): exact for the categorical keys.

The cycle keys (``outcome``, ``s_max`` …) are compared when the MuJoCo
engine reports them (after the cycle engine is merged); the reference must
report every key of CYCLE.md now.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rammer_mj import load_config, run_trial
from rammer_mj.results import make_result
from rammer_mj.stability import check_timestep
from rammer_mj.validation import CASES

EXISTING = ("engine", "motor", "rammed", "reason", "verdict", "t_ram", "v_shell_end",
            "v_rammer_end", "t_engage", "p1_max", "p2_max", "p1_mean_steady", "p2_mean_steady",
            "q_supply_mean", "v_shell_max", "cavitation", "t_end", "steps", "warnings", "config")
NEW = ("outcome", "outcome_detail", "s_max", "f_band_max", "f_retention", "retention_margin",
       "t_reverse", "reverse_cause", "f_held", "cycle_time", "oil_cycle", "p1_max_cycle",
       "p2_max_cycle", "f_link_max", "engaged_at_end", "gap_at_end", "suspect", "table1_band")
# §7's keys: None in ram mode (no band, no reversal)
CYCLE_ONLY = ("outcome", "outcome_detail", "s_max", "f_band_max", "f_retention",
              "retention_margin", "t_reverse", "reverse_cause", "f_held", "cycle_time")

CATEGORICAL = ("motor", "rammed", "reason", "verdict", "cavitation", "outcome", "reverse_cause",
               "suspect", "table1_band")
# relative tolerances: key → (bound, worst measured on CASES)
REL = {
    "v_shell_end": (2e-3, 7.4e-4),      # linear-very-stiff: the stiff contact at the end
    "v_shell_max": (5e-4, 1.7e-4),
    "p1_max": (1e-3, 3.1e-4),           # linear-damped-2000
    "p2_max": (1e-3, 2.3e-4),
    "p1_max_cycle": (1e-3, 3.1e-4),
    "p2_max_cycle": (1e-3, 2.3e-4),
    "p1_mean_steady": (1e-4, 3.1e-5),   # linear-surging-source-30deg
    "p2_mean_steady": (1e-4, 3.1e-5),
    "q_supply_mean": (1e-4, 2.9e-5),
    "oil_cycle": (3e-4, 9.6e-5),        # the trapezoid of MuJoCo's series, measured
    "f_link_max": (2e-2, 7.1e-3),       # a damped linkage's force jumps at contact
}
# absolute tolerances [s, m]
ABS = {
    "t_ram": (2e-5, 6.1e-6),
    "t_end": (2e-5, 6.1e-6),
    "t_engage": (1e-5, 2.8e-6),
    "gap_at_end": (1e-5, 1e-6),       # issue 14: 1e-4 let a 60 µm error of x_r(t_ram) pass
}
RESOLVED_COMPRESSION = 1e-4  # m: engaged_at_end is compared where |c(t_ram)| exceeds this


class _Pairs(dict):
    """(MuJoCo, reference) per case, run when first asked for (``-k`` one case runs one)."""

    def __missing__(self, name):
        cfg = load_config(overrides=CASES[name])
        self[name] = pair = (run_trial(cfg), run_trial(cfg, engine="reference"))
        return pair


@pytest.fixture(scope="module")
def pairs():
    return _Pairs()


def warning_kinds(warnings: list[str]) -> list[str]:
    """What each warning is about (its numbers are each engine's own)."""
    kinds = []
    for w in warnings:
        for key in ("linkage compressed", "front stop", "peak shell velocity",
                    "within solver.duration"):
            if key in w:
                kinds.append(key)
                break
        else:
            kinds.append(w)
    return sorted(kinds)


def test_the_reference_reports_every_key_of_the_contract(pairs):
    for name in CASES:
        _, b = pairs[name]
        assert set(EXISTING + NEW) <= set(b.summary)
        assert b.summary["engine"] == "reference"
        for key in CYCLE_ONLY:  # ram mode: no band, no reversal
            assert b.summary[key] is None, key


@pytest.mark.parametrize("name", list(CASES))
def test_summaries_agree_key_by_key(pairs, name):
    a, b = pairs[name]
    sa, sb = a.summary, b.summary
    assert sa["engine"] == "mujoco"
    missing = [k for k in EXISTING if k not in sa]
    assert not missing, f"the MuJoCo summary lacks {missing}"
    cycle_engine = "outcome" in sa
    if cycle_engine:
        missing = [k for k in NEW if k not in sa]
        assert not missing, f"the MuJoCo summary has some of CYCLE.md's new keys, not {missing}"
    keys = [k for k in EXISTING + NEW if k in sa]
    for key in keys:
        va, vb = sa[key], sb[key]
        if key in ("engine", "outcome_detail"):
            continue      # the engine's name; a line of words with each engine's numbers
        if key == "config":
            assert va == vb
        elif key == "warnings":
            own = set(check_timestep(a.config).warnings)  # MuJoCo's step criterion, its own
            assert warning_kinds([w for w in va if w not in own]) == warning_kinds(vb)
        elif key in CATEGORICAL:
            assert (list(va) if key == "table1_band" else va) == \
                (list(vb) if key == "table1_band" else vb), key
        elif va is None or vb is None:
            assert va is None and vb is None, (key, va, vb)
        elif key == "steps":
            assert abs(va - vb) <= 1
        elif key == "engaged_at_end":
            if abs(b.extra["compression_at_end"]) > RESOLVED_COMPRESSION:
                assert va == vb, (key, b.extra["compression_at_end"])
        elif key == "v_rammer_end":
            assert abs(va - vb) <= 4e-3 * sb["v_shell_max"], (key, va, vb)
        elif key in REL:
            assert va == pytest.approx(vb, rel=REL[key][0]), key
        elif key in ABS:
            assert va == pytest.approx(vb, abs=ABS[key][0]), key
        else:
            pytest.fail(f"no tolerance stated for summary key {key!r}")


def test_the_stated_tolerances_are_tighter_than_the_accuracy_bounds():
    """Each key's bound sits a few times above its measured worst case, never below it."""
    for bound, worst in [*REL.values(), *ABS.values()]:
        assert worst < bound <= 10 * worst + 1e-4


@pytest.mark.parametrize("name", ["linear-default", "linear-surging-source-30deg",
                                  "rotary-default", "linear-damped-2000"])
def test_own_summary_matches_make_result_on_its_own_series(pairs, name):
    """The reference's exact peaks and time averages against the sample statistics that
    make_result takes of the same solution: they differ by the sampling alone."""
    _, b = pairs[name]
    s = b.summary
    m = make_result(b.config, "reference", b.series, rammed=s["rammed"], t_ram=s["t_ram"],
                    v_shell_end=s["v_shell_end"], v_rammer_end=s["v_rammer_end"],
                    t_engage=s["t_engage"], reason=s["reason"], cavitation=s["cavitation"],
                    t_end=s["t_end"]).summary
    for key in ("p1_max", "p2_max", "v_shell_max"):
        # a sample max is below the true one by at most ½ Δt² |f''|/4 ≈ 1e-5 here
        assert 0.0 <= s[key] - m[key] <= 1e-4 * abs(s[key]), key
    for key in ("p1_mean_steady", "p2_mean_steady", "q_supply_mean"):
        assert s[key] == pytest.approx(m[key], rel=5e-5), key
    assert s["verdict"] == m["verdict"] and s["warnings"] == m["warnings"]
    # the exact integral of the supply against the trapezoid of the samples
    t, q = b["t"], b["q_supply"]
    assert s["oil_cycle"] == pytest.approx(np.trapezoid(q, t), rel=2e-4)
    assert s["f_link_max"] >= b["force_link"].max() - 1e-9


def test_warnings_computed_by_the_reference_itself():
    """The peak-velocity warning (CYCLE.md), and the plausibility warnings, from the
    reference's own code: k = 5e4 N/m flicks the shell to 3.01 m/s before the end."""
    r = run_trial(load_config(overrides={"mechanics.linkage_stiffness": 5e4,
                                         "control.mode": "ram"}), engine="reference")
    s = r.summary
    assert 3.0 < s["v_shell_max"] < 3.05 and s["v_shell_end"] < 3.0
    assert warning_kinds(s["warnings"]) == ["peak shell velocity"] and s["suspect"]
    assert f"{s['v_shell_max']:.2f} m/s" in s["warnings"][0]
    ok = run_trial(load_config(overrides={"control.mode": "ram"}), engine="reference").summary
    assert ok["warnings"] == [] and not ok["suspect"]
    assert math.isclose(ok["table1_band"][0], 0.3) and math.isclose(ok["table1_band"][1], 3.0)
