"""Fleet studies run in batches: the adaptive stop at the target half-width, the cap said in
words, identical rows on 1 and 2 workers and Dask, resuming after lost chunks and after SIGKILL,
rows against a direct recomputation, and the outputs.

Roads are short (40 m) and dt = 1e-3 s: what is checked is bookkeeping, identity of results and
the stop rule, not the physics (tests/test_studies.py checks crossing rows against simulate)."""
from __future__ import annotations

import copy
import json
import os
import signal
import subprocess
import time

import numpy as np
import pytest

from bumpsim.road import add_obstacles, obstacle_preset, roughness_profile
from bumpsim.studies import crossing_rows, finished_chunks, read_rows, run_study, study_from_dict
from bumpsim.studies.adaptive import fleet_status, plan_fleet_chunks
from bumpsim.studies.traffic import batch_size, max_batches
from bumpsim.studies.run import rows_equal
from study_helpers import study_command

FLEET = {
    "name": "tiny-fleet",
    "roughness": ["very-good-principal"],
    "obstacles": ["it-50"],
    "seed": 9,
    "dt": 1e-3,
    "chunk_crossings": 8,
    "road": {"length": 40.0, "obstacle_at": 15.0},
    "traffic": {"vehicles_per_day": 5000, "speed_bands": {"quantiles": [0.5, 0.85]}},
    "speed": {"distribution": "p85", "v85_kmh": 30.0, "std_kmh": 5.0},
    "fleet": [{"vehicle": "passenger-car", "share": 0.8},
              {"vehicle": "heavy-truck", "share": 0.2,
               "speed": {"distribution": "normal", "mean_kmh": 24.0, "std_kmh": 4.0}}],
    "monte_carlo": {"crossings": 100, "batch_crossings": 20, "target_halfwidth": 0.2},
}


def fleet(**mc):
    d = copy.deepcopy(FLEET)
    d["monte_carlo"].update(mc)
    return {**d, "monte_carlo": {k: v for k, v in d["monte_carlo"].items() if v is not None}}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    res = run_study(study_from_dict(fleet()), out, workers=1, plots=False)
    return out, res, read_rows(out)


def test_stops_at_the_first_batch_meeting_the_target(serial):
    out, res, rows = serial
    study = study_from_dict(fleet())
    summary = json.loads((out / "summary.json").read_text())
    sc = summary["scenarios"][0]
    assert res.complete and sc["reason"] == "target"
    b = sc["batches"]
    bs = batch_size(study.fleet)      # 20 rounded per stratum: 22
    assert bs == 22 and max_batches(study.fleet) == 4
    assert 1 <= b < 4                 # stopped before the cap
    assert "target half-width 0.2 reached" in sc["text"]
    assert sc["widest_halfwidth"] <= 0.2
    if b > 1:                         # the batch before did not meet it
        assert not fleet_status(study, rows, 0, b - 1)["stop"]
    assert set(rows["batch"]) == set(range(b))
    assert res.n_crossings == len(rows) // 2 == b * bs
    assert len(plan_fleet_chunks(study)) == 4 * 3     # the plan up to the cap, 3 chunks a batch


def test_cap_reached_is_said_in_words(tmp_path):
    s = study_from_dict(fleet(crossings=44, target_halfwidth=0.01))
    res = run_study(s, tmp_path, workers=1, plots=False)
    sc = json.loads((tmp_path / "summary.json").read_text())["scenarios"][0]
    assert res.complete and sc["reason"] == "cap" and sc["batches"] == 2
    assert "cap of 44 crossings" in sc["text"] and "before reaching the target" in sc["text"]
    md = (tmp_path / "traffic.md").read_text()
    assert "cap of 44 crossings" in md


