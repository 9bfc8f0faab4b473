"""Config refusals at their edges (a mutant moved one by an ulp and every test passed)."""

import pytest

from rammer_mj import load_config
from rammer_mj.config import ConfigError


def test_the_shortest_duration_is_ten_steps_exactly():
    """solver.duration ≥ 10 × solver.timestep: ten steps are accepted, fewer refused with a
    message naming the key and the fix."""
    ok = load_config(overrides={"solver.timestep": 1e-3, "solver.duration": 10 * 1e-3})
    assert ok["solver.duration"] == pytest.approx(0.01)
    with pytest.raises(ConfigError, match=r"solver\.duration = 0\.00999 s is shorter than 10 "
                                          r"steps.*use solver\.duration ≥ 0\.01 s"):
        load_config(overrides={"solver.timestep": 1e-3, "solver.duration": 0.00999})
