"""HTML reports of results folders: self-contained, complete, escaped, in words (no browser).

The browser checks (console errors, every figure drawn) are in test_reports_browser.py.
"""
import json
import re
import shutil

import numpy as np
import pandas as pd
import pytest

from bumpsim.cli import main
from bumpsim.errors import InputError
from bumpsim.reports import REPORT_KINDS, report_html, report_kind, write_report
from bumpsim.reports._page import fmt
from bumpsim.reports.design import wilson

from browser import folders, report_file  # noqa: F401  (session fixture)

KINDS = ["crossing", "no-deficit", "study", "fleet", "paper", "design", "multi"]


def _text(html):
    """The page without its scripts and styles: what a reader sees, plus the markup."""
    html = re.sub(r"<script.*?</script>", "", html, flags=re.S)
    return re.sub(r"<style.*?</style>", "", html, flags=re.S)


@pytest.mark.parametrize("kind", KINDS, ids=KINDS)
def test_report_is_self_contained(folders, kind):
    html = report_file(folders, kind).read_text()
    # nothing fetched: no script source, no stylesheet link, no http(s) reference in markup
    assert not re.search(r"<script[^>]*\ssrc\s*=", html, flags=re.I)
    assert not re.search(r"<link[^>]*\shref\s*=", html, flags=re.I)
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", html, flags=re.I)
    assert "Bokeh.safely" in html and "embed_document" in html      # BokehJS and data inline
    assert len(html) > 500_000                                        # the library is inside


@pytest.mark.parametrize("kind", KINDS, ids=KINDS)
def test_report_has_inputs_verdict_and_tables_and_no_nan(folders, kind):
    text = _text(report_file(folders, kind).read_text())
    for heading in ("Inputs", "Verdict" if kind not in ("paper",) else "Verdicts", "Tables"):
        assert f">{heading}" in text
    assert "<table" in text
    assert not re.search(r"\b(nan|NaN|inf|None)\b", re.sub(r"<[^>]+>", " ", text))


@pytest.mark.parametrize("kind", ["crossing", "no-deficit", "study", "fleet", "paper", "design"],
                         ids=["crossing", "no-deficit", "study", "fleet", "paper", "design"])
def test_report_kind_is_recognised(folders, kind):
    expected = {"no-deficit": "crossing"}.get(kind, kind)
    assert report_kind(folders[kind]) == expected
    assert expected in REPORT_KINDS


def test_not_a_results_folder_is_refused(tmp_path):
    (tmp_path / "timeseries.csv").write_text("x\n1\n")          # no summary.json: incomplete
    with pytest.raises(InputError, match="not a complete bumpsim results folder"):
        report_kind(tmp_path)
    with pytest.raises(InputError, match="no such results folder"):
        report_kind(tmp_path / "missing")


def test_crossing_verdict_gives_the_worst_D_of_each_axle(folders):
    folder = folders["crossing"]
    summary = json.loads((folder / "summary.json").read_text())
    text = _text((folder / "report.html").read_text())
    segs = pd.DataFrame(summary["deficit"]["segments"])
    assert len(segs) > 0
    if "obstacle" not in segs:                      # summaries that do not name the obstacle
        segs["obstacle"] = "obstacle at x_b = 15 m"
    for (ob, axle), g in segs.groupby(["obstacle", "axle"]):
        worst = g.loc[g["D_percent"].idxmax()]
        assert (f"{axle.capitalize()} axle, {ob}: worst D = "
                f"{fmt(worst['D_percent'])} % over {worst['x_start_m']:.2f}–"
                f"{worst['x_end_m']:.2f} m, field {int(worst['field'])}") in text
    n = len(summary["liftoffs"])
    assert (f"{n} lift-off(s)" in text) if n else ("No lift-off" in text)
    vdv = summary["comfort"]["cg"]["vdv_m_s1_75"]
    assert f"VDV = {fmt(vdv)} m/s^1.75" in text


def test_crossing_without_obstacle_says_why_D_is_missing(folders):
    text = _text((folders["no-deficit"] / "report.html").read_text())
    assert "D(%) was not computed" in text
    assert "D(%) per segment" not in text           # no empty bar chart or table


def test_multi_run_report_overlays_both_runs(folders):
    html = folders["multi"].read_text()
    for label in ("passenger-car at 40 km/h", "heavy-truck at 30 km/h"):
        assert html.count(label) >= 3             # inputs column, verdict, legend entries
    assert "contact force (overlay)" in html