def test_process_pool_and_dask_give_identical_rows(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    _, _, ref = serial
    run_study(study_from_dict(fleet()), tmp_path / "pool", workers=2, plots=False)
    assert rows_equal(read_rows(tmp_path / "pool"), ref)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=":0") as cluster:
        with distributed.Client(cluster) as client:
            run_study(study_from_dict(fleet()), tmp_path / "dask", scheduler=client,
                      plots=False)
    assert rows_equal(read_rows(tmp_path / "dask"), ref)


def test_resume_after_lost_chunks_gives_the_same_rows(serial, tmp_path):
    _, _, ref = serial
    s = study_from_dict(fleet())
    run_study(s, tmp_path, workers=1, plots=False)
    files = sorted((tmp_path / "chunks").glob("chunk-*.parquet"))
    for p in files[1::2]:
        p.unlink()
    (tmp_path / "summary.json").unlink()
    res = run_study(s, tmp_path, workers=1, plots=False)
    assert res.n_run == len(files[1::2]) and res.n_skipped == len(files) - len(files[1::2])
    assert rows_equal(read_rows(tmp_path), ref)
    assert (tmp_path / "summary.json").exists()


def test_rows_are_those_of_a_direct_crossing(serial):
    _, _, rows = serial
    study = study_from_dict(fleet())
    for n in (rows["crossing"].iloc[0], rows["crossing"].iloc[-1]):
        r = rows[rows["crossing"] == n]
        veh = study.fleet.classes[["passenger-car", "heavy-truck"].index(r["vehicle"].iloc[0])]
        road = add_obstacles(roughness_profile("very-good-principal", int(r["seed"].iloc[0]),
                                               40.0, 0.05), [obstacle_preset("it-50", 15.0)])
        got, _ = crossing_rows(veh.vehicle, road, float(r["speed_kmh"].iloc[0]) / 3.6,
                               dt=1e-3, obstacle_start=15.0)
        for axle_row in got:
            mine = r[r["axle"] == axle_row["axle"]].iloc[0]
            for k in ("max_D_percent", "n_field3", "n_liftoffs", "max_force_N"):
                assert mine[k] == axle_row[k]
        # the sampled speed lies in its band of the class's law
        e = study.fleet.band_edges(["passenger-car", "heavy-truck"].index(veh.name))
        u = float(veh.speed.cdf(r["speed_kmh"].iloc[0]))
        b = int(r["speed_band"].iloc[0])
        assert e[b] - 1e-12 <= u <= e[b + 1] + 1e-12


def test_outputs(tmp_path):
    s = study_from_dict(fleet(crossings=44, batch_crossings=20, target_halfwidth=None))
    run_study(s, tmp_path, workers=1, plots=True)
    for name in ("rows.csv", "traffic.csv", "bands.csv", "strata.csv", "traffic.md",
                 "bands_field3.png",
                 "bands_liftoff.png", "summary.json", "study.json"):
        assert (tmp_path / name).is_file(), name
    head = (tmp_path / "traffic.csv").read_text().splitlines()[0]
    assert "p_field3 [-]" in head and "field3_per_day [1/day]" in head
    for name in ("traffic.csv", "bands.csv", "strata.csv", "traffic.md", "rows.csv"):
        assert "nan" not in (tmp_path / name).read_text().lower(), name
    sc = json.loads((tmp_path / "summary.json").read_text())["scenarios"][0]
    assert "no target half-width" in sc["text"] and sc["batches"] == 2   # every batch run
    import pandas as pd
    csv_speeds = pd.read_csv(tmp_path / "rows.csv")["speed_kmh"].to_numpy()
    np.testing.assert_array_equal(csv_speeds, read_rows(tmp_path)["speed_kmh"].to_numpy())


def test_sigkill_then_resume_gives_the_rows_of_an_uninterrupted_run(serial, tmp_path):
    _, _, ref = serial
    toml = tmp_path / "fleet.toml"
    toml.write_text(_toml(fleet()))
    out = tmp_path / "out"
    cmd = study_command(toml, out, "--workers", 1)
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(finished_chunks(out)) < 2 \
            and proc.poll() is None:
        time.sleep(0.05)
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)     # the run and its workers, at once
    proc.wait()
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    assert rows_equal(read_rows(out), ref)


