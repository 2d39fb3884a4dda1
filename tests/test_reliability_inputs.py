"""Regression tests of issue 13, one per failure reported: each feeds that input and expects
exit status 2, one clear line naming the file, key or option, no traceback and nothing
written (docs/reliability.md has the checklist)."""
from __future__ import annotations

import dataclasses
import json
import math

import pandas as pd
import pytest

from bumpsim.cli import main

ROAD = ["--roughness", "none", "--length", "30", "--obstacle", "paper", "--at", "12"]


def run(argv):
    try:
        return main(argv)
    except SystemExit as exc:       # argparse usage errors
        return exc.code


def one_error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    lines = [e for e in err if "error" in e]
    assert len(lines) == 1, err
    assert not any("Traceback" in e for e in err), err
    return lines[0]


def write(path, text):
    path.write_text(text)
    return path


# ----------------------------------------------------------------------------- simulate
def simulate_args(tmp_path, *extra):
    return ["simulate", "--vehicle", "passenger-car", "--out", str(tmp_path / "out"),
            "--no-plots", *extra]


@pytest.fixture
def machine_of_8_gb(monkeypatch):
    """The refusals below do not depend on the memory of the machine running the tests."""
    import bumpsim.guard
    monkeypatch.setattr(bumpsim.guard, "machine_memory", lambda: 8_000_000_000)


@pytest.mark.parametrize("extra, fragments", [
    # held in memory (the exact integrator; Newmark streams such crossings in bounded memory,
    # tests/test_stream.py)
    (["--speed", "0.1", "--integrator", "exact"],
     ["estimate:", "--speed 0.1 km/h over 200 m", "memory", "--force"]),
    (["--speed", "60", "--length", "100000", "--integrator", "exact"],
     ["estimate:", "100000 m", "memory", "--force"]),
    (["--speed", "60", "--segment-length", "1e-9", *ROAD], ["segments of 1e-09 m"]),
    (["--speed", "60", "--output-dt", "1e-12", *ROAD],
     ["estimate:", "--output-dt 1e-12", "output rows"]),
    (["--speed", "60", "--dt", "1e-12", *ROAD], ["estimate:", "--dt 1e-12", "steps"]),
], ids=["speed-0.1", "length-100km", "segment-1e-9", "output-dt-1e-12", "dt-1e-12"])
def test_simulate_runaway_is_refused_with_the_estimate(tmp_path, capsys, machine_of_8_gb,
                                                       extra, fragments):
    assert run(simulate_args(tmp_path, *extra)) == 2
    line = one_error(capsys)
    for f in fragments:
        assert f in line
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("content, fragments", [
    ("x_m,z_m\n0,0\n1e300,0\n", ["x = 1e+300 m", "10 000 km"]),
    ("x_m,z_m\n0,0\n1,0\n2,1e6\n3,0\n", ["z jumps by 1e+06 m", "samples 2 and 3"]),
], ids=["x-1e300", "spike-1e6"])
def test_implausible_profile_is_refused_by_the_reader(tmp_path, capsys, content, fragments):
    prof = write(tmp_path / "road.csv", content)
    assert run(simulate_args(tmp_path, "--speed", "60", "--profile", str(prof))) == 2
    line = one_error(capsys)
    assert str(prof) in line
    for f in fragments:
        assert f in line
    assert not (tmp_path / "out").exists()


def test_profile_that_is_not_a_regular_file(tmp_path, capsys):
    assert run(simulate_args(tmp_path, "--speed", "60", "--profile", "/dev/zero")) == 2
    assert "/dev/zero is not a regular file" in one_error(capsys)
    assert not (tmp_path / "out").exists()


def test_profile_out_existing_folder_leaves_nothing(tmp_path, capsys):
    folder = tmp_path / "existing"
    folder.mkdir()
    assert run(["profile", "--out", str(folder), *ROAD]) == 2
    assert "is a folder" in one_error(capsys)
    assert not list(tmp_path.glob("*.tmp")) and not list(tmp_path.glob(".*.tmp"))
    assert list(folder.iterdir()) == []


def test_stiff_tyre_gets_a_step_warning_with_the_suggested_dt(tmp_path, capsys):
    from bumpsim.vehicles import vehicle_preset
    car = dataclasses.replace(vehicle_preset("passenger-car"), Kt1=1e15, Kt2=1e15)
    toml = tmp_path / "stiff.toml"
    toml.write_text("\n".join(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"'
                              for k, v in car.to_dict().items()) + "\n")
    assert run(["simulate", "--vehicle", str(toml), "--speed", "60", "--dt", "1e-4",
                "--out", str(tmp_path / "out"), "--no-plots", *ROAD]) == 0
    err = capsys.readouterr().err
    warn = [e for e in err.splitlines() if "coarser" in e]
    assert len(warn) == 1
    assert "dt = 0.0001 s is coarser than a tenth of the shortest natural period" in warn[0]
    assert "use dt <= 1e-07 s" in warn[0] and "--dt" in warn[0]


