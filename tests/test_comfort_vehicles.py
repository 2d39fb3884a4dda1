"""ISO 2631-1 comfort of any vehicle (quarter, half, full car) from the system's own
coordinates: at the CG, above each tyre and at the seat (heave + pitch + roll).

Oracles: the published Wk weighting (ISO 2631-1 Table 3) of a pure-heave sinusoid, closed-form
rigid-body kinematics (``z'' + x theta'' + y phi''``), and physical properties: roll is felt
off the centre line only; a symmetric road gives no roll; ``full_car(half)`` on identical tracks
is the half car (SPEC-vehicles V1)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import bumpsim
from bumpsim.comfort import body_comfort, vehicle_comfort
from bumpsim.errors import InputError
from bumpsim.road import default_road, obstacle_preset
from bumpsim.road.profile import TwoTrackProfile

HALF = bumpsim.vehicle_preset("passenger-car")
FULL = bumpsim.full_car(HALF, Tf=1.50, Tr=1.48, Jx=450.0)
QUARTER = bumpsim.QuarterCar.from_half_car(HALF, "front")
TABLE = pd.read_csv(Path(__file__).parent / "data" / "comfort"
                    / "iso2631_1_table3_nominal_Wk_Wd.csv")
FS = 1000.0
T = np.arange(0.0, 60.0, 1 / FS)


def systems():
    return [("half", HALF.system()), ("full", FULL.system()), ("quarter", QUARTER.system())]


def motion(system, **amplitudes):
    """qddot with the named coordinates' accelerations (others zero)."""
    a = np.zeros((T.size, system.n_dof))
    for name, series in amplitudes.items():
        if name in system.coordinates:
            a[:, system.coordinates.index(name)] = series
    return a


@pytest.mark.parametrize("f", [2.0, 4.0, 6.3, 12.5], ids=["2Hz", "4Hz", "6.3Hz", "12.5Hz"])
@pytest.mark.parametrize("name, system", systems(), ids=[n for n, _ in systems()])
def test_pure_heave_sinusoid_gives_the_published_wk_value(name, system, f):
    heave = "body" if "body" in system.coordinates else "heave"
    amp = 0.8
    c = vehicle_comfort(system, T, motion(system, **{heave: amp * np.sin(2 * np.pi * f * T)}),
                        seat=(0.4, 0.3), fs=FS)
    wk = TABLE.loc[np.isclose(TABLE.f_nominal_Hz, f), "Wk_x1000_table3"].item() / 1000
    # every body point moves with the heave; Table 3 gives 3 digits, and the record holds the
    # filter's start from rest (0.4 Hz high pass): within 0.5 %
    assert set(c) == {"cg", "seat", *(t.name for t in system.tyres)}
    for where, m in c.items():
        assert m["a_w_m_s2"] == pytest.approx(wk * amp / np.sqrt(2), rel=5e-3), where


@pytest.mark.parametrize("name, system", systems()[:2], ids=["half", "full"])
def test_pitch_and_roll_points_follow_rigid_body_kinematics(name, system):
    rng = np.random.default_rng(3)
    # a broadband motion: heave, pitch and roll accelerations from filtered noise
    w = [np.convolve(rng.standard_normal(T.size), np.ones(40) / 40, "same") for _ in range(3)]
    a = motion(system, heave=w[0], pitch=w[1], roll=w[2])
    seat = (0.6, 0.35)
    c = vehicle_comfort(system, T, a, seat=seat, fs=FS)
    ref = {"cg": w[0], "seat": w[0] + seat[0] * w[1] + ("roll" in system.coordinates)
           * seat[1] * w[2]}
    A = system.cg_offset
    for t in system.tyres:
        ref[t.name] = w[0] + (A - t.offset) * w[1] + ("roll" in system.coordinates) \
            * t.lateral * w[2]
    from bumpsim.comfort import comfort_metrics
    for where, acc in ref.items():
        # the same record, weighted the same way: round-off
        assert c[where]["vdv_m_s1_75"] == pytest.approx(
            comfort_metrics(acc, FS)["vdv_m_s1_75"], rel=1e-12), where
    if name == "half":
        old = body_comfort(T, w[0], w[1], HALF.A, HALF.B, fs=FS)
        for where in ("cg", "front", "rear"):
            assert c[where]["a_w_m_s2"] == pytest.approx(old[where]["a_w_m_s2"], rel=1e-12)


