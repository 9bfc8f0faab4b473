"""Fig. 4 (issue 5): the static resisting force G(sin j + f cos j), and the MuJoCo model's own."""

from __future__ import annotations

import csv
import math

import mujoco
import numpy as np
import pytest

import rammer_mj
from rammer_mj.cli import main
from rammer_mj.config import PROJECTILE_PRESETS
from rammer_mj.model import GRAVITY, Handles
from rammer_mj.staticforce import (
    parse_elevations,
    resisting_force,
    simulated_resistance,
    static_force_table,
)

MASSES = {name: p["mass"] for name, p in PROJECTILE_PRESETS.items()}


def test_formula_and_table():
    assert MASSES == {"152mm": 43.5, "122mm": 21.76}
    f = 0.15
    assert resisting_force(43.5, 0.0, f) == pytest.approx(43.5 * GRAVITY * f, rel=1e-15)
    assert resisting_force(43.5, 90.0, f) == pytest.approx(43.5 * GRAVITY, rel=1e-12)
    j = math.radians(45.0)
    assert resisting_force(21.76, 45.0, 0.2) == pytest.approx(
        21.76 * GRAVITY * (math.sin(j) + 0.2 * math.cos(j)), rel=1e-15)
    rows = static_force_table(parse_elevations("0:70:1"), f)
    assert [r["elevation_deg"] for r in rows] == [float(e) for e in range(71)]
    for r in rows:
        assert r["F_152mm"] == pytest.approx(resisting_force(43.5, r["elevation_deg"], f))
        assert r["F_122mm"] / r["F_152mm"] == pytest.approx(21.76 / 43.5)
    # Rising over 0…70° (the maximum is at atan(1/f) ≈ 81.5°).
    assert all(b["F_152mm"] > a["F_152mm"] for a, b in zip(rows, rows[1:], strict=False))


@pytest.mark.parametrize("projectile", ["152mm", "122mm"])
@pytest.mark.parametrize("elevation", [0.0, 20.0, 45.0, 70.0])
def test_mujoco_sliding_resistance_agrees(projectile, elevation):
    """Push the shell up the tray with a known force: m·a = F − G(sin j + f cos j) within 1 %."""
    m = MASSES[projectile]
    f = 0.15
    cfg = rammer_mj.load_config(overrides={"ammunition.projectile_mass": m,
                                           "mechanics.elevation_deg": elevation,
                                           "mechanics.tray_friction": f})
    expected = resisting_force(m, elevation, f)
    force = 1.5 * expected + 20.0
    r = simulated_resistance(cfg, force)
    assert r["expected"] == pytest.approx(expected, rel=1e-12)
    assert r["displacement"] > 1e-3                                   # it slides
    assert m * r["acceleration"] == pytest.approx(force - expected, rel=0.01)
    assert r["resistance"] == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("elevation", [0.0, 30.0, 70.0])
def test_mujoco_shell_holds_below_the_resistance(elevation):
    """Static friction: a push between the weight component and G(sin j + f cos j) moves nothing."""
    m, f = 43.5, 0.15
    cfg = rammer_mj.load_config(overrides={"mechanics.elevation_deg": elevation,
                                           "mechanics.tray_friction": f})
    j = math.radians(elevation)
    lo, hi = m * GRAVITY * math.sin(j), resisting_force(m, elevation, f)
    r = simulated_resistance(cfg, 0.5 * (lo + hi) if elevation else 0.5 * hi)
    assert abs(r["displacement"]) < 1e-5
    assert abs(r["acceleration"]) < 1e-2


def test_the_model_pushes_only_the_shell():
    """The check's premise: the shell dof carries the projectile mass and nothing else acts."""
    cfg = rammer_mj.load_config(overrides={"mechanics.elevation_deg": 30.0})
    model = rammer_mj.build_model(cfg)
    data = mujoco.MjData(model)
    hd = Handles(model)
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, M)            # MuJoCo ≥ 3.5
    except TypeError:
        mujoco.mj_fullM(model, M, data.qM)         # older
    assert M[hd.shell_dof, hd.shell_dof] == pytest.approx(43.5, rel=1e-9)
    assert all(M[hd.shell_dof, i] == 0.0 for i in range(model.nv) if i != hd.shell_dof)
    assert model.dof_armature[hd.shell_dof] == 0.0


def test_static_force_command(tmp_path, capsys):
    out = tmp_path / "fig4"
    assert main(["static-force", "--elevation", "0:70:10", "--friction", "0.2", "--check",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "f = 0.2" in text and "152 mm, 43.5 kg [N]" in text and "122 mm, 21.76 kg" in text
    assert text.count("MuJoCo check") == 6
    with open(out / "static_force.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["elevation_deg"]) for r in rows] == [10.0 * i for i in range(8)]
    for r in rows:
        assert float(r["F_152mm"]) == pytest.approx(
            resisting_force(43.5, float(r["elevation_deg"]), 0.2), rel=1e-12)
    assert (out / "static_force.png").read_bytes()[:4] == b"\x89PNG"
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    # The friction defaults to the configuration's.
    assert main(["static-force", "--elevation", "0,45", "--set", "mechanics.tray_friction=0.1",
                 "--quiet", "--out", str(tmp_path / "b")]) == 0
    with open(tmp_path / "b" / "static_force.csv", newline="") as fh:
        b = list(csv.DictReader(fh))
    assert float(b[0]["F_152mm"]) == pytest.approx(43.5 * GRAVITY * 0.1)


@pytest.mark.parametrize("args, words", [
    (["--friction", "2"], "mechanics.tray_friction = 2 is out of range"),
    (["--elevation", "0:70"], "not start:end:step"),
    (["--elevation", "a,b"], "not numbers"),
    (["--elevation", "70:0:1"], "end ≥ start"),
    (["--elevation", "0:95:5"], "outside"),
])
def test_static_force_bad_input(tmp_path, capsys, args, words):
    assert main(["static-force", *args, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err
    assert not (tmp_path / "x").exists()