def test_the_paper_vehicles_get_no_step_warning_at_the_defaults(tmp_path, capsys):
    from bumpsim._checks import step_advice
    from bumpsim.vehicles import vehicle_preset
    for name in ("passenger-car", "heavy-truck"):
        assert step_advice(vehicle_preset(name), 1e-3) is None       # the study default
        assert step_advice(vehicle_preset(name), 1e-2) is not None   # 0.1 T = 8 ms / 10 ms
    T = 1 / vehicle_preset("passenger-car").natural_frequencies().max()
    assert step_advice(vehicle_preset("passenger-car"), 0.1 * T * 1.01) is not None
    assert step_advice(vehicle_preset("passenger-car"), 0.1 * T * 0.99) is None


def strict_json(path):
    def refuse(name):
        raise AssertionError(f"{path} holds {name}, not strict JSON")
    return json.loads(path.read_text(), parse_constant=refuse)


def test_flat_road_summary_is_strict_json_with_the_undefined_ratios_said(tmp_path):
    assert run(["simulate", "--vehicle", "passenger-car", "--speed", "40", "--roughness",
                "none", "--length", "30", "--obstacle", "none", "--out",
                str(tmp_path / "out"), "--no-plots"]) == 0
    summary = strict_json(tmp_path / "out" / "summary.json")
    for where in summary["comfort"].values():
        if where["a_w_m_s2"] == 0:
            assert where["crest_factor"] is None and where["mtvv_ratio"] is None
            assert where["vdv_ratio"] is None and "undefined" in where["ratios_undefined"]
    assert any(w["a_w_m_s2"] == 0 for w in summary["comfort"].values())


def test_comfort_ratios_are_numbers_when_there_is_vibration():
    import numpy as np

    from bumpsim.comfort import comfort_metrics
    fs = 1000.0
    t = np.arange(0, 4, 1 / fs)
    m = comfort_metrics(np.sin(2 * np.pi * 5 * t), fs)
    # a sine: crest factor ~ sqrt(2), MTVV/a_w ~ 1 (ISO 2631-1 6.3.3 closed forms)
    # rel 5 %: the weighting filter starts from rest, its transient lifts the first peaks
    assert m["crest_factor"] == pytest.approx(math.sqrt(2), rel=0.05)
    assert m["mtvv_ratio"] == pytest.approx(1.0, rel=0.05)     # the same transient
    assert "ratios_undefined" not in m


def test_memory_error_at_the_boundary_is_one_line(monkeypatch, capsys):
    import bumpsim.cli.simulate as sim

    def exhausted(args):
        raise MemoryError
    monkeypatch.setattr(sim, "run", exhausted)
    from bumpsim.cli import build_parser
    parser = build_parser()
    args = parser.parse_args(["simulate", "--vehicle", "passenger-car", "--speed", "60",
                              "--out", "x"])
    args.func = exhausted
    monkeypatch.setattr("bumpsim.cli.build_parser", lambda *commands: _Fixed(parser, args))
    assert main([]) == 2
    assert "out of memory" in one_error(capsys)


class _Fixed:
    def __init__(self, parser, args):
        self.parser, self.args = parser, args

    def parse_args(self, argv):
        return self.args

    def print_help(self, *a):   # pragma: no cover - not reached
        pass


def test_critical_speed_min_speed_tiny_is_refused(capsys):
    assert run(["critical-speed", "--vehicle", "passenger-car", "--criterion", "liftoff",
                "--min-speed", "1e-6"]) == 2
    assert "0.1..540 km/h" in one_error(capsys)


def test_critical_speed_runaway_scan_is_refused_with_the_estimate(capsys, machine_of_8_gb):
    assert run(["critical-speed", "--vehicle", "passenger-car", "--criterion", "liftoff",
                "--scan-step", "1e-6", "--realisations", "2000", "--roughness", "A"]) == 2
    line = one_error(capsys)
    assert "scan speeds" in line and "estimate:" in line


# ----------------------------------------------------------------------------- study files
BASE = """\
vehicles = ["passenger-car"]
speeds_kmh = [30]
roughness = ["none"]
[road]
length = 30.0
obstacle_at = 12.0
"""


