"""The seating map (issue 8 item 7): categories, boundary, single-trial agreement, resume, input.

A small map, cheap enough for CI: both motors at 0°, 30° and 75° over four supply
pressures, solver.duration = 4 s (every reversal, fall-back and pressure-switch
trip of these points happens by 2.5 s; the return stroke is cut short, so some
rows are suspect, which the map shows).  The grid points were chosen with the
CLI on both sides of the boundary: rotary at 30° is not rammed at 1 MPa, falls
back at 2 MPa (held thrust 0.43 kN: η·F_held + f·m·g·cos j < m·g·sin j) and
seats at 2.5 MPa; at 75° it is not rammed up to 2.5 MPa (the pressure switch
trips as soon as it is armed, because the slow ram keeps p1 near the supply)
and seats at 3 MPa.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from rammer_mj import load_config, run_trial
from rammer_mj.cli import main
from rammer_mj.stability import resolve_timestep
from rammer_mj.studies.plot_seating_map import boundary_segments, map_figure
from rammer_mj.studies.seating_map import (
    ELEVATION_KEY,
    SeatingMap,
    axis_values,
    map_study,
    run_map,
)

ELEVATIONS = [0.0, 30.0, 75.0]
PRESSURES = [1.0e6, 2.0e6, 2.5e6, 3.0e6]
SET = {"solver.duration": 4.0}


@pytest.fixture(scope="module")
def small_map(tmp_path_factory) -> tuple[SeatingMap, Path]:
    out = tmp_path_factory.mktemp("map") / "m"
    study = map_study(load_config(overrides=SET), ELEVATIONS, PRESSURES)
    return run_map(study, out, workers=2, progress=False), out


def test_the_map_has_every_category_and_the_boundary_rises_with_elevation(small_map):
    m, _ = small_map
    rot = m.cells("rotary")
    at = {(y, j): rot[i][k] for i, y in enumerate(m.ys) for k, j in enumerate(m.elevations)}
    assert at[(2.0e6, 30.0)] == "fell back"
    assert at[(2.5e6, 30.0)] == "seated" and at[(1.0e6, 30.0)] == "not rammed"
    assert at[(2.5e6, 75.0)] == "not rammed" and at[(3.0e6, 75.0)] == "seated"
    for motor in ("linear", "rotary"):
        b = m.boundary(motor)
        lows = [b[j] for j in ELEVATIONS]
        assert None not in lows                       # 3 MPa seats at every elevation
        # physics: a steeper tray needs more supply to seat the shell
        assert lows == sorted(lows), (motor, lows)
        assert lows[-1] > lows[0], (motor, lows)
    # the rotary motor, a fifth of the held thrust, needs more supply than the linear one
    assert m.boundary("rotary")[75.0] > m.boundary("linear")[75.0]


@pytest.mark.parametrize("motor, elevation, pressure", [
    ("rotary", 30.0, 2.0e6), ("rotary", 30.0, 2.5e6),     # fell back | seated
    ("rotary", 75.0, 2.5e6), ("rotary", 75.0, 3.0e6),     # not rammed | seated
    ("linear", 30.0, 1.0e6), ("linear", 30.0, 2.0e6),     # not rammed | seated
])
def test_the_map_classifies_as_a_single_trial_does(small_map, motor, elevation, pressure):
    m, _ = small_map
    row = m.row(motor, elevation, pressure)
    cfg = resolve_timestep(load_config(overrides={**SET, "solver.timestep": "auto",
                                                  "motor": motor, ELEVATION_KEY: elevation,
                                                  "source.pressure_mean": pressure}))
    s = run_trial(cfg).summary
    assert row["outcome"] == s["outcome"]
    for k in ("s_max", "f_held", "t_reverse", "reverse_cause", "f_retention", "reason"):
        assert row[k] == s[k], k


def test_a_slow_ram_at_75_degrees_trips_the_pressure_switch_before_the_shell_arrives(small_map):
    m, _ = small_map
    for motor, p in (("rotary", 2.5e6), ("linear", 1.0e6)):
        row = m.row(motor, 75.0, p)
        assert row["outcome"] == "not rammed" and row["reverse_cause"] == "pressure switch"
        assert not row["rammed"] and row["t_reverse"] is not None


def test_the_fall_back_is_the_one_the_band_law_predicts(small_map):
    """§7a: held iff η·k_e·s_p + f·m·g·cos j ≥ m·g·sin j; margin is that ratio (§7d)."""
    m, _ = small_map
    fell, held = m.row("rotary", 30.0, 2.0e6), m.row("rotary", 30.0, 2.5e6)
    assert fell["retention_margin"] < 1.0 <= held["retention_margin"]


def test_the_picture_has_both_motors_the_boundary_and_the_assumed_parameters(small_map):
    m, out = small_map
    assert (out / "seating_map.png").read_bytes()[:4] == b"\x89PNG"
    fig = map_figure(m)
    title = fig.get_suptitle()
    assert "k_e = 750 kN/m (assumed)" in title and "η = 0.3 (assumed)" in title
    assert "43.5 kg" in title and "tray friction f = 0.15" in title and "k_RAM" in title
    assert [ax.get_title() for ax in fig.axes][:2] == ["linear motor (regenerative cylinder)",
                                                       "rotary motor (pinion and rack)"]
    for motor in ("linear", "rotary"):
        assert boundary_segments(m.cells(motor), [0, 1, 2, 3], [0, 1, 2, 3, 4])


def test_boundary_segments_part_seated_from_the_rest():
    cells = [["not rammed", "not rammed"], ["seated", "fell back"], ["seated", "seated"]]
    segs = boundary_segments(cells, [0, 1, 2], [0, 1, 2, 3])
    # between rows 0|1 under column 0, between columns 0|1 in row 1, rows 1|2 in column 1
    assert sorted(segs) == sorted([([0, 1], [1, 1]), ([1, 1], [1, 2]), ([1, 2], [2, 2])])


def test_a_resumed_map_computes_nothing_that_is_on_disk(tmp_path, monkeypatch, capsys):
    out = tmp_path / "m"
    args = ["seating-map", "--motors", "rotary", "--elevation", "0", "--pressure", "3,3.5",
            "--set", "solver.duration=1.5", "--workers", "1", "--out", str(out), "--no-plot"]
    assert main(args) == 0
    before = (out / "results.csv").read_bytes()
    import rammer_mj.studies.runner as runner

    def no_trial(*a, **k):
        raise AssertionError("a trial ran on resume")

    monkeypatch.setattr(runner, "run_row", no_trial)
    capsys.readouterr()
    for again in (args + ["--resume"], ["seating-map", "--resume", "--out", str(out),
                                        "--workers", "1", "--no-plot"]):
        assert main(again) == 0
        err = capsys.readouterr().err
        assert "resuming: 2 done, running 0" in err
        assert (out / "results.csv").read_bytes() == before


@pytest.mark.parametrize("extra, words", [
    (["--pressure", "1-4"], "--pressure 1-4: not a range; write start:end:step"),
    (["--pressure", "3900000"], "3.9e+06 MPa is too large; --pressure takes MPa"),
    (["--pressure", "1:4:0"], "give start ≤ end and a step > 0"),
    (["--pressure", "1,abc"], "not numbers"),
    (["--elevation", "0:90:15"], "--elevation 0:90:15: 90° is out of range"),
    (["--friction=-0.1,0.2"], "--friction -0.1,0.2: -0.1 is out of range"),
    (["--pressure", "2", "--friction", "0.1"], "give one second axis"),
    (["--motors", "linear,diesel"], "'diesel' is not a motor"),
    (["--set", "control.mode=ram"], "control.mode = ram has no seating outcome"),
    (["--set", "source.kind=pump"], "source.kind = pump: the supply pressure is the pump's"),
    (["--set", "mechanics.tray_fricton=0.2"], "mechanics.tray_friction"),
    (["--workers", "0"], "--workers 0"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, extra, words):
    out = tmp_path / "m"
    rc = main(["seating-map", *extra, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and words in err[0], err
    assert not out.exists()


def test_resume_needs_a_folder_and_a_map(tmp_path, capsys):
    assert main(["seating-map", "--resume"]) == 2
    assert "--resume needs the folder" in capsys.readouterr().err
    assert main(["seating-map", "--resume", "--out", str(tmp_path / "none")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_axis_values_are_people_units_in_si():
    assert axis_values("1:2:0.5", "pressure") == [1e6, 1.5e6, 2e6]
    assert axis_values("0:75:15", "elevation") == [0.0, 15.0, 30.0, 45.0, 60.0, 75.0]
    assert axis_values("0.2,0.1", "friction") == [0.1, 0.2]


def test_the_boundary_reads_from_the_top_for_pressure_and_from_the_bottom_for_friction():
    from rammer_mj.studies.seating_map import boundary

    # rows: y = 1, 2, 3; columns: two elevations
    cells = [["not rammed", "seated"], ["seated", "fell back"], ["seated", "seated"]]
    assert boundary(cells, [0.0, 30.0], [1.0, 2.0, 3.0]) == {0.0: 2.0, 30.0: 3.0}
    assert boundary(cells, [0.0, 30.0], [1.0, 2.0, 3.0], from_top=False) == {0.0: None,
                                                                             30.0: 1.0}


@pytest.mark.parametrize("extra, words", [
    (["--set", "mechanics.elevation_deg", "45"], "'mechanics.elevation_deg' has no '='"),
    (["--out", ""], "an empty folder name"),
])
def test_usage_slips_are_one_line_and_exit_2(tmp_path, monkeypatch, capsys, extra, words):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as stop:
        main(["seating-map", *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert stop.value.code == 2 and len(err) == 1 and words in err[0]
    assert list(tmp_path.iterdir()) == []
