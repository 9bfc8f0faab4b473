"""The viewer without a browser: scene conversion, poses, GUI logic, plots, the `view` command."""

from __future__ import annotations

import contextlib
import html
import io
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
from conftest import need

import rammer_mj
import rammer_mj.table1
from rammer_mj import ConfigError

viser = need("viser")

from rammer_mj.signals import AMBER, SIGNALS, VERDICT_COLOURS  # noqa: E402
from viewer import fields as vfields  # noqa: E402
from viewer import framing as vframing  # noqa: E402
from viewer import plots as vplots  # noqa: E402
from viewer import readout as vreadout  # noqa: E402
from viewer import scene as vscene  # noqa: E402
from viewer.app import ViewerApp  # noqa: E402
from viewer.cameras import device_points  # noqa: E402
from viewer.cli import free_port  # noqa: E402
from viewer.ramjob import RamJob  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


@contextlib.contextmanager
def _server():
    with contextlib.redirect_stdout(io.StringIO()):
        s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield s
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            s.stop()


@pytest.fixture(scope="module")
def server():
    with _server() as s:
        yield s


@pytest.fixture(scope="module")
def app():
    """One app (no playback thread: frames only when a test asks), with one default ram."""
    with _server() as s:
        a = ViewerApp(rammer_mj.load_config(), server=s, start_loop=False)
        assert a.request_ram() is not None
        assert a.wait_idle(60)
        yield a
        a._stop.set()


def _kinematics(model, qpos):
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(model, d)
    return d


# ------------------------------------------------------------------ scene


@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_scene_has_a_node_for_every_visible_geom(server, motor):
    model = rammer_mj.build_model(rammer_mj.load_config(overrides={"motor": motor}))
    scene = vscene.DeviceScene(server, model, root=f"/test_{motor}")
    visible = vscene.visible_geoms(model)
    assert visible == list(range(model.ngeom))          # every geom of the rammer is visible
    assert sorted(scene.geom_nodes) == visible
    for g in visible:
        name = model.geom(g).name
        body = model.body(model.geom_bodyid[g]).name
        assert scene.geom_paths[name] == f"/test_{motor}/{body}/{name}"
        assert scene.geom_nodes[g].name == scene.geom_paths[name]
    names = set(scene.geom_paths)
    device = {"tray", "breech_ring", "chamber", "barrel", "rammer_head", "piston_rod",
              "shell_body", "driving_band", "shell_nose", "floor"}
    assert device <= names
    if motor == "linear":
        assert {"cylinder_barrel", "piston"} <= names and "pinion" not in names
    else:
        assert {"pinion", "rack", "motor_housing"} <= names and "cylinder_barrel" not in names
    # Transparent geoms keep their alpha; the box keeps MuJoCo's full size.
    breech = scene.geom_nodes[model.geom("breech_ring").id]
    assert breech.opacity == pytest.approx(model.geom_rgba[model.geom("breech_ring").id][3])
    assert np.allclose(breech.dimensions, 2 * model.geom_size[model.geom("breech_ring").id])


