"""The band force the cycle reports (``force_band``, MODEL.md §7a), in each of its states.

Mutation testing found the series' band force unchecked where the shell rests in the
cone or slides out of it (the engines are compared on velocities, pressures and s_max).
The set [−F_hold, k_e s_p] gives it: moving in, k_e s_p; moving out, −F_hold = −η k_e s_p;
at rest with the linkage no longer pushing, the band alone holds the shell's weight along
the tray, −m g sin j (the tray friction, set-valued as well at rest, is given none of it).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rammer_mj import load_config, run_trial
from rammer_mj.model import GRAVITY
from rammer_mj.seating import REST_SPEED_BAND


def _cycle(**over):
    return run_trial(load_config(overrides={"solver.timestep": "auto", **over}))


def _depth(r):
    L = r.config["mechanics.ram_length"]
    s = r["x_shell"] - L
    return s, np.maximum.accumulate(np.maximum(s, 0.0))


def test_at_rest_in_the_cone_the_band_holds_the_weight_along_the_tray():
    r = _cycle(**{"mechanics.elevation_deg": 45.0})
    assert r.summary["outcome"] == "seated"
    s, _ = _depth(r)
    rest = (s > 0) & (np.abs(r["v_shell"]) < REST_SPEED_BAND) & (r["force_link"] == 0.0)
    assert rest.sum() > 100           # the rammer gone home, the shell held by the band alone
    m = r.config["ammunition.projectile_mass"]
    weight = m * GRAVITY * math.sin(math.radians(45.0))
    assert r["force_band"][rest] == pytest.approx(-weight, abs=1e-6 * weight)


def test_moving_in_and_sliding_out_the_band_is_at_the_ends_of_its_set():
    r = _cycle(**{"mechanics.elevation_deg": 75.0, "seating.retention_ratio": 0.03})
    assert r.summary["outcome"] == "fell back"
    s, s_p = _depth(r)
    k_e, eta = r.config["seating.engraving_stiffness"], r.config["seating.retention_ratio"]
    v = r["v_shell"]
    inward = (s > 0) & (v > REST_SPEED_BAND)
    outward = (s > 0) & (v < -REST_SPEED_BAND)
    assert inward.sum() > 10 and outward.sum() > 10
    # moving in: at least k_e s (the mid-step depth the step used is a little deeper)
    assert np.all(r["force_band"][inward] >= k_e * s[inward] - 1e-9)
    assert np.all(r["force_band"][inward] <= k_e * (s[inward] + v[inward] * 1e-3))
    # sliding out: the hold of the deepest set, pulling the shell in
    assert r["force_band"][outward] == pytest.approx(-eta * k_e * s_p[outward], rel=1e-3)
