"""What the Newmark kernel does not write per row and derives when asked (the road under the
tyres, its slope, the contact and switch flags), and the regular grid it computes itself: the
derived values are those the kernel used (its contact forces recomputed from them bit for bit),
equal the closed-form road, and are the same in one call, in chunks, for any rows asked."""
import dataclasses
import importlib

import numpy as np
import pytest

import bumpsim
from bumpsim._checks import RegularGrid, time_grid
from bumpsim.fullcar import full_car_preset
from bumpsim.road import default_road
from bumpsim.simulate import prepare_run

newmark = importlib.import_module("bumpsim.integrators.newmark")
CAR = bumpsim.vehicle_preset("passenger-car")
STOPS = dataclasses.replace(CAR, bump_clearance1=0.025, bump_stiffness1=4e5,
                            rebound_clearance1=0.03, rebound_stiffness1=4e5,
                            Cs_rebound1=2500.0)
ROAD = default_road(length=60.0, obstacle_at=30.0)

CASES = {
    "car-90": (CAR, 90 / 3.6),                       # lift-offs at the trapezoid
    "stops-70": (STOPS, 70 / 3.6),                   # stop and damper switches
    "full-car-60": (full_car_preset("passenger-car-full"), 60 / 3.6),
    "driver": (CAR, bumpsim.SpeedProfile([0.0, 30.0, 60.0], [25.0, 12.0, 20.0])),
}


def _run(vehicle, speed, dt=1e-4):
    run = prepare_run(vehicle, ROAD, speed, dt=dt)
    nr = newmark.NewmarkRun(run.system, [(r.x, r.z) for r in run.roads], run.kin,
                            run.x_start, run.q0, dt=dt)
    return run, nr


@pytest.fixture(scope="module", params=list(CASES), ids=list(CASES))
def case(request):
    vehicle, speed = CASES[request.param]
    run, nr = _run(vehicle, speed)
    return run, nr, nr.advance(RegularGrid(run.t_end, run.dt))


def test_contact_forces_recomputed_from_the_derived_road_are_the_kernels(case):
    # the derived road and slope are the values the kernel loaded the tyres with: the SPEC 4
    # force recomputed from them, in the kernel's operation order, is the kernel's bit for bit
    run, _, raw = case
    assert raw.road_pending
    vel = (run.speed_profile.speed_at_time(raw.t, run.x_start) if run.speed_profile is not None
           else np.full(raw.t.size, run.speed))
    # the speed of a profile is recomputed in numpy (not the kernel's own arithmetic): the
    # damper term then agrees to round-off only
    tol = 0.0 if run.speed_profile is None else 1e-9 * max(t.static_load for t in run.system.tyres)
    for i, ty in enumerate(run.system.tyres):
        f = ty.static_load + ty.stiffness * (raw.road[:, i] - raw.q[:, ty.dof]) + ty.damping * (
            vel * raw.slope[:, i] - raw.qdot[:, ty.dof])
        f = np.where(raw.contact[:, i].astype(bool) & (f > 0.0), f, 0.0)
        assert np.abs(f - raw.force[:, i]).max() <= tol


def test_derived_road_is_the_piecewise_linear_profile(case):
    # closed form: Z(x) by linear interpolation between the samples (np.interp, the same
    # formula), the slope that of the piece under the tyre (the piece ahead on a sample)
    run, _, raw = case
    xf = (run.speed_profile.position(raw.t, run.x_start) if run.speed_profile is not None
          else run.x_start + run.speed * raw.t)
    for i, (ty, r) in enumerate(zip(run.system.tyres, run.roads)):
        x = xf - ty.offset
        # the front position of a speed profile is recomputed in numpy: round-off of x
        assert np.abs(raw.road[:, i] - np.interp(x, r.x, r.z)).max() <= 1e-12   # [m]
        k = np.clip(np.searchsorted(r.x, x, side="right") - 1, 0, r.x.size - 2)
        near = np.minimum(np.abs(x - r.x[k]), np.abs(x - r.x[k + 1])) < 1e-9
        slope = np.diff(r.z) / np.diff(r.x)
        assert np.array_equal(raw.slope[~near, i], slope[k[~near]])


def test_contact_and_switch_flags_follow_the_switches(case):
    _, _, raw = case
    sw = np.zeros(raw.t.size, dtype=bool)
    sw[raw.event_row] = True
    sw[raw.element_row] = True
    assert np.array_equal(raw.is_switch, sw)
    c = raw.contact.astype(bool)
    assert c[0].all()
    for i in range(c.shape[1]):
        flips = np.flatnonzero(c[1:, i] != c[:-1, i]) + 1
        assert np.array_equal(flips, raw.event_row[raw.event_axle == i])
        # physical property: an airborne tyre carries no load
        assert (raw.force[~c[:, i], i] == 0.0).all()


def test_rows_asked_for_are_the_rows_of_the_whole(case):
    _, _, raw = case
    rows = np.flatnonzero(raw.is_switch)
    rows = np.unique(np.concatenate([rows, rows + 1, np.arange(0, raw.t.size, 997)]))
    rows = rows[rows < raw.t.size]
    part = raw.road_rows(rows)
    assert np.array_equal(part, raw.road[rows])
    assert np.array_equal(raw.road_rows(slice(10, 5000)), raw.road[10:5000])
    assert not raw.road_pending


@pytest.mark.parametrize("chunk", [1, 2749, 40000], ids=["steps-1", "steps-2749",
                                                        "steps-40000"])
def test_chunked_run_derives_the_same_rows(chunk):
    run, nr = _run(CAR, 90 / 3.6, dt=1e-3 if chunk == 1 else 1e-4)
    g = time_grid(run.t_end, run.dt)
    whole = _run(CAR, 90 / 3.6, dt=run.dt)[1].advance(g)
    parts = [nr.advance(g[k:k + chunk + 1]) for k in range(0, g.size - 1, chunk)]
    assert whole.event_row.size > 0
    for f in ("t", "q", "force", "road", "slope", "contact", "is_switch"):
        assert np.array_equal(np.concatenate([getattr(p, f) for p in parts]),
                              getattr(whole, f)), f


@pytest.mark.parametrize("t_end, dt", [(1.5, 1e-4), (1.23456, 1e-4), (0.25, 1e-3),
                                       (11.837, 1e-4)],
                         ids=["whole-steps", "short-last-step", "coarse", "200m-like"])
def test_regular_grid_is_time_grid(t_end, dt):
    g = RegularGrid(t_end, dt)
    t = time_grid(t_end, dt)
    assert np.array_equal(np.asarray(g), t) and len(g) == t.size and g.last == t[-1]
    assert g[-1] == t[-1] and np.array_equal(g[3:7], t[3:7])


def test_regular_grid_integrates_as_its_array():
    run, nr = _run(CAR, 90 / 3.6)
    a = nr.advance(RegularGrid(run.t_end, run.dt))
    b = _run(CAR, 90 / 3.6)[1].advance(time_grid(run.t_end, run.dt))
    # no room for the switches: the first call starts again from a new initial workspace
    c = _run(CAR, 90 / 3.6)[1].advance(RegularGrid(run.t_end, run.dt), event_capacity=1)
    assert a.event_row.size > 1
    for f in ("t", "q", "qdot", "qddot", "force", "road", "slope", "contact", "is_switch",
              "event_row", "event_kind"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
        assert np.array_equal(getattr(a, f), getattr(c, f)), f
    with pytest.raises(ValueError, match="one call"):
        nr.advance(RegularGrid(run.t_end, run.dt))
