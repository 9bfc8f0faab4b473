"""Every verdict rule at its edges, through real trials (issue 14 §1).

Table 1's limits (the paper's, written out here again so that a changed band in
``rammer_mj.table1`` is caught): for each limit a root finder sets the supply
pressure whose end velocity is exactly the limit, and trials 1 % of pressure either
side must get the verdict of their side, for every kind of round whose band has that
limit.  Then the outcome rules (rammed or not, seated or fell back) and each warning
that makes a trial suspect, just inside and just outside its threshold.

The trials are short ram-mode rams at a coarse fixed step (0.3 ms) with a steady
source (no pulsation: the end velocity is then monotone in the pressure); each root
is found once per test session.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from scipy.optimize import brentq

from rammer_mj import load_config, run_trial
from rammer_mj.model import GRAVITY

DT = 3e-4
RAM = {"control.mode": "ram", "solver.timestep": DT, "source.pressure_amplitude": 0.0}

# Table 1 (paper), per kind: (limit [m/s], verdict just below, verdict just above)
PAPER = {
    "projectile": [(0.3, "below", "within"), (3.0, "within", "above")],
    "charge": [(0.3, "below", "within"), (1.0, "within", "marginal"),
               (1.4, "marginal", "above")],
    "unitary": [(0.6, "below", "marginal"), (1.0, "marginal", "within"),
                (4.0, "within", "marginal"), (6.5, "marginal", "above")],
}
OUTER = {"projectile": [0.3, 3.0], "charge": [0.3, 1.4], "unitary": [0.6, 6.5]}
EDGES = [(kind, lim, lo, hi) for kind, rows in PAPER.items() for lim, lo, hi in rows]
# supply pressure brackets [Pa] of each limit (the default ram: 3.9 MPa gives 1.91 m/s)
BRACKET = {0.3: (0.34e6, 0.6e6), 0.6: (0.6e6, 1.2e6), 1.0: (1.2e6, 2.2e6),
           1.4: (1.8e6, 3.2e6), 3.0: (5e6, 9e6), 4.0: (8e6, 13e6), 6.5: (14e6, 24e6)}
SIDE = 0.01   # the trials either side: the root pressure ∓ 1 %


@cache
def _run(items: tuple, engine: str = "mujoco"):
    return run_trial(load_config(overrides=dict(items)), engine=engine)


def trial(engine: str = "mujoco", **over):
    """A trial of RAM with ``over`` (keys with '__' for '.'), run once per session."""
    cfg = {**RAM, **{k.replace("__", "."): v for k, v in over.items()}}
    return _run(tuple(sorted(cfg.items())), engine)


def v_end(p: float, **over) -> float:
    s = trial(source__pressure_mean=p, **over).summary
    return s["v_shell_end"] if s["rammed"] else 0.0


@cache
def root_pressure(limit: float) -> float:
    """The supply pressure whose ram ends at exactly ``limit`` m/s (Brent)."""
    return brentq(lambda p: v_end(p) - limit, *BRACKET[limit], rtol=1e-3)


@pytest.mark.parametrize("kind, limit, below, above", EDGES,
                         ids=[f"{k}-{lim:g}" for k, lim, _, _ in EDGES])
def test_table1_band_just_inside_and_outside_each_limit(kind, limit, below, above):
    p = root_pressure(limit)
    for factor, side in ((1 - SIDE, below), (1 + SIDE, above)):
        s = trial(source__pressure_mean=p * factor, ammunition__kind=kind).summary
        assert s["rammed"] and s["reason"] == "end position reached"
        v = s["v_shell_end"]
        # just on its side: within 1.5 % of the limit
        assert (v < limit if factor < 1 else v > limit), (v, limit)
        assert abs(v / limit - 1) < 0.015, (v, limit)
        assert s["verdict"] == side, (kind, v, s["verdict"])
        assert s["table1_band"] == pytest.approx(OUTER[kind])


def test_the_kind_selects_the_band_and_nothing_else():
    """The same ram for every kind: the series are equal, only the verdict differs."""
    runs = {k: trial(source__pressure_mean=root_pressure(1.0) * 1.01, ammunition__kind=k)
            for k in PAPER}
    for col in runs["projectile"].series:
        assert np.array_equal(runs["projectile"][col], runs["unitary"][col]), col
    assert [runs[k].summary["verdict"] for k in PAPER] == ["within", "marginal", "within"]


@pytest.mark.parametrize("limit", [3.0])
def test_the_reference_engine_gives_the_same_verdicts_at_the_edges(limit):
    """The reference's own summary (rammer_mj.reference.summary) at the same pressures."""
    p = root_pressure(limit)
    for factor in (1 - SIDE, 1 + SIDE):
        a = trial(source__pressure_mean=p * factor).summary
        b = trial("reference", source__pressure_mean=p * factor).summary
        assert b["verdict"] == a["verdict"]
        assert b["v_shell_end"] == pytest.approx(a["v_shell_end"], rel=2e-3)


# ------------------------------------------------------------------ warnings → suspect

