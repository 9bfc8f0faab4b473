"""The viewer without a browser: scene conversion, framing, poses, playback, readout, plots,
the `view` command (inputs, Cancel, the guard and a real process: test_viewer_inputs.py)."""

from __future__ import annotations

import contextlib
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
from viewer import framing as vframing  # noqa: E402
from viewer import plots as vplots  # noqa: E402
from viewer import readout as vreadout  # noqa: E402
from viewer import scene as vscene  # noqa: E402
from viewer.app import ViewerApp  # noqa: E402
from viewer.cameras import device_points  # noqa: E402
from viewer.cli import free_port  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _ctrl_c_default() -> None:
    """In the child: SIGINT as a terminal's Ctrl-C finds it.  A test run started in the
    background (a shell's ``&``) ignores SIGINT, its children inherit that, and Python
    then installs no KeyboardInterrupt handler: the Ctrl-C tests would time out."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)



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
        a = ViewerApp(rammer_mj.load_config(overrides={"control.mode": "ram"}), server=s,
                      start_loop=False)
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
                                text=True, env=_env(), cwd=ROOT, preexec_fn=_ctrl_c_default)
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
