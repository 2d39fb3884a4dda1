"""Tests of the paper's study (bumpsim.paper, ``bumpsim paper``, the paper figures).

The command is run once, in-process, on a reduced grid (2 vehicles x 35 and 60 km/h x 2 roughness
levels x 2 realisations) so that the suite stays fast; the full grid is checked by construction
(:func:`case_grid`) without running it.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

import bumpsim
from bumpsim import paper
from bumpsim.cli import main
from bumpsim.paper import (RESULT_COLUMNS, SEGMENT_COLUMNS, SPREAD_COLUMNS, Case, case_grid,
                           evaluate_claims, field_crosstab, paper_road)

N_SEGMENTS = 15     # 6.0 m / 0.40 m (paper section 6.1)
SPEEDS = (35.0, 60.0)
REALISATIONS = 2


# ----------------------------------------------------------------------------- the grid
def test_case_grid_is_the_papers_twelve_cases():
    cases = case_grid()
    assert len(cases) == 12
    assert len({c.name for c in cases}) == 12
    assert {c.vehicle for c in cases} == {"passenger-car", "heavy-truck"}
    assert sorted({c.speed_kmh for c in cases}) == [35.0, 60.0, 100.0]
    assert {c.roughness for c in cases} == {"very-good-principal", "average-principal"}
    c = Case("heavy-truck", 60.0, "average-principal")
    assert c.name == "heavy-truck_60kmh_average-principal"
    assert c.speed == pytest.approx(60.0 / 3.6, rel=1e-15)


@pytest.mark.parametrize("kw", [{"vehicles": ["bus"]}, {"roughness": ["bumpy"]},
                                {"speeds_kmh": [0.0]}, {"speeds_kmh": [float("nan")]}],
                         ids=["vehicle", "roughness", "zero-speed", "nan-speed"])
def test_case_grid_refuses_bad_names(kw):
    with pytest.raises(bumpsim.InputError):
        case_grid(**kw)


def test_roughness_levels_are_the_papers():
    # paper section 5: G(Omega0) = 5e-6/4pi and 50e-6/4pi two-sided per rad/m, i.e. one-sided
    # S(n0) = 5e-6 and 50e-6 m^3 per cycle/m at n0 = 1/(2 pi) cycles/m (SPEC 7)
    from bumpsim.road import spectrum
    n0 = 1.0 / (2.0 * math.pi)
    assert paper.ROUGHNESS == ("very-good-principal", "average-principal")
    assert float(spectrum("very-good-principal").psd(n0)) == pytest.approx(5e-6, rel=1e-9)
    assert float(spectrum("average-principal").psd(n0)) == pytest.approx(50e-6, rel=1e-9)


def test_paper_road_has_the_trapezoid_at_100_m():
    from bumpsim.road import roughness_profile
    road = paper_road("very-good-principal", 3)
    rough = roughness_profile("very-good-principal", 3, paper.ROAD_LENGTH, paper.ROAD_DX)
    assert road.start == 0.0 and road.end == pytest.approx(200.0)
    assert road.obstacle_start == pytest.approx(100.0)
    assert np.all(np.diff(road.x) > 1e-9)          # writable as a CSV of increasing x_m
    bump = road.elevation(road.x) - rough.elevation(road.x)
    # trapezoid 1.20 m / 0.40 m top / 0.07 m: zero outside, 0.07 m on the top, 0.035 m mid-ramp
    x = road.x
    assert np.abs(bump[(x < 100.0) | (x > 101.2)]).max() < 1e-12
    top = road.elevation([100.45, 100.6, 100.75]) - rough.elevation([100.45, 100.6, 100.75])
    np.testing.assert_allclose(top, 0.07, atol=1e-12)
    mid = road.elevation([100.2, 101.0]) - rough.elevation([100.2, 101.0])
    np.testing.assert_allclose(mid, 0.035, atol=1e-12)


def test_roughness_levels_share_the_seed():
    # common random numbers: the average road of a seed is the very good one times sqrt(10)
    vg, av = paper_road("very-good-principal", 5), paper_road("average-principal", 5)
    h = vg.obstacles[0].height_at(vg.x)
    np.testing.assert_allclose(av.z - h, math.sqrt(10.0) * (vg.z - h), atol=1e-12)


# ----------------------------------------------------------------------------- the command
@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "run"
    argv = ["paper", "--out", str(out), "--realisations", str(REALISATIONS), "--seed", "4",
            "--no-progress", "--speeds", *map(str, SPEEDS)]
    assert main(argv) == 0
    return out


@pytest.fixture(scope="module")
def tables(run_dir):
    return {name: pd.read_csv(run_dir / f"{name}.csv") for name in
            ("results", "spread", "realisations", "segments")}


def _cases():
    return case_grid(speeds_kmh=SPEEDS)


def test_command_writes_the_promised_files(run_dir):
    seeds = [4, 5]
    for r in paper.ROUGHNESS:
        for k in seeds:
            assert (run_dir / "roads" / f"{r}_seed{k}.csv").is_file()
    assert len(list((run_dir / "roads").iterdir())) == 2 * len(seeds)
    for c in _cases():
        d = run_dir / "cases" / c.name
        assert (d / "timeseries.csv").is_file() and (d / "summary.json").is_file()
    for name in ("results.csv", "results.md", "spread.csv", "spread.md", "realisations.csv",
                 "segments.csv", "crosstab.csv", "claims.json", "validation_tables.md",
                 "study.json"):
        assert (run_dir / name).is_file(), name
    manifest = json.loads((run_dir / "study.json").read_text())
    assert manifest["seeds"] == seeds
    assert manifest["obstacle"]["start_m"] == 100.0
    assert sorted(manifest["cases"]) == sorted(c.name for c in _cases())
    for f in manifest["figures"]:
        assert (run_dir / f).is_file() and (run_dir / f).stat().st_size > 5000


def test_results_table_columns_and_segment_counts(tables):
    res = tables["results"]
    assert list(res.columns) == RESULT_COLUMNS
    assert len(res) == len(_cases()) * 2
    assert set(res.seed) == {4}
    np.testing.assert_array_equal(res.n_field1 + res.n_field2 + res.n_field3, N_SEGMENTS)
    assert (res.n_liftoffs_bump <= res.n_liftoffs).all()
    assert (res.airborne_length_bump_m <= res.airborne_length_m + 1e-9).all()
    # a lift-off means a zero force somewhere, and the other way round
    assert ((res.n_liftoffs > 0) == (res.min_force_N == 0.0)).all()
    assert (res.max_force_N > res.static_load_N).all()
    assert list(tables["segments"].columns) == SEGMENT_COLUMNS
    assert list(tables["spread"].columns) == SPREAD_COLUMNS


def test_results_table_agrees_with_each_cases_summary(run_dir, tables):
    res = tables["results"]
    for c in _cases():
        s = json.loads((run_dir / "cases" / c.name / "summary.json").read_text())
        assert s["obstacle_start_m"] == 100.0 and s["seed"] == 4
        for axle in ("front", "rear"):
            row = res[(res.case == c.name) & (res.axle == axle)].iloc[0]
            lo = [r for r in s["liftoffs"] if r["axle"] == axle]
            seg = [r for r in s["deficit"]["segments"] if r["axle"] == axle]
            assert row.n_liftoffs == len(lo)
            assert row.airborne_length_m == pytest.approx(sum(r["length_m"] for r in lo),
                                                          rel=1e-5, abs=1e-9)
            assert row.max_D_percent == pytest.approx(max(r["D_percent"] for r in seg),
                                                      rel=1e-5)
            for f in (1, 2, 3):
                assert row[f"n_field{f}"] == sum(r["field"] == f for r in seg)
            assert row.min_force_N == pytest.approx(s["force_N"][axle]["min"], rel=1e-5,
                                                    abs=1e-6)
            assert row.max_force_N == pytest.approx(s["force_N"][axle]["max"], rel=1e-5)


def test_segments_left_road_agrees_with_the_liftoffs(run_dir, tables):
    seg = tables["segments"]
    seg = seg[seg.seed == 4]
    for c in _cases():
        s = json.loads((run_dir / "cases" / c.name / "summary.json").read_text())
        for axle in ("front", "rear"):
            lo = [(r["x_start_m"], r["x_end_m"]) for r in s["liftoffs"] if r["axle"] == axle]
            rows = seg[(seg.case == c.name) & (seg.axle == axle)]
            assert len(rows) == N_SEGMENTS
            for r in rows.itertuples():
                air = sum(max(0.0, min(b, r.x_end_m) - max(a, r.x_start_m)) for a, b in lo)
                assert r.airborne_m == pytest.approx(air, abs=1e-6)
                assert r.left_road == (air > 0)
                if r.airborne_m > 0.0:
                    # airborne over a part of the segment: D* = Fst there, so D >= its share
                    assert r.D_percent >= 100 * r.airborne_m / 0.40 - 1e-3


def test_rerun_from_the_written_road_reproduces_the_case(run_dir, tmp_path):
    c = Case("passenger-car", 60.0, "average-principal")
    out = tmp_path / "rerun"
    road = run_dir / "roads" / "average-principal_seed4.csv"
    assert main(["simulate", "--vehicle", c.vehicle, "--speed", "60", "--profile", str(road),
                 "--obstacle-start", "100", "--no-plots", "--out", str(out)]) == 0
    a = json.loads((out / "summary.json").read_text())
    b = json.loads((run_dir / "cases" / c.name / "summary.json").read_text())
    assert len(a["liftoffs"]) == len(b["liftoffs"])
    for ra, rb in zip(a["liftoffs"], b["liftoffs"]):
        assert ra["x_start_m"] == pytest.approx(rb["x_start_m"], abs=1e-9)
    np.testing.assert_allclose([s["D_percent"] for s in a["deficit"]["segments"]],
                               [s["D_percent"] for s in b["deficit"]["segments"]], atol=1e-9)


def test_spread_table(tables):
    sp, allr, res = tables["spread"], tables["realisations"], tables["results"]
    assert len(sp) == len(_cases()) * 2
    assert (sp.n_realisations == REALISATIONS).all()
    assert (sp.max_D_p05 <= sp.max_D_median + 1e-9).all()
    assert (sp.max_D_median <= sp.max_D_p95 + 1e-9).all()
    assert (sp.n_liftoffs_p05 <= sp.n_liftoffs_p95).all()
    m = sp.merge(res, on=["case", "axle"])
    np.testing.assert_allclose(m.max_D_single, m.max_D_percent, rtol=1e-5)
    np.testing.assert_array_equal(m.n_liftoffs_single, m.n_liftoffs)
    # the median of two realisations is their mean
    g = allr.groupby(["case", "axle"]).max_D_percent.mean().rename("mean").reset_index()
    m = sp.merge(g, on=["case", "axle"])
    np.testing.assert_allclose(m.max_D_median, m["mean"], rtol=1e-5)


def test_common_road_for_every_vehicle_and_speed(run_dir):
    # the same road file is named by every case of a roughness level
    for c in _cases():
        s = json.loads((run_dir / "cases" / c.name / "summary.json").read_text())
        assert s["profile"] == f"roads/{c.roughness}_seed4.csv"
        assert f"--profile roads/{c.roughness}_seed4.csv" in s["rerun"]


def test_crosstab_counts_every_segment(run_dir, tables):
    seg = tables["segments"]
    assert len(seg) == len(_cases()) * REALISATIONS * 2 * N_SEGMENTS
    ct = pd.read_csv(run_dir / "crosstab.csv", index_col="field")
    assert list(ct.index) == [1, 2, 3]
    assert ct.total.sum() == len(seg)
    for f in (1, 2, 3):
        s = seg[seg.field == f]
        assert ct.loc[f, "left_road"] == int(s.left_road.sum())
        assert ct.loc[f, "stayed_on_road"] == int((~s.left_road).sum())
    # a tyre airborne over part of a segment cannot leave D under 20 % there only if it flew
    # less than 8 cm of the 40 cm: check the field-1 segments that left the road
    s1 = seg[(seg.field == 1) & seg.left_road]
    assert (s1.airborne_m < 0.2 * 0.40 + 1e-6).all()


def test_claims_written_with_verdicts(run_dir):
    claims = json.loads((run_dir / "claims.json").read_text())
    assert len(claims) == 5
    for c in claims:
        assert c["verdict"] in {"confirmed", "partly confirmed", "not confirmed"}
        assert c["evidence"] and c["source"].startswith("section")
    md = (run_dir / "validation_tables.md").read_text()
    for c in claims:
        assert c["claim"] in md and f"**{c['verdict']}**" in md


# ----------------------------------------------------------------------------- verdict logic
def _rows(metric_fn, vehicles=("passenger-car", "heavy-truck"), speeds=(35.0, 60.0, 100.0),
          levels=("very-good-principal", "average-principal"), seeds=range(4)):
    rows = []
    for v in vehicles:
        for s in speeds:
            for r in levels:
                for k in seeds:
                    for axle in ("front", "rear"):
                        base = {"vehicle": v, "speed_kmh": s, "roughness": r, "seed": k,
                                "axle": axle}
                        rows.append(base | metric_fn(base))
    return pd.DataFrame(rows)


def _metrics(b):
    rough = 3.0 if b["roughness"] == "average-principal" else 1.0
    car = 1.5 if b["vehicle"] == "passenger-car" else 1.0
    return {"dlc_rough": 0.05 * rough * car, "dlc_bump": 0.3 * b["speed_kmh"] * rough,
            "tyre_rms_rough_m": 1e-3 * car, "airborne_length_m": car,
            "n_field3": int(b["speed_kmh"] // 30), "n_liftoffs_bump": int(b["speed_kmh"] // 30),
            "airborne_length_bump_m": b["speed_kmh"] / 100}


def _segments(D, left):
    return pd.DataFrame({"D_percent": D, "left_road": left,
                         "field": np.where(np.asarray(D) < 20, 1,
                                           np.where(np.asarray(D) > 60, 3, 2))})


def test_verdicts_follow_the_numbers():
    seg = _segments([5.0, 10.0, 80.0, 95.0], [False, False, True, True])
    claims = {c["claim"]: c for c in evaluate_claims(_rows(_metrics), seg)}
    assert all(c["verdict"] == "confirmed" for c in claims.values()), claims
    # reversing the roughness effect turns the first claim round
    def flipped(b):
        m = _metrics(b)
        m["dlc_rough"] = 0.05 / (3.0 if b["roughness"] == "average-principal" else 1.0)
        m["dlc_bump"] = 1.0 / (3.0 if b["roughness"] == "average-principal" else 1.0)
        return m
    c = {c["claim"]: c for c in evaluate_claims(_rows(flipped), seg)}
    assert c["Rougher roads give more irregular contact forces"]["verdict"] == "not confirmed"
    # D >= 20 without separation in half the stayed-on segments; D > 60 on the road once in 2
    seg2 = _segments([5.0, 30.0, 70.0, 95.0], [False, False, False, True])
    c = {c["claim"]: c for c in evaluate_claims(_rows(_metrics), seg2)}
    assert c["Without separation D stays under 20 %"]["verdict"] == "not confirmed"
    assert c["Without separation D stays under 20 %"]["numbers"]["max_D"] == 70.0
    assert c["Above 60 % the tyre really leaves the road"]["numbers"]["frac_left"] == 0.5


def test_field_crosstab_fills_empty_fields():
    ct = field_crosstab(_segments([5.0, 10.0], [False, False]))
    assert list(ct.index) == [1, 2, 3]
    assert ct.loc[1, "stayed_on_road"] == 2 and ct.loc[3, "total"] == 0


# ----------------------------------------------------------------------------- figures
@pytest.fixture(scope="module")
def crossing():
    road = paper_road("very-good-principal", 1)
    return bumpsim.simulate(bumpsim.vehicle_preset("passenger-car"), road, 60 / 3.6)


def test_deficit_beside_force_plot_artists(crossing):
    from bumpsim.plotting import paper_deficit_force_plot
    fig, d = paper_deficit_force_plot(crossing, "front", x_b=100.0)
    seg = paper.segment_metrics(crossing, 100.0)
    front = seg[seg.axle == "front"]
    assert len(d["bars"]) == N_SEGMENTS
    np.testing.assert_allclose([b.get_height() for b in d["bars"]], front.D_percent)
    assert len(d["airborne_marks"]) == int(front.left_road.sum()) > 0
    n_lo = int((crossing.liftoffs.axle == "front").sum())
    assert len(d["spans"]) == 2 * n_lo                # shaded in both panels
    ax_force, ax_d = fig.axes[:2]
    assert "[N]" in ax_force.get_ylabel() and "[%]" in ax_d.get_ylabel()
    assert "[m]" in ax_d.get_xlabel()
    x, y = d["force"].get_data()
    assert x.min() >= -1.0 - 0.1 and x.max() <= 7.0 + 0.1   # distance from the bump [m]
    assert y.min() == 0.0                                    # the tyre leaves the road


def test_comparison_plot_artists(crossing):
    from bumpsim.plotting import paper_comparison_plot
    fig, d = paper_comparison_plot([(crossing, "front", "front"), (crossing, "rear", "rear")],
                                   x_b=100.0, normalise=True)
    assert [ln.get_label() for ln in d["force"]] == ["front", "rear"]
    assert len(d["wheel"]) == len(d["road"]) == 2
    ax0, ax1 = fig.axes[:2]
    assert "[-]" in ax0.get_ylabel() and "[m]" in ax1.get_ylabel() and "[m]" in ax1.get_xlabel()
    # normalised: the static line at 1 and the force over its static load
    y = d["force"][0].get_ydata()
    assert d["static"][0].get_ydata()[0] == 1.0 and 2.0 < y.max() < 10.0


def test_study_figures_drawn(run_dir):
    names = {p.name for p in (run_dir / "figures").iterdir()}
    assert {"fig05_truck_front_60kmh_roughness.png", "fig07_truck_vs_car_front_60kmh.png",
            "fig08_truck_front_vs_rear_60kmh.png", "fig09_truck_front_speeds.png",
            "fig11_deficit_vs_distance.png", "fig11b_deficit_spread_60kmh.png",
            "fig12_deficit_beside_force.png"} <= names


# ----------------------------------------------------------------------------- bad input
def _run(argv):
    """``main(argv)``, with argparse's usage errors (SystemExit) turned into the status."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code
@pytest.mark.parametrize("extra", [["--realisations", "0"], ["--realisations", "two"],
                                   ["--seed", "-1"], ["--dt", "-1e-4"], ["--dt", "0.5"],
                                   ["--speeds", "0"], ["--vehicles", "bus"]],
                         ids=["zero-realisations", "word-realisations", "negative-seed",
                              "negative-dt", "huge-dt", "zero-speed", "unknown-vehicle"])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, extra):
    out = tmp_path / "out"
    code = _run(["paper", "--out", str(out), "--no-progress", *extra])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (out / "study.json").exists()


def test_output_path_that_is_a_file(tmp_path, capsys):
    f = tmp_path / "taken"
    f.write_text("x")
    assert _run(["paper", "--out", str(f), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "not a folder" in err