def kinds(s) -> list[str]:
    out = []
    for w in s["warnings"]:
        for key in ("linkage compressed", "front stop", "peak shell velocity",
                    "within solver.duration", "resolves the engaged linkage"):
            if key in w:
                out.append(key)
    assert len(out) == len(s["warnings"]), s["warnings"]
    assert s["suspect"] == bool(s["warnings"])
    return out


def test_peak_velocity_warning_at_the_end_velocity_edge():
    """Just below 3 m/s at the end the flick on the way was above it: warned, suspect; just
    above, the verdict itself says 'above' and there is nothing to warn of."""
    p = root_pressure(3.0)
    inside = trial(source__pressure_mean=p * (1 - SIDE)).summary
    outside = trial(source__pressure_mean=p * (1 + SIDE)).summary
    assert inside["v_shell_max"] > 3.0 > inside["v_shell_end"]
    assert kinds(inside) == ["peak shell velocity"] and inside["verdict"] == "within"
    assert kinds(outside) == [] and outside["verdict"] == "above"


@pytest.mark.parametrize("kind, hi", [("projectile", 3.0), ("charge", 1.4)])
def test_peak_velocity_warning_at_the_peak_edge(kind, hi):
    """The peak shell velocity just below and just above the band's highest limit."""
    def peak(p):
        return trial(source__pressure_mean=p, ammunition__kind=kind).summary["v_shell_max"]

    lo, up = (1.5e6, 3.2e6) if kind == "charge" else (3.5e6, 6e6)
    p = brentq(lambda p: peak(p) - hi, lo, up, rtol=1e-3)
    below = trial(source__pressure_mean=p * (1 - SIDE), ammunition__kind=kind).summary
    above = trial(source__pressure_mean=p * (1 + SIDE), ammunition__kind=kind).summary
    assert below["v_shell_max"] < hi < above["v_shell_max"]
    assert above["v_shell_end"] < hi          # the end velocity stays inside
    assert kinds(below) == [] and not below["suspect"]
    assert kinds(above) == ["peak shell velocity"] and above["suspect"]
    assert f"Table 1's {hi:g} m/s" in above["warnings"][0]
    assert below["verdict"] == above["verdict"]


def _compression(r) -> float:
    return float((r["x_rammer"] - r["x_shell"] - r.config["mechanics.clearance"]).max())


def test_linkage_compression_warning_at_50_mm():
    """A linkage compressed more than 50 mm is no linkage (k typed in kN/m): the supply
    pressure that compresses it by exactly 50 mm, ∓ 1 %."""
    p = brentq(lambda p: _compression(trial(source__pressure_mean=p)) - 0.05, 20e6, 40e6,
               rtol=1e-3)
    below = trial(source__pressure_mean=p * (1 - SIDE))
    above = trial(source__pressure_mean=p * (1 + SIDE))
    assert _compression(below) < 0.05 < _compression(above)
    assert kinds(below.summary) == []
    assert kinds(above.summary) == ["linkage compressed"] and above.summary["suspect"]
    assert below.summary["verdict"] == above.summary["verdict"] == "above"


def test_front_stop_warning_at_the_stroke():
    """The rammer within 0.1 mm of its front stop before the end position: the stroke set
    0.1 mm either side of that."""
    x_max = float(trial()["x_rammer"].max())
    clear = trial(linear__stroke=x_max + 2e-4)
    hit = trial(linear__stroke=x_max)
    assert clear.summary["rammed"] and hit.summary["rammed"]
    assert float(clear["x_rammer"].max()) < clear.config["linear.stroke"] - 1e-4
    assert kinds(clear.summary) == []
    assert kinds(hit.summary) == ["front stop"] and hit.summary["suspect"]


def test_duration_warning_either_side_of_the_time_to_ram():
    t_ram = trial().summary["t_ram"]
    enough = trial(solver__duration=t_ram + 2 * DT).summary
    n_short = math.floor(t_ram / DT) - 2          # a duration of whole steps, as people type
    short = trial(solver__duration=n_short * DT).summary
    assert enough["rammed"] and kinds(enough) == []
    assert enough["t_ram"] == t_ram
    assert not short["rammed"] and short["reason"] == "duration exceeded"
    assert kinds(short) == ["within solver.duration"] and short["verdict"] == "not rammed"
    # the trial runs up to solver.duration itself, not a step short of it
    assert short["t_end"] == pytest.approx(n_short * DT, abs=1e-9)
    assert short["steps"] == n_short


def test_timestep_warning_at_30_steps_per_linkage_half_period():
    """A stiff linkage resolved by fewer than 30 steps a half-period runs with a warning;
    the half-period is π/ω, ω² = k (1/m_r + 1/m_s) (stated here, not read from the code)."""
    k, m_r, m_s = 1e8, 15.0, 43.5
    half = math.pi / math.sqrt(k * (1 / m_r + 1 / m_s))
    over = {"mechanics__linkage_stiffness": k, "mechanics__ram_length": 0.4,
            "control__arm_position": 0.3,
            "source__pressure_mean": 3.9e6}
    fine = trial(solver__timestep=half / 30 * 0.98, **over).summary
    coarse = trial(solver__timestep=half / 30 * 1.02, **over).summary
    assert fine["rammed"] and coarse["rammed"]
    assert kinds(fine) == [] and not fine["suspect"]
    assert kinds(coarse) == ["resolves the engaged linkage"] and coarse["suspect"]
    assert coarse["verdict"] == fine["verdict"] == "within"


