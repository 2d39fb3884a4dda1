"""The explorer's computation and command line (no browser; see test_explore_browser.py)."""
import dataclasses

import numpy as np
import pytest

import bumpsim
from bumpsim.cli import main
from bumpsim.errors import InputError
from bumpsim.explorer import ExploreCase, run_case
from bumpsim.explorer.app import _finite, worst_deficit
from bumpsim.road import default_road


def _independent_worst_D(case):
    """The worst D(%) [%] of ``case`` from the public API alone."""
    vehicle = bumpsim.vehicle_preset(case.vehicle)
    road = default_road(case.roughness, case.seed, case.road_length, 0.05,
                        obstacle=case.obstacle, obstacle_at=case.obstacle_at)
    result = bumpsim.simulate(vehicle, road, case.speed_kmh / 3.6, dt=case.dt)
    # the presets used here are at most 1.20 m long: the paper's 6 m window
    return float(result.deficit(case.obstacle_at, covered_length=6.0)["D_percent"].max())


@pytest.mark.parametrize("speed", [20.0, 50.0], ids=["20kmh", "50kmh"])
def test_run_case_gives_what_simulate_gives(speed):
    case = ExploreCase(obstacle="it-50", speed_kmh=speed, comfort="off")
    _, summary, seconds = run_case(case)
    worst = max(v[0] for v in worst_deficit(summary).values())
    # the same computation by another route: equal to rounding
    assert worst == pytest.approx(_independent_worst_D(case), rel=1e-12, abs=1e-12)
    assert seconds > 0
    assert "comfort" not in summary


def test_resized_obstacle_and_no_obstacle():
    big = run_case(ExploreCase(obstacle="it-50", obstacle_height=0.06, speed_kmh=30))[1]
    small = run_case(ExploreCase(obstacle="it-50", obstacle_height=0.01, speed_kmh=30))[1]
    # a higher bump unloads the tyres more (physical property)
    assert max(v[0] for v in worst_deficit(big).values()) > \
        max(v[0] for v in worst_deficit(small).values())
    none = run_case(ExploreCase(obstacle="none", roughness="none"))[1]
    assert none["deficit"]["segments"] == [] and none["liftoffs"] == []


@pytest.mark.parametrize("change,message", [
    ({"vehicle": "bicycle"}, "unknown"), ({"speed_kmh": 0.0}, "speed"),
    ({"obstacle": "volcano"}, "unknown obstacle"), ({"obstacle_at": 1.0}, "wheelbase"),
    ({"obstacle_height": 0.0}, "height")],
    ids=["vehicle", "speed", "obstacle", "too-close", "height"])
def test_bad_inputs_are_input_errors(change, message):
    with pytest.raises(InputError, match=message):
        run_case(dataclasses.replace(ExploreCase(), **change))


def test_summary_json_has_no_nan():
    assert _finite({"a": float("nan"), "b": [np.float64(np.inf), 1.5], "c": np.int64(3)}) == \
        {"a": None, "b": [None, 1.5], "c": 3}


@pytest.mark.parametrize("argv,message", [
    (["explore", "--port", "70000"], "0..65535"),
    (["explore", "--vehicle", "bicycle", "--port", "0"], "unknown vehicle"),
    (["explore", "--speed", "-3", "--port", "0"], "speed")],
    ids=["port", "vehicle", "speed"])
