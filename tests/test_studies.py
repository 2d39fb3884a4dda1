"""Studies: schema validation, per-crossing rows against the full simulator, common random
roads, executors giving identical rows, resumable storage (including SIGKILL), aggregate and
Wilson intervals, critical speed.

Studies here are tiny (30-40 m roads, dt = 1e-3 s, where accuracy does not matter: what is
checked is bookkeeping and identity of results, not the values)."""
from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

import bumpsim
from bumpsim.errors import InputError
from bumpsim.road import default_road
from bumpsim.studies import (aggregate, critical_speed, crossing_rows, finished_chunks,
                             load_study, plan_chunks, read_rows, road_seed, run_study,
                             study_from_dict, study_road, wilson_interval)
from bumpsim.studies.run import rows_equal

SMALL = {
    "vehicles": ["passenger-car", "heavy-truck"],
    "speeds_kmh": [20, 45, 70],
    "roughness": ["average-principal", "none"],
    "realisations": 3,
    "seed": 11,
    "dt": 1e-3,
    "chunk_crossings": 6,
    "road": {"length": 30.0, "obstacle_at": 12.0},
}


def small(**changes):
    d = copy.deepcopy(SMALL)
    d.update(changes)
    return d


# ----------------------------------------------------------------------------- validation
BAD = [
    ("no-vehicles", {k: v for k, v in SMALL.items() if k != "vehicles"}, "vehicles"),
    ("unknown-top", small(speed=[3]), "speed"),
    ("bad-vehicle", small(vehicles=["bicycle"]), "vehicles[0]"),
    ("missing-vehicle-file", small(vehicles=["nope.toml"]), "vehicles[0]"),
    ("speed-negative", small(speeds_kmh=[30, -5]), "speeds_kmh[1]"),
    ("speed-string", small(speeds_kmh=["fast"]), "speeds_kmh[0]"),
    ("speed-duplicate", small(speeds_kmh=[30, 30]), "speeds_kmh"),
    ("range-step", small(speeds_kmh={"start": 30, "stop": 50, "step": 0}), "speeds_kmh.step"),
    ("range-missing", small(speeds_kmh={"start": 30, "stop": 50}), "speeds_kmh.step"),
    ("range-backwards", small(speeds_kmh={"start": 50, "stop": 30, "step": 5}),
     "speeds_kmh.stop"),
    ("roughness", small(roughness=["Z9"]), "roughness[0]"),
    ("obstacle-preset", small(obstacles=["speedbump-x"]), "obstacles[0]"),
    ("obstacle-key", small(obstacles=[{"preset": "paper", "colour": "red"}]),
     "obstacles[0].colour"),
    ("obstacle-height", small(obstacles=[{"shape": "circular", "length": 3.7, "height": -1}]),
     "obstacles[0].height"),
    ("obstacle-shape-size", small(obstacles=[{"shape": "circular", "height": 0.1}]),
     "obstacles[0].length"),
    ("obstacle-too-far", small(obstacles=[{"preset": "paper", "at": 25.0}]), "obstacles[0].at"),
    ("obstacle-too-close", small(obstacles=[{"preset": "paper", "at": 2.0}]), "obstacles[0].at"),
    ("obstacle-label-twice", small(obstacles=["paper", "paper"]), "obstacles[1].label"),
    ("realisations", small(realisations=0), "realisations"),
    ("seed", small(seed=-1), "seed"),
    ("seed-float", small(seed=1.5), "seed"),
    ("dt", small(dt=0), "dt"),
    ("keep", small(keep_timeseries="some"), "keep_timeseries"),
    ("road-key", small(road={"length": 30.0, "width": 3}), "road.width"),
    ("road-length", small(road={"length": "long"}), "road.length"),
    ("deficit-thresholds", small(deficit={"thresholds": [70, 20]}), "deficit.thresholds"),
    ("chunk", small(chunk_crossings=0), "chunk_crossings"),
]


