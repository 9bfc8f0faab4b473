"""The viewer plays the whole cycle (issue 8 item 6): the band in the cone, the distributor's
stretches and the events as in ram.png, the outcome beside the Table 1 verdict, suspect runs
amber, the mode and the flick in the GUI, jumps to the moments, the close-up camera, the
progress bar over the whole cycle."""

from __future__ import annotations

import contextlib
import html
import io
import re
from types import SimpleNamespace

import matplotlib.colors as mcolors
import numpy as np
import pytest
from conftest import need

import rammer_mj

viser = need("viser")

from test_viewer import _FakeClient, _FakeServer, _kinematics  # noqa: E402

from rammer_mj.signals import AMBER, GREEN, OUTCOME_COLOURS, SIGNALS  # noqa: E402
from viewer import cameras as vcameras  # noqa: E402
from viewer import cone as vcone  # noqa: E402
from viewer import framing as vframing  # noqa: E402
from viewer import plots as vplots  # noqa: E402
from viewer import readout as vreadout  # noqa: E402
from viewer.app import ViewerApp  # noqa: E402
from viewer.ramjob import RamJob  # noqa: E402


@pytest.fixture(scope="module")
def app():
    """One app on the default configuration (the cycle), with its default ram done."""
    with contextlib.redirect_stdout(io.StringIO()):
        s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    a = ViewerApp(rammer_mj.load_config(), server=s, start_loop=False)
    try:
        assert a.request_ram() is not None and a.wait_idle(120)
        yield a
    finally:
        a._stop.set()
        with contextlib.redirect_stdout(io.StringIO()):
            s.stop()


def _series(app, kind: str, t: float) -> dict[str, np.ndarray]:
    ps = app.plotset
    return dict(zip(ps.labels(kind), ps.data(kind, t), strict=True))


# ------------------------------------------------------------------ plots, as ram.png


def test_the_distributor_is_shaded_and_the_events_marked_with_ram_pngs_colours():
    # ram.png (rammer_mj/plots.py): switching "0.80", retract "0.92", neutral "#d9e4f0";
    # clearance taken up "0.6" dotted, end position "k" dashed, reversal tab:red
    # dash-dot, cycle end "k" solid
    hexes = {"switching": "0.80", "retract": "0.92", "neutral": "#d9e4f0"}
    for name, mpl in hexes.items():
        assert vplots.SHADES[name][1] == mcolors.to_hex(mpl)
    for key, mpl in (("t_engage", "0.6"), ("t_ram", "k"), ("t_reverse", "tab:red"),
                     ("cycle_time", "k")):
        assert vplots.MARKERS[key][1] == mcolors.to_hex(mpl)
    t = np.arange(0.0, 3.0, 1e-3)
    words = np.where(t < 1.0, "extend", np.where(t < 1.04, "switching",
                                                 np.where(t < 2.5, "retract", "neutral")))
    series = {"t": t, "v_shell": np.ones_like(t), "v_rammer": np.ones_like(t),
              "p1": np.full_like(t, 2e6), "p2": np.full_like(t, 3e6),
              "force_link": np.zeros_like(t), "force_band": np.zeros_like(t),
              "distributor": words}
    summary = {"rammed": True, "t_ram": 0.9, "t_end": 3.0, "t_engage": 0.02,
               "t_reverse": 1.0, "cycle_time": 2.9, "v_shell_end": 1.0, "v_rammer_end": 1.0}
    run = vplots.RunCurves.from_result(SimpleNamespace(series=series, summary=summary), "r")
    assert [st[0] for st in run.stretches] == ["switching", "retract", "neutral"]
    assert run.stretches[0][1:] == pytest.approx((1.0, 1.04))
    assert run.stretches[-1][1:] == pytest.approx((2.5, 3.0))
    ps = vplots.PlotSet(run)
    assert ps.shades == ("switching", "retract", "neutral")
    assert ps.marks == ("t_engage", "t_ram", "t_reverse", "cycle_time")
    for kind in vplots.KINDS:
        lo, hi = ps.ranges[kind]
        series_cfg = ps.series(kind)
        data = dict(zip(ps.labels(kind), ps.data(kind, 0.5), strict=True))
        x = data["t (s)"]
        assert ps.labels(kind)[1:4] == [vplots.SHADES[n][0] for n in ps.shades]  # drawn first
        for name, t0, t1 in run.stretches:
            label = vplots.SHADES[name][0]
            entry = next(e for e in series_cfg if e["label"] == label)
            assert entry["fillTo"] == lo and entry["width"] == 0
            y = data[label]
            inside = (x >= t0) & (x <= t1)
            assert np.all(y[inside] == hi) and np.all(y[~inside] < lo)   # out of sight
        for m in ps.marks:
            spike = data[vplots.MARKERS[m][0]]
            assert x[np.argmax(spike)] == pytest.approx(summary[m])
    key = vplots.key_html("events", ps)
    for word in ("end position", "reversal", "cycle end", "switching", "retract", "neutral"):
        assert word in key
    assert SIGNALS["force_band"].label in vplots.key_html("force", ps)


