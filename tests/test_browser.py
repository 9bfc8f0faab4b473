"""The viewer in a real browser: headless Chromium (Playwright) against `rammer-mj view`.

Needs ``pip install playwright`` and Debian's Chromium (``apt-get install chromium``;
``playwright install`` downloads nothing here).  Outside CI a missing browser skips
these tests; in CI (``CI`` set) it fails them: CI must run them.

Screenshots go to ``test-artifacts/`` (gitignored), or to ``$RAMMER_SHOTS``.  The
tests run in file order on one server and one browser, like a user's session:
open (framed at two window sizes and two elevations), move the camera and frame
it again, ram the default cycle and look at it (the band in the cone, the
close-up, the reversal, the end), change the elevation and ram again, bad and
exact inputs, the second tab sharing the viewer, a ram cancelled from it.  Two
pages in all (opening one costs tens of seconds of software WebGL on a busy
machine): the large window, and the small one, which is also the second tab.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import unavailable

ROOT = Path(__file__).resolve().parent.parent

ARTIFACTS = Path(os.environ.get("RAMMER_SHOTS") or ROOT / "test-artifacts")
CHROMIUM = os.environ.get("RAMMER_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox", "--headless=new", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-dev-shm-usage",  # a container's 64 MB /dev/shm crashes the renderer
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run", "--disable-default-apps", "--mute-audio",
]
VIEWPORT = {"width": 1400, "height": 900}
SMALL = {"width": 1024, "height": 700}
SLOW = 90_000   # ms: software WebGL on a busy machine draws a moving scene at a few fps


def _ctrl_c_default() -> None:
    """In the child: SIGINT as a terminal's Ctrl-C finds it.  A test run started in the
    background (a shell's ``&``) ignores SIGINT, its children inherit that, and Python
    then installs no KeyboardInterrupt handler: the Ctrl-C tests would time out."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)



def _unavailable(reason: str) -> None:
    unavailable(reason, what="the browser tests")


try:
    from playwright.sync_api import sync_playwright
except ImportError:  # pragma: no cover - depends on the machine
    sync_playwright = None



def _chromium() -> str:
    if sync_playwright is None:
        _unavailable("playwright is not installed (pip install playwright)")
    path = shutil.which(CHROMIUM) or (CHROMIUM if Path(CHROMIUM).is_file() else None)
    if path is None:
        _unavailable(f"no Chromium at {CHROMIUM} (apt-get install chromium)")
    return path


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server():
    """`rammer-mj view` on a free loopback port; stopped with Ctrl-C at the end."""
    chromium = _chromium()
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    # `rammer-mj view`, with SIGUSR1 printing every thread's stack (if it ever hangs)
    launch = ("import faulthandler, runpy, signal, sys; "
              "faulthandler.register(signal.SIGUSR1, all_threads=True); "
              "sys.argv = ['rammer-mj'] + sys.argv[1:]; "
              "runpy.run_module('rammer_mj.cli', run_name='__main__')")
    proc = subprocess.Popen([sys.executable, "-c", launch, "view", "--port", str(_free_port())],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=ROOT, preexec_fn=_ctrl_c_default)
    url = None
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and url is None:
        line = proc.stdout.readline()
        if not line:
            break
        m = re.search(r"serving on (http://127\.0\.0\.1:\d+/)", line)
        url = m.group(1) if m else None
    if url is None:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"rammer-mj view did not start: {out}{err}")
    info = {"url": url, "proc": proc, "chromium": chromium}
    yield info
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()


@pytest.fixture(scope="module")
def browser(server):
    ARTIFACTS.mkdir(exist_ok=True)
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=server["chromium"], headless=True,
                              args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def problems():
    """Console errors and page errors of every page opened."""
    return []


def _open(browser, server, problems, viewport=VIEWPORT):
    page = browser.new_page(viewport=viewport)
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}")
            if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.goto(server["url"])
    page.get_by_text("Hydraulic rammer, 152 mm SPH Mod. 77").wait_for(timeout=SLOW)
    # The software-rendering notice covers a corner of the view: close it when shown.
    page.wait_for_timeout(1500)
    close = page.locator(".mantine-Notification-closeButton")
    if close.count():
        try:
            close.first.click(timeout=5000)
        except Exception:  # noqa: BLE001 - cosmetic only
            pass
    return page


