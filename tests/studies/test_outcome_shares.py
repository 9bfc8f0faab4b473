"""Monte Carlo reliability (issue 8 item 6): the shares that fell back and were not rammed.

A real Monte Carlo study where all three outcomes occur: flick ramming at 75°
(the distributor reverses at control.reverse_position, the shell flies on) with
the reversal point drawn across the few millimetres where the free shell's
arrival speed crosses §7a's threshold (≈ 0.30 m/s at 75°): earlier it never
reaches the end position, a little later it arrives too slowly and falls back,
later still it seats.  The rotary motor, slower, is not rammed at all there.
"""

from __future__ import annotations

import contextlib
import io

import pytest
from scipy.stats import binomtest

from rammer_mj.cli import main
from rammer_mj.studies import read_rows
from rammer_mj.studies.api import Table

ARGS = ["sweep", "--samples", "12", "--seed", "1",
        "--vary", "control.reverse_position=uniform(1.468,1.482)",
        "--vary", "motor=choice(linear,rotary)",
        "--set", "mechanics.elevation_deg=75", "--set", "solver.duration=3", "--no-plot"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("mc") / "s"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main([*ARGS, "--workers", "2", "--out", str(out)]) == 0
    return read_rows(out / "results.csv"), buf.getvalue()


def _wilson(k: int, n: int) -> tuple[float, float]:
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    return ci.low, ci.high


def test_the_shares_are_the_counts_in_the_rows_with_scipys_wilson_interval(study):
    rows, _ = study
    table = Table(rows)
    outcomes = [r["outcome"] for r in rows]
    assert "fell back" in outcomes and "not rammed" in outcomes and "seated" in outcomes
    for o, sh in table.shares().items():
        k = outcomes.count(o)
        assert (sh.k, sh.n) == (k, len(rows))
        assert (sh.lo, sh.hi) == pytest.approx(_wilson(k, len(rows)), abs=1e-12)
    for (motor,), shares in table.shares(by=["motor"]).items():
        mine = [r["outcome"] for r in rows if r["motor"] == motor]
        for o, sh in shares.items():
            assert (sh.k, sh.n) == (mine.count(o), len(mine))
            assert (sh.lo, sh.hi) == pytest.approx(_wilson(mine.count(o), len(mine)), abs=1e-12)


def test_a_fall_back_is_a_shell_that_arrived_below_the_threshold(study):
    """§7a at 75°, f = 0.15: a free shell arriving below ≈ 0.25 m/s falls back, above ≈ 0.32
    m/s stays (MODEL.md's calibration)."""
    rows, _ = study
    fell = [r["v_shell_end"] for r in rows if r["outcome"] == "fell back"]
    seated = [r["v_shell_end"] for r in rows if r["outcome"] == "seated"]
    assert fell and seated and max(fell) < 0.30 < min(seated)
    assert all(r["retention_margin"] < 1.0 for r in rows if r["outcome"] == "fell back")


def test_the_printed_report_gives_both_shares_per_group(study):
    rows, text = study
    for motor in ("linear", "rotary"):
        mine = [r["outcome"] for r in rows if r["motor"] == motor]
        block = text.split(f"{motor} motor:", 1)[1].split(" motor:", 1)[0]
        for o in ("fell back", "not rammed"):
            k, n = mine.count(o), len(mine)
            lo, hi = _wilson(k, n)
            want = (f"{o:<16s} {k} of {n} = {100 * k / n:.1f} % "
                    f"(95 % Wilson CI {100 * lo:.1f}–{100 * hi:.1f} %)")
            assert want in block, (want, block)
