"""``bumpsim explore`` driven in headless Chromium, the server a real subprocess.

Skipped without a browser (the reason is printed); under CI=true a missing browser fails.
"""
import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from browser import assert_drawn, browser, page  # noqa: F401  (fixtures)
from test_explore import _independent_wheel_D, _independent_worst_D

from bumpsim.explorer import ExploreCase

START = 20.0


@pytest.fixture(scope="module")
def server():
    """``bumpsim explore --port 0`` in a subprocess; yields (process, url, stderr lines)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "bumpsim", "explore", "--port", "0", "--obstacle", "it-50",
         "--speed", f"{START:g}"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    lines = []
    found = threading.Event()

    def read_stdout():
        for line in proc.stdout:
            lines.append(line)
            if "http://127.0.0.1:" in line:
                found.set()

    threading.Thread(target=read_stdout, daemon=True).start()
    if not found.wait(120):                      # start-up includes the kernel's compilation
        proc.kill()
        pytest.fail(f"explore printed no URL: {lines} {proc.stderr.read()}")
    url = next(w for w in lines[-1].split() if w.startswith("http://"))
    yield proc, url
    if proc.poll() is None:
        proc.kill()
    proc.wait(10)
    proc.stdout.close()
    proc.stderr.close()


def _worst(pg):
    el = pg.locator("#worst-d")
    return float(el.get_attribute("data-value")), el.get_attribute("data-speed")


def test_explorer_updates_to_what_simulate_gives(server, page, tmp_path):
    proc, url = server
    pg = page.page
    pg.goto(url)
    pg.wait_for_selector("#worst-d", timeout=30_000)
    d0, speed0 = _worst(pg)
    assert speed0 == f"{START:g}"
    case = ExploreCase(obstacle="it-50")
    assert d0 == pytest.approx(_independent_worst_D(
        ExploreCase(obstacle="it-50", speed_kmh=START)), rel=1e-12)   # same computation
    canvases = pg.locator(".bk-Canvas canvas, canvas")
    pg.wait_for_timeout(500)
    # every figure drawn: force, tyre path, D(%) bars
    plots = [pg.locator(".bk-Figure").nth(i).locator("canvas").first
             for i in range(pg.locator(".bk-Figure").count())]
    assert len(plots) == 3 and canvases.count() >= 3
    for i, c in enumerate(plots):
        assert_drawn(c, f"explorer figure {i}")

    speed = pg.locator(".bumpsim-speed input")
    speed.fill("50")
    speed.press("Enter")
    pg.wait_for_selector('#worst-d[data-speed="50"]', timeout=10_000)
    d1, _ = _worst(pg)
    expected = _independent_worst_D(ExploreCase(obstacle=case.obstacle, speed_kmh=50.0))
    assert d1 == pytest.approx(expected, rel=1e-12)
    assert abs(d1 - d0) > 1.0                      # the speed matters here (28 % vs 79 %)
    assert "computed in" in pg.locator(".bumpsim-timing").inner_text()

    with pg.expect_download() as info:
        pg.locator(".bumpsim-download-csv button").click()
    csv = tmp_path / "run.csv"
    info.value.save_as(csv)
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("time_s,x_front_m,x_rear_m")
    assert len(lines) > 1000 and "nan" not in csv.read_text()
    assert "50kmh" in info.value.suggested_filename
    with pg.expect_download() as info:
        pg.locator(".bumpsim-download-json button").click()
    js = tmp_path / "run.json"
    info.value.save_as(js)
    summary = json.loads(js.read_text())
    assert summary["speed_kmh"] == pytest.approx(50.0)
    assert max(s["D_percent"] for s in summary["deficit"]["segments"]) == pytest.approx(d1)
    assert page.errors == []


def test_bad_input_in_the_page_is_said_not_crashed(server, page):
    proc, url = server
    pg = page.page
    pg.goto(url)
    pg.wait_for_selector("#worst-d", timeout=30_000)
    pg.locator(".bumpsim-vehicle select").select_option("TOML file")
    pg.wait_for_selector(".bumpsim-status .error", timeout=10_000)
    assert "TOML" in pg.locator(".bumpsim-status .error").inner_text()
    toml = pg.locator(".bumpsim-toml input")
    toml.fill("/nonexistent/van.toml")
    toml.press("Enter")
    pg.wait_for_selector(".bumpsim-status .error:has-text('van.toml')", timeout=10_000)
    assert "Not computed" in pg.locator(".bumpsim-status .error").inner_text()
    assert page.errors == []
    assert proc.poll() is None                      # the server is still up


def _view(pg):
    return int(pg.locator("#worst-d").get_attribute("data-view"))


def _act(pg, action, label, timings):
    """Do ``action`` in the page and wait for the next view; record the wall time [ms] from
    the action to the new view in the page, and the server's compute and draw times."""
    before = _view(pg)
    t0 = time.perf_counter()
    action()
    # Bokeh draws the page in shadow roots: poll with Playwright's locators, which pierce them
    deadline = t0 + 20.0
    while time.perf_counter() < deadline:
        if pg.locator(".bumpsim-status .error").count():
            break
        views = [pg.locator(sel).get_attribute("data-view")
                 for sel in ("#worst-d", ".bumpsim-timing")]     # verdict and status line
        if all(v is not None and int(v) > before for v in views):
            break
        pg.wait_for_timeout(20)
    else:
        pytest.fail(f"no new view after {label}")
    ms = 1e3 * (time.perf_counter() - t0)
    assert pg.locator(".bumpsim-status .error").count() == 0, \
        pg.locator(".bumpsim-status .error").inner_text()
    timing = pg.locator(".bumpsim-timing")
    timings.append((label, ms, timing.get_attribute("data-compute-ms"),
                    timing.get_attribute("data-draw-ms")))