@pytest.fixture(scope="module")
def page(browser, server, problems):
    p = _open(browser, server, problems)
    yield p
    p.close()


@pytest.fixture(scope="module")
def small_page(browser, server, problems):
    p = _open(browser, server, problems, SMALL)
    yield p
    p.close()


def _box(page, label: str):
    """The text box labelled ``label`` (viser's text input has no id for its label)."""
    return page.locator(f'xpath=//label[normalize-space(string(.))="{label}"]'
                        "/../../following-sibling::div//input")


def _type(page, label: str, text: str) -> None:
    box = _box(page, label)
    if not box.is_visible():                       # the Advanced folder starts closed
        page.get_by_text("Advanced", exact=True).click(timeout=SLOW)
    box.fill(text)
    box.press("Tab")


def _status(page) -> tuple[str, str]:
    s = page.locator("#rammer-status")
    return s.get_attribute("data-kind"), s.inner_text()


# The device's geoms as the browser draws them (every mesh under /rammer/<body>/<geom>
# but the floor and the end-position disc), projected by the browser's own camera.
_DEVICE_ON_CANVAS = """() => {
  const m = window.__viserMutable; const cam = m.camera;
  const r = m.canvas.getBoundingClientRect(); cam.updateMatrixWorld();
  const V = cam.position.constructor;
  let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity], n = 0;
  for (const [name, obj] of Object.entries(m.nodeRefFromName)) {
    const parts = name.split('/');
    if (parts.length !== 4 || parts[1] !== 'rammer' || !obj) continue;
    if (parts[3] === 'floor' || parts[3] === 'end_position') continue;
    obj.updateWorldMatrix(true, true);
    obj.traverse(o => {
      if (!o.isMesh || !o.geometry) return;
      o.geometry.computeBoundingBox(); const b = o.geometry.boundingBox;
      for (const x of [b.min.x, b.max.x]) for (const y of [b.min.y, b.max.y])
        for (const z of [b.min.z, b.max.z]) {
          const v = new V(x, y, z).applyMatrix4(o.matrixWorld).project(cam);
          const px = (v.x + 1) / 2 * r.width, py = (1 - v.y) / 2 * r.height;
          lo = [Math.min(lo[0], px), Math.min(lo[1], py)];
          hi = [Math.max(hi[0], px), Math.max(hi[1], py)]; n++;
        }
    });
  }
  const ram = [...document.querySelectorAll('button')].find(b => b.innerText.trim() === 'Ram');
  const charts = Object.values((window.__viserTestpoints || {}).uplots || {});
  return {lo, hi, n, canvas: {x: r.x, y: r.y, width: r.width, height: r.height},
          ram: ram ? ram.getBoundingClientRect().x : null,
          charts: charts.map(c => c.chart.root.getBoundingClientRect().right)};
}"""


def _device_on_canvas(page) -> dict:
    return page.evaluate(_DEVICE_ON_CANVAS)


def _framed(d: dict) -> bool:
    w, h = d["canvas"]["width"], d["canvas"]["height"]
    inside = d["lo"][0] >= 0 and d["lo"][1] >= 0 and d["hi"][0] <= w and d["hi"][1] <= h
    fill = max((d["hi"][0] - d["lo"][0]) / w, (d["hi"][1] - d["lo"][1]) / h)
    return d["n"] > 100 and inside and fill > 0.85


def _wait_framed(page, seconds: float = 60.0) -> dict:
    """The projected device once the camera holds still, framed (or the last look)."""
    end = time.monotonic() + seconds
    last = None
    while time.monotonic() < end:
        d = _device_on_canvas(page)
        if last is not None and d["lo"] == last["lo"] and d["hi"] == last["hi"] and _framed(d):
            return d
        last = d
        page.wait_for_timeout(400)
    return last


