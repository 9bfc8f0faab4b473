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


def test_a_start_resistance_equal_to_the_full_opening_is_accepted():
    """rotary.R1_start ≥ rotary.R1 (the distributor opens, resistance falls or stays): equal
    is a distributor without an opening ramp, accepted; below is refused."""
    cfg = load_config(overrides={"rotary.R1_start": 9.33e12, "rotary.R1": 9.33e12})
    assert cfg["rotary.R1_start"] == cfg["rotary.R1"]
    with pytest.raises(ConfigError, match=r"rotary\.R1_start = .* is below rotary\.R1"):
        load_config(overrides={"rotary.R1_start": 9.3e12, "rotary.R1": 9.33e12})


def test_a_preset_brings_its_mass_and_a_mass_alone_makes_the_round_custom():
    base = load_config()
    with pytest.raises(ConfigError, match="contradicts ammunition.preset"):
        base.replace({"ammunition.preset": "122mm", "ammunition.projectile_mass": 30.0})
    preset = base.replace({"ammunition.preset": "122mm"})
    assert preset["ammunition.projectile_mass"] == pytest.approx(21.76)   # the preset's own
    mass = preset.replace({"ammunition.projectile_mass": 25.0})
    assert mass["ammunition.preset"] == "custom" and mass["ammunition.projectile_mass"] == 25.0