def _toml(d):
    """A study dict as TOML (only the types used here)."""
    def val(v):
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + "}"
        return repr(v)
    lines, tables = [], []
    for k, v in d.items():
        if k == "fleet":
            for e in v:
                tables.append("[[fleet]]\n" + "\n".join(f"{a} = {val(b)}" for a, b in e.items()))
        elif isinstance(v, dict):
            tables.append(f"[{k}]\n" + "\n".join(f"{a} = {val(b)}" for a, b in v.items()))
        else:
            lines.append(f"{k} = {val(v)}")
    return "\n".join(lines) + "\n\n" + "\n\n".join(tables) + "\n"


# ----------------------------------------------------------------------------- speed limit
def test_fleet_speed_limit_bracket_and_common_crossings(tmp_path):
    from bumpsim.studies.critical_fleet import fleet_speed_limit
    from bumpsim.studies.traffic_aggregate import traffic_table
    d = fleet(crossings=22, target_halfwidth=None)
    d["traffic"]["speed_limit_kmh"] = 30.0
    s = study_from_dict(d)
    res = fleet_speed_limit(s, target=0.3, decision="estimate", min_limit_kmh=20.0,
                            max_limit_kmh=40.0, scan_step_kmh=10.0, tolerance_kmh=2.5)
    ev = {e["limit_kmh"]: e for e in res.evaluations}
    lo, hi = res.bracket_kmh
    assert res.limit_kmh == lo and ev[lo]["ok"] and not ev[hi]["ok"]
    assert 0 < hi - lo <= 2.5 and ev[lo]["p"] <= 0.3 < ev[hi]["p"]
    # shift model: the car's v85 follows the limit one for one (its margin is 0 here)
    for L, e in ev.items():
        # the truncation at 5 km/h (4 std below the mean) moves v85 by 1.2e-4 km/h
        assert e["v85_kmh"]["passenger-car"] == pytest.approx(L, abs=2e-4)
    # at the posted limit the crossings are those of the study itself
    run_study(s, tmp_path, workers=1, plots=False)
    t = traffic_table(read_rows(tmp_path), s.fleet).set_index("group")
    assert ev[30.0]["p"] == t.loc["all traffic", "p_field3"]
    assert res.n_crossings == 22 * len(res.evaluations)



def test_fleet_speed_limit_with_speed_bands_in_kmh(tmp_path):
    # Bands in km/h hold other shares of the traffic once its speeds move with the limit; the
    # search once sampled each limit by that limit's own bands, with another batch size, and
    # failed on a stratum left without a crossing. Every limit now runs the study's samples.
    from bumpsim.studies.critical_fleet import fleet_speed_limit
    from bumpsim.studies.traffic_aggregate import traffic_table
    d = fleet(crossings=24, target_halfwidth=None)
    d["traffic"].update(speed_limit_kmh=30.0, speed_bands={"edges_kmh": [25.0, 35.0]})
    s = study_from_dict(d)
    res = fleet_speed_limit(s, target=0.3, decision="estimate", min_limit_kmh=10.0,
                            max_limit_kmh=70.0, scan_step_kmh=20.0, tolerance_kmh=5.0)
    ev = {e["limit_kmh"]: e for e in res.evaluations}
    assert {10.0, 30.0}.issubset(ev)
    assert res.n_crossings == res.crossings_per_limit * len(ev) == batch_size(s.fleet) * len(ev)
    for e in ev.values():
        assert 0.0 <= e["p_low"] <= e["p"] <= e["p_high"] <= 1.0
    run_study(s, tmp_path, workers=1, plots=False)
    t = traffic_table(read_rows(tmp_path), s.fleet).set_index("group")
    assert ev[30.0]["p"] == t.loc["all traffic", "p_field3"]

