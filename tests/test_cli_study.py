"""``bumpsim study`` and ``bumpsim critical-speed`` in-process: outputs, resume, bad input."""
from __future__ import annotations

import json

import pandas as pd
import pytest

from bumpsim.cli import main

STUDY = """\
name = "cli-test"
vehicles = ["passenger-car"]
speeds_kmh = {start = 20, stop = 40, step = 10}
roughness = ["average-principal"]
realisations = 2
seed = 4
dt = 1e-3
[road]
length = 30.0
obstacle_at = 12.0
"""


def run(argv):
    """main(argv), or the status of the SystemExit raised by argparse usage errors."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def one_error_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


def test_study_command_writes_results_and_resumes(tmp_path, capsys):
    (tmp_path / "s.toml").write_text(STUDY)
    out = tmp_path / "out"
    assert run(["study", str(tmp_path / "s.toml"), "--out", str(out), "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "6 crossings" in err and "crossing" in err     # header line and the progress bar
    rows = pd.read_csv(out / "rows.csv")
    assert len(rows) == 12                                  # 3 speeds x 2 realisations x 2 axles
    assert {"vehicle", "speed_kmh", "roughness", "obstacle", "realisation", "seed", "axle",
            "max_D_percent", "n_field1", "n_field2", "n_field3", "n_liftoffs",
            "airborne_length_m", "min_force_N", "max_force_N", "dlc"} <= set(rows.columns)
    assert sorted(rows.speed_kmh.unique()) == [20, 30, 40]
    assert (out / "aggregate.md").read_text().count("| passenger-car |") == 3
    assert run(["study", str(tmp_path / "s.toml"), "--out", str(out), "--no-progress"]) == 0
    assert "0 chunk(s) run" in capsys.readouterr().err


@pytest.mark.parametrize("text, fragment", [
    (STUDY.replace("seed = 4", "seed = -4"), "seed:"),
    (STUDY.replace("step = 10", "step = -10"), "speeds_kmh.step:"),
    (STUDY + "colour = 3\n", "road.colour:"),
    (STUDY.replace('"average-principal"', '"Q"'), "roughness[0]:"),
], ids=["seed", "step", "road-key", "roughness"])
def test_study_bad_file_is_one_line_exit_2(tmp_path, capsys, text, fragment):
    (tmp_path / "s.toml").write_text(text)
    assert run(["study", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")]) == 2
    line = one_error_line(capsys)
    assert fragment in line and line.startswith("bumpsim study: error:")
    assert not (tmp_path / "o").exists()                   # validated before anything runs


def test_study_missing_file_and_changed_study(tmp_path, capsys):
    assert run(["study", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "not found" in one_error_line(capsys)
    (tmp_path / "s.toml").write_text(STUDY.replace("realisations = 2", "realisations = 1"))
    assert run(["study", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"),
                "--no-progress", "--no-plots"]) == 0
    capsys.readouterr()
    (tmp_path / "s.toml").write_text(STUDY)
    assert run(["study", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "different study" in one_error_line(capsys)


def test_study_bad_workers_is_a_usage_error(tmp_path, capsys):
    assert run(["study", "x.toml", "--out", str(tmp_path), "--workers", "0"]) == 2
    assert "--workers" in one_error_line(capsys)


def test_critical_speed_command_json_and_text(capsys):
    argv = ["critical-speed", "--vehicle", "passenger-car", "--obstacle", "paper",
            "--roughness", "none", "--criterion", "liftoff", "--min-speed", "5",
            "--max-speed", "30", "--scan-step", "5", "--tolerance", "0.5", "--dt", "1e-3",
            "--length", "30", "--obstacle-at", "15"]
    assert run(argv + ["--json"]) == 0
    got = capsys.readouterr()
    res = json.loads(got.out)
    lo, hi = res["bracket_kmh"]
    assert res["speed_kmh"] == hi and hi - lo <= 0.5
    assert res["n_crossings"] == len(res["evaluations"])
    # progress: a line on stderr per speed evaluated, in the order of the search
    progress = [e for e in got.err.splitlines() if e.startswith("bumpsim critical-speed: ")
                and " km/h: criterion met on " in e]
    assert len(progress) == len(res["evaluations"])
    for line, e in zip(progress, res["evaluations"]):
        assert line.startswith(f"bumpsim critical-speed: {e['speed_kmh']:g} km/h: criterion "
                               f"met on {e['k']} of {e['n']} road(s): ")
        assert line.endswith(": met" if e["met"] else ": not met")
    assert run(argv + ["--no-progress"]) == 0
    got = capsys.readouterr()
    assert " km/h: criterion met on " not in got.err
    text = got.out
    assert f"critical speed {hi:.2f} km/h" in text and f"{res['n_crossings']} crossings" in text


@pytest.mark.parametrize("extra, fragment", [
    (["--criterion", "comfort"], "--criterion"),
    (["--criterion", "field3", "--vehicle", "bicycle"], "bicycle"),
    (["--criterion", "field3", "--probability", "1.5"], "probability"),
    (["--criterion", "field3", "--roughness", "Q"], "roughness"),
], ids=["criterion", "vehicle", "probability", "roughness"])
def test_critical_speed_bad_input_is_one_line_exit_2(capsys, extra, fragment):
    argv = ["critical-speed", "--vehicle", "passenger-car"] + extra
    assert run(argv) == 2
    assert fragment in one_error_line(capsys)
