"""The viewer in a real browser: headless Chromium (Playwright) against `rammer-mj view`.

Needs ``pip install playwright`` and Debian's Chromium (``apt-get install chromium``;
``playwright install`` downloads nothing here).  Outside CI a missing browser skips
these tests; in CI (``CI`` set) it fails them: CI must run them.

Screenshots go to ``test-artifacts/`` (gitignored).  The tests run in file order
on one server and one browser, like a user's session: open, ram, change the
elevation and ram again, a bad input, a second tab.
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

ROOT = Path(__file__).resolve().parent.parent
ARTIFACTS = ROOT / "test-artifacts"
CHROMIUM = os.environ.get("RAMMER_CHROMIUM", "/usr/bin/chromium")
IN_CI = os.environ.get("CI", "").lower() not in ("", "0", "false", "no")
CHROMIUM_ARGS = [
    "--no-sandbox", "--headless=new", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-dev-shm-usage",  # a container's 64 MB /dev/shm crashes the renderer
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run", "--disable-default-apps", "--mute-audio",
]
VIEWPORT = {"width": 1440, "height": 900}
SLOW = 90_000   # ms: software WebGL on a busy machine draws a moving scene at a few fps


def _unavailable(reason: str) -> None:
    if IN_CI:
        pytest.fail(f"{reason}: CI must run the browser tests", pytrace=False)
    pytest.skip(reason)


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
    proc = subprocess.Popen([sys.executable, "-m", "rammer_mj.cli", "view", "--port",
                             str(_free_port())], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, cwd=ROOT)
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


def _open(browser, server, problems):
    page = browser.new_page(viewport=VIEWPORT)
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


def _plots(page):
    """For each uPlot chart: the number of finite values of its first curve."""
    return page.evaluate("""() => {
        const reg = (window.__viserTestpoints || {}).uplots || {};
        return Object.values(reg).map(e => Array.from(e.chart.data[1] || [])
            .filter(v => v !== null && Number.isFinite(v)).length); }""")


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


def test_ram_gives_a_verdict_and_plots(page):
    t0 = time.monotonic()
    readout = _ram(page)
    verdict = page.locator("#rammer-readout").get_attribute("data-verdict")
    assert verdict in ("within", "below", "above", "not rammed")
    word = page.locator("#rammer-readout td[data-field='Verdict (Table 1)'] .verdict")
    assert word.inner_text() == verdict
    assert re.fullmatch(r"\d+\.\d{3} s", readout["Time to ram"])
    assert re.fullmatch(r"\d+\.\d{3} m/s", readout["Shell velocity at end"])
    assert re.fullmatch(r"\d+\.\d{3} L/s", readout["Mean supply flow"])
    assert readout["Cavitation"] in ("no", "YES")
    page.wait_for_function("""() => { const r = (window.__viserTestpoints || {}).uplots || {};
        const c = Object.values(r);
        return c.length >= 2 && c.every(e => Array.from(e.chart.data[1] || [])
            .some(v => v !== null && Number.isFinite(v))); }""", timeout=SLOW)
    counts = _plots(page)
    assert len(counts) >= 2 and min(counts) > 100, counts
    assert time.monotonic() - t0 < SLOW / 1000
    page.wait_for_timeout(1500)                              # partway through the playback
    page.screenshot(path=str(ARTIFACTS / "viewer-ramming.png"))


def test_changing_the_elevation_and_ramming_again_changes_the_readout(page):
    before = _readout(page)
    field = page.get_by_label("Elevation (°)")
    field.fill("60")
    field.press("Tab")
    page.get_by_text("Changed: press Ram").wait_for(timeout=SLOW)
    after = _ram(page, previous_time=before["Time to ram"])
    assert after["Time to ram"] != before["Time to ram"]
    assert after["Shell velocity at end"] != before["Shell velocity at end"]
    head = page.locator("#rammer-readout").inner_text()
    assert "60°" in head and "previous" in head and "0°" in head   # the previous run is kept
    page.wait_for_timeout(6000)                                    # let the playback finish
    page.screenshot(path=str(ARTIFACTS / "viewer-60deg.png"))


def test_a_bad_input_shows_the_cli_message_and_the_server_keeps_serving(page):
    import rammer_mj

    with pytest.raises(rammer_mj.ConfigError) as err:
        rammer_mj.load_config(overrides={"mechanics.clearance": 0.6})
    field = page.get_by_label("Clearance (mm)")
    field.fill("600")
    field.press("Tab")
    status = page.locator("#rammer-status[data-kind='error']")
    status.wait_for(timeout=SLOW)
    assert str(err.value) in status.inner_text()
    page.screenshot(path=str(ARTIFACTS / "viewer-bad-input.png"))
    field.fill("20")
    field.press("Tab")
    page.locator("#rammer-status[data-kind='info']").wait_for(timeout=SLOW)


def test_two_tabs_share_the_viewer(browser, server, problems, page):
    second = _open(browser, server, problems)
    try:
        page.locator("#rammer-readout[data-verdict]").wait_for(timeout=SLOW)
        second.locator("#rammer-readout[data-verdict]").wait_for(timeout=SLOW)
        assert _readout(second) == _readout(page)
        field = second.get_by_label("Elevation (°)")
        field.fill("30")
        field.press("Tab")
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
    finally:
        second.close()


def test_no_console_errors(page, problems):
    page.wait_for_timeout(500)
    assert problems == []


def test_ctrl_c_stops_the_server_cleanly(server, page):
    proc = server["proc"]
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