# ------------------------------------------------------------------ the default cycle


def test_the_readout_puts_the_outcome_beside_the_verdict_and_says_which_round(app):
    s = app.current.summary
    assert s["outcome"] == "seated" and not s["suspect"]
    text = app.readout.content
    head = re.search(r'<div id="rammer-headline".*?</table>', text, re.S).group(0)
    # the outcome's words and the Table 1 verdict, side by side at the top, in colour
    assert f'color:{OUTCOME_COLOURS["seated"]};font-weight:700">Seated ' in head
    assert s["outcome_detail"][0].upper() + s["outcome_detail"][1:] in head
    assert f"Table 1: {s['verdict']} (0.3–3 m/s), {s['v_shell_end']:.2f} m/s" in head
    assert f"{s['s_max'] * 1e3:.1f} mm" in text and f"{s['f_retention'] / 1e3:.2f} kN" in text
    assert f"{s['t_reverse']:.3f} s (pressure switch)" in text
    assert f"{s['cycle_time']:.3f} s" in text and f"{s['oil_cycle'] * 1e3:.2f} L" in text
    assert f"{s['f_held'] / 1e3:.2f} kN" in text
    who = "round 152 mm (43.5 kg), f = 0.15, k_RAM = 200 kN/m, supply 3.9 MPa"
    assert who in text and who in app.status.content           # the readout and the status
    assert 'data-kind="ok"' in app.status.content


def test_the_charts_shade_the_real_cycles_distributor(app):
    run, ps = app.current, app.plotset
    s = run.summary
    assert ps.marks == ("t_engage", "t_ram", "t_reverse", "cycle_time")
    assert ps.shades == ("switching", "retract")                  # linear: no neutral
    sw = next(st for st in run.curves.stretches if st[0] == "switching")
    # the switching ramp begins at the step after the reversal, lasts control.switch_time
    assert sw[1] == pytest.approx(s["t_reverse"], abs=2 * run.dt)
    assert sw[2] - sw[1] == pytest.approx(run.config["control.switch_time"], abs=2 * run.dt)
    data = _series(app, "force", 1.0)
    lo, hi = ps.ranges["force"]
    x = data["t (s)"]
    on = data["distributor switching"] == hi
    assert x[on].min() >= sw[1] - 1e-9 and x[on].max() <= sw[2] + 1e-9
    # the band force is a curve, in kN, peaking at the summary's f_band_max
    band = data[SIGNALS["force_band"].label]
    assert np.nanmax(run.curves.columns["force_band"]) == pytest.approx(s["f_band_max"] / 1e3)
    assert np.nanmax(band) <= s["f_band_max"] / 1e3 + 1e-9