def test_roll_is_felt_off_the_centre_line_only():
    system = FULL.system()
    f, amp = 4.0, 0.5                         # [Hz], [rad/s^2]
    a = motion(system, roll=amp * np.sin(2 * np.pi * f * T))
    wk = TABLE.loc[np.isclose(TABLE.f_nominal_Hz, f), "Wk_x1000_table3"].item() / 1000
    on_line = vehicle_comfort(system, T, a, seat=(1.2, 0.0), fs=FS)
    assert on_line["seat"]["a_w_m_s2"] == 0.0 and on_line["cg"]["a_w_m_s2"] == 0.0
    for y in (0.4, -0.4):
        c = vehicle_comfort(system, T, a, seat=(1.2, y), fs=FS)
        # the published Wk at 4 Hz of the seat's y phi'': 0.5 % as above
        assert c["seat"]["a_w_m_s2"] == pytest.approx(wk * 0.4 * amp / np.sqrt(2), rel=5e-3)
    # the wheels at +-T/2: equal in magnitude
    assert c["fl"]["a_w_m_s2"] == pytest.approx(wk * FULL.Tf / 2 * amp / np.sqrt(2), rel=5e-3)
    assert c["fl"]["a_w_m_s2"] == pytest.approx(c["fr"]["a_w_m_s2"], rel=1e-12)


@pytest.mark.parametrize("kmh, height", [(15, 0.015), (40, 0.07)],
                         ids=["no-liftoff", "liftoff"])
def test_half_and_full_car_of_it_feel_the_same_on_identical_tracks(kmh, height):
    road = default_road("none", length=30.0, obstacle="paper", obstacle_at=12.0, height=height)
    half = bumpsim.simulate(HALF, road, kmh / 3.6, dt=5e-4)
    full = bumpsim.simulate(FULL.replace(seat_x=0.5), road, kmh / 3.6, dt=5e-4)
    assert (len(half.liftoffs) > 0) == (kmh == 40)
    ch = half.comfort(fs=FS, seat=(0.5, 0.0))
    cf = full.comfort(fs=FS)
    assert cf["seat"]["seat_x_m"] == 0.5
    # the same motion; the full car's history also holds the switch instants of the axle's
    # other wheel (equal to round-off, so distinct nodes), which the linear resampling onto
    # the uniform grid sees: 1e-6 with lift-off, round-off without
    tol = 1e-6 if kmh == 40 else 1e-9
    for key in ("a_w_m_s2", "vdv_m_s1_75", "mtvv_m_s2"):
        assert cf["seat"][key] == pytest.approx(ch["seat"][key], rel=tol)
        assert cf["cg"][key] == pytest.approx(ch["cg"][key], rel=tol)
        for axle, wheels in (("front", ("fl", "fr")), ("rear", ("rl", "rr"))):
            for w in wheels:
                assert cf[w][key] == pytest.approx(ch[axle][key], rel=tol), (w, key)


def test_symmetric_road_no_roll_one_sided_bump_rolls():
    road = TwoTrackProfile.from_roughness(default_road("C", seed=4, length=30.0,
                                                       obstacle=None), None,
                                          [obstacle_preset("paper", 12.0)])
    V = 30 / 3.6
    sym = bumpsim.simulate(FULL, road, V, dt=5e-4)
    centre = sym.comfort(fs=FS, seat=(0.3, 0.0))["seat"]["a_w_m_s2"]
    side = sym.comfort(fs=FS, seat=(0.3, 0.45))["seat"]["a_w_m_s2"]
    # physical: identical tracks give no roll, so a seat off the centre line feels the same
    assert side == pytest.approx(centre, rel=1e-9)
    one = TwoTrackProfile.from_roughness(default_road("C", seed=4, length=30.0,
                                                      obstacle=None), None,
                                         [obstacle_preset("paper", 12.0, width=1.0, y=0.75)])
    res = bumpsim.simulate(FULL, one, V, dt=5e-4)
    left = res.comfort(fs=FS, seat=(0.3, 0.45))["seat"]["a_w_m_s2"]
    right = res.comfort(fs=FS, seat=(0.3, -0.45))["seat"]["a_w_m_s2"]
    assert left > 1.05 * right                  # the bump under the left wheels


def test_quarter_car_comfort_is_its_body():
    q = QUARTER
    road = default_road("none", length=20.0, obstacle="paper", obstacle_at=8.0)
    res = bumpsim.simulate(q, road, 20 / 3.6, dt=5e-4)
    c = res.comfort(fs=FS)
    names = [t.name for t in res.system.tyres]
    assert set(c) == {"cg", "seat", *names}
    assert c["cg"]["a_w_m_s2"] > 0.1
    for k in names + ["seat"]:
        assert c[k]["a_w_m_s2"] == c["cg"]["a_w_m_s2"]


def test_bad_seat_and_shape_are_input_errors():
    system = HALF.system()
    with pytest.raises(InputError, match="seat position"):
        vehicle_comfort(system, T, motion(system), seat=(np.nan, 0.0), fs=FS)
    with pytest.raises(InputError, match="qddot"):
        vehicle_comfort(system, T, np.zeros((T.size, 3)), fs=FS)