def _canvas_box(page):
    """The bounding box of the 3D canvas (the largest canvas on the page)."""
    return page.evaluate("""() => {
        let best = null;
        for (const c of document.querySelectorAll('canvas')) {
            const r = c.getBoundingClientRect();
            if (!best || r.width * r.height > best.width * best.height)
                best = {x: r.x, y: r.y, width: r.width, height: r.height};
        }
        return best; }""")


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image  # Pillow comes with matplotlib, a dependency

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


_FIRST_CURVE = """(c) => { const k = c.series.findIndex((s, i) => i > 0
    && !String(s.label).startsWith('distributor')); return Array.from(c.data[k] || []); }"""


def _plots(page):
    """For each uPlot chart: the number of finite values of its first curve (not a shade)."""
    return page.evaluate("""(first) => { const f = eval(first);
        const reg = (window.__viserTestpoints || {}).uplots || {};
        return Object.values(reg).map(e => f(e.chart)
            .filter(v => v !== null && Number.isFinite(v)).length); }""", _FIRST_CURVE)


_MARKER_PIXELS = """(label) => {
  const c = Object.values(window.__viserTestpoints.uplots)
    .find(e => e.chart.series.some(s => s.label === 'shell velocity v_s')).chart;
  const k = c.series.findIndex(s => s.label === label);
  const ys = Array.from(c.data[k]); const i = ys.indexOf(Math.max(...ys));
  const px = Math.round(c.valToPos(c.data[0][i], 'x', true));
  const want = c.series[k].stroke();       // '#rrggbb'
  const rgb = [1, 3, 5].map(j => parseInt(want.slice(j, j + 2), 16));
  const H = c.ctx.canvas.height; let n = 0;
  for (let dx = -2; dx <= 2; dx++) {
    const col = c.ctx.getImageData(px + dx, 0, 1, H).data;
    for (let j = 0; j < col.length; j += 4)
      if (Math.abs(col[j] - rgb[0]) + Math.abs(col[j + 1] - rgb[1])
          + Math.abs(col[j + 2] - rgb[2]) < 90) n++;
  }
  return {n, plot: c.bbox.height, t: c.data[0][i]};
}"""


def _marker_pixels(page, label: str) -> dict:
    """Pixels of the marker series ``label`` drawn in its column of the velocity chart."""
    return page.evaluate(_MARKER_PIXELS, label)


def _readout(page) -> dict[str, str]:
    cells = page.locator("#rammer-readout td[data-field]")
    return {cells.nth(i).get_attribute("data-field"): cells.nth(i).inner_text()
            for i in range(cells.count())}


def _ram(page, previous_time: str | None = None) -> dict[str, str]:
    page.get_by_role("button", name="Ram", exact=True).click(timeout=SLOW)
    if previous_time is None:
        page.locator("#rammer-readout[data-verdict]").wait_for(timeout=SLOW)
    else:
        page.wait_for_function(
            """(old) => { const c = document.querySelector(
                '#rammer-readout td[data-field="Time to ram"]');
                return c && c.innerText !== old; }""", arg=previous_time, timeout=SLOW)
    return _readout(page)


