"""`bumpsim paper` on reduced grids: one or two vehicles, one or several speeds, one or several
realisations. Every claim the runs cannot test says so in words ("not tested" and why), and
nothing non-finite is written (claims.json is strict JSON, no "nan" in the tables)."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from bumpsim.cli import main
from bumpsim.paper import evaluate_claims

from test_paper import _metrics, _rows as paper_rows, _segments

CAR, TRUCK = "passenger-car", "heavy-truck"
VG, AV = "very-good-principal", "average-principal"


def _rows(vehicles, speeds, levels=(VG, AV)):
    return paper_rows(_metrics, vehicles, speeds, levels)


def _finite_or_null(obj):
    """Every number in ``obj`` finite (JSON null stands for an undefined one)."""
    if isinstance(obj, dict):
        return all(_finite_or_null(v) for v in obj.values())
    if isinstance(obj, list):
        return all(_finite_or_null(v) for v in obj)
    if isinstance(obj, float):
        return math.isfinite(obj)
    return True


GRIDS = [((CAR,), (40.0,)), ((TRUCK,), (100.0,)), ((CAR,), (35.0, 60.0)),
         ((CAR, TRUCK), (40.0,)), ((CAR, TRUCK), (35.0, 60.0, 100.0))]


@pytest.mark.parametrize("vehicles, speeds", GRIDS,
                         ids=["car-one-speed", "truck-one-speed", "car-two-speeds",
                              "both-one-speed", "both-three-speeds"])
def test_claims_of_every_reduced_grid(vehicles, speeds):
    seg = _segments([5.0, 10.0, 80.0, 95.0], [False, False, True, True])
    claims = {c["claim"]: c for c in evaluate_claims(_rows(vehicles, speeds), seg)}
    assert len(claims) == 5
    text = json.dumps(list(claims.values()), allow_nan=False)   # strict JSON
    assert "nan" not in text.lower()
    car_truck = claims["The car's tyre trajectory is more disturbed than the truck's"]
    speed = claims["Higher speed gives larger load oscillations and more detachment zones"]
    if len(vehicles) == 1:
        assert car_truck["verdict"] == "not tested"
        assert f"only {vehicles[0]} was run" in car_truck["evidence"]
    else:
        assert car_truck["verdict"] == "confirmed"        # the car's DLC is 1.5 times
    if len(speeds) == 1:
        assert speed["verdict"] == "not tested"
        assert f"only {speeds[0]:g} km/h was run" in speed["evidence"]
    else:
        assert speed["verdict"] == "confirmed"
        assert speed["numbers"]["pairs"] == 2 * 2 * 4 * len(vehicles)
    assert claims["Rougher roads give more irregular contact forces"]["verdict"] == "confirmed"


def test_claims_on_a_single_roughness_level():
    seg = _segments([5.0, 80.0], [False, True])
    c = {c["claim"]: c for c in evaluate_claims(_rows((CAR,), (40.0,), levels=(VG,)), seg)}
    rough = c["Rougher roads give more irregular contact forces"]
    assert rough["verdict"] == "not tested" and VG in rough["evidence"]


@pytest.mark.parametrize("D, left, claim, words", [
    ([70.0, 90.0], [True, True], "Without separation D stays under 20 %",
     "left the road in every one of the 2 segments"),
    ([5.0, 10.0], [False, False], "Above 60 % the tyre really leaves the road",
     "no segment of the 2 reached D > 60 %"),
    ([5.0, 30.0], [False, True], "Above 60 % the tyre really leaves the road",
     "the tyre left the road in 1 of them")],
    ids=["always-airborne", "never-field-3", "airborne-below-60"])
def test_segment_claims_without_segments_to_judge(D, left, claim, words):
    c = {c["claim"]: c for c in evaluate_claims(_rows((CAR, TRUCK), (40.0, 60.0)),
                                                _segments(D, left))}
    assert c[claim]["verdict"] == "not tested"
    assert words in c[claim]["evidence"]
    assert _finite_or_null(list(c.values()))


def test_undefined_ratio_is_null_with_words():
    """A median ratio over pairs whose second member is always zero is undefined: null in the
    numbers, "undefined" in the evidence."""
    rows = _rows((CAR, TRUCK), (40.0, 60.0))
    rows.loc[rows.vehicle == TRUCK, "tyre_rms_rough_m"] = 0.0
    seg = _segments([5.0, 80.0], [False, True])
    c = {c["claim"]: c for c in evaluate_claims(rows, seg)}
    car_truck = c["The car's tyre trajectory is more disturbed than the truck's"]
    assert car_truck["numbers"]["ratio_tyre_rms"] is None
    assert "median ratio undefined" in car_truck["evidence"]
    json.dumps(list(c.values()), allow_nan=False)


@pytest.mark.parametrize("vehicles, speeds, realisations", [
    (["passenger-car"], ["40"], "1"), (["heavy-truck"], ["60"], "2")],
    ids=["car-40-one-road", "truck-60-two-roads"])
def test_paper_command_on_one_vehicle_and_one_speed(tmp_path, capsys, vehicles, speeds,
                                                    realisations):
    """The reported crash: `bumpsim paper --vehicles passenger-car --speeds 40` failed writing
    claims.json with a NaN. Now the folder is complete, strict JSON, no "nan" anywhere."""
    out = tmp_path / "p"
    assert main(["paper", "--out", str(out), "--vehicles", *vehicles, "--speeds", *speeds,
                 "--realisations", realisations, "--dt", "1e-3", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "not tested" in err and "nan" not in err.lower()
    claims = json.loads((out / "claims.json").read_text(),
                        parse_constant=lambda c: pytest.fail(f"{c} in claims.json"))
    assert _finite_or_null(claims)
    assert json.loads((out / "study.json").read_text())["cases"]
    for name in ("claims.json", "validation_tables.md", "results.md", "spread.md",
                 "results.csv", "spread.csv", "realisations.csv", "segments.csv"):
        body = (out / name).read_text().lower()
        assert "nan" not in body.replace("nan_", "") and "inf," not in body, name
    figures = {p.name for p in (out / "figures").glob("*.png")}
    if speeds == ["60"] and realisations == "2":
        assert "fig11b_deficit_spread_60kmh.png" in figures
    else:            # no empty spread figure for a speed that was not run
        assert "fig11b_deficit_spread_60kmh.png" not in figures
    spread = pd.read_csv(out / "spread.csv")
    assert np.isfinite(spread.select_dtypes("number").to_numpy()).all()
