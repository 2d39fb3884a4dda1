"""Full cars in studies: four rows per crossing (one per wheel), two-track roads synthesised per
realisation, every output correct for any number of rows per crossing, the CLI end to end and
its resume.

Oracles: a closed form (``full_car(half)`` on identical tracks: each wheel carries half its
axle's load, SPEC-vehicles V1, so its rows equal the half car's per axle), a physical property
(independent left and right tracks give different wheel histories; the left track is the
one-track road of the same seed), and identity of resumed rows."""
from __future__ import annotations

import copy
import re
import json

import numpy as np
import pandas as pd
import pytest

import bumpsim
from bumpsim.cli import main
from bumpsim.errors import InputError
from bumpsim.studies import aggregate, run_study, study_from_dict, study_road
from bumpsim.studies.run import read_rows, rows_equal

HALF = bumpsim.vehicle_preset("passenger-car")
FULL = bumpsim.full_car(HALF, Tf=1.50, Tr=1.50, Jx=400.0, name="car-full")

BASE = {
    "speeds_kmh": [30, 50],
    "roughness": ["none"],
    "realisations": 1,
    "seed": 3,
    "dt": 1e-3,
    "road": {"length": 30.0, "obstacle_at": 12.0},
}


def spec(**changes):
    d = copy.deepcopy(BASE)
    d.update(changes)
    return d


@pytest.fixture(scope="module")
def flat_rows(tmp_path_factory):
    """The half car and full_car(half) on the same flat road with the paper bump."""
    out = tmp_path_factory.mktemp("flat")
    study = study_from_dict(spec(vehicles=[HALF, FULL]))
    run_study(study, out, workers=1, plots=False)
    return read_rows(out)


def test_full_car_gives_one_row_per_wheel(flat_rows):
    full = flat_rows[flat_rows.vehicle == "car-full"]
    half = flat_rows[flat_rows.vehicle == "passenger-car"]
    assert full.groupby("crossing").axle.agg(tuple).tolist() == [("fl", "fr", "rl", "rr")] * 2
    assert half.groupby("crossing").axle.agg(tuple).tolist() == [("front", "rear")] * 2
    assert len(flat_rows) == 2 * 4 + 2 * 2


@pytest.mark.parametrize("column", ["static_load_N", "max_force_N", "min_force_N"],
                         ids=["static", "max-force", "min-force"])
def test_full_car_of_half_on_identical_tracks_carries_half_each_axle(flat_rows, column):
    # closed form (SPEC-vehicles V1): full_car(half) on identical tracks, per-axle force sums
    # equal the half car's forces, each wheel half of it
    full = flat_rows[flat_rows.vehicle == "car-full"].set_index(["speed_kmh", "axle"])[column]
    half = flat_rows[flat_rows.vehicle == "passenger-car"].set_index(["speed_kmh", "axle"])[
        column]
    for v in BASE["speeds_kmh"]:
        for axle, wheels in (("front", ("fl", "fr")), ("rear", ("rl", "rr"))):
            total = full[(v, wheels[0])] + full[(v, wheels[1])]
            # round-off of two 4- and 7-DOF integrations of the same motion
            assert total == pytest.approx(half[(v, axle)], rel=1e-9, abs=1e-6)


@pytest.mark.parametrize("column", ["max_D_percent", "n_field3", "n_liftoffs", "dlc"],
                         ids=["maxD", "field3", "liftoffs", "dlc"])
def test_full_car_of_half_wheel_metrics_equal_axle_metrics(flat_rows, column):
    # a ratio to the static load (D, DLC) and the counts are those of the half car's axle
    full = flat_rows[flat_rows.vehicle == "car-full"]
    half = flat_rows[flat_rows.vehicle == "passenger-car"].set_index(["speed_kmh", "axle"])
    for r in full.itertuples():
        axle = "front" if r.axle.startswith("f") else "rear"
        # the forces agree to round-off at every common instant, but the full car's history
        # also holds the switch instants of the axle's other wheel (equal to round-off, so
        # distinct nodes): the trapezoid rule of the D(%) and DLC integrals then takes one more
        # node at a contact kink, a change of O(dt^2) (here < 1e-5 of the value)
        assert getattr(r, column) == pytest.approx(half.loc[(r.speed_kmh, axle), column],
                                                   rel=1e-4, abs=1e-9)


def test_aggregate_of_a_full_car_counts_any_wheel(flat_rows):
    table = aggregate(flat_rows)
    assert len(table) == 4 and (table.n_crossings == 1).all()
    full = table[table.vehicle == "car-full"].set_index("speed_kmh")
    half = table[table.vehicle == "passenger-car"].set_index("speed_kmh")
    for c in ("p_field3", "p_liftoff", "p_field3_front", "p_field3_rear", "p_liftoff_front",
              "p_liftoff_rear", "mean_max_D_percent"):
        np.testing.assert_allclose(full[c].to_numpy(float), half[c].to_numpy(float),
                                   rtol=1e-4)   # the D(%) integral, as above