@pytest.mark.parametrize("text, fragments", [
    (BASE.replace('roughness = ["none"]', 'roughness = ["none"]\ncontact = ["point"]'),
     ["contact: must be one of"]),
    (BASE.replace('roughness = ["none"]', 'roughness = ["none"]\ncontact = {a = 1}'),
     ["contact: must be one of"]),
    (BASE + 'method = {a = 1}\n', ["road.method: must be one of"]),
    (BASE.replace('roughness = ["none"]', 'roughness = ["none"]\nkeep_timeseries = [1]'),
     ["keep_timeseries: must be one of"]),
    (BASE.replace("speeds_kmh = [30]", "speeds_kmh = [1000]"),
     ["speeds_kmh[0]", "0.1..540 km/h"]),
    (BASE.replace("speeds_kmh = [30]", "speeds_kmh = [1e-9]"),
     ["speeds_kmh[0]", "0.1..540 km/h"]),
    (BASE.replace("length = 30.0", "length = 1e9"), ["road.length", "100000 m"]),
    (BASE.replace("length = 30.0", "length = 30.0\ndx = 1e-9"), ["road.dx", "road samples"]),
    (BASE.replace('roughness = ["none"]', 'roughness = ["none"]\ndt = 1e-12'),
     ["dt: must be >= 1e-07 s"]),
    (BASE.replace('roughness = ["none"]', 'roughness = ["none"]\noutput_dt = 1e-12'),
     ["output_dt: must be >= dt"]),
    (BASE + "[deficit]\nsegment_length = 1e-9\n", ["D(%) segments", "deficit.segment_length"]),
    (BASE.replace('roughness = ["none"]', 'roughness = ["none"]\nobstacles = [{preset = '
                  '"paper", at = 12.0, count = 1000000000, spacing = 5.0}]'),
     ["obstacles[0].count", "<= 10000"]),
], ids=["contact-list", "contact-table", "method-table", "keep-list", "speed-1000",
        "speed-1e-9", "length-1e9", "dx-1e-9", "dt-1e-12", "output-dt-1e-12",
        "segment-1e-9", "series-1e9"])
def test_bad_study_is_one_line_naming_file_and_key(tmp_path, capsys, text, fragments):
    toml = write(tmp_path / "bad.toml", text)
    out = tmp_path / "out"
    assert run(["study", str(toml), "--out", str(out), "--no-progress"]) == 2
    line = one_error(capsys)
    assert str(toml) in line
    for f in fragments:
        assert f in line
    assert not out.exists()


def test_study_file_with_a_byte_order_mark_is_read(tmp_path, capsys):
    toml = tmp_path / "bom.toml"
    toml.write_bytes(b"\xef\xbb\xbf" + BASE.encode())
    out = tmp_path / "out"
    assert run(["study", str(toml), "--out", str(out), "--workers", "1", "--no-progress",
                "--no-plots"]) == 0
    assert (out / "summary.json").exists()


# ----------------------------------------------------------------------------- escaping
def test_labels_are_escaped_in_rows_csv_and_aggregate_md(tmp_path):
    text = BASE.replace('roughness = ["none"]', 'roughness = ["none"]\nobstacles = ['
                        '{preset = "paper", at = 12.0, label = "=HYPERLINK(1)|x"}, '
                        '{preset = "paper", at = 12.0, label = "@sum"}]')
    toml = write(tmp_path / "esc.toml", text)
    out = tmp_path / "out"
    assert run(["study", str(toml), "--out", str(out), "--workers", "1", "--no-progress",
                "--no-plots"]) == 0
    rows = pd.read_csv(out / "rows.csv")
    assert set(rows["obstacle"]) == {"'=HYPERLINK(1)|x", "'@sum"}
    agg = pd.read_csv(out / "aggregate.csv")
    assert not agg["obstacle"].str.match(r"^[=+\-@]").any()
    md = (out / "aggregate.md").read_text()
    table = [line for line in md.splitlines() if line.startswith("| passenger-car")]
    assert len(table) == 2
    assert "=HYPERLINK(1)\\|x" in md
    for line in table:        # every row keeps its 8 cells
        assert len(line.replace("\\|", "").strip("|").split("|")) == 8


def test_escaping_functions():
    from bumpsim.escaping import csv_cell, html_text, markdown_cell
    assert [csv_cell(s) for s in ("=1+1", "+1", "-x", "@a", "\tx", "ok", "a=b")] == \
        ["'=1+1", "'+1", "'-x", "'@a", "'\tx", "ok", "a=b"]
    assert csv_cell(-1.5) == -1.5
    assert markdown_cell("a|b\nc") == "a\\|b c"
    assert html_text('<b a="1">&\'') == "&lt;b a=&quot;1&quot;&gt;&amp;&#x27;"


# ----------------------------------------------------------------------------- final check
def test_non_finite_table_or_summary_is_refused_naming_the_quantity():
    import numpy as np

    from bumpsim._checks import finite_mapping, finite_table
    from bumpsim.errors import InputError
    with pytest.raises(InputError, match=r"rows.csv: column dlc holds a non-finite value "
                                         r"\(nan\) in row 2"):
        finite_table(pd.DataFrame({"axle": ["front", "rear"], "dlc": [0.1, np.nan]}),
                     "rows.csv")
    with pytest.raises(InputError, match=r"summary.json: comfort.cg.vdv_ratio is inf"):
        finite_mapping({"comfort": {"cg": {"vdv_ratio": float("inf")}}}, "summary.json")
    finite_mapping({"a": [1.0, None, "x", {"b": 2}]}, "ok.json")      # no error
