"""Driver models in studies (``[driver]``, SPEC-vehicles V4): validation, rows, executors.

Oracles: a closed form (a driver who does not brake gives the constant-speed rows; steady
braking at ``a`` with ``h_cg`` shifts ``Ms a h_cg / L`` from the rear to the front axle), a
physical property (braking before a severe bump lowers the speed there and so the field-3
count), and identity of the rows over the executors (serial, process pool, Dask)."""
from __future__ import annotations

import copy

import numpy as np
import pandas as pd
import pytest

import bumpsim
from bumpsim.cli import main
from bumpsim.errors import InputError
from bumpsim.studies import run_study, study_from_dict
from bumpsim.studies.run import crossing_speed, read_rows, rows_equal

DRIVER = {"approach_kmh": [40, 55], "bump_kmh": 20, "decel_m_s2": 3.0, "accel_m_s2": 1.5}
BASE = {
    "vehicles": ["passenger-car", "passenger-car-full"],
    "roughness": ["A"],
    "realisations": 2,
    "seed": 7,
    "dt": 1e-3,
    "chunk_crossings": 4,
    "road": {"length": 70.0, "obstacle_at": 40.0},
    "driver": DRIVER,
}


def spec(**changes):
    d = copy.deepcopy(BASE)
    for k, v in changes.items():
        if k == "driver" and v is not None:
            d["driver"] = {**d["driver"], **v}
            d["driver"] = {k2: v2 for k2, v2 in d["driver"].items() if v2 is not None}
        elif v is None:
            d.pop(k, None)
        else:
            d[k] = v
    return d


# ----------------------------------------------------------------------------- validation
BAD = [
    ("unknown-key", spec(driver={"brake_at": 10}), "driver.brake_at"),
    ("no-approach", spec(driver={"approach_kmh": None}), "driver.approach_kmh"),
    ("approach-negative", spec(driver={"approach_kmh": [40, -3]}), "driver.approach_kmh[1]"),
    ("approach-range", spec(driver={"approach_kmh": {"start": 40, "stop": 30, "step": 5}}),
     "driver.approach_kmh.stop"),
    ("approach-too-fast", spec(driver={"approach_kmh": [600]}), "driver.approach_kmh[0]"),
    ("no-bump", spec(driver={"bump_kmh": None}), "driver.bump_kmh"),
    ("bump-zero", spec(driver={"bump_kmh": 0}), "driver.bump_kmh"),
    ("bump-string", spec(driver={"bump_kmh": "slow"}), "driver.bump_kmh"),
    ("no-decel", spec(driver={"decel_m_s2": None}), "driver.decel_m_s2"),
    ("decel-zero", spec(driver={"decel_m_s2": 0}), "driver.decel_m_s2"),
    ("decel-above-1g", spec(driver={"decel_m_s2": 15}), "driver.decel_m_s2"),
    ("accel-negative", spec(driver={"accel_m_s2": -1}), "driver.accel_m_s2"),
    ("accel-inf", spec(driver={"accel_m_s2": float("inf")}), "driver.accel_m_s2"),
    ("h_cg-high", spec(driver={"h_cg": 9.0}), "driver.h_cg"),
    ("h_cg-negative", spec(driver={"h_cg": -0.1}), "driver.h_cg"),
    ("not-a-table", spec(driver=None) | {"driver": 3}, "driver"),
    ("with-speeds", spec(speeds_kmh=[30]), "speeds_kmh"),
    ("braking-off-the-road", spec(driver={"decel_m_s2": 0.5}), "driver.decel_m_s2"),
]


@pytest.mark.parametrize("data, key", [(d, k) for _, d, k in BAD], ids=[i for i, _, _ in BAD])
def test_bad_driver_table_names_the_key(data, key):
    with pytest.raises(InputError) as info:
        study_from_dict(data)
    assert str(info.value).startswith(f"{key}:"), str(info.value)


