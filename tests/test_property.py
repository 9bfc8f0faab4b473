"""Property-based test over the whole valid configuration space (issue 9 §1).

Any configuration drawn from the key table's own ranges (rammer_mj.config.PARAMS: a few
keys changed at a time, each anywhere in its range, log-uniformly where the range spans
decades) is either refused in one clean line (ConfigError before the run, GuardError from a
runtime guard), or gives a result that passes the invariants below, checked here from the
series and the summary, independently of the guards' code:

- every number finite; the pressures above the vapour floor and below what the source
  (times the linear motor's area ratio) and the energy drawn can make;
- both bodies within their stops, the rack on its pinion;
- kinetic energy never beyond the energy drawn from the source (and gravity downhill);
- a summary consistent with itself (rammed ⇔ a verdict, t_ram within the run, the steps
  within solver.duration / solver.timestep, suspect ⇔ warnings).

Bounded for CI: EXAMPLES examples (``RAMMER_MJ_HYPOTHESIS_EXAMPLES=N`` asks for N new
random ones), short
trials (solver.duration ≤ 1 s, at most MAX_TEST_STEPS steps), both control modes,
derandomized in CI so it is repeatable.
"""

import math
import os
from datetime import timedelta

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from rammer_mj import ConfigError, load_config, run_trial
from rammer_mj.config import PARAMS
from rammer_mj.guards import GuardError
from rammer_mj.stability import resolve_timestep

EXAMPLES = int(os.environ.get("RAMMER_MJ_HYPOTHESIS_EXAMPLES", "200"))
# CI repeats the same examples; a longer local search (the variable set) draws new ones
DERANDOMIZE = "RAMMER_MJ_HYPOTHESIS_EXAMPLES" not in os.environ
# A drawn configuration may resolve to a tiny step (linear.C01 = 1e-15: 56 ns, 0.9 M steps
# for 0.05 s, a minute): accepted and valid, but not run here.
MAX_TEST_STEPS = 20_000
_SKIP = {"solver.timestep", "solver.duration", "control.mode"}   # drawn on their own
_KEYS = [p for p in PARAMS if p.key not in _SKIP]


def _value(p):
    """A strategy for any value of key ``p`` within its range (bounds included)."""
    if p.kind == "bool":
        return st.booleans()
    if p.kind == "choice":
        return st.sampled_from(p.choices)
    lo, hi = p.lo, p.hi
    if lo is not None and lo >= 0 and hi is not None and hi > 0:
        # decades: log-uniform from a billionth of the top, and the bounds themselves
        bottom = max(lo, hi * 1e-9) if lo == 0 else lo
        nums = st.floats(math.log10(bottom), math.log10(hi)).map(lambda e: 10.0 ** e)
        edges = [hi] + ([] if p.lo_open else [lo])
        nums = st.one_of(nums, st.sampled_from(edges))
    else:
        nums = st.floats(lo, hi, allow_nan=False, allow_infinity=False)
    if p.kind == "optional":
        return st.one_of(st.none(), nums)
    return nums


@st.composite
def configurations(draw):
    params = draw(st.lists(st.sampled_from(_KEYS), max_size=5, unique_by=lambda p: p.key))
    over = {p.key: draw(_value(p)) for p in params}
    over["control.mode"] = draw(st.sampled_from(["ram", "cycle"]))
    over["solver.duration"] = draw(st.sampled_from([0.05, 0.25, 1.0]))
    over["solver.timestep"] = draw(st.one_of(
        st.just("auto"), st.floats(-5.0, -3.0).map(lambda e: float(f"{10.0 ** e:.2g}"))))
    return over


def _check_invariants(r, cfg) -> None:
    s, dt = r.summary, cfg["solver.timestep"]
    for name, col in r.series.items():
        if col.dtype.kind == "f":
            assert np.all(np.isfinite(col)), f"{name} not finite"
    rotary = cfg["motor"] == "rotary"
    p_src = max(cfg["source.pressure_mean"] + cfg["source.pressure_amplitude"],
                cfg["rotary.tank_pressure"] if rotary else 0.0)
    D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
    ratio = 1.0 if rotary else D * D / (D * D - d * d)
    t, q = r["t"], r["q_supply"]
    oil = float(np.sum(np.abs(q[1:] + q[:-1]) * np.diff(t)) / 2) + abs(q[0]) * dt
    m_all = cfg["mechanics.rammer_mass"] + cfg["ammunition.projectile_mass"]
    g_down = 9.81 * m_all * max(0.0, -math.sin(math.radians(cfg["mechanics.elevation_deg"])))
    E_in = p_src * oil + g_down * (cfg["linear.stroke"] + cfg["mechanics.ram_length"] + 1) + 1.0
    C_min = min((cfg["rotary.C1"], cfg["rotary.C2"]) if rotary
                else (cfg["linear.C01"], cfg["linear.C02"]))
    p_max = 2.0 * (ratio * p_src + math.sqrt(2 * E_in / C_min))
    for col in ("p1", "p2"):
        assert r[col].max() <= p_max, f"{col} {r[col].max():.4g} Pa beyond {p_max:.4g}"
        assert r[col].min() >= cfg["hydraulics.vapour_pressure"] - 1.0
    h = cfg["linear.stroke"]
    assert -5e-3 <= r["x_rammer"].min() and r["x_rammer"].max() <= h + 5e-3
    assert r["x_shell"].min() >= -5e-3
    if rotary:
        assert np.abs(r["x_rammer"] - cfg["rotary.pinion_radius"] * r["phi"]).max() <= 1e-3
    J = cfg["rotary.rotor_inertia"] if rotary else 0.0
    ke = 0.5 * (cfg["mechanics.rammer_mass"] * r["v_rammer"] ** 2
                + cfg["ammunition.projectile_mass"] * r["v_shell"] ** 2
                + (J * r["omega"] ** 2 if rotary else 0.0))
    assert ke.max() <= 1.5 * E_in, f"kinetic energy {ke.max():.4g} J beyond {E_in:.4g} J in"
    assert s["rammed"] == (s["verdict"] != "not rammed")
    assert s["t_end"] <= cfg["solver.duration"] + dt + 1e-9
    assert s["steps"] <= cfg["solver.duration"] / dt + 1.5
    if s["rammed"]:
        assert 0.0 < s["t_ram"] <= s["t_end"] + dt
    assert s["suspect"] == bool(s["warnings"])


@settings(max_examples=EXAMPLES, deadline=timedelta(seconds=60), derandomize=DERANDOMIZE,
          database=None, suppress_health_check=[HealthCheck.too_slow])
@given(configurations())
def test_any_valid_configuration_is_refused_cleanly_or_passes_the_invariants(over):
    try:
        cfg = resolve_timestep(load_config(overrides=over))
        steps = cfg["solver.duration"] / cfg["solver.timestep"]
        if steps > MAX_TEST_STEPS:   # a stiff configuration's tiny step: minutes, not CI's
            event("accepted, not run: more than MAX_TEST_STEPS steps")
            return
        r = run_trial(cfg)
    except ConfigError as err:
        msg = str(err)
        assert msg and "\n" not in msg and "Traceback" not in msg
        event(f"refused: {err.key or 'no key'}")
        return
    except GuardError as err:
        msg = str(err)
        assert "\n" not in msg and msg.startswith("trial stopped at t = ")
        event(f"stopped by a guard: {err.check} ({over})")
        return
    event(f"ran: {r.summary['reason']}")
    _check_invariants(r, r.config)