def test_two_track_road_of_a_realisation():
    study = study_from_dict(spec(vehicles=[HALF, FULL], roughness=["B"], realisations=2))
    one, x_b, seed = study_road(study, "B", 1, 0)
    two, x_b2, seed2 = study_road(study, "B", 1, 0, two_track=True)
    assert (x_b, seed) == (x_b2, seed2)
    x = np.linspace(0.5, 29.5, 581)
    # the left track is the one-track road of the same seed (bumpsim profile --two-track)
    np.testing.assert_array_equal(two.wheel_profile(0.75, "left").elevation(x),
                                  one.elevation(x))
    right = two.wheel_profile(-0.75, "right").elevation(x)
    assert np.max(np.abs(right - one.elevation(x))) > 1e-4      # an independent track
    # both see the full-width bump
    on_bump = x_b + 0.6
    assert two.wheel_profile(-0.75, "right").elevation(on_bump) > 0.05
    # another realisation is another road
    other, *_ = study_road(study, "B", 0, 0, two_track=True)
    assert not np.array_equal(other.wheel_profile(-0.75, "right").elevation(x), right)


def test_full_car_rough_study_wheels_differ(tmp_path):
    study = study_from_dict(spec(vehicles=["passenger-car-full"], roughness=["C"],
                                 speeds_kmh=[40]))
    run_study(study, tmp_path, workers=1, plots=False)
    rows = read_rows(tmp_path)
    assert list(rows.axle) == ["fl", "fr", "rl", "rr"]
    # the left and right tracks differ: so do the wheels of an axle
    assert rows.max_force_N[0] != rows.max_force_N[1]
    assert rows.dlc[2] != rows.dlc[3]


def test_full_car_with_an_enveloping_contact_is_refused():
    with pytest.raises(InputError, match=r"^contact: .*vehicles\[0\]"):
        study_from_dict(spec(vehicles=["passenger-car-full"], contact="footprint"))


STUDY = """\
name = "full-cli"
vehicles = ["passenger-car-full", "passenger-car"]
speeds_kmh = [25, 45]
roughness = ["A", "none"]
realisations = 2
seed = 5
dt = 1e-3
chunk_crossings = 4
[road]
length = 30.0
obstacle_at = 12.0
"""