def test_labels_are_escaped(folders, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(folders["crossing"], run)
    evil = '<img src=x onerror="alert(1)">&co'
    s = json.loads((run / "summary.json").read_text())
    s["vehicle"] = evil
    (run / "summary.json").write_text(json.dumps(s))
    html = report_html(run)
    assert evil not in html and '<img src=x' not in html
    assert "&lt;img src=x onerror=&quot;alert(1)&quot;&gt;&amp;co" in _text(html)


def _study_copy(folders, tmp_path, p_field3):
    run = tmp_path / "study"
    shutil.copytree(folders["study"], run)
    agg = pd.read_csv(run / "aggregate.csv")
    agg["p_field3"] = p_field3(agg)
    agg.to_csv(run / "aggregate.csv", index=False)
    return report_html(run)


def test_saturated_probability_is_said_not_drawn(folders, tmp_path):
    html = _study_copy(folders, tmp_path, lambda a: np.ones(len(a)))
    assert "P(field 3) = 100 % in every case shown: nothing varies" in _text(html)
    assert "P(field 3) against speed" not in html


def test_varying_probability_is_drawn(folders, tmp_path):
    html = _study_copy(folders, tmp_path, lambda a: np.linspace(0.0, 1.0, len(a)))
    assert "P(field 3) against speed, 95 % Wilson intervals" in html
    assert "P(field 3) = 100 % in every case shown" not in html


def test_study_report_shows_distributions_per_vehicle_and_speed(folders):
    html = (folders["study"] / "report.html").read_text()
    text = _text(html)
    rows = pd.read_csv(folders["study"] / "rows.csv")
    for name in ("largest D(%) of the crossing", "airborne length, both axles"):
        assert f"{name} per vehicle and speed" in html or f"{name} = " in text
    for v in rows["vehicle"].unique():
        assert v in text


def test_wilson_interval_closed_forms_and_the_study_tables(folders):
    z = 1.959963984540054
    n = np.array([1, 4, 50])
    lo, hi = wilson(n, n)                        # k = n: lower bound n / (n + z^2)
    np.testing.assert_allclose(lo, n / (n + z * z), rtol=1e-12)   # exact in floating point
    lo0, hi0 = wilson(0 * n, n)                  # k = 0: upper bound z^2 / (n + z^2)
    np.testing.assert_allclose(hi0, z * z / (n + z * z), rtol=1e-12)
    np.testing.assert_allclose(lo0, 0.0, atol=1e-15)           # zero up to rounding
    agg = pd.read_csv(folders["study"] / "aggregate.csv")   # the study's own implementation
    lo, hi = wilson(agg["k_field3"], agg["n_crossings"])
    np.testing.assert_allclose(lo, agg["p_field3_low"], atol=1e-6)   # CSV keeps 6 digits
    np.testing.assert_allclose(hi, agg["p_field3_high"], atol=1e-6)


@pytest.mark.parametrize("value,text", [(float("nan"), "–"), (float("inf"), "–"), (None, "–"),
                                        (97.35187, "97.4"), (0.000787, "0.000787"),
                                        (26709.06, "2.67e+04"), (3, "3"), (True, "yes")],
                         ids=["nan", "inf", "none", "percent", "small", "large", "int", "bool"])
def test_numbers_for_people_never_print_nan(value, text):
    assert fmt(value) == text


def test_cli_report_errors_are_one_line_and_exit_2(folders, tmp_path, capsys):
    cases = [
        (["report", str(tmp_path / "missing")], "no such results folder"),
        (["report", str(folders["crossing"]), str(folders["truck"])], "needs --out"),
        (["report", str(folders["crossing"]), "--out", str(tmp_path)], "is a folder"),
        (["report", str(folders["crossing"]), "--out", str(tmp_path / "no" / "r.html")],
         "does not exist"),
        (["report", str(tmp_path)], "not a complete bumpsim results folder"),
    ]
    for argv, message in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not list(tmp_path.glob("*.html"))


def test_cli_report_default_and_explicit_output(folders, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(folders["crossing"], run)
    (run / "report.html").unlink()
    assert main(["report", str(run)]) == 0
    assert (run / "report.html").is_file()
    out = tmp_path / "mine.html"
    assert main(["report", str(run), "--title", "Bump on Via Roma", "--out", str(out)]) == 0
    assert "<title>Bump on Via Roma</title>" in out.read_text()
    assert str(out) in capsys.readouterr().err


def test_write_report_api_returns_the_path(folders, tmp_path):
    out = write_report([folders["crossing"], folders["study"]], tmp_path / "mixed.html")
    html = out.read_text()
    assert out == tmp_path / "mixed.html"
    assert "Crossing" in html and "Study" in html


def test_design_report_names_the_same_bump_under_two_names(folders):
    # it-30 is the paper's trapezoid (1.20 m, 7 cm, flat top a third): identical rows
    text = _text((folders["design"] / "report.html").read_text())
    assert "paper and it-30 give identical results" in text
    assert "it-50 and" not in text


def test_fleet_report_states_the_traffic_shares_of_its_tables(folders):
    # `bumpsim study FLEET.toml --report` (the fixture) once failed: a fleet folder was not a
    # report kind. The verdict gives the whole traffic's shares of traffic.csv, in per cent
    # with their intervals, and the crossings a day; every class and speed band is named.
    from bumpsim.reports.fleet import count
    folder = folders["fleet"]
    from html import unescape
    text = unescape(re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", _text(
        (folder / "report.html").read_text()))))
    traffic = pd.read_csv(folder / "traffic.csv").rename(columns=lambda c: c.split(" [")[0])
    a = traffic[traffic["group"] == "all traffic"].iloc[0]
    for crit, name in (("field3", "field 3"), ("liftoff", "lift-off")):
        words = (f"{fmt(100 * a[f'p_{crit}'])} % of the crossings with {name} (95 %: "
                 f"{fmt(100 * a[f'p_{crit}_low'])}-{fmt(100 * a[f'p_{crit}_high'])} %), about "
                 f"{count(a[f'{crit}_per_day'])} a day")
        assert words in text
    for v in ("passenger-car", "heavy-truck"):
        assert f"class {v}" in text
    for label in pd.read_csv(folder / "bands.csv")["band_label"]:
        assert label in text
    assert "5,000 vehicles per day" in text and "quantiles 50 %, 85 % of each class's law" in text
    assert "normal, 85th percentile 30 km/h, standard deviation 5 km/h, within 5-150 km/h" in text
    # the verdict's colour follows the whole traffic's field-3 share against 1 %
    html = (folder / "report.html").read_text()
    level = "bad" if a["p_field3"] > 0.01 else ("warn" if a["p_field3_high"] > 0.01
                                                or a["p_liftoff"] > 0.01 else "ok")
    assert f'class="verdict {level}"' in html
    assert html.count('<div class="fig">') == 5      # 2 classes, 2 bands, 1 distribution