def test_fleet_speed_limit_cli(tmp_path, capsys):
    from bumpsim.cli import main
    d = fleet(crossings=22, target_halfwidth=None)
    toml = tmp_path / "f.toml"
    toml.write_text(_toml(d))
    # no posted limit anywhere: one clear line, exit 2
    assert main(["critical-speed", "--fleet", str(toml)]) == 2
    assert "posted limit" in capsys.readouterr().err
    assert main(["critical-speed", "--fleet", str(toml), "--posted-limit", "30",
                 "--target", "0.99", "--min-speed", "20", "--max-speed", "25",
                 "--scan-step", "5", "--json"]) == 0
    got = capsys.readouterr()
    out = json.loads(got.out)
    assert out["limit_kmh"] == 25.0 and out["bracket_kmh"] == [25.0, None]
    # progress: a line on stderr per limit evaluated
    lines = [e for e in got.err.splitlines() if e.startswith("bumpsim critical-speed: limit ")]
    assert [float(e.split()[3]) for e in lines] == [v["limit_kmh"] for v in out["evaluations"]]
    assert all(e.endswith(": acceptable") for e in lines)


def test_a_capped_study_is_continued_in_its_folder_with_a_larger_cap(tmp_path):
    small = study_from_dict(fleet(crossings=44, target_halfwidth=0.01))
    run_study(small, tmp_path / "grow", workers=1, plots=False)
    big = study_from_dict(fleet(crossings=88, target_halfwidth=0.01))
    assert big.hash == small.hash
    res = run_study(big, tmp_path / "grow", workers=1, plots=False)
    assert res.n_skipped == 6 and res.n_run == 6          # batches 0-1 kept, 2-3 run
    run_study(big, tmp_path / "fresh", workers=1, plots=False)
    assert rows_equal(read_rows(tmp_path / "grow"), read_rows(tmp_path / "fresh"))
    sc = json.loads((tmp_path / "grow" / "summary.json").read_text())["scenarios"][0]
    assert sc["batches"] == 4 and sc["target_halfwidth"] == 0.01
    # a change that moves the rows is still refused
    other = study_from_dict(fleet(crossings=88, batch_crossings=30, target_halfwidth=0.01))
    with pytest.raises(Exception, match="different study"):
        run_study(other, tmp_path / "grow", workers=1, plots=False)


def test_sigterm_stops_a_fleet_study_cleanly_and_it_resumes(serial, tmp_path):
    _, _, ref = serial
    toml = tmp_path / "fleet.toml"
    toml.write_text(_toml(fleet()))
    out = tmp_path / "out"
    cmd = study_command(toml, out, "--workers", 2)
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not finished_chunks(out) and proc.poll() is None:
            time.sleep(0.02)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    if proc.returncode != 0:          # it was still running when the signal came
        assert proc.returncode == 143, err
        assert "stopped by SIGTERM" in err and "run the same command again" in err
        assert "Traceback" not in err
        assert not (out / "summary.json").exists()
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    assert rows_equal(read_rows(out), ref)


# ----------------------------------------------------------------------------- the search
@pytest.mark.parametrize("switch, expect", [
    (37.3, "bracket"), (5.0, "at-min"), (500.0, "never")], ids=["bracket", "at-min", "never"])
def test_scan_bisect_brackets_the_switch_of_a_step_function(switch, expect):
    from bumpsim.studies.critical import scan_bisect
    calls = []

    def met(v):
        calls.append(v)
        return v >= switch

    a, b = scan_bisect(met, 10.0, 120.0, 10.0, 0.5)
    if expect == "at-min":
        assert (a, b) == (None, 10.0) and calls == [10.0]
    elif expect == "never":
        assert (a, b) == (120.0, None) and calls == [10.0 + 10 * i for i in range(12)]
    else:
        assert a < switch <= b and b - a <= 0.5
        assert calls[:4] == [10.0, 20.0, 30.0, 40.0]      # the scan, then bisection in 30..40
        assert all(30.0 <= v <= 40.0 for v in calls[4:])