def test_jumping_to_the_moments_shows_the_band_in_the_cone_and_the_return(app):
    run = app.current
    s, series = run.summary, run.result.series
    model, L = run.model, run.config["mechanics.ram_length"]
    names = list(app.jump_input.options)
    assert names[1:] == ["start", "end position", "band deepest in the cone", "reversal",
                         "cycle end", "end of the run"]
    band = model.geom("driving_band").id
    brass = tuple(app.scene.geom_nodes[band].color)
    # at the start the band is brass and nothing is labelled
    assert app.jump("start")
    assert app.cone.label is None and tuple(app.scene.geom_nodes[band].color) == brass
    # deepest: the shell pose is the simulation's, the band brown, the label says s and F_b
    assert app.jump("band deepest in the cone")
    assert app.jump_input.value == "—" and not app.playing
    k = run.index(app.t)
    d = _kinematics(model, run.qpos[k])
    assert np.array_equal(app.scene.body_pose("shell")[0], d.xpos[model.body("shell").id])
    depth = series["x_shell"][k] - L
    assert depth == pytest.approx(s["s_max"], abs=1e-5)
    assert tuple(app.scene.geom_nodes[band].color) == vcone._BAND_RGB
    assert app.cone.label.text == (f"band {depth * 1e3:.1f} mm in the cone, "
                                   f"{series['force_band'][k] / 1e3:.2f} kN")
    clock = app.clock.content
    assert f"distributor {series['distributor'][k]}" in clock and "mm in the cone" in clock
    # the reversal: the distributor starts switching from there
    assert app.jump("reversal")
    k = run.index(app.t)
    assert app.t == pytest.approx(s["t_reverse"])
    assert "switching" in set(series["distributor"][k:k + 5])
    # the end: the rammer is back on its stop, the shell stays seated
    assert app.jump("end of the run")
    k = run.index(app.t)
    assert series["x_rammer"][k] == pytest.approx(0.0, abs=1e-3)
    assert "distributor retract" in app.clock.content
    assert app.cone.label is not None                          # seated: still in the cone
    assert not app.jump("no such moment")


def test_the_cone_mark_is_where_the_band_front_is_at_the_end_position(app):
    model, cfg = app.current.model, app.current.config
    geo = vcone.band_geometry(model, cfg["mechanics.ram_length"])
    # the shell at x_s = L_ram: its band's front edge is at the mouth (s = 0 there)
    q = model.qpos0.copy()
    q[model.jnt_qposadr[model.joint("shell_slide").id]] = cfg["mechanics.ram_length"]
    d = _kinematics(model, q)
    g = model.geom("driving_band").id
    p = geo["parent"]
    along = d.xmat[p].reshape(3, 3) @ geo["axis"]                  # the bore, in the world
    ends = [d.geom_xpos[g] + d.geom_xmat[g].reshape(3, 3) @ [0, 0, sgn * model.geom_size[g][1]]
            for sgn in (-1, 1)]
    front = max(ends, key=lambda e: float(e @ along))
    mouth = d.xpos[p] + d.xmat[p].reshape(3, 3) @ geo["mouth"]
    assert np.allclose(front, mouth, atol=1e-9)
    names = [n.name for n in app.cone.nodes]
    assert any(n.endswith("/forcing_cone_mark") for n in names)
    assert any(n.endswith("/forcing_cone_label") for n in names)


def test_the_close_up_frames_the_band_and_the_cone_and_follows_the_device(monkeypatch):
    monkeypatch.setattr(vcameras, "_GRACE", 0.0)
    cfg = rammer_mj.load_config()
    model = rammer_mj.build_model(cfg)
    server = _FakeServer()
    tabs = vcameras.TabCameras(server, model, cfg)
    tab, other = _FakeClient(1, 712, 900), _FakeClient(2, 712, 900)
    server.join(tab)
    server.join(other)
    whole = np.array(other.camera.position)
    tabs.frame(tab, "cone")
    assert tabs.target(tab) == "cone" and tabs.target(other) == "device"
    for c_cfg in (cfg, cfg.replace({"mechanics.elevation_deg": 60.0})):
        m = rammer_mj.build_model(c_cfg)
        tabs.set_device(m, c_cfg)                              # another elevation: followed
        pts = vcone.close_up_points(m, c_cfg["mechanics.ram_length"])
        px = vframing.project(pts, tab.camera.position, tab.camera.look_at, 712, 900)
        assert px.min() >= -1e-6 and px[:, 0].max() <= 712 + 1e-6 and px[:, 1].max() <= 900
        geo = vcone.band_geometry(m, c_cfg["mechanics.ram_length"])
        d = _kinematics(m, m.qpos0)
        mouth = d.xpos[geo["parent"]] + d.xmat[geo["parent"]].reshape(3, 3) @ geo["mouth"]
        # 15 mm of penetration is tens of pixels across the close-up
        shift = vframing.project(np.vstack([mouth, mouth + 0.015 * (
            d.xmat[geo["parent"]].reshape(3, 3) @ geo["axis"])]), tab.camera.position,
            tab.camera.look_at, 712, 900)
        assert np.linalg.norm(shift[1] - shift[0]) > 12
    assert np.linalg.norm(np.array(tab.camera.position) - whole) > 1.0
    tabs.frame(tab, "device")                                  # Frame the device: back
    assert tabs.target(tab) == "device"
    with pytest.raises(ValueError):
        tabs.frame(tab, "nose")


