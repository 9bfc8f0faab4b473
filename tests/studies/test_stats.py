"""Shares, Wilson intervals and summaries per group."""

import math

import pytest

from rammer_mj.studies import wilson_interval
from rammer_mj.studies.stats import group_summary, groups, share


def _wilson_formula(k, n, z=1.959963984540054):
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


@pytest.mark.parametrize("k, n", [(5, 20), (0, 36), (10, 10), (1, 3), (37, 1000)])
def test_wilson_interval_is_the_score_interval(k, n):
    lo, hi = wilson_interval(k, n)
    a, b = _wilson_formula(k, n)
    assert lo == pytest.approx(a, abs=1e-12) and hi == pytest.approx(b, abs=1e-12)
    assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_wilson_interval_known_values():
    assert wilson_interval(5, 20) == pytest.approx((0.1119, 0.4687), abs=1e-4)
    assert wilson_interval(0, 36)[0] == 0.0
    assert wilson_interval(0, 36)[1] == pytest.approx(0.0964, abs=1e-4)
    assert wilson_interval(10, 10)[1] == 1.0
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_shares_leave_failed_trials_out():
    rows = [{"verdict": "below"}, {"verdict": "within"}, {"verdict": "not rammed"},
            {"error": "boom"}]
    s = share(rows, lambda r: r.get("verdict") in ("below", "above", "not rammed"))
    assert (s.k, s.n) == (2, 3)
    assert s.text().startswith("2 of 3 = 66.7 % (95 % Wilson CI ")


def test_groups_are_summarised_apart():
    rows = [{"motor": m, "rammed": True, "verdict": "within", "v_shell_end": v,
             "t_ram": 1.0, "p1_max": 3e6} for m, v in
            (("linear", 1.9), ("linear", 1.8), ("rotary", 1.3), ("rotary", 1.5))]
    g = groups(rows, ["motor"])
    assert list(g) == [("linear",), ("rotary",)]
    lin, rot = (group_summary(x) for x in g.values())
    assert lin["v_shell_end"]["min"] == 1.8 and lin["v_shell_end"]["max"] == 1.9
    assert rot["v_shell_end"]["mean"] == pytest.approx(1.4)
    assert lin["verdicts"] == {"within": 2} and lin["failed"] == 0
