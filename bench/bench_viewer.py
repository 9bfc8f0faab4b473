"""Benchmark of the browser viewer: Ram click to first played frame, pose updates per second.

    .venv/bin/python bench/bench_viewer.py            # with headless Chromium if present
    .venv/bin/python bench/bench_viewer.py --browser no

The viewer runs in this process (on a free loopback port) so its clock and the
benchmark's are one.  With a browser, the click is a real Playwright click on
**Ram** and the time runs from the moment the click is sent; the pose-update
rate is counted twice: frames the server sends, and websocket frames the page
receives.  The page renders with software WebGL (SwiftShader) here, a few frames a
second while the scene moves, so the browser's part of the click latency is an
upper bound for a machine with a GPU.  Targets (issue 4): first frame within 1 s
of the click for the default ram, at least 30 pose updates a second during playback.

Then the bounds of issue 9 §2: the longest ram the viewer accepts (its step and
duration limits, ``viewer.fields``) — its wall time and the growth of the
process's peak memory — and how long Cancel takes to stop it.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import resource
import shutil
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import rammer_mj  # noqa: E402
from viewer import fields  # noqa: E402
from viewer.app import ViewerApp  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--headless=new", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
        "--disable-dev-shm-usage",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run"]


def _wait(predicate, timeout: float) -> bool:
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        if predicate():
            return True
        time.sleep(0.001)
    return False


def _first_frame(app: ViewerApp, click) -> tuple[float, float, float]:
    """(click→trial done, click→first played frame, click→accepted) in seconds."""
    rams = app.stats.rams
    t0 = time.perf_counter()
    click()
    if not _wait(lambda: app.stats.rams > rams and app.stats.first_frame_time is not None, 60):
        raise RuntimeError("no frame within 60 s of the click")
    s = app.stats
    return s.run_ready_time - t0, s.first_frame_time - t0, s.click_time - t0


def _rate(app: ViewerApp, seconds: float, received: list[float] | None,
          sleep=time.sleep) -> tuple[float, float, float]:
    """Pose updates a second during playback: sent by the server, and received by the page.

    ``sleep`` must let Playwright deliver its events when a page listens (its own wait).
    """
    app.set_speed(0.25)
    app.restart()
    sleep(0.2)
    f0, n0, t0 = app.stats.frames, len(received or ()), time.perf_counter()
    r0 = app.stats.render_seconds
    sleep(seconds)
    dt = time.perf_counter() - t0
    sent = (app.stats.frames - f0) / dt
    per_frame_ms = 1e3 * (app.stats.render_seconds - r0) / max(app.stats.frames - f0, 1)
    got = (len(received) - n0) / dt if received is not None else float("nan")
    return sent, got, per_frame_ms


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0   # Linux: KiB


def _longest(app: ViewerApp) -> tuple[float, float, float, int]:
    """(wall s of the longest accepted ram, peak-memory growth MB, Cancel → idle s, steps)."""
    old = {k: app.inputs[k].value for k in ("pressure", "duration", "timestep")}
    try:
        # too weak to ram, so it runs to the end: the most steps the limits allow
        app.inputs["pressure"].value = "0.3"
        app.inputs["duration"].value = f"{fields.MAX_STEPS * fields.MIN_TIMESTEP:g}"
        app.inputs["timestep"].value = f"{fields.MIN_TIMESTEP * 1e3:g}"
        peak0 = _peak_mb()
        t0 = time.perf_counter()
        job = app.request_ram()
        if job is None:
            raise RuntimeError(f"the longest ram was refused: {app.error}")
        app.wait_idle(600)
        wall = time.perf_counter() - t0
        steps = app.current.summary.get("steps", 0)
        grown = _peak_mb() - peak0
        job = app.request_ram()
        while job.progress.t < 0.1 * job.progress.t_max and job.running:
            time.sleep(0.005)
        t1 = time.perf_counter()
        app.cancel_ram()
        app.wait_idle(60)
        cancel = time.perf_counter() - t1
    finally:
        for k, v in old.items():
            app.inputs[k].value = v
        app.apply_inputs()
    return wall, grown, cancel, steps


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="rams to time (default 5)")
    ap.add_argument("--seconds", type=float, default=3.0,
                    help="playback window for the update rate (default 3 s, at 0.25×)")
    ap.add_argument("--browser", choices=("auto", "yes", "no"), default="auto")
    args = ap.parse_args(argv)

    use_browser = args.browser == "yes" or (args.browser == "auto" and shutil.which(CHROMIUM))
    if use_browser:
        try:
            from playwright.sync_api import sync_playwright
        except ImportError:
            if args.browser == "yes":
                raise
            use_browser = False

    app = ViewerApp(rammer_mj.load_config(), port=0)
    print(f"viewer on http://127.0.0.1:{app.port}/  (default ram, linear motor, 0°)")
    firsts, readies, accepts = [], [], []
    try:
        if use_browser:
            received: list[float] = []
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
                page = browser.new_page(viewport={"width": 1440, "height": 900})
                page.on("websocket", lambda ws: ws.on(
                    "framereceived", lambda _payload: received.append(time.perf_counter())))
                page.goto(f"http://127.0.0.1:{app.port}/")
                page.get_by_text("Hydraulic rammer").wait_for(timeout=60_000)
                page.wait_for_timeout(1500)
                button = page.get_by_role("button", name="Ram", exact=True)
                box = button.bounding_box()
                x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
                for _ in range(args.repeat):
                    app.set_speed(1.0)
                    # A bare mouse click at the button: Playwright's own click() first
                    # waits for the button to hold still over two painted frames, which
                    # in a software-rendered page is most of a second of its own.
                    ready, first, accept = _first_frame(app, lambda: page.mouse.click(x, y))
                    readies.append(ready)
                    firsts.append(first)
                    accepts.append(accept)
                    app.wait_idle(60)
                    _wait(lambda: not app.playing, 10)
                    page.wait_for_timeout(300)
                sent, got, per_frame = _rate(app, args.seconds, received,
                                  sleep=lambda s: page.wait_for_timeout(s * 1000))
                browser.close()
            how = "mouse click on Ram in headless Chromium (software WebGL)"
        else:
            for _ in range(args.repeat):
                app.set_speed(1.0)
                ready, first, accept = _first_frame(app, app.request_ram)
                readies.append(ready)
                firsts.append(first)
                accepts.append(accept)
                app.wait_idle(60)
                _wait(lambda: not app.playing, 10)
            sent, got, per_frame = _rate(app, args.seconds, None)
            how = "Ram handler called in-process (no browser)"
        longest = _longest(app)
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            app.close()

    def fmt(xs):
        return (f"median {statistics.median(xs) * 1e3:6.0f} ms, "
                f"max {max(xs) * 1e3:6.0f} ms  ({len(xs)} rams)")

    print(f"click: {how}")
    print(f"  click -> server accepts Ram        {fmt(accepts)}")
    print(f"  click -> trial done, in the scene  {fmt(readies)}")
    print(f"  click -> first played frame        {fmt(firsts)}   (target < 1000 ms)")
    print(f"pose updates during playback: {sent:5.1f} /s sent by the server (target >= 30)")
    if use_browser:
        print(f"                              {got:5.1f} /s websocket frames received by the page")
    print(f"server time per frame (pose, scrubber, plots): {per_frame:.2f} ms")
    wall, grown, cancel, steps = longest
    print(f"longest ram the viewer accepts ({fields.MAX_STEPS:,} steps at "
          f"{fields.MIN_TIMESTEP * 1e3:g} ms; ran {steps:,}): {wall:.2f} s wall, "
          f"peak memory +{grown:.0f} MB")
    print(f"Cancel of that ram -> idle: {cancel * 1e3:.0f} ms")
    ok = statistics.median(firsts) < 1.0 and sent >= 30
    print("targets met" if ok else "TARGETS NOT MET")
    return 0 if ok else 1


if __name__ == "__main__":
    from _machine import machine_load

    with machine_load():
        sys.exit(main())