def test_full_car_study_cli_end_to_end_and_resume(tmp_path, capsys):
    (tmp_path / "s.toml").write_text(STUDY)
    out = tmp_path / "out"
    argv = ["study", str(tmp_path / "s.toml"), "--out", str(out), "--workers", "1",
            "--no-progress"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    # 2 vehicles x 2 speeds x (2 + 1) roads = 12 crossings; rows 6 x 4 + 6 x 2
    assert "12 crossings" in err and "36 output rows" in err
    rows = pd.read_csv(out / "rows.csv")
    assert len(rows) == 36
    per = rows.groupby(["crossing", "vehicle"]).size().reset_index(name="n")
    assert set(per[per.vehicle == "passenger-car-full"].n) == {4}
    assert set(per[per.vehicle == "passenger-car"].n) == {2}
    assert set(rows.axle) == {"fl", "fr", "rl", "rr", "front", "rear"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_rows"] == 36 and summary["n_crossings"] == 12
    agg = pd.read_csv(out / "aggregate.csv")
    assert len(agg) == 2 * 2 * 2 and set(agg.n_crossings) == {1, 2}
    assert agg.notna().all().all()
    md = (out / "aggregate.md").read_text()
    assert md.count("| passenger-car-full |") == 4

    # resume: a lost chunk is recomputed to the same rows, the tables rewritten
    before = read_rows(out)
    chunk = sorted((out / "chunks").glob("chunk-*.parquet"))[1]
    chunk.unlink()
    (out / "summary.json").unlink()
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "1 chunk(s) run" in err
    assert rows_equal(read_rows(out), before)
    assert json.loads((out / "summary.json").read_text())["n_rows"] == 36

    # the report of the folder
    assert main(["report", str(out), "--out", str(tmp_path / "report.html")]) == 0
    html = (tmp_path / "report.html").read_text()
    assert "passenger-car-full" in html and ">nan<" not in html


def test_fleet_study_with_a_full_car(tmp_path):
    data = {"name": "fleet-full", "roughness": ["A"], "seed": 3,
            "road": {"length": 30.0, "obstacle_at": 12.0},
            "fleet": [{"vehicle": "passenger-car-full", "share": 0.5,
                       "speed": {"distribution": "p85", "v85_kmh": 30.0, "std_kmh": 4.0}},
                      {"vehicle": "passenger-car", "share": 0.5,
                       "speed": {"distribution": "p85", "v85_kmh": 30.0, "std_kmh": 4.0}}],
            "monte_carlo": {"batch_crossings": 8, "crossings": 16}}
    res = run_study(study_from_dict(data), tmp_path, workers=1, plots=False)
    assert res.complete
    rows = pd.read_csv(tmp_path / "rows.csv")
    per = rows.groupby("crossing").agg(vehicle=("vehicle", "first"), n=("axle", "size"),
                                       axles=("axle", tuple))
    assert set(per[per.vehicle == "passenger-car-full"].axles) == {("fl", "fr", "rl", "rr")}
    assert set(per[per.vehicle == "passenger-car"].n) == {2}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["n_crossings"] == 16 and summary["n_rows"] == len(rows)
    # the full car rides two independent tracks: its left and right wheels differ
    full = rows[rows.vehicle == "passenger-car-full"]
    assert (full[full.axle == "fl"].dlc.to_numpy() != full[full.axle == "fr"].dlc.to_numpy()).all()


@pytest.mark.parametrize("axle", ["any", "rear"])
def test_critical_speed_of_full_car_of_half_on_identical_tracks(axle):
    from bumpsim.studies import critical_speed
    opts = dict(criterion="liftoff", probability=0.5, roughness="none", realisations=1,
                min_speed_kmh=5.0, max_speed_kmh=45.0, scan_step_kmh=10.0, tolerance_kmh=2.0,
                road_length=30.0, obstacle_at=12.0, axle=axle)
    a = critical_speed(HALF, **opts)
    b = critical_speed(FULL, **opts)
    # the same crossings (closed form above): the same speed, the front or rear wheels
    # standing for their axle
    assert a.speed_kmh is not None and b.speed_kmh == a.speed_kmh


def test_study_over_a_cushion_car_rides_it_truck_straddles_it(tmp_path):
    # physical (SPEC-vehicles V2): the 1.70 m cushion; the car's wheels (track 1.5 m) ride
    # over it, the truck's (track 2.03 m) pass either side of it and so feel a flat road
    s = study_from_dict(spec(vehicles=["passenger-car-full", "heavy-truck-full"],
                             speeds_kmh=[30], obstacles=["cushion"]))
    run_study(s, tmp_path, workers=1, plots=False)
    rows = read_rows(tmp_path).set_index(["vehicle", "axle"])
    car, truck = rows.loc["passenger-car-full"], rows.loc["heavy-truck-full"]
    assert (car.n_field3 > 0).all() and (car.max_force_N > 1.5 * car.static_load_N).all()
    assert (truck.n_field3 == 0).all() and (truck.n_liftoffs == 0).all()
    # a flat road: the static load throughout, to round-off
    np.testing.assert_allclose(truck.max_force_N, truck.static_load_N, rtol=1e-9)
    np.testing.assert_allclose(truck.min_force_N, truck.static_load_N, rtol=1e-9)
    assert (truck.max_D_percent.abs() < 1e-6).all()


def test_obstacles_with_a_lateral_extent_in_a_study(tmp_path):
    # a bump under the left wheel line only (y = 0.75 +- 0.4 m): the full car's left wheels
    # ride it, its right wheels and the half car (on the centre line) do not
    ob = {"preset": "paper", "width": 0.8, "y": 0.75, "label": "left-bump"}
    s = study_from_dict(spec(vehicles=[HALF, FULL], speeds_kmh=[30], obstacles=[ob]))
    assert s.obstacles[0].options == {"width": 0.8, "y": 0.75}
    run_study(s, tmp_path, workers=1, plots=False)
    rows = read_rows(tmp_path).set_index(["vehicle", "axle"])
    full, half = rows.loc["car-full"], rows.loc["passenger-car"]
    assert full.loc["fl", "n_field3"] > 0 and full.loc["fr", "n_field3"] == 0
    assert (full.loc[["fr", "rr"], "max_force_N"] < full.loc[["fl", "rl"], "max_force_N"]
            .to_numpy()).all()
    # the half car on a flat road: its static loads throughout
    np.testing.assert_allclose(half.max_force_N, half.static_load_N, rtol=1e-9)
    for bad, key in (({"width": -1.0}, "obstacles[0].width"), ({"y": "left"}, "obstacles[0].y"),
                     ({"skew_deg": 89.9}, "obstacles[0]")):
        with pytest.raises(InputError, match=rf"^{re.escape(key)}"):
            study_from_dict(spec(vehicles=[FULL], obstacles=[{"preset": "paper", **bad}]))


def test_full_car_study_comfort_columns(tmp_path):
    s = study_from_dict(spec(vehicles=[HALF, FULL.replace(seat_x=0.4)], speeds_kmh=[30],
                             comfort=True))
    run_study(s, tmp_path, workers=1, plots=False)
    rows = read_rows(tmp_path).set_index(["vehicle", "axle"])
    full, half = rows.loc["car-full"], rows.loc["passenger-car"]
    # identical tracks: each wheel feels what the half car feels above its axle, the CG alike;
    # the switch nodes of the other wheel of an axle change the resampled record: 1e-5
    for w, axle in (("fl", "front"), ("fr", "front"), ("rl", "rear"), ("rr", "rear")):
        for c in ("a_w_m_s2", "vdv_m_s1_75", "a_w_cg_m_s2"):
            assert full.loc[w, c] == pytest.approx(half.loc[axle, c], rel=1e-5), (w, c)
    # the full car's seat 0.4 m ahead of the CG, the half car's at the CG (it gives no seat)
    np.testing.assert_allclose(half.a_w_seat_m_s2, half.a_w_cg_m_s2, rtol=1e-12)
    assert (full.a_w_seat_m_s2 != full.a_w_cg_m_s2).all()
    assert rows.comfort_label.notna().all()