def test_page_connects_and_draws_the_device(page):
    box = _canvas_box(page)
    assert box and box["width"] > 400 and box["height"] > 300
    page.wait_for_timeout(1500)
    shot = page.screenshot(path=str(ARTIFACTS / "viewer-open.png"))
    px = _pixels(shot)
    x0, y0 = int(box["x"]), int(box["y"])
    region = px[y0 + int(0.3 * box["height"]):y0 + int(box["height"]),
                x0:x0 + int(box["width"])]
    assert region.std() > 10.0, "the 3D view is blank"
    colours = np.unique((region // 8).reshape(-1, 3), axis=0)
    assert len(colours) > 30, "the 3D view has almost no detail"
    # the device itself, not only the floor grid: the olive cradle, tray and barrel
    canvas = px[y0:y0 + int(box["height"]), x0:x0 + int(box["width"])].astype(int)
    r, g, b = canvas[..., 0], canvas[..., 1], canvas[..., 2]
    olive = (g - b > 25) & (g >= r - 5) & (g < 200)
    assert olive.sum() > 500, f"the device is not in the 3D view ({olive.sum()} olive pixels)"
    assert page.get_by_text("No ram yet: press Ram.").is_visible()


def _check_framed(page, name: str) -> None:
    d = _wait_framed(page)
    w, h = d["canvas"]["width"], d["canvas"]["height"]
    page.screenshot(path=str(ARTIFACTS / f"{name}.png"))
    assert d["n"] > 100, d                                     # the device's meshes are there
    assert d["lo"][0] >= 0 and d["lo"][1] >= 0, d              # nothing off the canvas ...
    assert d["hi"][0] <= w and d["hi"][1] <= h, d
    fill = max((d["hi"][0] - d["lo"][0]) / w, (d["hi"][1] - d["lo"][1]) / h)
    assert fill > 0.85, d                                      # ... and not small in it
    # the canvas is the visible part: the panels are beside it, not over it
    left, right = d["canvas"]["x"], d["canvas"]["x"] + w
    assert d["ram"] is not None and d["ram"] >= right - 1, d
    assert d["charts"] and max(d["charts"]) <= left + 1, d


def test_the_device_starts_framed_in_the_visible_canvas(page, small_page):
    _check_framed(page, "framed-1400x900-0deg")
    _check_framed(small_page, "framed-1024x700-0deg")


def test_the_framing_follows_the_elevation_at_every_window_size(page, small_page):
    _type(page, "Elevation (°)", "70")
    page.get_by_text("Changed: press Ram").wait_for(timeout=SLOW)
    try:
        _check_framed(page, "framed-1400x900-70deg")
        _check_framed(small_page, "framed-1024x700-70deg")
    finally:
        _type(page, "Elevation (°)", "0")
        page.get_by_text("Changed: press Ram").wait_for(timeout=SLOW)
    _check_framed(page, "framed-1400x900-0deg-again")


def test_frame_the_device_brings_back_a_camera_the_user_moved(page):
    box = _canvas_box(page)
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    before = _device_on_canvas(page)
    page.mouse.move(cx, cy)
    page.mouse.wheel(0, -1500)                     # zoom in: the device runs off the canvas
    page.mouse.down()
    page.mouse.move(cx + 120, cy + 40, steps=8)    # and orbit
    page.mouse.up()
    page.wait_for_timeout(1500)
    moved = _device_on_canvas(page)
    assert moved["lo"] != before["lo"] and not _framed(moved), moved
    page.screenshot(path=str(ARTIFACTS / "framing-user-moved.png"))
    page.get_by_role("button", name="Frame the device").click(timeout=SLOW)
    _check_framed(page, "framing-after-frame-the-device")


def test_ram_gives_a_verdict_and_plots(page):
    t0 = time.monotonic()
    readout = _ram(page)
    verdict = page.locator("#rammer-readout").get_attribute("data-verdict")
    assert verdict in ("within", "marginal", "below", "above", "not rammed")
    word = page.locator("#rammer-readout td[data-field='Verdict (Table 1)'] .verdict")
    assert word.inner_text() == verdict
    assert re.fullmatch(r"\d+\.\d{3} s", readout["Time to ram"])
    assert re.fullmatch(r"\d+\.\d{3} m/s", readout["Shell velocity at end"])
    assert re.fullmatch(r"\d+\.\d{3} L/s", readout["Mean supply flow"])
    assert readout["Cavitation"] in ("no", "YES")
    page.wait_for_function("""(first) => { const f = eval(first);
        const r = (window.__viserTestpoints || {}).uplots || {};
        const c = Object.values(r);
        return c.length >= 2 && c.every(e => f(e.chart)
            .some(v => v !== null && Number.isFinite(v))); }""", arg=_FIRST_CURVE,
                           timeout=SLOW)
    counts = _plots(page)
    assert len(counts) >= 2 and min(counts) > 100, counts
    assert time.monotonic() - t0 < SLOW / 1000
    page.wait_for_timeout(1500)                              # partway through the playback
    page.screenshot(path=str(ARTIFACTS / "viewer-ramming.png"))


def _jump(page, moment: str, clock: str) -> str:
    """Pick ``moment`` in "Jump to"; wait until the clock line contains ``clock``."""
    page.get_by_role("combobox", name="Jump to").click(timeout=SLOW)
    page.get_by_role("option", name=moment, exact=True).click(timeout=SLOW)
    page.wait_for_function("""(want) => { const c = document.querySelector('#rammer-clock');
        return c && c.innerText.includes(want); }""", arg=clock, timeout=SLOW)
    page.wait_for_timeout(1200)                  # the frame drawn (software WebGL)
    return page.locator("#rammer-clock").inner_text()


_BAND_ON_CANVAS = """() => {
  const m = window.__viserMutable; const cam = m.camera; cam.updateMatrixWorld();
  const r = m.canvas.getBoundingClientRect(); const V = cam.position.constructor;
  const obj = m.nodeRefFromName['/rammer/shell/driving_band']; obj.updateWorldMatrix(true, true);
  let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
  obj.traverse(o => { if (!o.isMesh) return; o.geometry.computeBoundingBox();
    const b = o.geometry.boundingBox;
    for (const x of [b.min.x, b.max.x]) for (const y of [b.min.y, b.max.y])
      for (const z of [b.min.z, b.max.z]) {
        const v = new V(x, y, z).applyMatrix4(o.matrixWorld).project(cam);
        const px = (v.x + 1) / 2 * r.width, py = (1 - v.y) / 2 * r.height;
        lo = [Math.min(lo[0], px), Math.min(lo[1], py)];
        hi = [Math.max(hi[0], px), Math.max(hi[1], py)]; } });
  return {lo, hi, width: r.width, height: r.height,
          label: Object.keys(m.nodeRefFromName).some(n => n.endsWith('/band_label'))};
}"""


def test_the_cycle_plays_the_band_in_the_cone_the_reversal_and_the_return(page):
    """Issue 8 item 6: the default trial is the whole cycle; look at its moments."""
    head = page.locator("#rammer-headline .headline")
    assert head.count() == 2
    outcome, verdict = head.nth(0).inner_text(), head.nth(1).inner_text()
    assert outcome.startswith("Seated ") and "mm deep, held by" in outcome, outcome
    assert verdict.startswith("Table 1: within"), verdict
    assert page.locator("#rammer-readout").get_attribute("data-outcome") == "seated"
    readout = _readout(page)
    assert readout["Reversal at"].endswith("(pressure switch)")
    assert re.fullmatch(r"\d+\.\d{3} s", readout["Cycle time"])
    text = page.locator("#rammer-readout").inner_text()
    assert "round 152 mm (43.5 kg), f = 0.15, k_RAM = 200 kN/m, supply 3.9 MPa" in text
    # the band at its deepest: labelled in the 3D view, in the clock line
    clock = _jump(page, "band deepest in the cone", "mm in the cone")
    depth = readout["Seating depth"].split()[0]
    assert f"band {depth} mm in the cone" in clock, clock
    band = page.evaluate(_BAND_ON_CANVAS)
    assert band["label"], band
    page.screenshot(path=str(ARTIFACTS / "viewer-cycle-band-in-cone.png"))
    far = band["hi"][1] - band["lo"][1]
    page.get_by_role("button", name="Close-up of the cone").click(timeout=SLOW)
    deadline = time.monotonic() + SLOW / 1000
    while True:                                   # the camera moves when the server says
        near = page.evaluate(_BAND_ON_CANVAS)
        if near["hi"][1] - near["lo"][1] > 4 * far or time.monotonic() > deadline:
            break
        page.wait_for_timeout(300)
    page.wait_for_timeout(800)
    near = page.evaluate(_BAND_ON_CANVAS)
    # the band fills a good part of the close-up's height, and stays in the canvas
    assert near["hi"][1] - near["lo"][1] > max(4 * far, 0.12 * near["height"]), (band, near)
    assert near["lo"][0] >= 0 and near["hi"][0] <= near["width"], near
    page.screenshot(path=str(ARTIFACTS / "viewer-cycle-closeup.png"))
    page.get_by_role("button", name="Frame the device").click(timeout=SLOW)
    # the reversal and the return stroke
    t_rev = readout["Reversal at"].split()[0]
    clock = _jump(page, "reversal", f"t = {t_rev} s")
    assert "distributor" in clock
    page.screenshot(path=str(ARTIFACTS / "viewer-cycle-reversal.png"))
    clock = _jump(page, "end of the run", "distributor retract")
    assert "rammer 0.00" in clock, clock                       # back on its stop
    page.screenshot(path=str(ARTIFACTS / "viewer-cycle-end.png"))
    shades = page.evaluate("""() => Object.values(window.__viserTestpoints.uplots).map(
        e => e.chart.series.filter(s => String(s.label).startsWith('distributor'))
        .map(s => s.label))""")
    assert all(s == ["distributor switching", "distributor retract"] for s in shades), shades


def test_changing_the_elevation_and_ramming_again_changes_the_readout(page):
    before = _readout(page)
    _type(page, "Elevation (°)", "60")
    page.get_by_text("Changed: press Ram").wait_for(timeout=SLOW)
    after = _ram(page, previous_time=before["Time to ram"])
    assert after["Time to ram"] != before["Time to ram"]
    assert after["Shell velocity at end"] != before["Shell velocity at end"]
    head = page.locator("#rammer-readout").inner_text()
    assert "60°" in head and "previous" in head and "0°" in head   # the previous run is kept
    page.wait_for_timeout(6000)                                    # let the playback finish
    page.screenshot(path=str(ARTIFACTS / "viewer-60deg.png"))
    # the markers are drawn, at the end of the run too (they were not: a NaN next to
    # a marker in its pixel column made uPlot drop it)
    for label, share in (("now", 0.6), ("end position", 0.25)):    # solid; dashed 3-3
        m = _marker_pixels(page, label)
        assert m["n"] > share * m["plot"], (label, m)


def test_a_bad_input_is_said_in_the_boxs_unit_and_the_server_keeps_serving(page):
    _type(page, "Clearance (mm)", "600")
    status = page.locator("#rammer-status[data-kind='error']")
    status.wait_for(timeout=SLOW)
    assert "Clearance (mm): 600 mm is too large; use at most 500 mm" in status.inner_text()
    _type(page, "Source pressure (MPa)", "3900000")          # pascals, typed into MPa
    page.get_by_text("3900000 MPa is too large").wait_for(timeout=SLOW)
    assert "3900000 Pa is 3.9 MPa" in _status(page)[1]
    page.screenshot(path=str(ARTIFACTS / "viewer-bad-input.png"))
    _type(page, "Source pressure (MPa)", "3.9")
    page.get_by_text("Clearance (mm): 600 mm").wait_for(timeout=SLOW)   # the other is still bad
    _type(page, "Clearance (mm)", "20")
    page.locator("#rammer-status[data-kind='info']").wait_for(timeout=SLOW)


# What viser's number inputs made of these (issue 9 §3, issue 10 §2).
_REFUSED = [
    ("Elevation (°)", "1,5", "'1,5' is not a number; write the decimal point as a point: 1.5"),
    ("Elevation (°)", "45abc", "'45abc' is not a number"),
    ("Elevation (°)", "--5", "'--5' is not a number"),
    ("Elevation (°)", "1e999", "1e999 is too large to be a number here"),
    ("Time step (ms)", "1e-9", "1e-9 ms is too small; use at least 0.01 ms"),
    ("Time step (ms)", "0.0001", "0.0001 ms is too small; use at least 0.01 ms"),
]


def test_a_box_keeps_what_was_typed_and_refuses_it_in_words(page):
    for label, text, words in _REFUSED:
        _type(page, label, text)
        page.get_by_text(f"{label}: {words}").wait_for(timeout=SLOW)
        assert _box(page, label).input_value() == text           # not rewritten by the page
        assert _status(page)[0] == "error"
        _type(page, label, "0.1" if label.startswith("Time") else "0")
        page.locator("#rammer-status[data-kind='info']").wait_for(timeout=SLOW)
    # exact values: the run's name repeats what the server took, in the box's unit
    before = _readout(page)["Time to ram"]
    _type(page, "Clearance (mm)", "0.02")
    _type(page, "Tray friction (–)", "0.125")
    page.get_by_text("Changed: press Ram").wait_for(timeout=SLOW)
    assert _box(page, "Clearance (mm)").input_value() == "0.02"
    assert _box(page, "Tray friction (–)").input_value() == "0.125"
    _ram(page, previous_time=before)
    head = page.locator("#rammer-readout").inner_text()
    assert "clearance 0.02 mm" in head and "friction 0.125" in head, head
    page.screenshot(path=str(ARTIFACTS / "viewer-exact-inputs.png"))
    _type(page, "Clearance (mm)", "20")
    _type(page, "Tray friction (–)", "0.15")
    page.get_by_text("Changed: press Ram").wait_for(timeout=SLOW)


def test_two_tabs_share_the_viewer(page, small_page):
    second = small_page                      # the small window, open since the start
    page.locator("#rammer-readout[data-verdict]").wait_for(timeout=SLOW)
    second.locator("#rammer-readout[data-verdict]").wait_for(timeout=SLOW)
    assert _readout(second) == _readout(page)
    _type(second, "Elevation (°)", "30")
    second.get_by_text("Changed: press Ram").wait_for(timeout=SLOW)
    before = _readout(page)["Time to ram"]
    _ram(second, previous_time=before)
    page.wait_for_function(
        """(old) => { const c = document.querySelector(
            '#rammer-readout td[data-field="Time to ram"]');
            return c && c.innerText !== old; }""", arg=before, timeout=SLOW)
    assert _readout(page) == _readout(second)
    assert "30°" in page.locator("#rammer-readout").inner_text()
    second.screenshot(path=str(ARTIFACTS / "viewer-second-tab.png"))


def test_a_ram_shows_in_every_tab_and_any_tab_can_cancel_it(page, small_page):
    _type(page, "Source pressure (MPa)", "0.3")        # too weak: runs to the longest trial
    _type(page, "Longest trial (s)", "15")
    page.get_by_text("Changed: press Ram").wait_for(timeout=SLOW)
    second = small_page
    try:
        page.get_by_role("button", name="Ram", exact=True).click(timeout=SLOW)
        second.get_by_text("simulated").wait_for(timeout=SLOW)   # the other tab sees the ram
        kind, text = _status(second)
        assert kind == "busy" and "Ramming" in text and "shell at" in text, text
        assert second.get_by_role("button", name="Ramming…").is_disabled()
        second.screenshot(path=str(ARTIFACTS / "viewer-ram-running-other-tab.png"))
        second.get_by_role("button", name="Cancel", exact=True).click(timeout=SLOW)
        for p in (second, page):
            p.get_by_text("Cancelled at simulated").wait_for(timeout=SLOW)
            assert p.get_by_role("button", name="Ram", exact=True).is_enabled()
        assert _status(page)[0] == "warn"
        assert not page.get_by_role("button", name="Cancel", exact=True).is_visible()
    finally:
        _type(page, "Source pressure (MPa)", "3.9")
        _type(page, "Longest trial (s)", "6")


def test_no_console_errors(page, problems):
    page.wait_for_timeout(500)
    assert problems == []


def test_ctrl_c_stops_the_server_cleanly(server, page):
    proc = server["proc"]
    proc.send_signal(signal.SIGINT)
    try:
        _out, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGUSR1)             # its threads' stacks, to say where
        time.sleep(2.0)
        proc.kill()
        _out, err = proc.communicate()
        pytest.fail(f"rammer-mj view did not stop within 30 s of Ctrl-C:\n{err[-6000:]}")
    assert proc.returncode == 0, err
    assert "Traceback" not in err