_OTHER_TYPES = """
<mujoco>
  <asset>
    <mesh name="tet" vertex="0 0 0  1 0 0  0 1 0  0 0 1"/>
    <hfield name="hf" nrow="3" ncol="4" size="1 1 0.2 0.1"/>
    <material name="red" rgba="1 0 0 1"/>
  </asset>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1"/>
    <geom name="terrain" type="hfield" hfield="hf" pos="5 0 0"/>
    <body name="b" pos="0 0 1">
      <freejoint/>
      <geom name="cap" type="capsule" size="0.1 0.3"/>
      <geom name="ball" type="sphere" size="0.2" pos="1 0 0" material="red"/>
      <geom name="egg" type="ellipsoid" size="0.1 0.2 0.3" pos="2 0 0"/>
      <geom name="tetra" type="mesh" mesh="tet" pos="3 0 0"/>
      <geom name="hidden_group" type="box" size="0.1 0.1 0.1" group="3"/>
      <geom name="hidden_alpha" type="box" size="0.1 0.1 0.1" rgba="1 1 1 0"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_scene_converts_every_drawable_geom_type(server):
    model = mujoco.MjModel.from_xml_string(_OTHER_TYPES)
    scene = vscene.DeviceScene(server, model, root="/test_types")
    names = set(scene.geom_paths)
    assert names == {"ground", "terrain", "cap", "ball", "egg", "tetra"}
    cap = scene.geom_nodes[model.geom("cap").id]
    ext = np.abs(np.asarray(cap.vertices)).max(axis=0)
    assert np.allclose(ext, [0.1, 0.1, 0.4], atol=1e-6)            # r, r, half-length + r
    ball = scene.geom_nodes[model.geom("ball").id]
    assert tuple(ball.color) == (255, 0, 0)                          # material colour wins
    egg = scene.geom_nodes[model.geom("egg").id]
    assert tuple(egg.scale) == pytest.approx((0.1, 0.2, 0.3))
    tetra = scene.geom_nodes[model.geom("tetra").id]
    assert np.asarray(tetra.faces).shape == (4, 3)


@pytest.mark.parametrize("elevation", [0.0, 70.0])
@pytest.mark.parametrize("aspect", [712 / 900, 336 / 700, 2.2, 0.45])
def test_framing_puts_every_corner_inside_the_canvas_and_fills_it(elevation, aspect):
    cfg = rammer_mj.load_config(overrides={"mechanics.elevation_deg": elevation})
    model = rammer_mj.build_model(cfg)
    pts = device_points(model, cfg)
    h = 900.0
    w = aspect * h
    pos, look = vframing.frame(pts, aspect)
    px = vframing.project(pts, pos, look, w, h)
    lo, hi = px.min(axis=0), px.max(axis=0)
    m = vframing.MARGIN / 2 * np.array([w, h])            # the margin, in pixels
    assert np.all(lo >= m - 1e-6) and np.all(hi <= np.array([w, h]) - m + 1e-6), (lo, hi)
    # as large as the margin allows in one direction, centred in the other
    fill = (hi - lo) / np.array([w, h])
    assert max(fill) == pytest.approx(1 - vframing.MARGIN, abs=1e-6)
    centre = (lo + hi) / 2 / np.array([w, h])
    assert centre == pytest.approx([0.5, 0.5], abs=1e-6)
    # the orbit centre (on the view axis, at the device's depth) is at the device, and
    # the camera sees it from outside
    blo, bhi = vframing.device_bounds(pts)
    outside = np.linalg.norm(np.maximum(blo - look, 0) + np.maximum(look - bhi, 0))
    assert outside < 0.3 * np.linalg.norm(bhi - blo)
    assert not np.all((pos >= blo) & (pos <= bhi))


def test_framing_covers_the_device_at_the_end_position_too():
    cfg = rammer_mj.load_config()
    model = rammer_mj.build_model(cfg)
    rest = vframing.device_points(model, vscene.visible_geoms(model))
    both = device_points(model, cfg)
    assert both.shape[0] == 2 * rest.shape[0]
    shell = model.geom("shell_nose").id
    geoms = vscene.visible_geoms(model)
    k = [g for g in geoms if int(model.geom_type[g]) != mujoco.mjtGeom.mjGEOM_PLANE].index(shell)
    nose_rest, nose_end = both[8 * k:8 * k + 8], both[rest.shape[0] + 8 * k:][:8]
    shift = (nose_end - nose_rest).mean(axis=0)
    assert np.linalg.norm(shift) == pytest.approx(cfg["mechanics.ram_length"], rel=1e-9)


def test_framing_a_region_of_the_canvas():
    cfg = rammer_mj.load_config()
    pts = device_points(rammer_mj.build_model(cfg), cfg)
    w, h = 800.0, 800.0
    pos, look = vframing.frame(pts, w / h, region=(0.0, 0.0, 1.0, 0.4))   # the top 40 %
    px = vframing.project(pts, pos, look, w, h)
    assert px[:, 1].max() <= 0.4 * h + 1e-6 and px[:, 1].min() >= -1e-6


class _FakeCamera:
    def __init__(self, w, h):
        self.position, self.look_at = np.array([0.0, -9.0, 4.0]), np.zeros(3)
        self.up_direction, self.fov = (0.0, 0.0, 1.0), 0.8
        self.image_width, self.image_height = w, h
        self.callbacks = []

    def on_update(self, cb):
        self.callbacks.append(cb)

    def report(self, position=None, look_at=None, size=None):
        """The browser reports its camera (as it does after every change)."""
        if position is not None:
            self.position, self.look_at = np.asarray(position), np.asarray(look_at)
        if size is not None:
            self.image_width, self.image_height = size
        for cb in self.callbacks:
            cb(self)


class _FakeClient:
    def __init__(self, cid, w, h):
        self.client_id, self.camera = cid, _FakeCamera(w, h)

    @contextlib.contextmanager
    def atomic(self):
        yield


class _FakeServer:
    def __init__(self):
        self.initial_camera = SimpleNamespace()
        self.clients, self.connect, self.disconnect = {}, [], []

    def on_client_connect(self, cb):
        self.connect.append(cb)

    def on_client_disconnect(self, cb):
        self.disconnect.append(cb)

    def get_clients(self):
        return dict(self.clients)

    def join(self, client):
        self.clients[client.client_id] = client
        for cb in self.connect:
            cb(client)


def test_each_tab_is_framed_for_its_canvas_and_followed_until_the_user_moves_it(monkeypatch):
    from viewer import cameras

    monkeypatch.setattr(cameras, "_GRACE", 0.0)
    cfg = rammer_mj.load_config()
    model = rammer_mj.build_model(cfg)
    server = _FakeServer()
    tabs = cameras.TabCameras(server, model, cfg)
    wide, narrow = _FakeClient(1, 1030, 900), _FakeClient(2, 336, 700)
    server.join(wide)
    server.join(narrow)
    pts = device_points(model, cfg)
    for c in (wide, narrow):                     # started framed, each for its own canvas
        w, h = c.camera.image_width, c.camera.image_height
        assert np.allclose(c.camera.position, vframing.frame(pts, w / h)[0])
        px = vframing.project(pts, c.camera.position, c.camera.look_at, w, h)
        assert px.min() >= 0 and px[:, 0].max() <= w and px[:, 1].max() <= h
    # the canvas changes shape (a resized window): framed again
    narrow.camera.report(size=(500, 700))
    assert np.allclose(narrow.camera.position, vframing.frame(pts, 500 / 700)[0])
    # the device changes (70°): both follow
    m70 = rammer_mj.build_model(cfg.replace({"mechanics.elevation_deg": 70.0}))
    cfg70 = cfg.replace({"mechanics.elevation_deg": 70.0})
    tabs.set_device(m70, cfg70)
    p70 = device_points(m70, cfg70)
    assert np.allclose(wide.camera.position, vframing.frame(p70, 1030 / 900)[0])
    # a late report of the pose before is not the user's move ...
    old = vframing.frame(pts, 1030 / 900)
    wide.camera.report(*old)
    assert tabs.following(wide)
    # ... an orbit is: after it the tab keeps its camera
    for k in range(3):
        wide.camera.report([1.0 + k, -7.0, 6.0], [0.0, 0.0, 3.0])
    assert not tabs.following(wide) and tabs.following(narrow)
    tabs.set_device(model, cfg)
    assert np.allclose(wide.camera.position, [3.0, -7.0, 6.0])          # left alone
    assert np.allclose(narrow.camera.position, vframing.frame(pts, 500 / 700)[0])
    tabs.frame(wide)                                                     # Frame the device
    assert tabs.following(wide)
    assert np.allclose(wide.camera.position, vframing.frame(pts, 1030 / 900)[0])


# ------------------------------------------------------------------ poses


def test_poses_at_a_playback_time_equal_the_simulation(app):
    run = app.current
    model = run.model
    n = len(run.t)
    assert run.qpos.shape == (n, model.nq)
    moving = {model.body(b).name for b in vscene.moving_bodies(model)}
    assert {"rammer", "shell"} <= moving and "cradle" not in moving
    for k in (0, n // 3, (2 * n) // 3, n - 1):
        app.seek(float(run.t[k]))
        d = _kinematics(model, run.qpos[k])
        for b in range(model.nbody):
            pos, quat = app.scene.body_pose(b)
            assert np.array_equal(pos, d.xpos[b]), model.body(b).name
            assert np.array_equal(quat, d.xquat[b]), model.body(b).name
        for g in app.scene.geom_nodes:
            gpos, gmat = app.scene.geom_world_pose(g)
            assert np.allclose(gpos, d.geom_xpos[g], atol=1e-12)
            assert np.allclose(gmat, d.geom_xmat[g].reshape(3, 3), atol=1e-12)
    # The shell really moved, by the simulation's x_shell.
    app.seek(float(run.t[n - 1]))
    x_end = run.result.series["x_shell"][n - 1]
    app.seek(0.0)
    x0 = app.scene.body_pose("shell")[0]
    app.seek(float(run.t[n - 1]))
    x1 = app.scene.body_pose("shell")[0]
    assert np.linalg.norm(x1 - x0) == pytest.approx(x_end, abs=1e-12)
    # Between two steps the frame is the nearest recorded step.
    app.seek(float(run.t[100]) + 0.4 * run.dt)
    assert np.array_equal(app.scene.body_pose("shell")[0],
                          _kinematics(model, run.qpos[100]).xpos[model.body("shell").id])


def test_playback_clock_advances_and_stops_at_the_end(app):
    run = app.current
    app.set_speed(1.0)
    assert app.speed == 1.0
    app.restart()
    assert app.playing
    app._last_tick = time.perf_counter() - 0.3          # 0.3 s of wall time at 1×
    frames = app.stats.frames
    app._tick()
    assert app.t == pytest.approx(0.3, abs=0.05)
    assert app.stats.frames == frames + 1
    app._last_tick = time.perf_counter() - 10.0
    app._tick()
    assert app.t == run.t_end and not app.playing
    assert app.play_button.label == "Play"
    app.toggle_play()                                     # at the end: plays from the start
    assert app.playing and app.t == 0.0
    app.toggle_play()
    assert not app.playing
    app.set_speed(0.25)


def test_elevation_moves_the_cradle_without_rebuilding(server):
    cfg = rammer_mj.load_config()
    scene = vscene.DeviceScene(server, rammer_mj.build_model(cfg), root="/test_elev")
    builds = scene.builds
    m60 = rammer_mj.build_model(cfg.replace({"mechanics.elevation_deg": 60.0}))
    assert scene.show(m60) is False and scene.builds == builds
    d = _kinematics(m60, m60.qpos0)
    pos, quat = scene.body_pose("cradle")
    assert np.allclose(quat, d.xquat[m60.body("cradle").id])
    tray = d.xmat[m60.body("loading_tray").id].reshape(3, 3)[:, 0]
    assert np.degrees(np.arcsin(tray[2])) == pytest.approx(60.0)
    m_cl = rammer_mj.build_model(cfg.replace({"mechanics.clearance": 0.05}))
    assert scene.show(m_cl) is True and scene.builds == builds + 1


# ------------------------------------------------------------------ readouts, inputs


def test_readout_has_the_summary_in_peoples_units(app):
    s = app.current.summary
    text = app.readout.content
    assert f'data-verdict="{s["verdict"]}"' in text
    assert f"{s['t_ram']:.3f} s" in text
    assert f"{s['v_shell_end']:.3f} m/s" in text
    assert f"{s['q_supply_mean'] * 1e3:.3f} L/s" in text
    assert s["verdict"] in rammer_mj.table1.VERDICTS
    assert "Cavitation" in text
    assert not app.busy and app.ram_button.disabled is False and app.progress.visible is False
    assert app.current.t_end <= app.scrubber.max < app.current.t_end + 1e-3


@pytest.mark.parametrize(("name", "text", "words"), [
    ("clearance", "600", "Clearance (mm): 600 mm is too large; use at most 500 mm"),
    ("elevation", "80", "Elevation (°): 80° is too large; use at most 75°"),
    # a contradiction between keys: the CLI's line, with its pascals repeated in MPa
    ("pressure", "0.1", "Source pressure (MPa): config: source.pressure_amplitude = 200000 Pa "
                        "(0.2 MPa) exceeds source.pressure_mean; use at most 100000 Pa (0.1 MPa)"),
    # a value typed in Pa into the MPa box: said in MPa
    ("pressure", "3900000", "Source pressure (MPa): 3900000 MPa is too large; use at most 100 "
                            "MPa (this box is in MPa: 3900000 Pa is 3.9 MPa)"),
])
def test_bad_input_speaks_the_box_and_its_unit_and_keeps_serving(app, name, text, words):
    old = app.inputs[name].value
    runs = app.stats.rams
    try:
        assert app.set_input(name, text) is None
        assert app.error == words
        assert html.escape(words) in app.status.content
        assert app.request_ram() is None                   # Ram refuses with the same line
        assert app.error == words and app.stats.rams == runs
        assert app.inputs[name].value == text              # the box keeps what was typed
    finally:
        assert app.set_input(name, old) is not None
    assert app.error is None


# What viser's number inputs did to these (issue 9 §3, issue 10 §2): 1,5 → 15,
# 45abc → 45, --5 → 5, 1e999 → 1999, 1e-9 → −19, 0.0001 ms → 0, 0.02 mm → 0, 0.125 → 0.12.
@pytest.mark.parametrize(("name", "text", "words"), [
    ("elevation", "1,5", "Elevation (°): '1,5' is not a number; write the decimal point as a "
                         "point: 1.5"),
    ("elevation", "45abc", "Elevation (°): '45abc' is not a number"),
    ("elevation", "--5", "Elevation (°): '--5' is not a number"),
    ("elevation", "1e999", "Elevation (°): 1e999 is too large to be a number here"),
    ("elevation", "nan", "Elevation (°): 'nan' is not a number"),
    ("elevation", "", "Elevation (°): empty; type a number"),
    ("timestep", "1e-9", "Time step (ms): 1e-9 ms is too small; use at least 0.01 ms (the "
                         "viewer's limit"),
    ("timestep", "0.0001", "Time step (ms): 0.0001 ms is too small; use at least 0.01 ms"),
    ("clearance", "1e-400", "Clearance (mm): 1e-400 mm is too small to be told from 0"),
])
def test_typed_text_that_is_not_exactly_a_number_is_refused_in_words(app, name, text, words):
    old = app.inputs[name].value
    try:
        assert app.set_input(name, text) is None
        assert app.error.startswith(words), app.error
        assert app.inputs[name].value == text
    finally:
        assert app.set_input(name, old) is not None


@pytest.mark.parametrize(("name", "text", "key", "si"), [
    ("clearance", "0.02", "mechanics.clearance", 2e-05),
    ("friction", "0.125", "mechanics.tray_friction", 0.125),
    ("elevation", "12.5", "mechanics.elevation_deg", 12.5),
    ("elevation", "\u22125", "mechanics.elevation_deg", -5.0),     # the hint's minus sign
    ("stiffness", "212.5", "mechanics.linkage_stiffness", 212500.0),
    ("pressure", "3.95", "source.pressure_mean", 3950000.0),
    ("pressure", " 4e0 ", "source.pressure_mean", 4e6),
    ("timestep", "0.05", "solver.timestep", 5e-05),
    ("duration", "2.5", "solver.duration", 2.5),
])
def test_typed_text_is_used_exactly(app, name, text, key, si):
    old = app.inputs[name].value
    try:
        cfg = app.set_input(name, text)
        assert cfg is not None, app.error
        assert cfg[key] == si                        # exactly: the decimal, rounded once
        assert app.inputs[name].value == text
        assert app.error is None
    finally:
        assert app.set_input(name, old) is not None


def test_unstable_time_step_says_the_limit_in_ms(app):
    cfg = rammer_mj.load_config(overrides={"solver.timestep": 1e-3})
    with pytest.raises(ConfigError) as err:
        rammer_mj.check_timestep(cfg)
    old = app.inputs["timestep"].value
    try:
        assert app.set_input("timestep", "1") is None       # ms
        assert app.error.startswith("Time step (ms): " + str(err.value).split(" s ")[0])
        limit = float(str(err.value).rsplit("≤ ", 1)[1].split(" s")[0])
        assert f"{limit:g} s ({limit * 1e3:g} ms)" in app.error
    finally:
        app.set_input("timestep", old)


@pytest.mark.parametrize(("values", "words"), [
    ({"duration": "600"}, "Longest trial (s): 600 s is too large; use at most 15 s (the "
                          "viewer's limit"),
    ({"timestep": "0.001"}, "Time step (ms): 0.001 ms is too small; use at least 0.01 ms"),
    ({"timestep": "0.01", "duration": "6"},
     "Longest trial (s) 6 s (solver.duration) at Time step (ms) 0.01 ms (solver.timestep) is "
     "600,000 steps; the viewer runs at most 150,000: use a step of at least 0.04 ms or a "
     "trial of at most 1.5 s"),
])
def test_viewer_limits_refuse_naming_the_box_and_the_limit(app, values, words):
    old = {k: app.inputs[k].value for k in values}
    try:
        for k, v in values.items():
            app.inputs[k].value = v
        assert app.apply_inputs() is None
        assert app.error.startswith(words), app.error
        assert app.request_ram() is None and app.job is None
    finally:
        for k, v in old.items():
            app.inputs[k].value = v
        assert app.apply_inputs() is not None


def test_the_viewer_limits_bound_the_work_of_any_accepted_ram():
    # every configuration the limits accept runs at most MAX_STEPS steps
    for dt in (vfields.MIN_TIMESTEP, 1e-4, 1e-3):
        for dur in (0.1, 1.0, vfields.MAX_DURATION):
            try:
                cfg = rammer_mj.Config({"solver.timestep": dt, "solver.duration": dur})
                vfields.check_viewer_limits(cfg)
            except ConfigError:
                continue
            assert dur / dt <= vfields.MAX_STEPS * (1 + 1e-9)
    with pytest.raises(ConfigError, match="solver.duration"):
        vfields.check_viewer_limits(rammer_mj.Config({"solver.duration": 600.0}))


def test_inputs_are_in_peoples_units(app):
    cfg = app.config_from_gui()
    assert cfg == rammer_mj.load_config()
    assert app.inputs["stiffness"].value == "200"           # kN/m
    assert app.inputs["clearance"].value == "20"            # mm
    assert app.inputs["pressure"].value == "3.9"            # MPa
    assert app.inputs["timestep"].value == "0.1"            # ms
    assert app.inputs["duration"].value == "6"              # s


def test_second_ram_keeps_the_previous_run_and_clear_removes_it(app):
    first = app.current
    app.set_input("elevation", "60")
    worker = app.request_ram()
    assert worker is not None
    assert app.busy and app.ram_button.disabled and app.progress.visible   # busy state shown
    assert app.request_ram() is None                     # one ram at a time
    assert app.wait_idle(60)
    try:
        assert app.previous is first and app.current is not first
        assert "60°" in app.current.label and "0°" in app.previous.label
        assert app.current.summary["t_ram"] != first.summary["t_ram"]
        data = app.plotset.data("velocity", 0.2)
        assert np.isfinite(data[1]).any() and np.isfinite(data[3]).any()   # both runs drawn
        assert "previous" in app.readout.content
        assert app.clear_button.disabled is False
        app.clear_previous()
        assert app.previous is None and app.clear_button.disabled
        data = app.plotset.data("velocity", 0.2)
        assert np.isnan(data[3]).all() and np.isnan(data[4]).all()
        assert "previous" not in app.readout.content
    finally:
        app.set_input("elevation", "0")


def test_a_ram_that_fails_says_not_rammed(app):
    try:
        app.set_input("pressure", "0.3")                      # MPa: too weak to ram
        assert app.request_ram() is not None and app.wait_idle(60)
        s = app.current.summary
        assert s["verdict"] == "not rammed" and not s["rammed"]
        assert 'data-verdict="not rammed"' in app.readout.content
        assert s["reason"] in app.readout.content
        assert 'data-kind="warn"' in app.status.content and app.error is None
        assert app.current.t_end == pytest.approx(s["t_end"])
        data = app.plotset.data("velocity", 1.0)
        assert len(data) == 6                                   # no end-position marker
        assert len(app.plotset.series("velocity")) == 6
    finally:
        app.set_input("pressure", "3.9")


# ------------------------------------------------------------------ Cancel, progress


def test_cancel_stops_a_long_ram_at_once_and_keeps_the_last_run(app):
    before, runs, cancelled = app.current, app.stats.rams, app.stats.cancelled
    old = {k: app.inputs[k].value for k in ("pressure", "duration")}
    try:
        app.inputs["pressure"].value = "0.3"        # MPa: too weak to ram, so it runs to the end
        app.inputs["duration"].value = "15"         # s: 150,000 steps, the viewer's most
        job = app.request_ram()
        assert job is not None and app.busy and app.cancel_button.visible
        assert app.ram_button.disabled and app.ram_button.label == "Ramming…"
        deadline = time.monotonic() + 30
        while job.progress.t < 0.5 and time.monotonic() < deadline:   # well under way
            time.sleep(0.01)
        assert 0.5 <= job.progress.t < 15.0
        # meanwhile the last run still plays and scrubs (every tab shares it)
        app.seek(0.3)
        assert app.t == pytest.approx(0.3) and app.current is before
        app.restart()
        assert app.playing
        app.toggle_play()
        t0 = time.monotonic()
        assert app.cancel_ram()
        assert app.wait_idle(5)
        assert time.monotonic() - t0 < 1.0           # at the next progress report
        assert job.cancelled and job.result is None and not job.running
        assert app.stats.cancelled == cancelled + 1 and app.stats.rams == runs
        assert app.current is before                 # the last run stays, playable
        assert 'data-kind="warn"' in app.status.content and "Cancelled at" in app.status.content
        assert not app.cancel_button.visible and not app.ram_button.disabled
        assert app.ram_button.label == "Ram" and not app.progress.visible
        assert app.cancel_ram() is False             # nothing to cancel
    finally:
        for k, v in old.items():
            app.inputs[k].value = v
        app.apply_inputs()


def test_progress_shows_the_shell_on_its_way_to_the_end_not_a_share_of_the_duration():
    cfg = rammer_mj.load_config()                      # solver.duration 6 s; the ram, 0.9 s
    seen = []
    job = RamJob(cfg, on_progress=seen.append, report_every=0.0).start()
    assert job.join(60) and job.error is None and not job.cancelled
    series, L = job.result.series, cfg["mechanics.ram_length"]
    assert len(seen) >= 3
    for p in seen:
        k = int(round(p.t / cfg["solver.timestep"]))
        if p.phase == "ramming" and k < len(series["t"]):
            # the live state MuJoCo had at that step: the shell's share of its travel
            assert p.fraction == series["x_shell"][k] / L
            assert f"{series['x_shell'][k]:.2f} of {L:.2f} m" in p.text()
    last = [p for p in seen if p.phase == "ramming"][-1]
    assert last.fraction > 0.7 and last.t / last.t_max < 0.15   # near the end, not at 15 %
    assert f"simulated {last.t:.2f} s" in last.text()
    fracs = [p.fraction for p in seen if p.phase == "ramming"]
    assert fracs == sorted(fracs)


def test_a_second_request_while_ramming_is_refused_and_said(app):
    class Client:
        said: list = []

        def add_notification(self, title, body, **kw):
            self.said.append((title, body))

    old = app.inputs["duration"].value, app.inputs["pressure"].value
    try:
        app.inputs["pressure"].value, app.inputs["duration"].value = "0.3", "15"
        job = app.request_ram()
        assert job is not None
        client = Client()
        assert app.request_ram(client) is None
        assert client.said and client.said[0][0] == "A ram is running"
        assert "Cancel" in client.said[0][1]
        assert 'data-kind="busy"' in app.status.content   # every tab sees it: shared status
    finally:
        app.cancel_ram()
        assert app.wait_idle(10)
        app.inputs["duration"].value, app.inputs["pressure"].value = old
        app.apply_inputs()


# ------------------------------------------------------------------ readout


def _summary_run(summary, label="linear, 0°"):
    return SimpleNamespace(summary=summary, label=label, config=rammer_mj.load_config())


def test_readout_takes_summaries_without_the_new_keys_and_with_them():
    old = {"rammed": True, "verdict": "within", "t_ram": 0.9, "v_shell_end": 1.9}
    text = vreadout.readout_html(_summary_run(old))
    assert 'data-verdict="within"' in text and "Seating depth" not in text
    assert "Outcome" not in text and "suspect" not in text
    assert VERDICT_COLOURS["within"] in text
    new = {**old, "verdict": "marginal", "outcome": "seated", "suspect": False,
           "s_max": 0.0123, "f_retention": 2767.0, "retention_margin": None,
           "t_reverse": 1.01, "cycle_time": 2.4, "warnings": []}
    text = vreadout.readout_html(_summary_run(new), _summary_run(old, "previous"))
    assert f'data-verdict="marginal" style="color:{AMBER}' in text          # amber
    assert 'data-outcome="seated"' in text and "12.3 mm" in text and "2.77 kN" in text
    assert "— (level tray)" in text and "2.400 s" in text
    # a run with warnings is never a clean green pass
    warned = {**old, "warnings": ["the rammer reached its front stop before the shell"]}
    text = vreadout.readout_html(_summary_run(warned))
    assert 'data-suspect="yes"' in text and f"color:{AMBER}" in text
    assert VERDICT_COLOURS["within"] not in text and "front stop" in text
    flagged = {**old, "suspect": True}
    assert 'data-suspect="yes"' in vreadout.readout_html(_summary_run(flagged))
    # the round, the tray, the linkage and the supply are named
    assert "152 mm (43.5 kg)" in text and "f = 0.15" in text and "200 kN/m" in text
    assert "3.9 MPa" in text


def test_plots_name_and_colour_each_signal_as_rammer_mj_signals_does():
    for kind, (_title, req, _opt) in vplots.KINDS.items():
        series = vplots.series_config(kind)
        for c, entry in zip(req, series[1:], strict=False):
            assert entry["label"] == SIGNALS[c].label and entry["stroke"] == SIGNALS[c].colour
    cur = _fake_run(0.9, "0°")
    cur.columns["force_band"] = np.linspace(0.0, 3.0, cur.t.size)
    ps = vplots.PlotSet(cur)
    assert ps.columns["force"] == ("force_link", "force_band")
    labels = [e["label"] for e in ps.series("force")]
    assert SIGNALS["force_band"].label in labels
    assert len(ps.data("force", 0.3)) == len(ps.series("force"))


# ------------------------------------------------------------------ plot data


def _fake_run(t_end, label, v=1.0, p=2e6):
    t = np.arange(0.0, t_end, 1e-3)
    series = {"t": t, "v_shell": np.full_like(t, v), "v_rammer": np.full_like(t, v / 2),
              "p1": np.full_like(t, p), "p2": np.full_like(t, 2 * p)}
    summary = {"rammed": True, "t_ram": t_end, "t_end": t_end, "v_shell_end": v,
               "v_rammer_end": v / 2}
    return vplots.RunCurves.from_result(SimpleNamespace(series=series, summary=summary), label)


def test_plot_data_markers_gaps_and_units():
    cur, prev = _fake_run(0.9, "0°"), _fake_run(1.2, "60°", v=2.0)
    ps = vplots.PlotSet(cur, prev)
    x, shell, rammer, shell_p, rammer_p, now, end = ps.data("velocity", 0.5)
    assert np.all(np.diff(x) >= 0)                                      # sorted for uPlot
    assert x[-1] == pytest.approx(1.2)
    assert np.isnan(shell[x > 0.9 + 1e-9]).all() and np.isfinite(shell[x <= 0.9]).all()
    assert np.isfinite(shell_p).all()                                   # the longer run
    assert np.allclose(shell_p, 2.0) and np.allclose(rammer[x <= 0.9], 0.5)
    lo, hi = ps.ranges["velocity"]
    assert lo < 0.0 < 2.0 < hi
    # markers: a spike to the top of the range at the marked time, out of sight elsewhere
    # (finite: a NaN in the marker's pixel column makes uPlot drop the marker)
    for marker, t in ((now, 0.5), (end, 0.9)):
        assert np.all(np.isfinite(marker))
        assert np.count_nonzero(marker >= lo) == 1 and marker.max() == hi
        assert x[np.argmax(marker)] == pytest.approx(t) and np.all(marker[marker < hi] < lo)
    _x, p1, p2, *_ = ps.data("pressure", 0.5)
    assert np.nanmax(p1) == pytest.approx(2.0) and np.nanmax(p2) == pytest.approx(4.0)  # MPa
    assert all(len(a) == len(x) for a in ps.data("pressure", 0.0))
    series = ps.series("velocity")
    assert len(series) == 7 and ps.scales("velocity")["x"]["time"] is False
    assert "60°" in ps.title("velocity") and "0°" in ps.title("velocity")


# ------------------------------------------------------------------ the command


def test_view_subcommand_is_registered_with_loopback_defaults():
    from rammer_mj.cli import build_parser

    args = build_parser().parse_args(["view"])
    assert (args.host, args.port) == ("127.0.0.1", 8080)
    args = build_parser().parse_args(["view", "--port", "9000", "--set",
                                      "mechanics.elevation_deg=30"])
    assert args.port == 9000 and args.overrides == ["mechanics.elevation_deg=30"]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def test_the_cli_does_not_import_viser_for_other_commands():
    code = ("import sys, rammer_mj.cli as c; c.build_parser(); "
            "print('viser' in sys.modules, 'viewer.app' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=_env(), cwd=ROOT, timeout=60)
    assert out.stdout.split() == ["False", "False"], out.stderr


def test_view_refuses_a_bad_config_with_one_line():
    out = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "view", "--set",
                          "mechanics.elevation_deg=99"], capture_output=True, text=True,
                         env=_env(), cwd=ROOT, timeout=60)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "mechanics.elevation_deg" in lines[0], out.stderr


def test_free_port_finds_the_next_port_and_names_bad_hosts():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        got = free_port("127.0.0.1", port)
        assert got != port and port < got <= port + 50
    with pytest.raises(ConfigError, match="--port"):
        free_port("127.0.0.1", 70000)
    with pytest.raises(ConfigError, match="host"):
        free_port("no-such-host.invalid", 8080)
    with pytest.raises(ConfigError, match="cannot listen"):
        free_port("192.0.2.1", 8080)                     # TEST-NET-1: not this machine's


def test_view_serves_says_a_busy_port_and_stops_cleanly_on_ctrl_c():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = subprocess.Popen([sys.executable, "-m", "rammer_mj.cli", "view", "--port",
                                 str(port)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env=_env(), cwd=ROOT)
        try:
            lines = []
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                line = proc.stdout.readline()
                if not line:
                    break
                lines.append(line)
                if "serving on" in line:
                    break
            text = "".join(lines)
            assert f"port {port} is busy" in text, text
            served = int(text.split("serving on http://127.0.0.1:")[1].split("/")[0])
            assert served != port
            with socket.create_connection(("127.0.0.1", served), timeout=5):
                pass                                   # a bare probe: no traceback for it
            with urllib.request.urlopen(f"http://127.0.0.1:{served}/", timeout=10) as page:
                assert page.status == 200 and b"<html" in page.read(2000).lower()
            proc.send_signal(signal.SIGINT)
            _out, err = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
    assert proc.returncode == 0, f"{proc.returncode}: {err}"
    assert "Traceback" not in err and "stopped" in err


# ------------------------------------------------------------------ a real process, its websocket


class _Page:
    """A minimal viser client: the websocket protocol a page speaks, without a browser."""

    def __init__(self, port: int, width: int = 712, height: int = 900):
        import websockets.sync.client as wsc

        self.ws = wsc.connect(f"ws://127.0.0.1:{port}/", max_size=None,
                              subprotocols=[f"viser-v{viser.__version__}"])
        self.messages: list[dict] = []
        # viser counts a client as connected from its first camera message
        self.send({"type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0],
                   "position": [0.0, -8.0, 4.0], "fov": 0.785, "near": 0.01, "far": 100.0,
                   "image_height": height, "image_width": width, "look_at": [0.0, 0.0, 3.3],
                   "up_direction": [0.0, 0.0, 1.0]})
        self.read(2.0)

    def send(self, message: dict) -> None:
        import msgspec

        self.ws.send(msgspec.msgpack.encode(message))

    def read(self, seconds: float, until=None) -> list[dict]:
        """Messages received for ``seconds`` (or until ``until(message)`` holds)."""
        import msgspec
        import zstandard

        got: list[dict] = []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                frame = self.ws.recv(timeout=0.1)
            except TimeoutError:
                continue
            n = int.from_bytes(frame[0:8], "little")
            c = int.from_bytes(frame[8:16], "little")
            inner = zstandard.ZstdDecompressor().decompress(frame[16:16 + c], max_output_size=n)
            batch = msgspec.msgpack.decode(inner)["messages"]
            got.extend(batch)
            if until is not None and any(until(m) for m in batch):
                break
        self.messages.extend(got)
        return got

    def uuid(self, label: str) -> str:
        return next(m["uuid"] for m in self.messages
                    if m["type"].startswith("Gui") and m.get("props", {}).get("label") == label)

    def click(self, label: str) -> None:
        self.send({"type": "GuiUpdateMessage", "uuid": self.uuid(label),
                   "updates": {"value": True}})

    def close(self) -> None:
        self.ws.close()


def _status(m: dict) -> str:
    content = str(m.get("updates", {}).get("content", "")) if m["type"] == "GuiUpdateMessage" \
        else ""
    return content if 'id="rammer-status"' in content else ""


@contextlib.contextmanager
def _view(*args: str):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen([sys.executable, "-m", "rammer_mj.cli", "view", "--port", str(port),
                             *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=_env(), cwd=ROOT)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line or "serving on" in line:
                break
        assert proc.poll() is None, proc.communicate()
        yield proc, port
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


# A ram that runs the viewer's longest (150,000 steps, a few seconds): too weak to ram.
_LONG = ("--set", "source.pressure_mean=0.3e6", "--set", "solver.duration=15")


def test_ctrl_c_during_a_ram_stops_the_worker_and_exits_0_with_stopped():
    """Issue 9 §3: this was a segfault (exit −11) in 5 of 5 tries."""
    for _ in range(3):
        with _view(*_LONG) as (proc, port):
            page = _Page(port)
            page.click("Ram")
            bar = next(m["uuid"] for m in page.messages if m["type"] == "GuiProgressBarMessage")

            def under_way(m: dict, bar: str = bar) -> bool:   # a progress report: in its loop
                return "simulated" in _status(m) or (
                    m.get("uuid") == bar and m.get("updates", {}).get("value", 0) > 0)

            ramming = page.read(30, until=under_way)
            assert any(under_way(m) for m in ramming), "the ram did not start"
            assert not any("Rammed" in _status(m) or "Not rammed" in _status(m)
                           for m in ramming)                         # it is still running
            t0 = time.monotonic()
            proc.send_signal(signal.SIGINT)
            _out, err = proc.communicate(timeout=30)
            page.close()
            assert proc.returncode == 0, f"{proc.returncode}: {err}"
            assert "rammer-mj view: stopped" in err and "Traceback" not in err, err
            assert time.monotonic() - t0 < 10


def test_a_browser_cannot_change_the_guis_structure_or_print_tracebacks():
    """Issue 9 §3: {"removed": true} to Ram disabled it for every tab; wrong types gave
    server tracebacks."""
    with _view() as (proc, port):
        page = _Page(port)
        ram, speed = page.uuid("Ram"), page.uuid("Speed (×)")
        elevation, motor = page.uuid("Elevation (°)"), page.uuid("Motor")
        for m in [
            {"uuid": ram, "updates": {"removed": True}},
            {"uuid": ram, "updates": {"update_cb": [], "value": True}},
            {"uuid": ram, "updates": {"value": "yes"}},
            {"uuid": speed, "updates": {"value": "fast"}},
            {"uuid": speed, "updates": {"value": [1, 2]}},
            {"uuid": speed, "updates": {"value": 50.0}},
            {"uuid": speed, "updates": {"value": True}},
            {"uuid": elevation, "updates": {"value": 5}},
            {"uuid": elevation, "updates": {"value": "1" * 10_000}},
            {"uuid": motor, "updates": {"value": "steam"}},
            {"uuid": page.uuid("Play"), "updates": {"value": True}},     # disabled: no run yet
            {"uuid": "no-such-element", "updates": {"value": True}},
            {"uuid": ram, "updates": {}},
        ]:
            page.send({"type": "GuiUpdateMessage", **m})
        page.send({"type": "FileTransferStartUpload", "source_component_uuid": ram,
                   "transfer_uuid": "t", "filename": "f", "mime_type": "x", "part_count": 3,
                   "size_bytes": 10**9})
        page.send({"type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0],
                   "position": [float("nan")] * 3, "fov": 0.8, "near": 0.01, "far": 100.0,
                   "image_height": 0, "image_width": 0, "look_at": [0.0, 0.0, 0.0],
                   "up_direction": [0.0, 0.0, 1.0]})
        echoed = page.read(1.5)
        assert not any(m["type"] == "GuiRemoveMessage" for m in echoed)
        page.send({"type": "NoSuchMessage"})       # undecodable: this connection ends
        page.close()
        # Another tab: everything is as it was, and Ram works.
        other = _Page(port)
        slider = next(m for m in other.messages if m["type"] == "GuiSliderMessage"
                      and m["props"]["label"] == "Speed (×)")
        assert slider["value"] == 0.25
        assert not any(m["type"] == "GuiRemoveMessage" for m in other.messages)
        other.click("Ram")
        done = other.read(60, until=lambda m: "Rammed in" in _status(m))
        assert any("Rammed in" in _status(m) for m in done), "Ram no longer works"
        other.close()
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert "Traceback" not in err, err


def test_the_guard_passes_only_checked_values(app):
    from viser import _messages

    def msg(handle, updates):
        return _messages.GuiUpdateMessage(handle._impl.uuid, updates)

    g = app.guard
    assert g.accepts(msg(app.ram_button, {"value": True}))
    assert not g.accepts(msg(app.ram_button, {"removed": True}))
    assert not g.accepts(msg(app.ram_button, {"value": True, "removed": True}))
    assert g.accepts(msg(app.inputs["elevation"], {"value": "1,5"}))   # text: said, not dropped
    assert not g.accepts(msg(app.inputs["elevation"], {"value": 1.5}))
    assert g.accepts(msg(app.speed_input, {"value": 0.5}))
    assert not g.accepts(msg(app.speed_input, {"value": 2.0}))
    assert not g.accepts(msg(app.speed_input, {"value": float("nan")}))
    assert g.accepts(msg(app.motor_input, {"value": "rotary"}))
    assert not g.accepts(msg(app.motor_input, {"value": "steam"}))
    assert not g.accepts(msg(app.cancel_button, {"value": True}))       # hidden: no ram running
    assert not g.accepts(_messages.GuiUpdateMessage("no-such-uuid", {"value": True}))


def test_view_refuses_what_the_viewer_will_not_run_in_seconds():
    out = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "view", "--set",
                          "solver.duration=600"], capture_output=True, text=True,
                         env=_env(), cwd=ROOT, timeout=60)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "solver.duration" in lines[0] and "15 s" in lines[0], out.stderr


def test_poses_follow_the_state_mujoco_had_while_it_stepped(app):
    """Independent of the recorded series: capture MuJoCo's own state during a run of the
    same configuration (after mj_step n, data.qpos is the state at t_n), and compare
    the viewer's poses at those times with that state's kinematics."""
    sim = rammer_mj.Simulation(app.current.result.config)
    captured = {}

    def grab(t, t_max):
        n = round(t / sim.config["solver.timestep"])
        captured[n] = sim.data.qpos.copy()

    sim.run(progress=grab)
    run = app.current
    checked = 0
    for k, qpos in captured.items():
        if k >= len(run.t):
            continue
        d = _kinematics(run.model, qpos)
        app.seek(float(run.t[k]))
        for b in range(run.model.nbody):
            pos, quat = app.scene.body_pose(b)
            assert np.array_equal(pos, d.xpos[b]), (k, run.model.body(b).name)
            assert np.array_equal(quat, d.xquat[b]), (k, run.model.body(b).name)
        checked += 1
    assert checked >= 3
