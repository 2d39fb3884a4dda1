"""Property tests of every reader and of the command-line options (issue 13, item 5).

For any input: a valid object or an InputError, never another exception, never a non-finite
number in a result. Hypothesis profiles: ``ci`` (default; fixed, derandomised, the whole file
within a minute on 2 cores) and ``long`` (``HYPOTHESIS_PROFILE=long``: 20 times more examples,
random). Inputs are built from pieces of valid files with random damage, so that the readers
are driven deep (past the header) as well as refused early.
"""
from __future__ import annotations

import math
import os
import string
import tempfile
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from bumpsim.errors import InputError  # noqa: E402

settings.register_profile("ci", max_examples=60, derandomize=True, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.function_scoped_fixture],
                          database=None, print_blob=True)
settings.register_profile("long", max_examples=1200, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.function_scoped_fixture],
                          print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

_DIR = Path(tempfile.mkdtemp(prefix="bumpsim-fuzz-"))


def _file(name, data) -> Path:
    path = _DIR / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode("utf-8", "surrogatepass"))
    return path


def _assert_profile(p):
    """A read profile is finite, strictly increasing in x, at least two samples."""
    x = np.asarray(p.x, dtype=float)
    assert x.size >= 2 and np.all(np.isfinite(x)) and np.all(np.diff(x) > 0)
    for name in ("z", "z_left", "z_right"):
        z = getattr(p, name, None)
        if z is not None:
            z = np.asarray(z, dtype=float)
            assert z.shape == x.shape and np.all(np.isfinite(z))


# ----------------------------------------------------------------------------- text pieces
_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["", " ", "nan", "inf", "-inf", "1e308", "1e309", "-0", "0x10", "1_000",
                     "1,5", "1.5.5", "--1", "+", "e5", "\x00", "٣"]))
_separators = st.sampled_from([",", ";", "\t", " ", "|", ",,", ""])
_newlines = st.sampled_from(["\n", "\r\n", "\r"])


@st.composite
def csv_texts(draw):
    header = draw(st.sampled_from([
        "x_m,z_m", "x_m,z_m", "x_m,z_left_m,z_right_m", "z_m,x_m", "x_m,z_m,extra", "x,z", "",
        "x_m", "\ufeffx_m,z_m", '"x_m","z_m"', "# comment\nx_m,z_m"]))
    nl = draw(_newlines)
    n_cols = max(1, header.count(",") + 1)
    lines = [header]
    x = draw(st.floats(-1e3, 1e3, allow_nan=False))
    damage = draw(st.sampled_from([0.0, 0.0, 0.1, 0.5]))     # share of damaged lines
    for _ in range(draw(st.integers(0, 12))):
        if draw(st.floats(0, 1)) >= damage:   # a sensible sample: increasing x, small z
            x += draw(st.floats(0.001, 5.0))
            cells = [repr(x)] + [repr(draw(st.floats(-0.5, 0.5))) for _ in range(n_cols - 1)]
        else:
            cells = [draw(_numbers) for _ in range(draw(st.integers(0, n_cols + 1)))]
        lines.append(draw(_separators).join(cells) if damage and draw(st.integers(0, 9)) == 0
                     else ",".join(cells))
        if damage and draw(st.integers(0, 9)) == 0:
            lines.append(draw(st.sampled_from(["# note", "", "   ", "\x00\x01", "x_m,z_m"])))
    return nl.join(lines) + draw(st.sampled_from(["", nl]))


@given(text=csv_texts())
def test_profile_csv_reader_gives_a_profile_or_an_input_error(text):
    from bumpsim.io import read_profile
    path = _file("fuzz.csv", text)
    try:
        p = read_profile(path)
    except InputError:
        return
    _assert_profile(p)


@given(data=st.binary(max_size=300))
def test_profile_reader_on_arbitrary_bytes(data):
    from bumpsim.io import read_profile
    try:
        p = read_profile(_file("bytes.csv", data))
    except InputError:
        return
    _assert_profile(p)


_column = st.one_of(st.none(), st.integers(-2, 5), st.sampled_from(
    ["x_m", "z_m", "1", "2", "0", "distance", "", "z_left_m", "z_right_m", "x"]))


@given(text=csv_texts(),
       options=st.fixed_dictionaries({}, optional={
           "x": _column, "z": _column,
           "units": st.sampled_from([None, "m", "mm", "m,mm", "cm", "furlong", "", "mm,"]),
           "delimiter": st.sampled_from([None, ",", ";", "tab", "whitespace", "|", "::", ""]),
           "decimal": st.sampled_from([None, ".", ",", ";", ""]),
           "header": st.sampled_from([None, True, False, 2, "yes"])}))