# ------------------------------------------------------------------ the inputs of the cycle


def test_the_mode_and_the_flick_are_inputs_and_name_the_run(app):
    first = app.current
    try:
        assert app.set_input("mode", "ram") is not None
        assert app.request_ram() is not None and app.wait_idle(120)
        s = app.current.summary
        assert app.current.config["control.mode"] == "ram" and s["outcome"] is None
        assert app.current.t_end == pytest.approx(s["t_ram"], abs=2 * app.current.dt)
        assert app.plotset.marks == ("t_engage", "t_ram") and app.plotset.shades == ()
        assert "ram only" in app.current.label and "cycle" in app.previous.label
        cell = re.search(r'data-field="Outcome"[^>]*>(.*?)</td>', app.readout.content)
        assert cell.group(1) == "—"                          # a ram has none (the cycle had)
        assert "ram only" in app.readout.content
        # the flick: reversed by the position switch, said in the run's name
        app.set_input("mode", "cycle")
        assert app.set_input("flick", "1.5") is not None
        assert app.request_ram() is not None and app.wait_idle(120)
        s = app.current.summary
        assert s["reverse_cause"] == "position switch" and s["outcome"] == "seated"
        assert "flick 1.5 m" in app.current.label and "(position switch)" in app.readout.content
        assert "flick at x_r = 1.5 m" in app.readout.content
        # a flick the configuration refuses: in the box's words, exact text kept
        assert app.set_input("flick", "1.8") is None
        assert app.error.startswith("Flick at rammer (m): config: control.reverse_position = "
                                    "1.8 m is beyond the stroke")
        assert app.set_input("flick", "None") is None and "'None' is not a number" in app.error
        assert app.set_input("flick", "none") is not None
    finally:
        app.set_input("flick", "none")
        app.set_input("mode", "cycle")
    assert app.previous is not first


def test_a_suspect_cycle_is_amber_with_its_warnings_never_green(app):
    try:
        app.set_input("stiffness", "20")                   # kN/m: a linkage no gun has
        assert app.request_ram() is not None and app.wait_idle(120)
        s = app.current.summary
        assert s["suspect"] and s["warnings"] and s["verdict"] == "within"
        assert s["outcome"] == "seated"
        text = app.readout.content
        head = re.search(r'<div id="rammer-headline".*?</div></div>', text, re.S).group(0)
        # the outcome, the verdict and each warning beside them: amber, none green
        assert GREEN not in head
        assert head.count(f"color:{AMBER}") == 2 + len(s["warnings"])
        assert "SUSPECT" in head and all(html.escape(w) in head for w in s["warnings"])
        row = re.search(r'data-field="Outcome"[^>]*>(.*?)</td>', text).group(1)
        assert f"color:{AMBER}" in row and GREEN not in row
        assert "linkage compressed" in text                  # the warning beside it
        assert 'data-kind="warn"' in app.status.content and "SUSPECT" in app.status.content
        assert vreadout.outcome_colour(s) == AMBER
    finally:
        app.set_input("stiffness", "200")


def test_the_progress_bar_runs_once_over_the_whole_cycle():
    cfg = rammer_mj.load_config()
    seen = []
    job = RamJob(cfg, on_progress=seen.append, report_every=0.0).start()
    assert job.join(120) and job.error is None
    s = job.result.summary
    bars = [p.overall for p in seen if p.overall is not None]
    assert bars == sorted(bars) and bars[-1] > 0.9               # forward only, to the end
    for p in seen:
        if p.phase == "ramming":
            assert p.overall <= 0.5 and p.t <= s["t_ram"] + 1e-9
        elif p.phase == "returning":
            assert p.overall >= 0.5 and p.t > s["t_reverse"]
    assert {"ramming", "returning"} <= {p.phase for p in seen}