# ------------------------------------------------------------------ outcomes (the cycle)

CYCLE = {"control.mode": "cycle", "solver.timestep": "auto", "source.pressure_amplitude": 0.0}


def cycle(**over):
    cfg = {**CYCLE, **{k.replace("__", "."): v for k, v in over.items()}}
    return _run(tuple(sorted(cfg.items())))


@pytest.mark.parametrize("elevation, inside", [(10.0, "seated"), (45.0, "fell back")])
def test_rammed_or_not_at_the_flick_position_that_just_reaches_the_end(elevation, inside):
    """Flick ramming: the position switch reverses the rammer and the shell flies on.  The
    flick position whose shell just reaches L_ram, ∓ 0.5 mm: short of it 'not rammed', past
    it rammed at a crawl (below Table 1): seated at 10° (a fraction of a millimetre holds
    it), fallen back at 45° (it needs 1.1 mm).  (At 0° the early flick alone carries the
    shell to the end position whatever the switch does.)"""
    bracket = (1.0, 1.6)
    L = 1.65
    over = {"mechanics__elevation_deg": elevation, "control__arm_position": 0.1}

    def reach(x):
        return float(cycle(control__reverse_position=x, **over)["x_shell"].max()) - L

    x = brentq(reach, *bracket, xtol=1e-4)
    short = cycle(control__reverse_position=x - 5e-4, **over)
    past = cycle(control__reverse_position=x + 5e-4, **over)
    s, r = short.summary, past.summary
    assert not s["rammed"] and s["outcome"] == "not rammed" and s["verdict"] == "not rammed"
    assert "short of the end position" in s["outcome_detail"]
    assert r["rammed"] and r["outcome"] == inside, r["outcome_detail"]
    assert r["verdict"] == "below" and r["v_shell_end"] < 0.3


def test_seated_or_fell_back_either_side_of_the_holding_condition():
    """At 75° under the pressure switch: the retention ratio that just holds the shell at its
    depth, η* = m g (sin j − f cos j) / (k_e s_max) (MODEL.md §7a), ± 5 %."""
    j = math.radians(75.0)
    m, f, k_e = 43.5, 0.15, 7.5e5
    first = cycle(mechanics__elevation_deg=75.0).summary
    eta = m * GRAVITY * (math.sin(j) - f * math.cos(j)) / (k_e * first["s_max"])
    held = cycle(mechanics__elevation_deg=75.0, seating__retention_ratio=eta * 1.05).summary
    lost = cycle(mechanics__elevation_deg=75.0, seating__retention_ratio=eta * 0.95).summary
    for s in (held, lost):
        assert s["rammed"] and s["s_max"] == pytest.approx(first["s_max"], rel=1e-4)
        assert s["verdict"] == first["verdict"]
    assert held["retention_margin"] > 1 and held["outcome"] == "seated"
    assert lost["retention_margin"] < 1 and lost["outcome"] == "fell back"
    assert "fell back out of the cone" in lost["outcome_detail"]


def test_the_band_in_words_is_table1():
    """What the verdict line and ram.png say: the paper's limits, ranges where the sources
    differ."""
    from rammer_mj.table1 import band

    assert band("projectile").text() == "0.3–3 m/s"
    assert band("charge").text() == "min 0.3, max 1–1.4 m/s"
    assert band("unitary").text() == "min 0.6–1, max 4–6.5 m/s"


def test_not_rammed_says_the_rammer_reached_its_front_stop():
    """A linkage too soft to push the shell up a rough 60° tray: the rammer runs onto its
    front stop and the shell stops short; the outcome says both (MODEL.md §7d)."""
    r = cycle(mechanics__linkage_stiffness=300.0, mechanics__elevation_deg=60.0,
              mechanics__tray_friction=0.5)
    s = r.summary
    assert s["outcome"] == "not rammed" and s["verdict"] == "not rammed"
    assert float(r["x_rammer"].max()) >= r.config["linear.stroke"] - 1e-4
    assert "short of the end position; the rammer reached its front stop" in s["outcome_detail"]
    assert "front stop" in kinds(s)


def test_the_distributor_column_switches_at_the_reversal_sample():
    """The distributor reads 'switching' from the sample of t_reverse on and 'retract' from
    t_reverse + control.switch_time on (MODEL.md §7c), not a sample late."""
    r = cycle()
    s, t, words = r.summary, r["t"], r["distributor"]
    for when, before, after in ((s["t_reverse"], "extend", "switching"),
                                (s["t_reverse"] + r.config["control.switch_time"], "switching",
                                 "retract")):
        k = int(np.searchsorted(t, when - 1e-9 * r.config["solver.timestep"]))
        assert abs(t[k] - when) < 1e-9 * r.config["solver.timestep"] or t[k - 1] < when < t[k]
        assert words[k - 1] == before and words[k] == after, (when, words[k - 1], words[k])
