"""Crossings integrated in chunks (``bumpsim.stream``, ``bumpsim.output.simulate_to``): the
same tables, time series, figures and summary as the crossing held in memory, whatever the
chunking (boundaries on a switch, on a road sample, inside a lift-off)."""
import json
import math

import numpy as np
import pandas as pd
import pytest

import bumpsim
from bumpsim import guard
from bumpsim.cli import main
from bumpsim.errors import InputError
from bumpsim.metrics import obstacle_windows
from bumpsim.road import default_road
from bumpsim.stream import stream_crossing

V = 60 / 3.6


@pytest.fixture(scope="module")
def truck():
    """The heavy truck at 60 km/h over the paper's road: three lift-offs, one obstacle."""
    veh = bumpsim.vehicle_preset("heavy-truck")
    road = default_road()
    return veh, road, bumpsim.simulate(veh, road, V)


def _streamed(veh, road, speed, chunk_steps, **kw):
    parts = []
    wins = obstacle_windows(road.obstacles, None)
    res = stream_crossing(veh, road, speed, sink=parts.append, windows=wins,
                          detail=lambda w: (w.obstacle_start - 5.0, w.end + 5.0),
                          chunk_steps=chunk_steps, **kw)
    return res, pd.concat(parts, ignore_index=True), wins