def test_cli_refuses_bad_options_before_listening(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


# ---- full cars -----------------------------------------------------------------------------
def _independent_wheel_D(case, wheel):
    """The worst D(%) [%] of one wheel of a full-car ``case``, from the public API alone: the
    two-track road of SPEC-vehicles V2 (own left and right roughness, the obstacle seen by the
    wheel lines it covers) and ``bumpsim.simulate`` with the lateral offset."""
    from bumpsim.road import obstacle_preset, synthesize_two_track
    car = bumpsim.full_car_preset(case.vehicle)
    ob = obstacle_preset(case.obstacle, case.obstacle_at)
    road = synthesize_two_track(case.roughness, case.road_length, 0.05, case.seed,
                                obstacles=[ob])
    result = bumpsim.simulate(car, road, case.speed_kmh / 3.6, dt=case.dt,
                              lateral_offset=case.lateral_offset)
    covered = max(6.0, float(ob.length) + 4.8)     # the window rule of docs/model.md
    d = result.deficit(case.obstacle_at, covered_length=covered)
    return float(d[d.axle == wheel].D_percent.max())


FULL = [("passenger-car-full", "cushion", 0.0), ("passenger-car-full", "cushion", 0.6),
        ("heavy-truck-full", "it-50", -0.3)]


@pytest.mark.parametrize("vehicle, obstacle, offset", FULL,
                         ids=["car-cushion-centred", "car-cushion-offset", "truck-hump"])
def test_full_car_case_gives_what_simulate_gives_for_each_wheel(vehicle, obstacle, offset):
    case = ExploreCase(vehicle=vehicle, obstacle=obstacle, speed_kmh=30.0, comfort="off",
                       lateral_offset=offset)
    result, summary, _ = run_case(case)
    assert result.tyre_names == ("fl", "fr", "rl", "rr")
    assert summary["lateral_offset_m"] == offset
    worst = worst_deficit(summary)
    for wheel in ("fl", "fr", "rl", "rr"):
        # the same computation by another route: equal to rounding
        assert worst[wheel][0] == pytest.approx(_independent_wheel_D(case, wheel), rel=1e-12)


def test_lateral_offset_moves_a_wheel_off_the_cushion():
    """Physical property (SPEC-vehicles V2): centred, both front wheels of the car ride over
    the 1.70 m cushion; 0.95 m to the left, the left wheels (at 0.95 + 0.69 m) pass beside it
    on a flat road and are far less unloaded than the right ones, which still cross it."""
    base = dict(vehicle="passenger-car-full", obstacle="cushion", speed_kmh=30.0,
                roughness="none", comfort="off")
    centred = worst_deficit(run_case(ExploreCase(**base))[1])
    offset = worst_deficit(run_case(ExploreCase(**base, lateral_offset=0.95))[1])
    assert centred["fl"][0] == pytest.approx(centred["fr"][0], rel=1e-9)   # symmetric car
    assert offset["fr"][0] > 20.0 and offset["fl"][0] < 0.5 * offset["fr"][0]


def test_road_length_choice_keeps_the_obstacle_and_its_result():
    """A longer road adds road after the window: the D(%) of the obstacle is unchanged up to
    the different roughness realisation of a longer synthesis, on a flat road exactly."""
    short = run_case(ExploreCase(roughness="none", road_length=60.0, comfort="off"))
    long = run_case(ExploreCase(roughness="none", road_length=150.0, comfort="off"))
    assert long[0].timeseries.x_front_m.max() > 140.0 > short[0].timeseries.x_front_m.max()
    a, b = worst_deficit(short[1]), worst_deficit(long[1])
    for axle in ("front", "rear"):
        assert a[axle][0] == pytest.approx(b[axle][0], rel=1e-9, abs=1e-9)  # round-off


@pytest.mark.parametrize("change, message", [
    ({"lateral_offset": 0.5}, "full car"),
    ({"vehicle": "passenger-car-full", "contact": "footprint"}, "half car only"),
    ({"vehicle": "passenger-car-full", "lateral_offset": float("nan")}, "finite")],
    ids=["offset-on-a-half-car", "contact-on-a-full-car", "nan-offset"])
def test_full_car_inputs_refused_in_words(change, message):
    with pytest.raises(InputError, match=message):
        run_case(dataclasses.replace(ExploreCase(), **change))


@pytest.mark.parametrize("vehicle, point", [("passenger-car", "cg"),
                                            ("passenger-car-full", "seat")],
                         ids=["half-car-cg", "full-car-seat"])
def test_comfort_shown_equals_the_crossings_comfort(vehicle, point):
    """The page evaluates the comfort only where it shows it: the same numbers as
    CrossingResult.comfort() at that point, to the last bit (the same record, the same rate)."""
    result, summary, _ = run_case(ExploreCase(vehicle=vehicle, speed_kmh=30.0))
    assert list(summary["comfort"]) == [point] and "road_load" not in summary
    ref = result.comfort()[point]
    assert set(summary["comfort"][point]) <= set(ref)
    for key, value in summary["comfort"][point].items():
        assert value == ref[key], key
