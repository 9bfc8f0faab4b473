"""Check 6 of rammer_mj.stability: the §8 supply node's stiff mode in the step check."""

import math

import numpy as np
import pytest

from hydraulics.supply import RK4_REAL_LIMIT, SupplyNode
from rammer_mj import ConfigError, load_config, run_trial
from rammer_mj.stability import check_timestep, step_limits, supply_step_limit

STIFF = {"source.kind": "pump", "supply.line_capacity": 1e-12, "supply.accumulator_volume": 0.0}


def test_the_pressure_source_has_no_supply_limit_and_the_default_pump_passes():
    assert supply_step_limit(load_config()) == math.inf
    lim = check_timestep(load_config(overrides={"source.kind": "pump"}))
    assert 1e-4 < lim.dt_supply_s < math.inf and lim.dt_max_s <= lim.dt_supply_s


def test_the_limit_is_the_stiffest_eigenvalue_of_node_and_chamber():
    cfg = load_config(overrides=STIFF)
    node = SupplyNode.from_config(cfg)
    g = 1.0 / math.sqrt(cfg["linear.R1"] * cfg["hydraulics.orifice_transition"])
    # with no accumulator the node is C_line alone; its pair with the cap side at a pressure
    # in the compensator band, eigenvalues of the 2×2 written out here
    G = node.pump.max_conductance
    Cs, C1 = cfg["supply.line_capacity"], cfg["linear.C01"]
    A = np.array([[-(G + g) / Cs, g / Cs], [g / C1, -g / C1]])
    lam = np.linalg.eigvals(A).real.min()
    assert supply_step_limit(cfg) <= RK4_REAL_LIMIT / -lam * (1 + 1e-9)


def test_a_step_beyond_the_supply_limit_is_refused_in_one_line_naming_the_step():
    cfg = load_config(overrides={**STIFF, "solver.timestep": 2e-4})
    lim = supply_step_limit(cfg)
    assert lim < 2e-4 and step_limits(cfg).dt_rk4_s > 2e-4   # only the supply binds
    with pytest.raises(ConfigError, match="supply node") as err:
        check_timestep(cfg)
    msg = str(err.value)
    assert "\n" not in msg and "solver.timestep ≤" in msg and err.value.key == "solver.timestep"


def test_auto_takes_a_step_the_supply_allows_and_the_ram_runs():
    cfg = load_config(overrides={**STIFF, "solver.timestep": "auto", "control.mode": "ram"})
    lim = step_limits(cfg)
    assert lim.dt_auto_s <= 0.9 * lim.dt_supply_s
    r = run_trial(cfg)
    assert r.rammed and np.all(np.isfinite(r["p_s"]))
    assert r["p_s"].max() < cfg["supply.relief_pressure"] + 1e5