def _same_summary(a, b, path=""):
    """Equal structure and values; floats to round-off (sums accumulated chunk by chunk)."""
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            _same_summary(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for k, (x, y) in enumerate(zip(a, b)):
            _same_summary(x, y, f"{path}[{k}]")
    elif isinstance(a, float):
        # round-off of sums taken in another order over ~1e5 rows
        assert a == pytest.approx(b, rel=1e-9, abs=1e-12), path
    else:
        assert a == b, path


def _check_equal(ref, res, ts, wins, bins=None):
    pd.testing.assert_frame_equal(ts, ref.timeseries, check_exact=True)
    pd.testing.assert_frame_equal(res.liftoffs, ref.liftoffs, check_exact=True)
    pd.testing.assert_frame_equal(res.deficits(wins), ref.deficits(wins), check_exact=True)
    for i in range(len(ref.tyre_names)):
        for a, b in zip(res.force_envelope(i, bins), ref.force_envelope(i, bins)):
            np.testing.assert_array_equal(a, b)
        w = wins[0]
        xlim = (w.obstacle_start - 5.0, w.end + 5.0)
        got, want = res.tyre_trace(i, xlim), ref.tyre_trace(i, xlim)
        for k in want:
            np.testing.assert_array_equal(got[k], want[k])
    _same_summary(res.summary(wins[0].obstacle_start), ref.summary(wins[0].obstacle_start))


def _liftoff_steps(ref, dt):
    lo = ref.liftoffs.iloc[0]
    return lo.t_start_s / dt, lo.t_end_s / dt


@pytest.mark.parametrize("where", ["switch-step-end", "switch-step-start", "inside-liftoff",
                                   "many-chunks"],
                         ids=["boundary-ends-the-switch-step", "boundary-starts-the-switch-step",
                              "liftoff-spans-two-chunks", "many-chunks"])
def test_streamed_crossing_equals_the_one_in_memory(truck, where):
    veh, road, ref = truck
    k0, k1 = _liftoff_steps(ref, 1e-4)
    chunk = {"switch-step-end": math.ceil(k0), "switch-step-start": math.floor(k0),
             "inside-liftoff": int(0.5 * (k0 + k1)), "many-chunks": 4999}[where]
    if where == "inside-liftoff":
        assert math.floor(k0) < chunk < math.ceil(k1) - 1    # the boundary is inside
    res, ts, wins = _streamed(veh, road, V, chunk)
    assert res.n_rows > chunk
    _check_equal(ref, res, ts, wins)


def test_boundary_on_a_road_sample():
    # 45 km/h and dt = 1e-4 s: 1.25 mm per step, a 5 cm sample every 40 steps under the front
    # tyre, which starts on a sample (x_start = 3.00 m): every chunk boundary (a multiple of
    # 40 steps) falls on a road sample under the front tyre
    veh = bumpsim.vehicle_preset("passenger-car")
    road = default_road()
    assert np.diff(road.x[:3]) == pytest.approx([0.05, 0.05]) and road.x[0] == 0.0
    speed = 45 / 3.6
    ref = bumpsim.simulate(veh, road, speed, x_start=3.0)
    res, ts, wins = _streamed(veh, road, speed, 40 * 250, x_start=3.0)
    _check_equal(ref, res, ts, wins)


def test_output_step_off_the_integration_grid(truck):
    # output every 0.35 ms: instants between nodes, sampled by Hermite interpolation
    veh, road, _ = truck
    ref = bumpsim.simulate(veh, road, V, output_dt=3.5e-4)
    res, ts, wins = _streamed(veh, road, V, 6007, output_dt=3.5e-4)
    _check_equal(ref, res, ts, wins)


def test_envelope_of_a_history_shorter_than_its_bins(truck):
    # fewer rows than twice the bins: the whole force history, as in memory
    veh, road, ref = truck
    bins = ref.t.size // 2 + 10
    res, ts, wins = _streamed(veh, road, V, 9000, envelope_bins=bins)
    assert res.force_envelope(0, bins)[0].size == ref.t.size
    _check_equal(ref, res, ts, wins, bins=bins)


def test_speed_profile_streamed():
    veh = bumpsim.vehicle_preset("passenger-car")
    road = default_road()
    prof = bumpsim.SpeedProfile.driver(70 / 3.6, 30 / 3.6, 3.0, 2.0, 100.0, 1.2,
                                       wheelbase=veh.wheelbase)
    ref = bumpsim.simulate(veh, road, prof)
    res, ts, wins = _streamed(veh, road, prof, 8000)
    _check_equal(ref, res, ts, wins)


def test_full_car_streamed():
    # four tyres, roll, the seat's comfort: the same results chunk by chunk
    from bumpsim.io import load_vehicle
    veh = load_vehicle("passenger-car-full")
    road = default_road()
    ref = bumpsim.simulate(veh, road, V)
    res, ts, wins = _streamed(veh, road, V, 7001)
    assert "seat" in res.comfort() and len(res.tyre_names) == 4
    _check_equal(ref, res, ts, wins)


def test_rows_outside_the_kept_spans_are_refused(truck):
    veh, road, _ = truck
    res, _, _ = _streamed(veh, road, V, 20000)
    with pytest.raises(InputError, match="not kept"):
        res.deficit(30.0)
    with pytest.raises(InputError, match="time series"):
        res.timeseries


def test_comfort_and_road_load_are_those_of_the_whole_run(truck):
    # physical property of the accumulation: the sums over chunks give the whole-run values
    veh, road, ref = truck
    res, _, _ = _streamed(veh, road, V, 3001)
    _same_summary(res.comfort(), ref.comfort())
    _same_summary(res.road_load(), ref.road_load())
    assert res.road_load()["front"]["airborne_fraction"] > 0     # the truck does lift off


# ---------------------------------------------------------------------------- the folder
def _cli(out, extra=()):
    return main(["simulate", "--vehicle", "heavy-truck", "--speed", "60", "--out", str(out),
                 "--no-progress", *extra])


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    """The same ``bumpsim simulate`` run held in memory and streamed in chunks of 9000 steps."""
    from bumpsim.output import crossing as oc
    from bumpsim import stream
    base = tmp_path_factory.mktemp("stream")
    assert _cli(base / "memory") == 0
    mp = pytest.MonkeyPatch()
    mp.setattr(oc, "STREAM_STEPS", 10_000)
    mp.setattr(stream, "CHUNK_STEPS", 9000)
    try:
        assert _cli(base / "streamed") == 0
    finally:
        mp.undo()
    return base / "memory", base / "streamed"


@pytest.mark.parametrize("name", ["timeseries.csv", "deficit.csv", "liftoffs.csv",
                                  "overview.png", "obstacle_1.png"],
                         ids=["timeseries", "deficit", "liftoffs", "overview", "detail"])
def test_streamed_folder_has_the_same_files(folders, name):
    memory, streamed = folders
    assert (streamed / name).read_bytes() == (memory / name).read_bytes()


def test_streamed_folder_summary(folders):
    memory, streamed = folders
    a = json.loads((streamed / "summary.json").read_text())
    b = json.loads((memory / "summary.json").read_text())
    _same_summary(a, b)
    assert not list(streamed.glob(".*.tmp"))


@pytest.mark.parametrize("bad", [["--output-dt", "0"], ["--output-dt", "nan"],
                                 ["--output-dt", "1e-15"], ["--dt", "1e-13"],
                                 ["--dt", "2e300"]],
                         ids=["output-dt-zero", "output-dt-nan", "output-dt-tiny", "dt-tiny",
                              "dt-huge"])
def test_bad_steps_of_a_streamed_run_exit_2(tmp_path, monkeypatch, capsys, bad):
    from bumpsim.output import crossing as oc
    monkeypatch.setattr(oc, "STREAM_STEPS", 10)
    assert _cli(tmp_path / "out", bad) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "error" in err.strip().splitlines()[-1] and "dt" in err.strip().splitlines()[-1]
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------------------- the guard
def test_guard_lets_a_streamed_long_crossing_through():
    # 20 km, car at 60 km/h, dt = 1e-4 s, plots: refused in memory on a 4 GB machine, accepted
    # streamed, whose estimate does not grow with the road beyond its D(%) windows
    kw = dict(plots=True, samples=20000 / 0.05, segments=2 * 15 * 39)
    held = guard.crossing_estimate(20000, V, 1e-4, 1e-3, **kw)
    streamed = guard.crossing_estimate(20000, V, 1e-4, 1e-3, streamed=True, windows=39, **kw)
    with pytest.raises(guard.ResourceError):
        guard.check(held, memory=4e9)
    assert guard.check(streamed, memory=4e9) is streamed
    assert streamed.memory < 500e6 < held.memory
    longer = guard.crossing_estimate(80000, V, 1e-4, 1e-3, streamed=True, windows=39, **kw)
    assert longer.memory == pytest.approx(streamed.memory)


# ---------------------------------------------------------------------------- the report
def test_report_reads_a_long_series_thinned(folders):
    # the report's series of a long run: bounded, every row near the obstacle, the extreme
    # forces of both axles, the first and the last row kept
    from bumpsim.reports.crossing import read_timeseries
    memory, _ = folders
    full = pd.read_csv(memory / "timeseries.csv")
    keep = [(95.0, 115.0)]
    thin = read_timeseries(memory / "timeseries.csv", keep, max_rows=1200, chunk_rows=3000)
    near = ((full.x_front_m >= 95) & (full.x_front_m <= 115)) | \
        ((full.x_rear_m >= 95) & (full.x_rear_m <= 115))
    assert len(thin) < 1200 + 2 * near.sum() < len(full)
    pd.testing.assert_frame_equal(thin[thin.time_s.isin(full.time_s[near])].reset_index(drop=True),
                                  full[near].reset_index(drop=True))
    for col in ("force_front_N", "force_rear_N"):
        assert thin[col].max() == full[col].max() and thin[col].min() == full[col].min()
    assert thin.time_s.iloc[0] == full.time_s.iloc[0]
    assert thin.time_s.iloc[-1] == full.time_s.iloc[-1]
    small = read_timeseries(memory / "timeseries.csv", keep)     # short: read whole
    pd.testing.assert_frame_equal(small, full)


def test_simulate_to_without_an_obstacle_says_why(tmp_path):
    # a measured road with no obstacle known: D(%) not computed, said in words; the rest as
    # write_crossing of the crossing held in memory
    from bumpsim.output import write_crossing
    from bumpsim.road import Profile
    road = default_road()
    bare = Profile(road.x, road.z)          # the same samples, no obstacle recorded
    veh = bumpsim.vehicle_preset("heavy-truck")
    a = bumpsim.simulate_to(tmp_path / "s", veh, bare, V, chunk_steps=11000, plots=False)
    b = write_crossing(bumpsim.simulate(veh, bare, V), tmp_path / "m", plots=False)
    assert a["deficit"]["computed"] is False and "no obstacle" in a["deficit"]["reason"]
    _same_summary(a, b)
    for name in ("timeseries.csv", "deficit.csv", "liftoffs.csv"):
        assert (tmp_path / "s" / name).read_bytes() == (tmp_path / "m" / name).read_bytes()
