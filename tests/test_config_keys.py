"""Configuration keys that depend on others: the calibre preset, the derived switch pressure,
the optional flick position, the §7 cross-checks; and Table 1's bands per kind of round."""

import math
import tomllib

import pytest

import rammer_mj
from rammer_mj import ConfigError, load_config
from rammer_mj.config import PROJECTILE_PRESETS, Config, _flatten
from rammer_mj.table1 import BANDS, verdict


def test_preset_sets_the_mass_unless_it_is_given():
    assert load_config()["ammunition.projectile_mass"] == PROJECTILE_PRESETS["152mm"]["mass"]
    c = load_config(overrides={"ammunition.preset": "122mm"})
    assert c["ammunition.projectile_mass"] == PROJECTILE_PRESETS["122mm"]["mass"]
    # a mass alone makes the round custom, in a file and through replace()
    alone = load_config(overrides={"ammunition.projectile_mass": 30})
    assert alone["ammunition.preset"] == "custom"
    c30 = c.replace({"ammunition.projectile_mass": 30.0})
    assert (c30["ammunition.preset"], c30["ammunition.projectile_mass"]) == ("custom", 30.0)
    # a new preset brings its own mass; "custom" keeps the mass it had
    assert c30.replace({"ammunition.preset": "152mm"})["ammunition.projectile_mass"] == 43.5
    assert c.replace({"ammunition.preset": "custom"})["ammunition.projectile_mass"] == 21.76


def test_preset_and_mass_that_disagree_are_refused():
    with pytest.raises(ConfigError, match=r"ammunition.projectile_mass .*contradicts"):
        load_config(overrides={"ammunition.preset": "122mm", "ammunition.projectile_mass": 30})


def test_reverse_pressure_follows_the_source_unless_given():
    c = load_config()
    assert c["control.reverse_pressure"] == pytest.approx(0.9 * c["source.pressure_mean"])
    low = c.replace({"source.pressure_mean": 2e6})
    assert low["control.reverse_pressure"] == pytest.approx(1.8e6)
    fixed = load_config(overrides={"control.reverse_pressure": 3e6})
    assert fixed.replace({"source.pressure_mean": 2e6})["control.reverse_pressure"] == 3e6


def test_optional_reverse_position_round_trips_through_toml():
    for value in ("none", 0.9):
        c = load_config(overrides=[f"control.reverse_position={value}"])
        assert c["control.reverse_position"] == (None if value == "none" else value)
        back = load_config(overrides=_flatten(tomllib.loads(c.to_toml())))
        assert back == c
    assert Config(dict(load_config())) == load_config()


@pytest.mark.parametrize("override, key", [
    ("control.reverse_position=1.8", "control.reverse_position"),
    ("control.reverse_position=abc", "control.reverse_position"),
    ("control.reverse_position=-0.1", "control.reverse_position"),
    ("control.arm_position=1.7", "control.arm_position"),
    ("control.home_position=1.8", "control.home_position"),
    ("control.mode=flick", "control.mode"),
    ("control.mode=1", "control.mode"),
    # the §7b switches must be able to act: a flick before the switch is armed, a
    # pressure switch whose delay outlasts the timeout, a rotary neutral before arming
    ("control.reverse_position=0.5", "control.reverse_position"),
    ("control.reverse_delay=1.0", "control.reverse_delay"),
    ("control.reverse_delay=-0.01", "control.reverse_delay"),
    ("control.hold_timeout=0", "control.hold_timeout"),
    ("control.switch_time=-1", "control.switch_time"),
    ("control.reverse_pressure=nan", "control.reverse_pressure"),
    ("seating.retention_ratio=1.5", "seating.retention_ratio"),
    ("seating.engraving_stiffness=0", "seating.engraving_stiffness"),
    ("ammunition.kind=shell", "ammunition.kind"),
    ("ammunition.preset=155mm", "ammunition.preset"),
])
def test_bad_control_and_seating_input(override, key):
    with pytest.raises(ConfigError) as err:
        load_config(overrides=[override])
    assert err.value.key == key and key in str(err.value) and "\n" not in str(err.value)


def test_contradictions_that_name_both_keys():
    with pytest.raises(ConfigError, match=r"control.home_position .*control.arm_position"):
        load_config(overrides={"motor": "rotary", "control.home_position": 0.9})
    with pytest.raises(ConfigError, match=r"control.reverse_position .*control.arm_position"):
        load_config(overrides={"control.reverse_position": 0.6, "control.arm_position": 0.7})
    # a flick before the default arming point is fine once the arming point is lowered
    ok = load_config(overrides={"control.reverse_position": 0.6, "control.arm_position": 0.5})
    assert ok["control.reverse_position"] == 0.6
    # the linear motor has no neutral: its home_position is not checked against arming
    assert load_config(overrides={"control.home_position": 0.9})["control.home_position"] == 0.9
    # a long delay is fine with the position switch, which does not use it
    assert load_config(overrides={"control.reverse_position": 1.2,
                                  "control.reverse_delay": 2.0})["control.reverse_delay"] == 2.0


def test_ram_mode_with_seating_keys_is_fine():
    c = load_config(overrides={"control.mode": "ram", "seating.engraving_stiffness": 1e6})
    assert c["control.mode"] == "ram"


@pytest.mark.parametrize("kind", list(BANDS))
def test_table1_bands_at_their_edges(kind):
    b = BANDS[kind]
    (a, lo_safe), (hi_safe, d) = b.v_min, b.v_max
    eps = 1e-9
    assert verdict(a - eps, True, kind) == "below"
    assert verdict(d + eps, True, kind) == "above"
    assert verdict(0.5 * (lo_safe + hi_safe), True, kind) == "within"
    assert verdict(lo_safe, True, kind) == "within" and verdict(hi_safe, True, kind) == "within"
    inner = [(a + lo_safe) / 2] if lo_safe > a else []
    inner += [(hi_safe + d) / 2] if d > hi_safe else []
    for v in inner:
        assert verdict(v, True, kind) == "marginal"
    assert verdict(None, False, kind) == "not rammed"
    assert not math.isnan(hi_safe)


def test_public_band_name_is_the_projectile_band():
    assert rammer_mj.TABLE1_SEPARATE_PROJECTILE == (0.3, 3.0)
