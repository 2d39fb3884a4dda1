"""The reports in headless Chromium: no console error, nothing fetched, every figure drawn.

Skipped without a browser (the reason is printed); under CI=true a missing browser fails.
"""
import pytest

from browser import (assert_drawn, browser, figure_canvases, folders, page,  # noqa: F401
                     report_file, wait_for_figures)

KINDS = ["crossing", "no-deficit", "study", "fleet", "paper", "design", "multi"]


@pytest.mark.parametrize("kind", KINDS, ids=KINDS)
def test_report_opens_offline_and_draws_every_figure(folders, page, kind):
    path = report_file(folders, kind)
    n_figures = path.read_text().count('<div class="fig">')
    assert n_figures >= 1
    page.page.goto(path.resolve().as_uri())
    wait_for_figures(page.page, n_figures)
    assert page.errors == []
    assert page.requests == []                    # nothing asked from the network
    canvases = figure_canvases(page.page)
    assert len(canvases) == n_figures
    for i, canvas in enumerate(canvases):
        assert_drawn(canvas, f"{kind} figure {i}")


def test_hover_shows_values_with_units(folders, page):
    path = report_file(folders, "crossing")
    page.page.goto(path.resolve().as_uri())
    wait_for_figures(page.page, path.read_text().count('<div class="fig">'))
    canvas = figure_canvases(page.page)[0]          # the front axle's contact force
    canvas.scroll_into_view_if_needed()
    box = canvas.bounding_box()
    shown = []
    for frac in (0.5, 0.52, 0.6, 0.7):              # vline mode: any height over the curve
        page.page.mouse.move(box["x"] + frac * box["width"], box["y"] + 0.5 * box["height"])
        page.page.wait_for_timeout(300)
        shown = [t for t in page.page.locator(".bk-tooltip-content").all_inner_texts() if t]
        if shown:
            break
    assert any("force" in t and "kN" in t and " m" in t and " s" in t for t in shown), shown
    assert page.errors == []
