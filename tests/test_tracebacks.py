"""Issue 9 §4: every input that gave a traceback (or hung, or ate the memory) is a one-line
refusal with exit status 2 that names the key, and nothing is written; and §2: a trial of
more steps than a trial may take is refused naming both keys."""

import os
import subprocess
import sys

import pytest

from rammer_mj import ConfigError, load_config
from rammer_mj.cli import main
from rammer_mj.config import MAX_STEPS

SHORT = ["--set", "control.mode=ram", "--set", "solver.duration=0.05"]

# (overrides, the key the message must name)
REFUSED = {
    "stroke+clearance 0.1 m (no room for the bed)": (
        {"linear.stroke": 0.1, "mechanics.clearance": 0.0, "mechanics.ram_length": 0.05,
         "control.arm_position": 0.04, "control.home_position": 0.01}, "linear.stroke"),
    "piston 0.2 mm, rod 0.1 mm": ({"linear.piston_diameter": 0.0002,
                                   "linear.rod_diameter": 0.0001}, "linear.piston_diameter"),
    "rotor 1e-16 kg m2": ({"motor": "rotary", "rotary.rotor_inertia": 1e-16},
                          "rotary.rotor_inertia"),
    "projectile 1e-320 kg": ({"ammunition.projectile_mass": 1e-320},
                             "ammunition.projectile_mass"),
    "pinion 1e-300 m": ({"motor": "rotary", "rotary.pinion_radius": 1e-300},
                        "rotary.pinion_radius"),
    "rammer 1e-300 kg": ({"mechanics.rammer_mass": 1e-300}, "mechanics.rammer_mass"),
    "C02 1e-320": ({"linear.C02": 1e-320}, "linear.C02"),
    "rotary C1 1e-320": ({"motor": "rotary", "rotary.C1": 1e-320}, "rotary.C1"),
    "tank above supply": ({"motor": "rotary", "rotary.tank_pressure": 5e6},
                          "rotary.tank_pressure"),
    "tank at the supply": ({"motor": "rotary", "rotary.tank_pressure": 3.9e6},
                           "rotary.tank_pressure"),
    "1e-7 s step (6e7 steps)": ({"solver.timestep": 1e-7}, "solver.timestep"),
    "600 s at 0.1 ms (6e6 steps)": ({"solver.duration": 600.0}, "solver.timestep"),
}


def _cli(capsys, *args):
    try:
        code = main(list(args))
    except SystemExit as stop:   # argparse's usage errors
        code = stop.code
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.parametrize("name", list(REFUSED))
def test_each_instance_is_one_line_exit_2_naming_the_key(name, capsys, tmp_path):
    over, key = REFUSED[name]
    with pytest.raises(ConfigError) as err:
        load_config(overrides=over)
    assert err.value.key == key and "\n" not in str(err.value)
    out = tmp_path / "run"
    sets = [a for k, v in over.items() for a in ("--set", f"{k}={v!r}" if isinstance(v, float)
                                                 else f"{k}={v}")]
    code, stdout, stderr = _cli(capsys, "trial", "-q", "--out", str(out), *sets)
    assert code == 2 and stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in stderr
    assert not out.exists()


def test_the_step_limit_names_both_keys_and_the_bounds_that_work():
    with pytest.raises(ConfigError) as err:
        load_config(overrides={"solver.timestep": 1e-7})
    msg = str(err.value)
    assert "solver.duration" in msg and "solver.timestep" in msg and f"{MAX_STEPS:.0e}" in msg
    # the step and the duration it names are accepted
    load_config(overrides={"solver.timestep": 1.2e-6})
    load_config(overrides={"solver.timestep": 1e-7, "solver.duration": 0.5})


def test_auto_is_held_to_the_step_limit_once_resolved():
    from rammer_mj.stability import resolve_timestep

    cfg = resolve_timestep(load_config(overrides={"solver.timestep": "auto",
                                                  "solver.duration": 600.0}))
    assert cfg["solver.duration"] / cfg["solver.timestep"] <= MAX_STEPS


def test_the_floors_sit_where_the_model_still_works():
    """At its floor every key builds and passes the derived checks (and a ram starts)."""
    from rammer_mj.config import FLOORS

    for key, (floor, _) in FLOORS.items():
        over = {key: floor}
        if key.startswith("rotary."):
            over["motor"] = "rotary"
        if key == "linear.piston_diameter":
            over["linear.rod_diameter"] = 0.5 * floor
        load_config(overrides=over)   # no ConfigError
        with pytest.raises(ConfigError):
            load_config(overrides={**over, key: 0.5 * floor})


def test_config_dev_zero_and_a_folder_are_refused(capsys):
    for path in ("/dev/zero", "/tmp"):
        code, _, err = _cli(capsys, "trial", "--config", path)
        assert code == 2 and len(err.strip().splitlines()) == 1 and path in err


def test_config_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "cfg.toml"
    os.mkfifo(fifo)
    p = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "trial", "--config", str(fifo)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "not a regular file" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_a_huge_config_file_is_refused(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (1 << 20) + "\n")
    with pytest.raises(ConfigError, match="not a configuration"):
        load_config(big)


@pytest.mark.parametrize("how", ["--set", "file", "no-equals"])
def test_a_100000_character_key_is_echoed_short(how, capsys, tmp_path):
    key = "k" * 100_000
    if how == "file":
        f = tmp_path / "c.toml"
        f.write_text(f"{key} = 1\n")
        args = ["--config", str(f)]
    elif how == "--set":
        args = ["--set", f"{key}=1"]
    else:
        args = ["--set", key]
    code, out, err = _cli(capsys, "trial", *args)
    assert code == 2 and len(err) < 400 and "100,0" in err and len(err.strip().splitlines()) == 1


def test_a_sweep_refuses_what_every_trial_would_refuse_with_exit_2(capsys, tmp_path):
    out = tmp_path / "sw"
    code, _, err = _cli(capsys, "sweep", "--set", "solver.timestep=0.01", "--vary",
                        "mechanics.elevation_deg=0,30", "--out", str(out), "--no-plot")
    assert code == 2 and "solver.timestep" in err and not out.exists()
    code, _, err = _cli(capsys, "sweep", "--set", "solver.timestep=1e-7", "--vary",
                        "mechanics.elevation_deg=0,30", "--out", str(out), "--no-plot")
    assert code == 2 and "steps" in err and not out.exists()


def test_mujoco_compile_errors_are_config_errors_naming_the_key():
    """The backstop behind the checks: whatever MuJoCo refuses to compile is a ConfigError."""
    from rammer_mj.model import compile_error

    err = compile_error(ValueError("Error: size 0 must be positive in geom\nElement name "
                                   "'piston', id 17, line 116"))
    assert isinstance(err, ConfigError) and err.key == "linear.piston_diameter"
    assert "\n" not in str(err)