@pytest.mark.parametrize("data, key", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_validation_names_the_key(data, key):
    with pytest.raises(InputError) as exc:
        study_from_dict(data)
    assert str(exc.value).startswith(f"{key}:"), str(exc.value)


def test_vehicle_file_relative_to_study_and_changed_vehicle_changes_hash(tmp_path):
    car = bumpsim.vehicle_preset("passenger-car").to_dict()
    (tmp_path / "van.toml").write_text(
        "\n".join(f"{k} = {v!r}" if k != "name" else 'name = "van"' for k, v in car.items()))
    text = ('vehicles = ["van.toml"]\nspeeds_kmh = {start = 30, stop = 50, step = 10}\n'
            'dt = 1e-3\n[road]\nlength = 30.0\nobstacle_at = 12.0\n')
    (tmp_path / "s.toml").write_text(text)
    s1 = load_study(tmp_path / "s.toml")
    assert s1.vehicles[0].name == "van"
    assert s1.speeds_kmh == (30.0, 40.0, 50.0)        # stop included
    (tmp_path / "van.toml").write_text((tmp_path / "van.toml").read_text()
                                       .replace(f"Ks1 = {car['Ks1']!r}", "Ks1 = 60000.0"))
    assert load_study(tmp_path / "s.toml").hash != s1.hash


def test_bad_toml_is_refused_with_the_file_name(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("vehicles = [passenger-car\n")
    with pytest.raises(InputError, match="s.toml: invalid TOML"):
        load_study(p)


# ----------------------------------------------------------------------------- one crossing
@pytest.mark.parametrize("vehicle, speed_kmh, roughness, seed", [
    ("passenger-car", 35.0, "average-principal", 3),
    ("heavy-truck", 60.0, "average-principal", 4),
    ("passenger-car", 15.0, "none", 1),
], ids=["car-35-rough", "truck-60-rough", "car-15-flat"])
def test_crossing_rows_match_the_full_simulation(vehicle, speed_kmh, roughness, seed):
    veh = bumpsim.vehicle_preset(vehicle)
    road = default_road(roughness, seed=seed, length=40.0, obstacle_at=15.0)
    rows, _ = crossing_rows(veh, road, speed_kmh / 3.6, dt=1e-3, obstacle_start=15.0)
    full = bumpsim.simulate(veh, road, speed_kmh / 3.6, dt=1e-3)
    d, lo, F = full.deficit(15.0), full.liftoffs, full.forces
    assert sum(r["n_liftoffs"] for r in rows) > 0      # the cases do exercise lift-off
    for i, (row, axle) in enumerate(zip(rows, ("front", "rear"))):
        da, la = d[d.axle == axle], lo[lo.axle == axle]
        # D(%) from the same exact integral over the same nodes: equal to round-off
        assert row["max_D_percent"] == pytest.approx(da.D_percent.max(), rel=1e-12)
        assert [row[f"n_field{k}"] for k in (1, 2, 3)] == [int((da.field == k).sum())
                                                           for k in (1, 2, 3)]
        assert row["n_liftoffs"] == len(la)
        assert row["airborne_length_m"] == pytest.approx(la.length_m.sum(), abs=1e-12)
        assert row["min_force_N"] == F[:, i].min()
        assert row["max_force_N"] == F[:, i].max()
        # road-load metrics over the full resolution, from the result's own road-load table
        rl = full.road_load()[axle]
        assert row["dlc"] == pytest.approx(rl["dlc"], rel=1e-12)
        assert row["fourth_power_factor"] == pytest.approx(rl["fourth_power_factor"], rel=1e-12)
        assert row["airborne_fraction"] == pytest.approx(la.duration_s.sum() / full.t_end,
                                                         abs=1e-12)


# ----------------------------------------------------------------------------- seeds and roads
def test_road_seed_depends_on_roughness_and_realisation_only():
    assert road_seed(11, "B", 0) == road_seed(11, "B", 0)
    seeds = {road_seed(11, r, k) for r in ("B", "C") for k in range(3)}
    assert len(seeds) == 6
    assert road_seed(12, "B", 0) != road_seed(11, "B", 0)


def test_study_road_is_rebuilt_from_the_row_seed():
    s = study_from_dict(small())
    profile, x_b, seed = study_road(s, "average-principal", 2, 0)
    ref = default_road("average-principal", seed=seed, length=30.0, obstacle_at=12.0)
    assert x_b == 12.0
    np.testing.assert_array_equal(profile.x, ref.x)
    np.testing.assert_array_equal(profile.z, ref.z)


def test_chunks_cover_every_crossing_once():
    s = study_from_dict(small())
    chunks = plan_chunks(s)
    assert sum(c.n_crossings(s) for c in chunks) == s.n_crossings == 2 * 3 * (3 + 1)
    assert len({c.id for c in chunks}) == len(chunks)


# ----------------------------------------------------------------------------- executors
@pytest.fixture(scope="module")
def serial_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    res = run_study(study_from_dict(small()), out, workers=1, plots=False)
    assert res.complete and res.n_run == len(plan_chunks(study_from_dict(small())))
    return read_rows(out)


def test_serial_rows_and_common_random_roads(serial_rows):
    rows = serial_rows
    s = study_from_dict(small())
    assert len(rows) == 2 * s.n_crossings
    assert not rows.duplicated(["crossing", "axle"]).any()
    rough = rows[rows.roughness == "average-principal"]
    # one road per (roughness, realisation): the same seed for every vehicle and speed
    assert (rough.groupby("realisation")["seed"].nunique() == 1).all()
    assert rough.groupby("realisation")["seed"].first().nunique() == s.realisations
    # and different roads do give different results
    assert rough.groupby("realisation")["dlc"].first().nunique() == s.realisations


def test_process_pool_gives_identical_rows(serial_rows, tmp_path):
    run_study(study_from_dict(small()), tmp_path, workers=2, plots=False)
    assert rows_equal(read_rows(tmp_path), serial_rows)


def test_dask_gives_identical_rows(serial_rows, tmp_path):
    distributed = pytest.importorskip("distributed")
    # threads in this process: fast and reliable on loopback; the process pool test covers
    # pickling to other processes
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=":0") as cluster:
        res = run_study(study_from_dict(small()), tmp_path, scheduler=cluster.scheduler_address,
                        plots=False)
    assert res.complete
    assert rows_equal(read_rows(tmp_path), serial_rows)


# ----------------------------------------------------------------------------- storage
def test_resume_runs_only_missing_chunks(serial_rows, tmp_path):
    s = study_from_dict(small())
    run_study(s, tmp_path, workers=1, plots=False)
    chunks = sorted((tmp_path / "chunks").glob("chunk-*.parquet"))
    chunks[1].unlink()
    (tmp_path / "chunks" / ".chunk-x.parquet.123.tmp").write_text("half a chunk")
    res = run_study(s, tmp_path, workers=1, plots=False)
    assert (res.n_run, res.n_skipped) == (1, len(chunks) - 1)
    assert not list((tmp_path / "chunks").glob(".*.tmp"))
    assert rows_equal(read_rows(tmp_path), serial_rows)
    csv = pd.read_csv(tmp_path / "rows.csv")
    assert len(csv) == len(serial_rows)


def test_changed_study_is_refused(tmp_path):
    run_study(study_from_dict(small(realisations=1, roughness=["none"])), tmp_path, workers=1,
              plots=False)
    with pytest.raises(InputError, match="different study"):
        run_study(study_from_dict(small(realisations=1, roughness=["none"], seed=12)), tmp_path,
                  workers=1)
    # renaming the study is not a change of its results
    run_study(study_from_dict(small(realisations=1, roughness=["none"], name="x")), tmp_path,
              workers=1, plots=False)


def test_sigkill_then_resume_gives_the_rows_of_an_uninterrupted_run(tmp_path):
    # 16 chunks of about 30 ms each once the first lands (measured): the kill, polled every
    # 10 ms, lands between the second and the last even on a machine several times faster
    study = small(speeds_kmh=[20, 30, 40, 50], realisations=16, roughness=["average-principal"],
                  chunk_crossings=8, road={"length": 40.0, "obstacle_at": 15.0})
    toml = tmp_path / "kill.toml"
    toml.write_text(_to_toml(study))
    out = tmp_path / "out"
    n_chunks = len(plan_chunks(study_from_dict(study)))
    proc = subprocess.Popen([sys.executable, "-m", "bumpsim", "study", str(toml), "--out",
                             str(out), "--workers", "2", "--no-progress", "--no-plots"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline and len(finished_chunks(out)) < 2:
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)     # the run and its workers, at once
        proc.wait()
    done = finished_chunks(out)
    assert 2 <= len(done) < n_chunks, "the run must be killed in the middle"
    assert not (out / "rows.csv").exists()
    from bumpsim.cli import main
    assert main(["study", str(toml), "--out", str(out), "--workers", "1", "--no-progress",
                 "--no-plots"]) == 0
    ref = tmp_path / "ref"
    run_study(study_from_dict(study), ref, workers=1, plots=False)
    assert rows_equal(read_rows(out), read_rows(ref))
    pd.testing.assert_frame_equal(pd.read_csv(out / "rows.csv"), pd.read_csv(ref / "rows.csv"))


def _to_toml(d, prefix=None):
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in tables:
        lines.append(f"[{k}]")
        lines += [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


def _toml_value(v):
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def test_keep_timeseries_first(tmp_path):
    s = study_from_dict(small(keep_timeseries="first", roughness=["average-principal"],
                              vehicles=["passenger-car"], speeds_kmh=[40]))
    run_study(s, tmp_path, workers=1, plots=False)
    files = sorted((tmp_path / "timeseries").glob("*.parquet"))
    assert len(files) == 1                        # realisation 0 of the one combination
    ts = pd.read_parquet(files[0])
    from bumpsim.simulate import TIMESERIES_COLUMNS
    assert list(ts.columns) == TIMESERIES_COLUMNS


# ----------------------------------------------------------------------------- aggregate
def test_wilson_interval_textbook_values():
    # Newcombe (1998), Stat. Med. 17, Table I: 0/10 -> 0-0.2775, 5/10 -> 0.2366-0.7634
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson_interval(10, 10)[1] == 1.0


def test_aggregate_counts_a_crossing_when_either_axle_meets_the_criterion():
    rows = pd.DataFrame({
        "crossing": [0, 0, 1, 1, 2, 2], "vehicle": "v", "speed_kmh": 30.0, "roughness": "B",
        "obstacle": "paper", "realisation": [0, 0, 1, 1, 2, 2],
        "axle": ["front", "rear"] * 3,
        "n_field3": [0, 2, 0, 0, 1, 1], "n_liftoffs": [1, 0, 0, 0, 0, 0],
        "max_D_percent": [10, 70, 5, 6, 80, 90.0], "airborne_length_m": [0.2, 0, 0, 0, 0, 0]})
    t = aggregate(rows)
    assert len(t) == 1
    r = t.iloc[0]
    assert (r.n_crossings, r.k_field3, r.k_liftoff) == (3, 2, 1)
    assert r.p_field3_front == pytest.approx(1 / 3) and r.p_field3_rear == pytest.approx(2 / 3)
    assert (r.p_field3_low, r.p_field3_high) == pytest.approx(wilson_interval(2, 3))
    assert r.mean_max_D_percent == pytest.approx((70 + 6 + 90) / 3)


def test_outputs_and_plots(serial_rows, tmp_path):
    from bumpsim.plotting import study_probability_plot
    s = study_from_dict(small())
    run_study(s, tmp_path, workers=1)
    for name in ("rows.csv", "aggregate.csv", "aggregate.md", "summary.json", "study.json",
                 "p_field3_vs_speed.png", "p_liftoff_vs_speed.png"):
        assert (tmp_path / name).is_file(), name
    table = pd.read_csv(tmp_path / "aggregate.csv")
    assert len(table) == 2 * 3 * 2                 # vehicles x speeds x roughness
    assert table.n_crossings.tolist() == [3] * 3 + [1] * 3 + [3] * 3 + [1] * 3
    drawn = study_probability_plot(table, "liftoff", roughness="average-principal")
    assert len(drawn["lines"]) == 2                # one line per vehicle
    np.testing.assert_allclose(drawn["lines"][0].get_xdata(), [20, 45, 70])


@pytest.mark.parametrize("batch", [1, 200_000], ids=["chunk-by-chunk", "one-batch"])
def test_outputs_are_those_of_the_whole_table_read_chunk_by_chunk(serial_rows, tmp_path,
                                                                   monkeypatch, batch):
    """rows.csv is assembled from per-(vehicle, speed) parts and the aggregate from running
    sums (memory flat in the number of crossings), the chunks read in batches of whole chunks
    (one chunk each, or all at once): the same files as from the whole table."""
    from bumpsim.escaping import csv_safe_frame
    from bumpsim.studies import AggregateSums
    import bumpsim.studies.run as run_module
    monkeypatch.setattr(run_module, "ROW_PARTS_OPEN", 4)   # 6 (vehicle, speed) pairs: 2 passes
    monkeypatch.setattr(run_module, "ROW_BATCH", batch)
    s = study_from_dict(small(obstacles=[{"preset": "paper", "label": "=hump, \"paper\""}]))
    run_study(s, tmp_path, workers=1, plots=False)
    rows = read_rows(tmp_path)
    assert (tmp_path / "rows.csv").read_text() == csv_safe_frame(rows).to_csv(
        index=False, float_format="%.10g")
    whole = aggregate(rows)
    assert (tmp_path / "aggregate.csv").read_text() == csv_safe_frame(whole).to_csv(
        index=False, float_format="%.6g")
    sums = AggregateSums()
    for chunk in sorted((tmp_path / "chunks").glob("chunk-*.parquet")):
        sums.add(pd.read_parquet(chunk).sort_values("crossing", kind="stable"))
    pd.testing.assert_frame_equal(sums.table(), whole, check_exact=True)
    assert not list(tmp_path.glob(".*.tmp"))               # the parts are removed


def test_row_batches_join_chunks_of_different_schemas(tmp_path, monkeypatch):
    # chunks whose columns differ in type (a column of integers in one, of floats in the
    # other) are joined as pandas joins them
    import bumpsim.studies.run as run_module
    a = pd.DataFrame({"crossing": [2, 0], "x": [1, 2]})
    b = pd.DataFrame({"crossing": [1, 3], "x": [0.5, 1.5]})
    files = []
    for k, df in enumerate((a, b)):
        files.append(tmp_path / f"chunk-{k}.parquet")
        df.to_parquet(files[-1], index=False)
    (rows, whole), = run_module._row_batches(files)
    assert whole
    pd.testing.assert_frame_equal(rows, run_module._in_order(pd.concat([a, b],
                                                                       ignore_index=True)))
    monkeypatch.setattr(run_module, "ROW_BATCH", 1)
    got = list(run_module._row_batches(files))
    assert [w for _, w in got] == [False, False]
    assert [r.crossing.tolist() for r, _ in got] == [[0, 2], [1, 3]]


def test_a_failed_commit_stops_the_run_and_the_same_command_resumes(serial_rows, tmp_path,
                                                                    monkeypatch):
    """Commits run in their own thread: the error of one (a full disk) reaches the caller,
    the chunks committed before it stay, and a second run completes the same rows."""
    import bumpsim.studies.run as run_module
    real, calls = run_module._commit, []

    def failing(out, result, manifest=None):
        calls.append(result["id"])
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        return real(out, result, manifest)

    monkeypatch.setattr(run_module, "_commit", failing)
    s = study_from_dict(small())
    with pytest.raises(OSError, match="No space left"):
        run_study(s, tmp_path, workers=1, plots=False)
    assert len(calls) == 3                                 # no commit after the failed one
    assert finished_chunks(tmp_path) == set(calls[:2])
    monkeypatch.setattr(run_module, "_commit", real)
    res = run_study(s, tmp_path, workers=1, plots=False)
    assert res.complete and res.n_skipped == 2
    assert rows_equal(read_rows(tmp_path), serial_rows)


# ----------------------------------------------------------------------------- critical speed
def test_critical_speed_on_a_flat_road_lies_in_the_bracket_of_a_dense_sweep():
    car = bumpsim.vehicle_preset("passenger-car")
    road = default_road("none", length=30.0, obstacle_at=15.0)
    speeds = np.arange(5.0, 20.01, 0.25)
    lifts = [len(bumpsim.simulate(car, road, v / 3.6, dt=1e-3).liftoffs) > 0 for v in speeds]
    k = lifts.index(True)
    assert k > 0                                    # no lift-off at the lowest speed
    a, b = speeds[k - 1], speeds[k]
    res = critical_speed("passenger-car", "paper", criterion="liftoff", roughness="none",
                         min_speed_kmh=5.0, max_speed_kmh=30.0, tolerance_kmh=0.1,
                         scan_step_kmh=2.5, dt=1e-3, road_length=30.0, obstacle_at=15.0)
    lo, hi = res.bracket_kmh
    assert hi - lo <= 0.1
    assert lo < b and hi > a                        # the two brackets overlap
    assert res.speed_kmh == hi
    assert res.n_crossings == len(res.evaluations)  # one realisation per evaluated speed


def test_critical_speed_probability_on_common_roads():
    kw = dict(roughness="average-principal", realisations=4, seed=3, dt=1e-3,
              road_length=30.0, obstacle_at=12.0)
    res = critical_speed("heavy-truck", "it-50", criterion="field3", probability=0.5,
                         min_speed_kmh=5.0, max_speed_kmh=80.0, tolerance_kmh=1.0,
                         scan_step_kmh=15.0, **kw)
    assert res.speed_kmh is not None
    lo, hi = res.bracket_kmh
    truck = bumpsim.vehicle_preset("heavy-truck")

    def fraction(v):
        hits = 0
        for r in range(4):
            seed = road_seed(3, "average-principal", r)
            road = default_road("average-principal", seed=seed, length=30.0,
                                obstacle="it-50", obstacle_at=12.0)
            hits += (bumpsim.simulate(truck, road, v / 3.6, dt=1e-3).deficit(12.0).field
                     == 3).any()
        return hits / 4

    assert fraction(hi) >= 0.5
    if lo is not None:
        assert fraction(lo) < 0.5


def test_critical_speed_on_the_exact_path_brackets_the_switch_of_simulate_exact():
    # the search on the metrics-only exact path (issue 12 item 1: studies and searches); its
    # bracket holds the lift-off switch of simulate(method="exact") on the same common roads,
    # and the Newmark search at dt = 1e-4 s finds the same bracket
    kw = dict(criterion="liftoff", roughness="very-good-principal", realisations=3, seed=2,
              min_speed_kmh=10.0, max_speed_kmh=40.0, tolerance_kmh=0.5, scan_step_kmh=10.0,
              road_length=40.0, obstacle_at=15.0)
    ex = critical_speed("passenger-car", "it-50", method="exact", **kw)
    lo, hi = ex.bracket_kmh
    assert lo is not None and hi is not None and hi - lo <= 0.5
    car = bumpsim.vehicle_preset("passenger-car")

    def lifted(v):          # P >= 0.05 over 3 roads: a lift-off on any of them
        for r in range(3):
            road = default_road("very-good-principal", seed=road_seed(2, "very-good-principal",
                                                                      r),
                                length=40.0, obstacle="it-50", obstacle_at=15.0)
            if len(bumpsim.simulate(car, road, v / 3.6, method="exact").liftoffs):
                return True
        return False

    assert lifted(hi) and not lifted(lo)
    nm = critical_speed("passenger-car", "it-50", method="newmark", dt=1e-4, **kw)
    assert nm.bracket_kmh == ex.bracket_kmh
    assert [e["k"] for e in nm.evaluations] == [e["k"] for e in ex.evaluations]


def test_critical_speed_bad_input():
    with pytest.raises(InputError, match="criterion"):
        critical_speed("passenger-car", criterion="comfort")
    with pytest.raises(InputError, match="maximum speed"):
        critical_speed("passenger-car", min_speed_kmh=50, max_speed_kmh=40)


@pytest.mark.parametrize("change, words", [
    ({"keep_timeseries": True}, "keep_timeseries: must be one of none, first, all, got true"),
    ({"speeds_kmh": [30, False]}, "speeds_kmh[1]: must be a number [km/h], got false")],
    ids=["keep-bool", "speed-bool"])
def test_a_toml_boolean_is_quoted_as_the_user_wrote_it(change, words):
    with pytest.raises(InputError) as err:
        study_from_dict(small(**change))
    assert words in str(err.value)