def test_braking_off_the_road_says_the_accepted_deceleration():
    # 55 -> 20 km/h at 0.5 m/s^2 takes 202 m; the obstacle is 40 - 2.81 m after the start
    with pytest.raises(InputError, match=r"decel_m_s2 >= 2\.7\d m/s\^2"):
        study_from_dict(spec(driver={"decel_m_s2": 0.5}))


def test_bad_driver_table_on_the_command_line(tmp_path, capsys):
    (tmp_path / "s.toml").write_text(
        'vehicles = ["passenger-car"]\n[driver]\napproach_kmh = [40]\nbump_kmh = 20\n'
        'decel_m_s2 = 30\naccel_m_s2 = 1\n')
    assert main(["study", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "driver.decel_m_s2" in err[0] and "0..10 m/s^2" in err[0]
    assert "Traceback" not in err[0]
    assert not (tmp_path / "o").exists()          # nothing written


def test_driver_is_part_of_the_study_hash():
    a = study_from_dict(spec())
    b = study_from_dict(spec(driver={"bump_kmh": 25}))
    c = study_from_dict(spec(driver={"h_cg": 0.5}))
    assert len({a.hash, b.hash, c.hash}) == 3
    assert a.normalised()["driver"] == {"bump_kmh": 20.0, "decel_m_s2": 3.0,
                                        "accel_m_s2": 1.5, "h_cg": None}
    # the table's h_cg is every vehicle's load transfer
    assert all(v.h_cg == 0.5 for v in c.vehicles)
    assert a.speeds_kmh == (40.0, 55.0)


def test_crossing_follows_the_driver_model():
    s = study_from_dict(spec())
    car = s.vehicles[0]
    prof, extra = crossing_speed(s, 0, car, 55.0)
    assert extra == {"bump_speed_kmh": 20.0}
    # braking point: (va^2 - vb^2) / (2 decel) before the obstacle start (SPEC-vehicles V4)
    va, vb = 55 / 3.6, 20 / 3.6
    x_brake = 40.0 - (va ** 2 - vb ** 2) / (2 * 3.0)
    assert prof.x[0] == pytest.approx(x_brake, rel=1e-12)        # round-off
    assert float(prof.speed_at(40.0)) == pytest.approx(vb, rel=1e-12)
    # the bump speed until the rear axle leaves the 1.20 m paper bump
    x_end = 40.0 + 1.2 + car.wheelbase
    assert float(prof.speed_at(x_end - 1e-9)) == pytest.approx(vb, rel=1e-9)
    assert float(prof.speed_at(x_end + (va ** 2 - vb ** 2) / 3.0 + 1.0)) == pytest.approx(va)


# ----------------------------------------------------------------------------- rows
@pytest.fixture(scope="module")
def driver_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("driver")
    run_study(study_from_dict(spec()), out, workers=1, plots=False)
    return read_rows(out)


def test_rows_say_approach_and_bump_speed(driver_rows):
    rows = driver_rows
    assert list(rows.columns[:4]) == ["crossing", "vehicle", "speed_kmh", "bump_speed_kmh"]
    assert set(rows.speed_kmh) == {40.0, 55.0} and set(rows.bump_speed_kmh) == {20.0}
    # 2 speeds x 2 realisations: half car 2 rows, full car 4 rows per crossing
    assert len(rows) == 4 * 2 + 4 * 4


def test_no_braking_gives_the_constant_speed_rows(tmp_path):
    # closed form (SPEC-vehicles V4): a constant speed profile is the constant speed; here a
    # bump speed at or above every approach speed (the driver does not brake)
    drv = study_from_dict(spec(driver={"bump_kmh": 60}))
    const = study_from_dict({k: v for k, v in spec(speeds_kmh=[40, 55]).items()
                             if k != "driver"})
    run_study(drv, tmp_path / "d", workers=1, plots=False)
    run_study(const, tmp_path / "c", workers=1, plots=False)
    a, b = read_rows(tmp_path / "d"), read_rows(tmp_path / "c")
    assert set(a.bump_speed_kmh) == {40.0, 55.0}         # the approach speed itself
    a = a.drop(columns="bump_speed_kmh")
    assert list(a.columns) == list(b.columns) and len(a) == len(b)
    for c in a.columns:
        if a[c].dtype.kind == "f":
            # the speed as km/h * (1/3.6) instead of km/h / 3.6: round-off of the speed
            np.testing.assert_allclose(a[c], b[c], rtol=1e-7, atol=1e-9, err_msg=c)
        else:
            assert a[c].tolist() == b[c].tolist(), c


def test_braking_lowers_the_field3_count_at_a_severe_bump(tmp_path):
    # physical: the 7 cm paper bump at 55 km/h puts many segments in field 3; braking to
    # 15 km/h before it leaves far fewer (flat road, so nothing else differs)
    base = spec(roughness=["none"], driver={"approach_kmh": [55], "bump_kmh": 15})
    const = {k: v for k, v in base.items() if k != "driver"} | {"speeds_kmh": [55]}
    run_study(study_from_dict(base), tmp_path / "d", workers=1, plots=False)
    run_study(study_from_dict(const), tmp_path / "c", workers=1, plots=False)
    d = read_rows(tmp_path / "d").set_index(["vehicle", "axle"])
    c = read_rows(tmp_path / "c").set_index(["vehicle", "axle"])
    assert c.n_field3.sum() >= 8
    assert d.n_field3.sum() < c.n_field3.sum()
    for key in c.index:
        assert d.n_field3[key] <= c.n_field3[key], key
        assert d.max_force_N[key] < c.max_force_N[key], key


def test_steady_braking_shifts_the_load_by_the_closed_form(tmp_path):
    # closed form (SPEC-vehicles V4 load transfer): in steady braking at a on a flat road the
    # pitch moment Ms a h_cg is carried by the axles, +Ms a h_cg / L on the front tyre
    car = bumpsim.vehicle_preset("passenger-car")
    a, h = 1.0, 0.6
    data = {"vehicles": ["passenger-car"], "roughness": ["none"], "dt": 1e-3,
            "keep_timeseries": "first", "output_dt": 1e-2,
            "road": {"length": 200.0, "obstacle_at": 160.0},
            "driver": {"approach_kmh": [55], "bump_kmh": 20, "decel_m_s2": a,
                       "accel_m_s2": 1.0, "h_cg": h}}
    run_study(study_from_dict(data), tmp_path, workers=1, plots=False)
    ts = pd.read_parquet(next((tmp_path / "timeseries").glob("*.parquet")))
    x_brake = 160.0 - ((55 / 3.6) ** 2 - (20 / 3.6) ** 2) / (2 * a)
    # after the transient (body modes near 1-1.5 Hz, damped within ~4 s), before the bump
    t_brake = ts.time_s[ts.x_front_m >= x_brake].iloc[0]
    steady = (ts.time_s > t_brake + 5.0) & (ts.x_front_m < 159.0)
    assert steady.sum() > 100
    assert np.allclose(ts.accel_m_s2[steady], -a)
    dF = car.sprung_mass * a * h / car.wheelbase
    Fst = car.static_loads
    # the residual of the decaying pitch transient: measured 0.1 % of the transfer
    assert ts.force_front_N[steady].mean() - Fst[0] == pytest.approx(dF, rel=3e-3)
    assert ts.force_rear_N[steady].mean() - Fst[1] == pytest.approx(-dF, rel=3e-3)


# ----------------------------------------------------------------------------- executors
def test_process_pool_gives_identical_driver_rows(driver_rows, tmp_path):
    run_study(study_from_dict(spec()), tmp_path, workers=2, plots=False)
    assert rows_equal(read_rows(tmp_path), driver_rows)


def test_dask_gives_identical_driver_rows(driver_rows, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=":0") as cluster:
        res = run_study(study_from_dict(spec()), tmp_path,
                        scheduler=cluster.scheduler_address, plots=False)
    assert res.complete
    assert rows_equal(read_rows(tmp_path), driver_rows)


def test_driver_study_outputs(tmp_path):
    from bumpsim.studies.run import write_outputs
    s = study_from_dict(spec())
    run_study(s, tmp_path, workers=1, plots=False)
    agg = pd.read_csv(tmp_path / "aggregate.csv")
    assert list(agg.columns[:5]) == ["vehicle", "speed_kmh", "roughness", "obstacle",
                                     "bump_speed_kmh"]
    md = (tmp_path / "aggregate.md").read_text()
    assert "approach speed [km/h] | speed at the bump [km/h]" in md
    assert "| passenger-car | 55 | 20 | A | paper | 2 |" in md
    assert write_outputs(tmp_path, s, plots=False)["n_rows"] == 24


def test_example_driver_study_is_valid():
    from pathlib import Path

    from bumpsim.studies import load_study
    path = Path(__file__).resolve().parents[1] / "examples" / "studies" / "driver_braking.toml"
    s = load_study(path)
    assert s.driver.bump_kmh == 20.0 and s.speeds_kmh == (30.0, 40.0, 50.0, 60.0)
    # 2 vehicles x 4 approach speeds x 2 roughness x 20 roads; 2 + 4 rows per crossing
    assert (s.n_crossings, s.n_rows) == (320, 160 * 2 + 160 * 4)


def test_driver_study_on_the_command_line(tmp_path, capsys):
    (tmp_path / "s.toml").write_text(
        'vehicles = ["passenger-car"]\nroughness = ["none"]\ndt = 1e-3\n'
        '[road]\nlength = 40.0\nobstacle_at = 20.0\n'
        '[driver]\napproach_kmh = {start = 30, stop = 40, step = 10}\nbump_kmh = 20\n'
        'decel_m_s2 = 4\naccel_m_s2 = 2\n')
    out = tmp_path / "o"
    assert main(["study", str(tmp_path / "s.toml"), "--out", str(out), "--workers", "1",
                 "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "2 approach speeds, braking at 4 m/s^2 to 20 km/h" in err
    rows = pd.read_csv(out / "rows.csv")
    assert rows.bump_speed_kmh.tolist() == [20.0] * 4 and rows.speed_kmh.tolist() == [30, 30,
                                                                                     40, 40]
    assert main(["report", str(out), "--out", str(tmp_path / "r.html")]) == 0
    html = (tmp_path / "r.html").read_text()
    assert "approach speeds" in html and "brakes at 4 m/s^2 to 20 km/h at the obstacle" in html


# ----------------------------------------------------------------------------- fuzzing
from hypothesis import given, strategies as st  # noqa: E402

_driver_values = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**18), st.text(max_size=4),
    st.floats(allow_nan=True, allow_infinity=True), st.lists(st.floats(-1e3, 1e3), max_size=3),
    st.sampled_from([{"start": 20, "stop": 60, "step": 10}, {"start": 1, "stop": 2},
                     {"start": 1e-3, "stop": 1e9, "step": 1e-6}, [0.1, 540], [1e-9], {}]))


@given(table=st.dictionaries(st.sampled_from(["approach_kmh", "bump_kmh", "decel_m_s2",
                                              "accel_m_s2", "h_cg", "brake_at"]),
                             _driver_values, max_size=5),
       good=st.booleans())
def test_any_driver_table_gives_a_study_or_an_input_error(table, good):
    from bumpsim import guard
    base = {"vehicles": ["passenger-car", "passenger-car-full"], "roughness": ["none"],
            "road": {"length": 60.0, "obstacle_at": 40.0}}
    data = {**base, "driver": ({**DRIVER, **table} if good else table)}
    try:
        s = study_from_dict(data)
    except InputError:
        return
    assert s.driver is not None and s.n_crossings >= 1
    est = guard.study_estimate(s)
    for v in (est.steps, est.memory, est.seconds, est.steps_per_crossing):
        assert np.isfinite(v) and v > 0
    for kmh in s.speeds_kmh[:3]:
        prof, extra = crossing_speed(s, 0, s.vehicles[0], kmh)
        assert np.all(np.isfinite(prof.v)) and 0 < extra["bump_speed_kmh"] <= kmh