def test_column_mapped_reader_gives_a_profile_or_an_input_error(text, options):
    from bumpsim.io import read_profile
    path = _file("fuzz.txt", text.replace(",", draw_sep(options)))
    try:
        p = read_profile(path, **{k: v for k, v in options.items()})
    except InputError:
        return
    _assert_profile(p)


def draw_sep(options):
    d = options.get("delimiter")
    return {";": ";", "tab": "\t", "|": "|", "whitespace": " "}.get(d, ",")


@st.composite
def erd_texts(draw):
    n_chan = draw(st.sampled_from(["1", "2", "0", "-1", "1.5", "x", ""]))
    n_scan = draw(st.sampled_from(["3", "5", "1", "0", "100000000000", "4.2", ""]))
    dx = draw(st.sampled_from(["0.25", "0", "-1", "1e-300", "1e300", "nan", "x"]))
    fmt = ",".join([n_chan, n_scan, "1", "1", "0.001", dx, "0"][:draw(st.integers(3, 8))])
    head = ["ERDFILEV2.00", fmt, "TITLE fuzz",
            draw(st.sampled_from(["UNITS m", "UNITS mm", "UNITS parsec", "UNITS", ""])),
            draw(st.sampled_from(["LUNITS m", "LUNITS", "", "LUNITS km"])),
            "SHORTNAM z", "EOH"]
    if draw(st.booleans()):
        head = [h for h in head if draw(st.integers(0, 5))]     # drop some header lines
    data = [" ".join(draw(st.lists(_numbers, max_size=3))) if draw(st.integers(0, 3)) == 0
            else repr(draw(st.floats(-0.1, 0.1))) for _ in range(draw(st.integers(0, 7)))]
    return "\n".join(head + data) + "\n"


@given(text=erd_texts(), channel=st.sampled_from([1, 2, 0, -1]))
def test_erd_reader_gives_a_profile_or_an_input_error(text, channel):
    from bumpsim.io.erd import read_erd
    try:
        p = read_erd(_file("fuzz.erd", text), channel=channel)
    except InputError:
        return
    _assert_profile(p)


# ----------------------------------------------------------------------------- TOML values
_scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**63, 2**63 - 1),
    st.booleans(), st.text(string.printable, max_size=12), st.just(""))
_tables = st.dictionaries(st.text(string.ascii_lowercase, max_size=6), _scalars, max_size=3)
_values = st.one_of(_scalars, st.lists(_scalars, max_size=3), _tables,
                    st.lists(_tables, max_size=2))


def _vehicle_values():
    from bumpsim.vehicles import vehicle_preset
    base = vehicle_preset("passenger-car").to_dict()
    return base, st.dictionaries(st.sampled_from(sorted(base) + ["model", "colour", "wheels"]),
                                 _values, max_size=4)


_VEHICLE_BASE, _VEHICLE_CHANGES = _vehicle_values()


def _assert_finite_numbers(obj):
    for v in vars(obj).values() if hasattr(obj, "__dict__") else []:
        if isinstance(v, float):
            assert math.isfinite(v)


@given(changes=_VEHICLE_CHANGES, drop=st.sets(st.sampled_from(sorted(_VEHICLE_BASE)),
                                               max_size=2))
def test_vehicle_from_dict_gives_a_vehicle_or_an_input_error(changes, drop):
    from bumpsim.io.vehicles import vehicle_from_dict
    data = {k: v for k, v in {**_VEHICLE_BASE, **changes}.items() if k not in drop}
    try:
        v = vehicle_from_dict(data, source="fuzz.toml")
    except InputError:
        return
    import dataclasses
    if dataclasses.is_dataclass(v):
        for f in dataclasses.fields(v):
            val = getattr(v, f.name)
            if isinstance(val, float):
                assert math.isfinite(val), f.name
    loads = np.asarray(v.static_loads, dtype=float)
    assert np.all(np.isfinite(loads)) and np.all(loads > 0)


@given(text=st.one_of(
    st.text(max_size=200),
    st.lists(st.sampled_from(["A = 1.8", "B = 1.01", "Ms1 = 322.41", "Kt1 = 1e400",
                              "Kt1 = nan", "name = 'x'", "[table]", "Cs1 = -1", "A = [1]",
                              "A = {a = 1}", "x = 1979-05-27", "\ufeff", "a = '''",
                              'model = "full"', "[[a]]", "A = 1e-320"]),
             max_size=8).map("\n".join)))