@pytest.mark.parametrize("contributions, words", [
    ([0.0, 0.2, 0.3, 0.5], "The fastest 15 % of the traffic (speed bands 85-95 %, 95-100 %) "
                           "carry 80 % of the field-3 crossings."),
    ([0.1, 0.1, 0.1, 0.7], "The fastest 5 % of the traffic (speed band 95-100 %) carries "
                           "70 % of the field-3 crossings."),
    ([0.5, 0.35, 0.1, 0.05], ""),           # the risk is not with the fast: nothing said
    ([0.0, 0.0, 0.0, 0.0], "")], ids=["two-bands", "one-band", "slow", "none"])
def test_fleet_verdict_names_the_fastest_bands_that_carry_most_field3(contributions, words):
    from bumpsim.reports.fleet import _fastest
    bands = pd.DataFrame({"band": [0, 1, 2, 3],
                          "band_label": ["0-50 %", "50-85 %", "85-95 %", "95-100 %"],
                          "traffic_share": [0.5, 0.35, 0.1, 0.05],
                          "contribution_field3": contributions})
    assert _fastest(bands) == (" " + words if words else "")


def test_count_words_for_people():
    from bumpsim.reports.fleet import count
    assert [count(v) for v in (1190.8, 100.0, 99.5, 3.0, float("nan"))] == [
        "1,191", "100", "99.5", "3", "–"]


def test_fleet_verdict_names_no_most_exposed_class_when_none_is_exposed():
    from bumpsim.reports.fleet import _verdict
    traffic = pd.DataFrame({"_sc": ["none, sine"] * 3,
                            "group": ["all traffic", "passenger-car", "heavy-truck"],
                            **{f"p_{c}{s}": [0.0, 0.0, 0.0] for c in ("field3", "liftoff")
                               for s in ("", "_low")},
                            **{f"p_{c}_high": [0.0234, 0.04, 0.05] for c in ("field3", "liftoff")}})
    bands = pd.DataFrame({"_sc": ["none, sine"] * 2, "band": [0, 1],
                          "band_label": ["0-50 %", "50-100 %"], "traffic_share": [0.5, 0.5],
                          "contribution_field3": [0.0, 0.0]})
    (line,) = _verdict(traffic, bands)
    assert line == ("none, sine: 0 % of the crossings with field 3 (95 %: 0-2.34 %); 0 % of the "
                    "crossings with lift-off (95 %: 0-2.34 %).")
    traffic.loc[2, "p_field3"] = 0.2
    assert "The most exposed class is heavy-truck (20.0 % in field 3)." in _verdict(traffic,
                                                                                   bands)[0]


def test_fleet_report_leaves_a_speed_band_without_traffic_out_of_its_figures(folders, tmp_path):
    # speed bands in km/h can hold no vehicle of the traffic: their shares are undefined
    # (empty cells in bands.csv) and a figure would offer them to the hover as NaN
    run = tmp_path / "fleet"
    shutil.copytree(folders["fleet"], run)
    bands = pd.read_csv(run / "bands.csv")
    empty = bands.iloc[[-1]].copy()
    empty.iloc[0, 2] = len(bands)                       # band [-]
    empty["band_label"] = ">= 120 km/h"
    for c in empty.columns[4:]:
        empty[c] = 0.0 if ("share" in c or "contribution" in c or "per_day" in c
                           or c.startswith("n_")) else np.nan
    pd.concat([bands, empty]).to_csv(run / "bands.csv", index=False)
    html = report_html(run)
    text = _text(html)
    assert "Left out of the figures, no vehicle of the traffic at those speeds" in text
    assert "&gt;= 120 km/h" in text
    assert not re.search(r"\b(nan|NaN|inf|None)\b", re.sub(r"<[^>]+>", " ", text))
