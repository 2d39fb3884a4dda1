"""``bumpsim simulate`` in-process: the SPEC 8 contract, refusals, and the published case."""
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bumpsim import __version__
from bumpsim.cli import main
from bumpsim.simulate import TIMESERIES_COLUMNS

DATA = Path(__file__).parent / "data"
EXAMPLE = DATA / "flat_trapezoid.csv"


@pytest.fixture(scope="module")
def published(tmp_path_factory):
    """The published reference case, run once (passenger car, 60 km/h, trapezoid at 20 m)."""
    out = tmp_path_factory.mktemp("published")
    rc = main(["simulate", "--vehicle", "passenger-car", "--speed", "60", "--profile",
               str(EXAMPLE), "--obstacle-start", "20", "--out", str(out)])
    assert rc == 0
    return out


def test_writes_the_contract_files(published):
    ts = pd.read_csv(published / "timeseries.csv")
    assert list(ts.columns) == TIMESERIES_COLUMNS
    s = json.loads((published / "summary.json").read_text())
    for key in ("speed_kmh", "dt_s", "static_load_N", "obstacle_start_m", "liftoffs", "deficit"):
        assert key in s
    assert s["speed_kmh"] == pytest.approx(60.0) and s["dt_s"] == 1e-4
    assert set(s["static_load_N"]) == {"front", "rear"}
    for lo in s["liftoffs"]:
        assert lo["axle"] in ("front", "rear")
        assert {"t_start_s", "t_end_s", "x_start_m", "x_end_m", "max_gap_m"} <= set(lo)
    segs = s["deficit"]["segments"]
    assert len(segs) == 30 and s["deficit"]["segment_length_m"] == 0.4
    assert {p.name for p in published.glob("*.png")} == {"overview.png", "obstacle_1.png"}
    assert s["plots"] == ["overview.png", "obstacle_1.png"]


def test_published_reference_case_matches(published):
    # the project's published case (exact piecewise solution): 5 mm, 1 point of D, 1 % force
    ref = json.loads((DATA / "reference_car_60kmh.json").read_text())
    s = json.loads((published / "summary.json").read_text())
    got = sorted((lo["axle"], lo["x_start_m"], lo["x_end_m"]) for lo in s["liftoffs"])
    want = sorted((lo["axle"], lo["x_start_m"], lo["x_end_m"]) for lo in ref["liftoffs"])
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert g[0] == w[0]
        assert g[1] == pytest.approx(w[1], abs=5e-4) and g[2] == pytest.approx(w[2], abs=5e-4)
    D = {(d["axle"], round(d["x_start_m"], 3)): d for d in s["deficit"]["segments"]}
    for w in ref["deficit"]["segments"]:
        g = D[(w["axle"], round(w["x_start_m"], 3))]
        assert g["D_percent"] == pytest.approx(w["D_percent"], abs=0.05)
        assert g["field"] == w["field"]
    ts = pd.read_csv(published / "timeseries.csv")
    f = pd.read_csv(DATA / "reference_car_60kmh_forces.csv")
    grid = on_grid(ts, 1e-3).assign(k=lambda d: np.round(d.time_s * 1000).astype(int))
    m = grid.merge(f.assign(k=np.round(f.time_s * 1000).astype(int)), on="k")
    assert len(m) == len(f)
    for axle in ("front", "rear"):
        err = np.abs(m[f"force_{axle}_N_x"] - m[f"force_{axle}_N_y"]).max()
        # 0.1 % of the static load, ten times tighter than the published tolerance
        assert err < 1e-3 * s["static_load_N"][axle]


def on_grid(ts, step):
    """Rows of the regular output grid (switch instants left out)."""
    k = ts.time_s / step
    return ts[np.abs(k - np.round(k)) < 1e-6]


def test_default_road_runs_and_reports(tmp_path, capsys):
    rc = main(["simulate", "--vehicle", "heavy-truck", "--speed", "35", "--out",
               str(tmp_path), "--no-plots", "--dt", "5e-4"])
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["obstacle_start_m"] == 100.0
    assert not list(tmp_path.glob("*.png"))
    assert "lift-off" in capsys.readouterr().err


def test_toml_vehicle_and_output_dt(tmp_path):
    toml = tmp_path / "car.toml"
    from bumpsim.vehicles import PRESETS
    d = PRESETS["passenger-car"].to_dict()
    d["name"] = "my-car"
    toml.write_text("\n".join(f"{k} = {v!r}" if k != "name" else f'name = "{v}"'
                              for k, v in d.items()))
    rc = main(["simulate", "--vehicle", str(toml), "--speed", "60", "--profile", str(EXAMPLE),
               "--obstacle-start", "20", "--out", str(tmp_path / "o"), "--no-plots",
               "--output-dt", "0.01"])
    assert rc == 0
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["vehicle"] == "my-car"
    ts = pd.read_csv(tmp_path / "o" / "timeseries.csv")
    grid = on_grid(ts, 0.01).time_s.to_numpy()
    np.testing.assert_allclose(np.diff(grid), 0.01, atol=1e-8)
    # every other row is a switch instant
    assert len(ts) == len(grid) + 2 * len(s["liftoffs"])