def test_vehicle_toml_file_gives_a_vehicle_or_an_input_error(text):
    from bumpsim.io import read_vehicle
    try:
        v = read_vehicle(_file("fuzz_vehicle.toml", text))
    except InputError:
        return
    assert np.all(np.isfinite(np.asarray(v.static_loads, dtype=float)))


# ----------------------------------------------------------------------------- study TOML
_STUDY = {"vehicles": ["passenger-car"], "speeds_kmh": [30, 50], "roughness": ["none"],
          "realisations": 2, "road": {"length": 40.0, "obstacle_at": 15.0}}
_STUDY_KEYS = ["vehicles", "speeds_kmh", "roughness", "obstacles", "realisations", "seed",
               "dt", "output_dt", "keep_timeseries", "chunk_crossings", "contact", "comfort",
               "road", "deficit", "name", "description", "bogus"]
_study_values = st.one_of(
    _values,
    st.sampled_from([{"start": 10, "stop": 1e9, "step": 1e-9}, {"start": 1, "stop": 2},
                     [{"preset": "paper", "at": 1e300}], [{"shape": "trapezoid"}],
                     {"length": 1e9}, {"segment_length": 1e-12}, ["A", "Z", "none"],
                     {"method": {"a": 1}}, 10**18, -1, 1e-12, "all", ["point"],
                     [{"preset": "paper", "count": 10**12, "spacing": 1.0}]]))


_good_study_values = st.sampled_from([
    ("speeds_kmh", {"start": 20, "stop": 60, "step": 20}), ("roughness", ["A", "none"]),
    ("obstacles", ["paper", {"shape": "trapezoid", "length": 1.0, "height": 0.05, "at": 14}]),
    ("realisations", 3), ("seed", 0), ("dt", 5e-4), ("output_dt", 0.002),
    ("keep_timeseries", "first"), ("chunk_crossings", 1), ("contact", "point"),
    ("comfort", True), ("deficit", {"segment_length": 0.5, "covered_length": 5.0}),
    ("name", "n"), ("vehicles", ["passenger-car", "heavy-truck"])])


@given(changes=st.dictionaries(st.sampled_from(_STUDY_KEYS), _study_values, max_size=2),
       good=st.lists(_good_study_values, max_size=4), damaged=st.booleans())
def test_study_from_dict_gives_a_study_or_an_input_error(changes, good, damaged):
    changes = {**dict(good), **(changes if damaged else {})}
    from bumpsim.studies import study_from_dict
    try:
        s = study_from_dict({**_STUDY, **changes})
    except InputError:
        return
    assert s.n_crossings >= 1
    for v in (s.dt, s.output_dt, s.road_length, s.road_dx, *s.speeds_kmh):
        assert math.isfinite(v) and v > 0
    from bumpsim import guard
    est = guard.study_estimate(s)        # arithmetic, whatever the size
    assert est.crossings == s.n_crossings


@given(text=st.one_of(st.text(max_size=120), st.binary(max_size=120).map(
    lambda b: b.decode("latin-1"))))
def test_study_file_gives_a_study_or_an_input_error(text):
    from bumpsim.studies import load_study
    try:
        load_study(_file("fuzz_study.toml", text))
    except InputError:
        pass


# ----------------------------------------------------------------------------- options
class _Reached(BaseException):
    """Raised instead of running: the options were accepted (a BaseException, like
    KeyboardInterrupt: the command line's last-resort handler of bugs does not take it)."""


_OPTION_VALUES = st.sampled_from(["0", "-1", "1e-300", "1e300", "nan", "inf", "-inf", "x",
                                  "", "1e-9", "0.1", "60", "1e6", "10", "200", "3", "none",
                                  "paper", "A", "tcp://127.0.0.1:1", "--", "=1"])
_SIMULATE_OPTIONS = ["--speed", "--dt", "--output-dt", "--segment-length",
                     "--covered-length", "--length", "--dx", "--roughness", "--seed",
                     "--obstacle-start", "--beta", "--gamma", "--at", "--height",
                     "--thresholds", "--channel", "--fade-in", "--road-start"]


@given(opts=st.lists(st.tuples(st.sampled_from(_SIMULATE_OPTIONS), _OPTION_VALUES),
                     max_size=4))
