"""The rammer-mj command: a default trial, and every kind of bad input."""

import csv
import json
import subprocess
import sys

import pytest

from rammer_mj.cli import main

REQUIRED_COLUMNS = {"t", "x_rammer", "v_rammer", "x_shell", "v_shell", "p1", "p2", "force_ram",
                    "force_link", "q_supply"}
REQUIRED_SUMMARY = {"rammed", "t_ram", "v_shell_end", "v_rammer_end", "p1_max", "p2_max",
                    "p1_mean_steady", "p2_mean_steady", "q_supply_mean", "t_engage",
                    "cavitation", "verdict", "reason", "config"}


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "rammer_mj.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def test_default_trial_writes_the_three_files(tmp_path):
    out = tmp_path / "run"
    p = _cli("trial", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "rammed in" in p.stdout and "within" in p.stdout and "MPa" in p.stdout
    assert sorted(f.name for f in out.iterdir()) == ["ram.png", "summary.json", "timeseries.csv"]
    summary = json.loads((out / "summary.json").read_text())
    assert REQUIRED_SUMMARY <= set(summary)
    assert summary["rammed"] is True and summary["verdict"] == "within"
    assert summary["config"]["mechanics"]["clearance"] == 0.02
    with open(out / "timeseries.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert REQUIRED_COLUMNS <= set(rows[0])
    assert len(rows) == summary["steps"]
    assert float(rows[1]["t"]) == pytest.approx(1e-4)
    png = (out / "ram.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000


def test_trial_with_config_file_override_and_thinning(tmp_path):
    cfg = tmp_path / "steep.toml"
    cfg.write_text("motor = \"rotary\"\n[mechanics]\nelevation_deg = 45\n")
    out = tmp_path / "steep"
    assert main(["trial", "--config", str(cfg), "--set", "mechanics.tray_friction=0.2",
                 "--every", "10", "--no-plot", "--quiet", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["motor"] == "rotary"
    assert s["config"]["mechanics"]["elevation_deg"] == 45.0
    assert s["config"]["mechanics"]["tray_friction"] == 0.2
    lines = (out / "timeseries.csv").read_text().splitlines()
    # every 10th step, and the last one
    assert len(lines) - 1 == -(-s["steps"] // 10) + (1 if (s["steps"] - 1) % 10 else 0)
    assert not (out / "ram.png").exists()


def test_reference_engine_from_the_cli(tmp_path):
    out = tmp_path / "ref"
    assert main(["trial", "--engine", "reference", "--quiet", "--no-plot", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["engine"] == "reference" and s["rammed"]


BAD = [
    (["--set", "mechanics.elevaton_deg=30"], "did you mean mechanics.elevation_deg"),
    (["--set", "mechanics.elevation_deg=abc"], "mechanics.elevation_deg"),
    (["--set", "mechanics.elevation_deg=nan"], "not finite"),
    (["--set", "mechanics.linkage_stiffness=inf"], "not finite"),
    (["--set", "mechanics.rammer_mass=-15"], "mechanics.rammer_mass"),
    (["--set", "ammunition.projectile_mass=0"], "ammunition.projectile_mass"),
    (["--set", "linear.piston_diameter=0"], "linear.piston_diameter"),
    (["--set", "linear.rod_diameter=0.05"], "linear.rod_diameter"),
    (["--set", "mechanics.elevation_deg=80"], "≥ -5 and ≤ 75"),
    (["--set", "mechanics.elevation_deg=-6"], "mechanics.elevation_deg"),
    (["--set", "mechanics.ram_length=1.74"], "beyond the stroke"),
    (["--set", "mechanics.rammer_weight=1"], "true/false"),
    (["--set", "motor=diesel"], "motor"),
    (["--set", "mechanics.linkage_stiffness=1e8", "--set", "solver.timestep=0.001"], "eq. 16"),
    (["--set", "solver.timestep=0.002"], "solver.timestep"),
    (["--set", "noequals"], "KEY=VALUE"),
    # people's units typed for SI ones: caught, and the slip named
    (["--set", "mechanics.clearance=20"], "20 mm is 0.02"),
    (["--set", "source.pressure_mean=3.9"], "3.9 MPa is 3.9e+06"),
    (["--config", "does-not-exist.toml"], "no such file"),
    (["--bogus-flag"], "unrecognized"),
    (["--engine", "abaqus"], "invalid choice"),
]


@pytest.mark.parametrize("args,needle", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, args, needle):
    out = tmp_path / "out"
    p = _cli("trial", *args, "--out", str(out), cwd=tmp_path)
    assert p.returncode == 2
    assert p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert needle in lines[0]
    assert "Traceback" not in p.stderr
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("content,needle", [
    ("[mechanics\nclearance = 0.02\n", "not valid TOML"),
    ("[mechanics]\nclearence = 0.02\n", "did you mean mechanics.clearance"),
    ("[mechanics]\nclearance = \"20 mm\"\n", "not a number"),
    ("mechanics = 3\n", "unknown key mechanics"),
    ("[linear]\nR1 = nan\n", "not finite"),
    ("[rotary]\nrotor_inertia = -1e-3\n", "rotary.rotor_inertia"),
    ("[rotary]\nR1_start = 1e12\n", "rotary.R1_start"),
])
def test_bad_config_files(tmp_path, content, needle):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(content)
    out = tmp_path / "out"
    p = _cli("trial", "--config", str(cfg), "--out", str(out))
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and needle in p.stderr, p.stderr
    assert not out.exists()


def test_unreadable_config_file(tmp_path):
    cfg = tmp_path / "folder.toml"
    cfg.mkdir()
    p = _cli("trial", "--config", str(cfg))
    assert p.returncode == 2 and "cannot read" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_keys_lists_every_parameter():
    p = _cli("keys")
    assert p.returncode == 0
    from rammer_mj import PARAMS

    for param in PARAMS:
        assert param.key in p.stdout


def test_every_keeps_the_last_sample(tmp_path):
    out = tmp_path / "thin"
    assert main(["trial", "--every", "7", "--no-plot", "-q", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    rows = list(csv.DictReader(open(out / "timeseries.csv")))
    assert float(rows[-1]["t"]) == pytest.approx((s["steps"] - 1) * 1e-4)


def test_output_that_cannot_be_written_is_refused_before_the_run(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    for out in (blocker, blocker / "sub"):
        p = _cli("trial", "-q", "--out", str(out))
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
        assert "not a folder" in p.stderr
    p = _cli("compare", "-q", "--out", str(blocker))
    assert p.returncode == 2 and "not a folder" in p.stderr


def test_a_failed_write_leaves_the_folder_as_it_was(tmp_path):
    out = tmp_path / "run"
    (out / "ram.png").mkdir(parents=True)   # something in the way of one file
    p = _cli("trial", "-q", "--out", str(out))
    assert p.returncode == 2 and "cannot write" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    assert sorted(f.name for f in out.iterdir()) == ["ram.png"]


def test_an_implausible_ram_says_so():
    """200 N/m (kN/m typed for N/m): the model rams, but the summary warns why not to trust it."""
    from rammer_mj import load_config, run_trial

    for engine in ("mujoco", "reference"):
        r = run_trial(load_config(overrides={"mechanics.linkage_stiffness": 200.0}), engine=engine)
        text = " ".join(r.summary["warnings"])
        assert "linkage compressed by" in text and "front stop" in text
    assert run_trial(load_config()).summary["warnings"] == []