def bad_profile(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("x_m,z_m\n0,0\n1,zero\n")
    return str(p)


@pytest.mark.parametrize("args, match", [
    (["--vehicle", "go-kart", "--speed", "60"], "unknown vehicle preset"),
    (["--vehicle", "passenger-car", "--speed", "0"], "must be finite and > 0"),
    (["--vehicle", "passenger-car", "--speed", "-20"], "must be finite and > 0"),
    (["--vehicle", "passenger-car", "--speed", "fast"], "not a number"),
    (["--vehicle", "passenger-car", "--speed", "60", "--profile", "missing.csv"], "not found"),
    (["--vehicle", "passenger-car", "--speed", "60", "--profile", "BAD"], "bad.csv:3"),
    (["--vehicle", "missing.toml", "--speed", "60"], "not found"),
    (["--vehicle", "passenger-car", "--speed", "60", "--profile", "SHORT"], "wheelbase"),
    (["--vehicle", "passenger-car", "--speed", "60", "--dt", "0"], "must be finite and > 0"),
    (["--vehicle", "passenger-car", "--speed", "60", "--profile", "GOOD",
      "--obstacle-start", "500"], "not fully crossed"),
    (["--vehicle", "passenger-car"], "required"),
    (["--vehicle", "passenger-car", "--speed", "1000"], "beyond any road vehicle"),
], ids=["preset", "zero-speed", "negative-speed", "text-speed", "missing-profile",
        "malformed-profile", "missing-toml", "short-profile", "zero-dt", "obstacle-outside",
        "missing-option", "absurd-speed"])
def test_bad_input_exits_2_with_one_line_and_no_results(tmp_path, capsys, args, match):
    short = tmp_path / "short.csv"
    short.write_text("x_m,z_m\n0,0\n2,0\n")
    args = [{"BAD": bad_profile(tmp_path), "SHORT": str(short), "GOOD": str(EXAMPLE)}.get(a, a)
            for a in args]
    out = tmp_path / "out"
    rc = main(["simulate", *args, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and match in err[0], err
    assert "Traceback" not in err[0]
    assert not (out / "summary.json").exists()


def test_failure_does_not_leave_old_summary_vouching_for_new_files(tmp_path, published,
                                                                   monkeypatch, capsys):
    out = tmp_path / "again"
    shutil.copytree(published, out)
    import sys
    sim = sys.modules["bumpsim.simulate"]

    def broken(self):
        raise RuntimeError("disk full")
    monkeypatch.setattr(sim.CrossingResult, "timeseries", property(broken))
    args = ["simulate", "--vehicle", "passenger-car", "--speed", "50", "--profile",
            str(EXAMPLE), "--obstacle-start", "20", "--out", str(out), "--no-plots"]
    capsys.readouterr()
    assert main(args) == 1            # a bug, said in one line
    err = capsys.readouterr().err
    assert "Traceback" not in err
    (line,) = [e for e in err.splitlines() if "error" in e]
    assert "internal error: RuntimeError: disk full" in line and "BUMPSIM_TRACEBACK=1" in line
    assert not (out / "summary.json").exists()
    monkeypatch.setenv("BUMPSIM_TRACEBACK", "1")
    with pytest.raises(RuntimeError):
        main(args)
    assert not (out / "summary.json").exists()
    assert not list(out.glob(".*.tmp"))


def test_version_and_help_state_units(capsys):
    assert main(["--version"]) == 0
    assert __version__ in capsys.readouterr().out
    assert main(["simulate", "--help"]) == 0
    text = capsys.readouterr().out
    assert "km/h" in text and "[s]" in text and "[m]" in text


def test_profile_without_obstacle_start_reports_no_segments(tmp_path, capsys):
    rc = main(["simulate", "--vehicle", "passenger-car", "--speed", "40", "--profile",
               str(EXAMPLE), "--out", str(tmp_path), "--no-plots", "--dt", "1e-3"])
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["obstacle_start_m"] is None and s["deficit"]["segments"] == []
    assert s["deficit"]["computed"] is False and "--obstacle-start" in s["deficit"]["reason"]
    err = capsys.readouterr().err
    assert "D(%) not computed" in err and "nan" not in err


def test_exact_method_from_the_command_line(tmp_path):
    rc = main(["simulate", "--vehicle", "passenger-car", "--speed", "60", "--profile",
               str(EXAMPLE), "--obstacle-start", "20", "--out", str(tmp_path), "--no-plots",
               "--integrator", "exact"])
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["integrator"] == "exact" and "newmark" not in s
    ref = json.loads((DATA / "reference_car_60kmh.json").read_text())
    got = sorted((lo["axle"], lo["x_start_m"]) for lo in s["liftoffs"])
    want = sorted((lo["axle"], lo["x_start_m"]) for lo in ref["liftoffs"])
    # the exact solution against the published exact one: within the 1e-5 m it is printed to
    assert [g[0] for g in got] == [w[0] for w in want]
    assert max(abs(g[1] - w[1]) for g, w in zip(got, want)) < 2e-5


def test_output_path_that_is_a_file_is_refused_before_the_run(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    rc = main(["simulate", "--vehicle", "passenger-car", "--speed", "60", "--out", str(target)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "not a folder" in err[0]
    assert target.read_text() == "not a folder"


def test_the_system_refusing_a_write_is_one_line_and_status_1(tmp_path, monkeypatch, capsys):
    import errno
    import sys
    sim = sys.modules["bumpsim.simulate"]

    def full(self):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "out"))
    monkeypatch.setattr(sim.CrossingResult, "timeseries", property(full))
    assert main(["simulate", "--vehicle", "passenger-car", "--speed", "50", "--profile",
                 str(EXAMPLE), "--obstacle-start", "20", "--out", str(tmp_path / "out"),
                 "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    (line,) = [e for e in err.splitlines() if "error" in e]
    assert line.startswith("bumpsim simulate: error: [Errno 28] No space left on device")
    assert "internal" not in line and "files already written are kept" in line
