"""The damped linkage letting go (MODEL.md §2: F_link = max(0, k c + c_RAM ċ) for c > 0),
against the reference's exact release events (issue 14 §4).

While still compressed, a damped linkage whose compression closes fast enough would pull
(k c + c ċ < 0); it cannot, so it releases, and both its spring and its damper must drop
out until it pushes again.  The MuJoCo trial switches the tendon's stiffness and damping
per step for this; here, for two dampings of the linear motor and two of the rotary one,
it must release as often as the reference does and at the same moments (within the
step the series sees it), and agree on the series, the time to ram and the end velocity
to about twice the differences measured when these cases were written (beside each bound).
"""

from __future__ import annotations

import numpy as np
import pytest

from rammer_mj import load_config, run_trial
from rammer_mj.validation import engine_errors

RELEASE = "linkage releases (damper would pull)"
# case → (overrides, bounds: max |Δv_shell|, |Δv_rammer| / peak v_shell, |Δv_end| relative,
# |Δt_ram| [s]), about twice what was measured (in the comment above each)
CASES = {
    # 6.5e-4, 1.4e-3, 6.3e-5, 3.1 µs; 3 releases
    "linear-c500": ({"mechanics.linkage_damping": 500.0}, (1.3e-3, 2.8e-3, 1.3e-4, 6.2e-6)),
    # 3.1e-3, 9.2e-3, 6.5e-6, 1.0 µs; 4 releases
    "linear-c2000": ({"mechanics.linkage_damping": 2000.0}, (6.2e-3, 1.9e-2, 1.3e-5, 2.1e-6)),
    # 5.5e-5, 1.6e-4, 3.7e-8, 0.38 µs; 2 releases
    "rotary-c500": ({"motor": "rotary", "mechanics.linkage_damping": 500.0},
                    (1.1e-4, 3.2e-4, 1e-6, 1e-6)),
    # 1.6e-4, 4.2e-4, 1.1e-6, 10.1 µs; 2 releases (the slowest ram: the largest Δt_ram)
    "rotary-c200-30deg": ({"motor": "rotary", "mechanics.linkage_damping": 200.0,
                           "mechanics.elevation_deg": 30.0}, (3.2e-4, 8.4e-4, 2.3e-6, 2.1e-5)),
}


class _Pairs(dict):
    def __missing__(self, name):
        cfg = load_config(overrides={"control.mode": "ram", **CASES[name][0]})
        self[name] = pair = (run_trial(cfg), run_trial(cfg, engine="reference"))
        return pair


@pytest.fixture(scope="module")
def pairs():
    return _Pairs()


def mujoco_releases(r) -> np.ndarray:
    """Sample times at which the MuJoCo linkage stops pushing while still compressed."""
    comp = r["x_rammer"] - r["x_shell"] - r.config["mechanics.clearance"]
    pushing = r["force_link"] > 0.0
    k = np.nonzero(pushing[:-1] & ~pushing[1:] & (comp[1:] > 0.0))[0] + 1
    return r["t"][k]


def reference_releases(r) -> list[float]:
    return [t for t, what in r.extra["events"] if what == RELEASE]


@pytest.mark.parametrize("name", list(CASES))
def test_the_damped_linkage_releases_when_and_as_often_as_in_the_reference(pairs, name):
    a, b = pairs[name]
    ref = reference_releases(b)
    assert ref, "the case must exercise the release"
    mine = mujoco_releases(a)
    assert len(mine) == len(ref), (mine, ref)
    dt = a.config["solver.timestep"]
    # the series sees a release at the first sample after it (a grazing one up to 2 steps on)
    late = (mine - np.asarray(ref)) / dt
    assert np.all((late >= -1.0) & (late <= 3.0)), late


@pytest.mark.parametrize("name", list(CASES))
def test_released_linkage_agrees_on_series_time_to_ram_and_end_velocity(pairs, name):
    a, b = pairs[name]
    v_shell, v_rammer, v_end, t_ram = CASES[name][1]
    e = engine_errors(a, b)
    assert e["v_shell"] <= v_shell, e
    assert e["v_rammer"] <= v_rammer, e
    assert e["v_end"] <= v_end, e
    assert e["t_ram"] <= t_ram, e
    assert a.summary["verdict"] == b.summary["verdict"]


def test_released_means_no_force_at_all():
    """Between a release and the next push the linkage carries nothing although it is
    compressed: the rammer decelerates on its own (drive, damping, weight) while the shell
    coasts on friction alone, so the shell's deceleration there is f g at 0°."""
    a, _ = _Pairs()["linear-c2000"]
    comp = a["x_rammer"] - a["x_shell"] - a.config["mechanics.clearance"]
    free = (comp > 0.0) & (a["force_link"] == 0.0)
    free[1:] &= free[:-1]          # whole steps inside a released interval
    free[:-1] &= free[1:]
    assert free.sum() >= 5
    dv = np.diff(a["v_shell"])[free[:-1]] / a.config["solver.timestep"]
    f, g = a.config["mechanics.tray_friction"], 9.81
    assert np.median(dv) == pytest.approx(-f * g, rel=0.02)
