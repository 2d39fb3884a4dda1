"""The resource guard for studies on the exact metrics-only path (``method = "exact"``).

Oracles: a closed form (the pieces of a crossing: every distinct tyre offset passes a road
sample every ``road.dx`` over the road travelled), the pieces the exact model actually builds
for the same crossing, and properties (pieces do not depend on the speed; crossings that keep
their time series run on the grid and are counted in steps)."""
from __future__ import annotations

import importlib

import numpy as np
import pytest

from bumpsim import guard
from bumpsim.studies import study_from_dict, study_road
from bumpsim.studies import crossing as study_crossing

exact = importlib.import_module("bumpsim.integrators.exact")

BASE = {"vehicles": ["passenger-car", "heavy-truck", "passenger-car-full"],
        "speeds_kmh": [30, 60, 90], "roughness": ["very-good-principal"], "realisations": 4,
        "road": {"length": 120.0, "obstacle_at": 60.0}, "method": "exact"}


def test_exact_study_counts_pieces_by_the_closed_form():
    study = study_from_dict(BASE)
    est = guard.study_estimate(study)
    want = 0.0
    for v in study.vehicles:
        s = v.system()
        offsets = {round(t.offset, 9) for t in s.tyres}
        # half cars: front and rear; the full car's left and right wheels share their offsets
        assert len(offsets) == 2
        want += len(offsets) * (study.road_length - s.wheelbase) / study.road_dx * 3 * 4
    assert est.step_word == "pieces"
    assert est.steps == pytest.approx(want, rel=1e-12)
    assert "pieces" in est.describe()


@pytest.mark.parametrize("vehicle", ["passenger-car", "heavy-truck", "passenger-car-full"],
                         ids=["car", "truck", "full-car"])
def test_exact_pieces_match_those_the_model_builds(vehicle):
    study = study_from_dict({**BASE, "vehicles": [vehicle], "realisations": 1})
    v = study.vehicles[0]
    road, x_b, _ = study_road(study, study.roughness[0], 0, 0,
                              two_track=callable(getattr(v, "tyre_roads", None)))
    study_crossing.crossing_rows(v, road, 60 / 3.6, dt=1e-4, obstacle_start=x_b,
                                 method="exact")
    su = next(s for s in reversed(study_crossing._SETUPS.values()) if s.vehicle is v)
    model = exact.ExactModel.of(su.system)
    rp = exact._road_pieces(model, su.roads, su.x0, su.profile.end, su.edges)
    # the model's pieces also end at the D(%) segment edges (16 per tyre offset) and where a
    # tyre passes an obstacle's own breakpoints: within 1 % of the estimate
    assert rp.hx.size == pytest.approx(guard.exact_pieces(su.system, study.road_length,
                                                          study.road_dx), rel=0.01)


def test_exact_study_is_estimated_faster_than_newmark_at_the_same_accuracy():
    ex = guard.study_estimate(study_from_dict(BASE), workers=2)
    nm = guard.study_estimate(study_from_dict({**BASE, "method": "newmark", "dt": 1e-4}),
                              workers=2)
    assert ex.seconds < nm.seconds
    # the full car's pieces cost more than the half car's (more coordinates and tyres)
    from bumpsim.fullcar import full_car_preset
    assert guard.exact_piece_factor(full_car_preset("passenger-car-full").system()) > 2.0
    assert guard.exact_piece_factor(None) == 1.0


def test_kept_time_series_run_on_the_grid_and_count_as_steps():
    # keep_timeseries = "all": every crossing runs simulate(method="exact") on the grid
    kept = guard.study_estimate(study_from_dict({**BASE, "keep_timeseries": "all"}))
    grid = guard.study_estimate(study_from_dict({**BASE, "method": "newmark",
                                                 "keep_timeseries": "all"}))
    assert kept.step_word == "steps"
    assert kept.steps == pytest.approx(grid.steps, rel=1e-12)
    # "first": the first realisation on the grid, the other three on pieces
    first = guard.study_estimate(study_from_dict({**BASE, "keep_timeseries": "first"}))
    pieces = guard.study_estimate(study_from_dict(BASE)).steps
    assert first.steps == pytest.approx(0.25 * grid.steps + 0.75 * pieces, rel=1e-12)
    assert np.isfinite(first.seconds) and first.seconds > 0


def test_an_exact_speed_search_is_estimated_in_pieces_at_every_point(capsys):
    import json

    from bumpsim.cli import main
    study = study_from_dict({"vehicles": ["passenger-car"], "speeds_kmh": [10.0],
                             "realisations": 5, "method": "exact",
                             "road": {"length": 120.0, "obstacle_at": 60.0}})
    est = guard.search_estimate(study, min_kmh=10.0, max_kmh=120.0, scan_step_kmh=10.0,
                                tolerance_kmh=0.5)
    n_points = 12 + 5                      # scan 10, 20, ..., 120; bisection 10 -> 0.3125
    per = guard.exact_pieces(study.vehicles[0].system(), 120.0, study.road_dx)
    assert est.step_word == "pieces"
    assert est.steps == pytest.approx(n_points * 5 * per, rel=1e-12)
    assert est.crossings == n_points * 5
    assert main(["critical-speed", "--vehicle", "passenger-car", "--criterion", "liftoff",
                 "--method", "exact", "--obstacle", "it-50", "--realisations", "2",
                 "--length", "40", "--obstacle-at", "15", "--max-speed", "40",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_crossings"] >= 2 and out["speed_kmh"] is not None