@hypothesis.example(opts=[("--gamma", "1e300")])          # found by the long profile
@hypothesis.example(opts=[("--beta", "1e300")])
def test_simulate_options_are_accepted_or_refused_in_one_line(opts, monkeypatch, capsys,
                                                             tmp_path):
    import sys

    import bumpsim.simulate  # noqa: F401 - the module, shadowed by the function in bumpsim
    from bumpsim.cli import main

    def reached(*a, **k):
        raise _Reached
    monkeypatch.setattr(sys.modules["bumpsim.simulate"], "simulate", reached)
    argv = ["simulate", "--vehicle", "passenger-car", "--out", str(tmp_path / "out"),
            "--no-plots"]
    if not any(o == "--speed" for o, _ in opts):
        argv += ["--speed", "40"]
    for o, v in opts:
        argv += [o, v] if o != "--thresholds" else [o, v, v]
    capsys.readouterr()
    try:
        code = main(argv)
    except _Reached:
        return
    except SystemExit as exc:       # argparse
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, (argv, err)
    lines = [e for e in err.strip().splitlines() if "error" in e]
    assert len(lines) == 1 and "Traceback" not in err, (argv, err)
    assert not (tmp_path / "out" / "summary.json").exists()


_STUDY_OPTIONS = ["--workers", "--scheduler", "--out"]


@given(opts=st.lists(st.tuples(st.sampled_from(_STUDY_OPTIONS), _OPTION_VALUES), max_size=3),
       force=st.booleans())
def test_study_options_are_accepted_or_refused_in_one_line(opts, force, monkeypatch, capsys,
                                                          tmp_path):
    import bumpsim.studies
    from bumpsim.cli import main

    def reached(*a, **k):
        raise _Reached
    monkeypatch.setattr(bumpsim.studies, "run_study", reached)
    toml = tmp_path / "s.toml"
    toml.write_text('vehicles = ["passenger-car"]\nspeeds_kmh = [30]\nroughness = ["none"]\n'
                    '[road]\nlength = 30.0\nobstacle_at = 12.0\n')
    argv = ["study", str(toml), "--no-progress"] + (["--force"] if force else [])
    if not any(o == "--out" for o, _ in opts):
        argv += ["--out", str(tmp_path / "out")]
    for o, v in opts:
        argv += [o, str(tmp_path / v) if o == "--out" and v else v]
    capsys.readouterr()
    try:
        code = main(argv)
    except _Reached:
        return
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, (argv, err)
    lines = [e for e in err.strip().splitlines() if "error" in e]
    assert len(lines) == 1 and "Traceback" not in err, (argv, err)


# ----------------------------------------------------------------------------- OpenCRG
def _crg_seeds():
    from bumpsim.io.crg import write_crg
    from bumpsim.road.profile import Profile
    x = np.arange(0.0, 3.0, 0.25)
    road = Profile(x, 0.01 * np.sin(x), name="seed")
    seeds = []
    for fmt in ("LRFI", "LDFI", "KRBI", "KDBI"):
        path = _DIR / f"seed.{fmt}.crg"
        write_crg(path, road, format=fmt)
        seeds.append(path.read_bytes())
    samples = Path("/work/shared/validation_data/opencrg")
    for name in ("handmade_straight.crg", "handmade_sloped.crg"):
        if (samples / name).is_file():
            seeds.append((samples / name).read_bytes())
    return seeds


_CRG_SEEDS = _crg_seeds()


@st.composite
def crg_files(draw):
    data = bytearray(draw(st.sampled_from(_CRG_SEEDS)))
    for _ in range(draw(st.integers(0, 4))):
        kind = draw(st.sampled_from(["flip", "cut", "drop-line", "value", "insert"]))
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        if kind == "flip":
            data[i] = draw(st.integers(0, 255))
        elif kind == "cut":
            del data[i:]
        elif kind == "drop-line":
            j = data.find(b"\n", i)
            del data[i:j + 1 if j >= 0 else len(data)]
        elif kind == "value":          # a header value replaced by something odd
            j = data.find(b"=", i)
            if j >= 0:
                k = data.find(b"\n", j)
                data[j + 1:k if k >= 0 else len(data)] = draw(st.sampled_from(
                    [b" nan", b" -1", b" 0", b" 1e300", b" 1e-300", b" x", b"", b" 3.5"]))
        else:
            data[i:i] = draw(st.sampled_from([b"$$$$\n", b"*\n", b"!\n", b"\x00" * 8,
                                              b"$ROAD_CRG\n", b"1.0e+00   "]))
    return bytes(data)


@given(data=crg_files(), v=st.sampled_from([0.0, 1.0, -5.0, 1e6]))
def test_crg_reader_gives_a_surface_or_an_input_error(data, v):
    from bumpsim.io.crg import read_crg
    try:
        surface = read_crg(_file("fuzz.crg", data))
        p = surface.profile(v)
    except InputError:
        return
    _assert_profile(p)