def test_full_car_wheels_and_lateral_offset(server, page):
    """A full car in the page: the worst D shown for the chosen wheel equals
    ``bumpsim.simulate`` for that wheel (two-track road, lateral offset); changing the wheel
    redraws the crossing, the offset slider recomputes it. The update times are printed."""
    proc, url = server
    pg = page.page
    pg.goto(url)
    pg.wait_for_selector("#worst-d", timeout=30_000)
    timings = []
    _act(pg, lambda: pg.locator(".bumpsim-vehicle select").select_option("passenger-car-full"),
         "vehicle -> passenger-car-full", timings)
    _act(pg, lambda: pg.locator(".bumpsim-obstacle select").select_option("cushion"),
         "obstacle -> cushion", timings)
    el = pg.locator("#worst-d")
    assert el.get_attribute("data-tyres") == "fl" and el.get_attribute("data-offset") == "0"
    base = ExploreCase(vehicle="passenger-car-full", obstacle="cushion", speed_kmh=START)
    d_fl = float(el.get_attribute("data-value"))
    assert d_fl == pytest.approx(_independent_wheel_D(base, "fl"), rel=1e-12)

    _act(pg, lambda: pg.locator(".bumpsim-wheel select").select_option("rr"),
         "wheel -> rr (redraw only)", timings)
    assert el.get_attribute("data-tyres") == "rr"
    assert float(el.get_attribute("data-value")) == pytest.approx(
        _independent_wheel_D(base, "rr"), rel=1e-12)
    assert "redrawn" in pg.locator(".bumpsim-timing").inner_text()

    # the slider by keyboard: End puts the handle at the right end, +1.0 m (to the left)
    handle = pg.locator(".bumpsim-offset .noUi-handle")
    _act(pg, lambda: (handle.focus(), handle.press("End")), "offset -> +1.0 m", timings)
    assert el.get_attribute("data-offset") == "1"
    moved = ExploreCase(vehicle="passenger-car-full", obstacle="cushion", speed_kmh=START,
                        lateral_offset=1.0)
    for wheel in ("rr", "fl"):
        if el.get_attribute("data-tyres") != wheel:
            _act(pg, lambda: pg.locator(".bumpsim-wheel select").select_option(wheel),
                 f"wheel -> {wheel} (redraw only)", timings)
        assert float(el.get_attribute("data-value")) == pytest.approx(
            _independent_wheel_D(moved, wheel), rel=1e-12)
    # 1.0 m to the left the left wheels (at 1.69 m) pass beside the 1.70 m cushion
    assert float(el.get_attribute("data-value")) < d_fl

    _act(pg, lambda: pg.locator(".bumpsim-road-length select").select_option("100"),
         "road length -> 100 m", timings)
    assert pg.locator(".bumpsim-timing").get_attribute("data-road-m") == "100"
    pg.wait_for_timeout(400)
    plots = [pg.locator(".bk-Figure").nth(i).locator("canvas").first
             for i in range(pg.locator(".bk-Figure").count())]
    assert len(plots) == 3
    for i, c in enumerate(plots):
        assert_drawn(c, f"full-car figure {i}")
    assert page.errors == []
    print("\nexplorer update times (page wall time from the action to the new view; server "
          "compute and draw):")
    for label, ms, compute, draw in timings:
        print(f"  {label:32s} {ms:7.0f} ms   (compute {compute} ms, draw {draw} ms)")


def test_ctrl_c_stops_cleanly(server, page):
    proc, url = server
    proc.send_signal(signal.SIGINT)
    code = proc.wait(30)
    err = proc.stderr.read()
    assert code == 0
    assert "Traceback" not in err and "stopped" in err
