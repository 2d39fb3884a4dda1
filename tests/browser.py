"""Shared fixtures of the report and explorer tests: small results folders of every kind,
written once per session by the command line itself, and one headless Chromium per session.

The browser is Debian's ``chromium`` (installed by ``.ci/run``), driven by Playwright for Python
with ``executable_path``; Playwright's own browser downloads are never used. Without a browser
the browser tests skip with the reason; under ``CI=true`` they fail instead.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from bumpsim.cli import main

CHROMIUM_NAMES = ("chromium", "chromium-browser")


def chromium_path():
    """The Chromium executable, or None."""
    env = os.environ.get("BUMPSIM_CHROMIUM")
    if env and Path(env).is_file():
        return env
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def _unavailable(reason):
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"browser tests must run under CI=true: {reason}")
    pytest.skip(reason)


_SHARED = {"users": 0}


@pytest.fixture(scope="session")
def browser():
    """One headless Chromium for the whole session.

    Every test module imports this fixture, so pytest sees one definition per module; they
    share a single Playwright driver and browser (two sync drivers cannot run in one thread),
    closed when the last of them is torn down.
    """
    exe = chromium_path()
    if exe is None:
        _unavailable("no chromium on PATH (Debian: apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("playwright is not installed (pip install -e '.[test]')")
    if "browser" not in _SHARED:
        driver = sync_playwright().start()
        _SHARED["driver"] = driver
        _SHARED["browser"] = driver.chromium.launch(executable_path=exe, headless=True,
                                                    args=["--no-sandbox", "--disable-gpu"])
    _SHARED["users"] += 1
    yield _SHARED["browser"]
    _SHARED["users"] -= 1
    if _SHARED["users"] == 0:
        _SHARED.pop("browser").close()
        _SHARED.pop("driver").stop()


class PageLog:
    """A browser page that records console errors, page errors and network requests."""

    def __init__(self, page):
        self.page = page
        self.errors = []
        self.requests = []
        page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(str(e)))


@pytest.fixture
def page(browser):
    """A fresh page (1200 x 900) whose http(s) requests are refused and recorded, unless they
    go to 127.0.0.1 (the explorer)."""
    context = browser.new_context(viewport={"width": 1200, "height": 900},
                                  accept_downloads=True)
    pg = context.new_page()
    log = PageLog(pg)

    def route(r):
        url = r.request.url
        if url.startswith(("file:", "data:", "blob:", "http://127.0.0.1:")):
            return r.continue_()
        log.requests.append(url)
        return r.abort()

    pg.route("**/*", route)
    yield log
    context.close()


def wait_for_figures(pg, n, timeout_s=30.0):
    """Wait until ``n`` Bokeh plots have drawn their canvases, then let them settle."""
    pg.wait_for_function("() => window.Bokeh !== undefined && Bokeh.documents.length > 0",
                         timeout=timeout_s * 1e3)
    deadline = timeout_s * 1e3
    waited = 0
    while waited < deadline:
        if pg.locator(".bk-Canvas canvas, canvas").count() >= n:
            break
        pg.wait_for_timeout(100)
        waited += 100
    pg.wait_for_timeout(400)


def coloured_pixels(png_bytes):
    """``(non-white, coloured)`` pixel counts of a PNG: coloured means clearly not grey
    (max - min channel > 60), i.e. data glyphs rather than axes, grid or text."""
    from io import BytesIO

    from PIL import Image
    im = np.asarray(Image.open(BytesIO(png_bytes)).convert("RGB")).astype(int)
    non_white = int((im.min(axis=2) < 235).sum())
    coloured = int(((im.max(axis=2) - im.min(axis=2)) > 60).sum())
    return non_white, coloured


def figure_canvases(pg, selector="div.fig"):
    """The plot canvas (the first canvas) of every figure element, as locators."""
    figs = pg.locator(selector)
    return [figs.nth(i).locator("canvas").first for i in range(figs.count())]


def assert_drawn(canvas, label=""):
    """The canvas has data on it: non-white pixels over 1 % of its box, and coloured ones."""
    box = canvas.bounding_box()
    assert box is not None and box["width"] > 100 and box["height"] > 100, label
    non_white, coloured = coloured_pixels(canvas.screenshot())
    area = box["width"] * box["height"]
    # axes, grid and text alone are grey; data glyphs (curves, bars, boxes) are coloured
    assert non_white > 0.01 * area, (label, non_white)
    assert coloured > 150, (label, coloured)


# ---- results folders -----------------------------------------------------------------------
ROAD = ["--length", "40", "--obstacle", "paper", "--at", "15"]


def _run(argv):
    assert main(argv) == 0, argv


_FOLDERS = {}


@pytest.fixture(scope="session")
def folders(tmp_path_factory):
    """Small results folders of every kind, each written with ``--report`` (once per session,
    whichever module asks first)."""
    if not _FOLDERS:
        _FOLDERS.update(_write_folders(tmp_path_factory.mktemp("results")))
    return _FOLDERS


#: The study files of the ``study`` and ``fleet`` folders (small: 40 m roads, dt = 1 ms).
_STUDIES = {
    "study": 'name = "tiny"\nvehicles = ["passenger-car", "heavy-truck"]\nspeeds_kmh = [20, 40]\n'
             'roughness = ["very-good-principal"]\nrealisations = 3\nseed = 5\ndt = 1e-3\n'
             'comfort = true\n[road]\nlength = 40.0\nobstacle_at = 15.0\n'
             '[[obstacles]]\npreset = "it-50"\n',
    "fleet": 'name = "tiny-fleet"\nroughness = ["very-good-principal"]\nobstacles = ["it-50"]\n'
             'seed = 9\ndt = 1e-3\n[road]\nlength = 40.0\nobstacle_at = 15.0\n'
             '[traffic]\nvehicles_per_day = 5000\nspeed_bands = { quantiles = [0.5, 0.85] }\n'
             '[speed]\ndistribution = "p85"\nv85_kmh = 30.0\nstd_kmh = 5.0\n'
             '[[fleet]]\nvehicle = "passenger-car"\nshare = 0.8\n'
             '[[fleet]]\nvehicle = "heavy-truck"\nshare = 0.2\n'
             'speed = { distribution = "normal", mean_kmh = 24.0, std_kmh = 4.0 }\n'
             '[monte_carlo]\ncrossings = 22\nbatch_crossings = 20\n'}


def _write_folders(root):
    out = {}
    out["crossing"] = root / "car40"
    _run(["simulate", "--vehicle", "passenger-car", "--speed", "40", *ROAD, "--no-plots",
          "--report", "--out", str(out["crossing"])])
    out["truck"] = root / "truck30"
    _run(["simulate", "--vehicle", "heavy-truck", "--speed", "30", *ROAD, "--no-plots",
          "--out", str(out["truck"])])
    flat = root / "flat.csv"
    x = np.arange(0, 40.0001, 0.05)
    flat.write_text("x_m,z_m\n" + "".join(f"{v:.3f},{0.002 * np.sin(v):.6f}\n" for v in x))
    out["no-deficit"] = root / "nod"
    _run(["simulate", "--vehicle", "passenger-car", "--speed", "50", "--profile", str(flat),
          "--no-plots", "--report", "--out", str(out["no-deficit"])])
    for kind, text in _STUDIES.items():
        study = root / f"{kind}.toml"
        study.write_text(text)
        out[kind] = root / kind
        _run(["study", str(study), "--out", str(out[kind]), "--workers", "1", "--no-progress",
              "--no-plots", "--report"])
    out["paper"] = root / "paper"
    # both vehicles and two speeds: every claim of the paper has its pairs to compare
    _run(["paper", "--out", str(out["paper"]), "--realisations", "2", "--speeds", "35", "60",
          "--dt", "1e-3", "--no-figures", "--no-progress", "--report"])
    out["design"] = root / "design"
    _run(["design", "--limit", "30", "--obstacles", "paper,it-30,it-50", "--vehicles",
          "passenger-car", "--speeds", "30,45", "--realisations", "2", "--workers", "1",
          "--no-progress", "--no-plots", "--report", "--out", str(out["design"])])
    out["multi"] = root / "multi.html"
    _run(["report", str(out["crossing"]), str(out["truck"]), "--out", str(out["multi"])])
    return out


def report_file(folders, kind):
    """The report.html of ``kind`` (``multi``: the overlay of two crossings)."""
    return folders[kind] if kind == "multi" else folders[kind] / "report.html"
