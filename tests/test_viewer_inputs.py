"""The viewer's inputs and its ram, without a browser: exact boxes, limits, Cancel, progress,
the message guard, and a real `rammer-mj view` process driven over its websocket."""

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
from pathlib import Path

import numpy as np
import pytest
from conftest import need

import rammer_mj
import rammer_mj.table1
from rammer_mj import ConfigError

viser = need("viser")

from viewer import fields as vfields  # noqa: E402
from viewer.app import ViewerApp  # noqa: E402
from viewer.ramjob import RamJob  # noqa: E402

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
def app():
    """One app (no playback thread: frames only when a test asks), with one default ram."""
    with _server() as s:
        a = ViewerApp(rammer_mj.load_config(), server=s, start_loop=False)
        assert a.request_ram() is not None
        assert a.wait_idle(60)
        yield a
        a._stop.set()


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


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
        data = dict(zip(app.plotset.labels("velocity"), app.plotset.data("velocity", 0.2),
                        strict=True))
        shell, prev = "shell velocity v_s", "shell velocity v_s, prev."
        assert np.isfinite(data[shell]).any() and np.isfinite(data[prev]).any()  # both drawn
        assert "previous" in app.readout.content
        assert app.clear_button.disabled is False
        app.clear_previous()
        assert app.previous is None and app.clear_button.disabled
        data = dict(zip(app.plotset.labels("velocity"), app.plotset.data("velocity", 0.2),
                        strict=True))
        assert np.isnan(data[prev]).all() and np.isnan(data["rammer velocity v_r, prev."]).all()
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
        assert "t_ram" not in app.plotset.marks                 # no end-position marker
        # x, the distributor's shades, 2 current, 2 previous, "now", and the markers of
        # what happened: the clearance taken up, the reversal (the timeout) if it reversed
        marks = app.plotset.marks
        assert marks == tuple(m for m in ("t_engage", "t_reverse", "cycle_time")
                              if s.get(m) is not None)
        n = 6 + len(marks) + len(app.plotset.shades)
        assert len(data) == n and len(app.plotset.series("velocity")) == n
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
                            env=_env(), cwd=ROOT, preexec_fn=_ctrl_c_default)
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
            # the worker was stopped (cancelled), not waited for nor left running
            assert err.strip().splitlines()[-1] == \
                "rammer-mj view: stopped (the running ram cancelled)", err
            assert "Traceback" not in err, err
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
    assert g.accepts(msg(app.mode_input, {"value": "ram"}))
    assert not g.accepts(msg(app.mode_input, {"value": "flick"}))
    assert g.accepts(msg(app.inputs["flick"], {"value": "none"}))
    assert g.accepts(msg(app.close_up_button, {"value": True}))
    assert not g.accepts(msg(app.close_up_button, {"removed": True}))
    assert g.accepts(msg(app.jump_input, {"value": "reversal"}))        # one of this run's
    assert not g.accepts(msg(app.jump_input, {"value": "the moon"}))
    assert not g.accepts(_messages.GuiUpdateMessage("no-such-uuid", {"value": True}))


def test_view_refuses_what_the_viewer_will_not_run_in_seconds():
    out = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "view", "--set",
                          "solver.duration=100"], capture_output=True, text=True,
                         env=_env(), cwd=ROOT, timeout=60)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "solver.duration" in lines[0] and "15 s" in lines[0], out.stderr

