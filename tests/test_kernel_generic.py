"""The generic kernel: any MechanicalSystem, suspension stops and asymmetric dampers (V3),
driver speed profiles with load transfer (V4). Closed forms, solve_ivp, physical properties."""
import dataclasses
import importlib

import numpy as np
import pytest

import bumpsim
from bumpsim.errors import InputError
from bumpsim.simulate import static_equilibrium
from bumpsim.system import MechanicalSystem, PointTyre, SuspensionElement

from oracles import params, rough_road
from reference_ivp import liftoff_table, reference_solution

newmark = importlib.import_module("bumpsim.integrators.newmark")
CAR = bumpsim.vehicle_preset("passenger-car")
# a car with stops and harder rebound damping (clearances from static equilibrium)
STOPS = dict(bump_clearance1=0.025, bump_stiffness1=4e5, rebound_clearance1=0.03,
             rebound_stiffness1=4e5, Cs_rebound1=2500.0, bump_clearance2=0.025,
             bump_stiffness2=3e5, rebound_clearance2=0.035, rebound_stiffness2=3e5,
             Cs_rebound2=1800.0)
CAR_STOPS = dataclasses.replace(CAR, **STOPS)


def flat(length=40.0, dx=0.5, z=0.0):
    x = np.arange(0.0, length + dx / 2, dx)
    return bumpsim.Profile(x, np.full(x.size, z))


# --------------------------------------------------------------------------- closed forms
def _chain(n):
    """A chain of n masses on springs, the last on a tyre (a generic n-DOF system)."""
    m = np.linspace(300.0, 40.0, n)
    k = np.linspace(2e4, 6e4, n)
    K = np.zeros((n, n))
    for i in range(n - 1):
        K[i, i] += k[i]
        K[i + 1, i + 1] += k[i]
        K[i, i + 1] -= k[i]
        K[i + 1, i] -= k[i]
    Fst = m.sum() * 9.81
    tyre = PointTyre("wheel", n - 1, 2e5, 0.0, Fst, 0.0)
    return MechanicalSystem(np.diag(m), K, np.zeros((n, n)), (tyre,),
                            coordinates=tuple(f"q{i}" for i in range(n)))


@pytest.mark.parametrize("n", [2, 3, 5], ids=["n2", "n3", "n5"])
def test_free_vibration_of_any_system_follows_its_K_M_eigenpairs(n):
    # closed form: q(t) = phi cos(omega t), (omega^2, phi) the eigenpairs of (K + Kt, M)
    from scipy.linalg import eigh
    s = _chain(n)
    w2, phi = eigh(s.tyre_stiffness_matrix([True]), s.mass)
    mode = n - 1
    q0 = 1e-4 * phi[:, mode] / np.abs(phi[:, mode]).max()
    t_end = 6 * 2 * np.pi / np.sqrt(w2[mode])
    dt = 2 * np.pi / np.sqrt(w2[mode]) / 400
    t = bumpsim._checks.time_grid(t_end, dt)
    road = (np.array([-10.0, 100.0]), np.zeros(2))
    raw = newmark.integrate(s, [road], 5.0, t, 0.0, q0, dt=dt)
    want = np.cos(np.sqrt(w2[mode]) * raw.t)[:, None] * q0
    # Newmark's period error ~ (omega dt)^2 / 12 over 6 periods: 1e-3 of the amplitude
    np.testing.assert_allclose(raw.q, want, atol=2e-3 * np.abs(q0).max())
    assert raw.event_axle.size == 0


def test_stops_with_a_huge_clearance_give_the_linear_result_exactly():
    prof = rough_road(seed=5)
    far = dataclasses.replace(CAR, bump_clearance1=5.0, bump_stiffness1=1e6,
                              rebound_clearance2=5.0, rebound_stiffness2=1e6)
    assert len(far.system().elements) == 2
    a = bumpsim.simulate(CAR, prof, 50 / 3.6)
    b = bumpsim.simulate(far, prof, 50 / 3.6)
    np.testing.assert_array_equal(a.forces, b.forces)
    np.testing.assert_array_equal(a.q, b.q)
    assert b.stop_contacts.empty
    assert (b.timeseries[["stop_front", "stop_rear"]] == 0).all().all()


def test_symmetric_damper_element_gives_the_linear_result_exactly():
    # an element whose rebound damping equals Cs and whose stops are out of reach
    prof = rough_road(seed=6)
    s = CAR.system()
    el = SuspensionElement("front", (-1.0, -CAR.A, 1.0, 0.0), CAR.Cs1, CAR.Cs1, 5.0, 1e6)
    s2 = dataclasses.replace(s, elements=(el,))
    t = bumpsim._checks.time_grid(1.5, 1e-4)
    x0 = prof.start + CAR.wheelbase
    q0 = bumpsim.simulate.__globals__["static_equilibrium"](s, (prof, prof), x0)
    a = newmark.integrate(s, [(prof.x, prof.z)] * 2, 40 / 3.6, t, x0, q0, dt=1e-4)
    b = newmark.integrate(s2, [(prof.x, prof.z)] * 2, 40 / 3.6, t, x0, q0, dt=1e-4)
    np.testing.assert_array_equal(a.force, b.force)


def test_a_constant_speed_profile_gives_the_constant_speed_result_exactly(tmp_path):
    prof = rough_road(seed=7)
    V = 45 / 3.6
    a = bumpsim.simulate(CAR, prof, V)
    csv = tmp_path / "v.csv"
    csv.write_text("x_m,speed_kmh\n0,45\n10,45\n30,45\n")
    for sp in (bumpsim.SpeedProfile.constant(V), bumpsim.SpeedProfile.from_csv(csv)):
        b = bumpsim.simulate(CAR, prof, sp)
        np.testing.assert_array_equal(a.forces, b.forces)
        np.testing.assert_array_equal(a.t, b.t)
        ts = b.timeseries
        assert list(ts.columns[-2:]) == ["speed_m_s", "accel_m_s2"]
        np.testing.assert_allclose(ts.speed_m_s, V, rtol=1e-15)
        assert (ts.accel_m_s2 == 0).all()
        assert list(ts.columns[:-2]) == list(a.timeseries.columns)


def test_speed_profile_kinematics_closed_forms():
    # v linear in x: t(x) = ln(v(x)/v0)/k; constant deceleration: v^2 = v0^2 - 2 d (x - x0)
    sp = bumpsim.SpeedProfile([0.0, 50.0], [20.0, 10.0])
    k = -10.0 / 50.0
    x = np.array([10.0, 25.0, 49.0])
    t = sp.time_at(x, 0.0)
    np.testing.assert_allclose(t, np.log(sp.speed_at(x) / 20.0) / k, rtol=1e-13)
    np.testing.assert_allclose(sp.position(t, 0.0), x, rtol=1e-13)
    np.testing.assert_allclose(sp.speed_at_time(t, 0.0), 20.0 + k * x, rtol=1e-13)
    np.testing.assert_allclose(sp.acceleration_at_time(t, 0.0), k * (20.0 + k * x), rtol=1e-12)
    d = bumpsim.SpeedProfile.driver(50, 20, 3.0, 1.5, 100.0, 1.2, 2.81)
    va, vb = 50 / 3.6, 20 / 3.6
    x_brake = 100.0 - (va**2 - vb**2) / 6.0
    assert d.x[0] == pytest.approx(x_brake, rel=1e-14)
    assert d.speed_at(100.0) == pytest.approx(vb, rel=1e-14)
    xm = 0.5 * (x_brake + 100.0)
    assert d.speed_at(xm) == pytest.approx(np.sqrt(va**2 - 6.0 * (xm - x_brake)), rel=1e-14)
    # braking time (va - vb)/d; bump speed until the rear axle has left the obstacle
    tn = d.time_at_nodes(0.0)
    assert tn[1] - tn[0] == pytest.approx((va - vb) / 3.0, rel=1e-13)
    assert d.speed_at(100.0 + 1.2 + 2.81 - 1e-9) == pytest.approx(vb, rel=1e-12)
    assert d.speed_at(1e4) == pytest.approx(va)


def test_braking_pitches_the_nose_down_by_the_static_load_transfer():
    # closed form: under a constant deceleration a, the body settles at K(c) q = b a, with
    # b[pitch] = Ms h_cg (SPEC-vehicles V4); braking (a < 0) pitches the nose down
    car = dataclasses.replace(CAR, h_cg=0.55)
    prof = flat(length=400.0, dx=1.0)
    d = bumpsim.SpeedProfile.driver(60, 10, 2.0, 2.0, 300.0, 1.2, car.wheelbase)
    r = bumpsim.simulate(car, prof, d, x_end=299.0)
    s = car.system()
    q_static = np.linalg.solve(s.tyre_stiffness_matrix([True, True]), s.load_transfer * -2.0)
    assert q_static[1] < 0
    # at the end of the run, 1 m before the braking ends (after ~6.9 s of constant
    # deceleration: the transient of its onset has decayed)
    t_on = float(d.time_at(d.x[0], r.x_start))
    assert float(d.time_at(300.0, r.x_start)) > r.t_end > t_on + 5
    k = r.t.size - 1
    # 1 %: what remains of the lightly damped pitch transient of the braking onset (0.4 %)
    np.testing.assert_allclose(r.q[k], q_static, rtol=1e-2, atol=1e-7)
    # without h_cg the same run does not pitch at all
    r0 = bumpsim.simulate(CAR, prof, d, x_end=299.0)
    assert np.abs(r0.q).max() < 1e-12


def test_exact_integrator_refuses_a_varying_speed_profile():
    d = bumpsim.SpeedProfile.driver(60, 20, 3.0, 2.0, 20.0, 1.2, CAR.wheelbase)
    with pytest.raises(InputError, match="Newmark"):
        bumpsim.simulate(CAR, flat(), d, method="exact")


@pytest.mark.parametrize("text, match", [
    ("x,speed\n0,30\n", "header"),
    ("x_m,speed_kmh\n0,30\n0,40\n", "line 3"),
    ("x_m,speed_kmh\n0,30\n5,-1\n", "line 3"),
    ("x_m,speed_kmh\n0,abc\n", "line 2"),
    ("x_m,speed_kmh\n", "no data"),
], ids=["header", "not-increasing", "negative", "not-a-number", "empty"])
def test_speed_profile_csv_is_read_strictly(tmp_path, text, match):
    p = tmp_path / "v.csv"
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        bumpsim.SpeedProfile.from_csv(p)


@pytest.mark.parametrize("kw, match", [
    (dict(bump_clearance1=0.03), "bump_stiffness1"),
    (dict(rebound_stiffness2=1e5), "rebound_clearance2"),
    (dict(bump_clearance1=-0.01, bump_stiffness1=1e5), "bump_clearance1"),
    (dict(Cs_rebound2=-5.0), "Cs_rebound2"),
    (dict(h_cg=float("nan")), "h_cg"),
], ids=["clearance-alone", "stiffness-alone", "negative-clearance", "negative-damping",
        "nan-h_cg"])
def test_bad_suspension_keys_are_refused(kw, match):
    with pytest.raises(InputError, match=match):
        dataclasses.replace(CAR, **kw)


def test_toml_keys_of_v3_and_v4_are_read(tmp_path):
    d = {**CAR.to_dict(), **STOPS, "h_cg": 0.5}
    v = bumpsim.Vehicle.from_dict(d)
    assert v.bump_clearance1 == 0.025 and v.h_cg == 0.5 and len(v.system().elements) == 2
    with pytest.raises(InputError, match="unknown key 'bump_clearance'"):
        bumpsim.Vehicle.from_dict({**CAR.to_dict(), "bump_clearance": 0.02})


# --------------------------------------------------------------------------- solve_ivp
@pytest.fixture(scope="module")
def stop_crossing():
    # a rough road with the trapezoid at 60 km/h: lift-off, both stops and both damper sides
    prof = rough_road(seed=3, height=0.08)
    V = 60 / 3.6
    ref = reference_solution({**params(CAR), **STOPS}, prof.x, prof.z, V)
    r = bumpsim.simulate(CAR_STOPS, prof, V)
    return prof, V, ref, r


def test_stops_and_asymmetric_dampers_match_solve_ivp_forces(stop_crossing):
    prof, V, ref, r = stop_crossing
    t = np.arange(0.0, r.t_end, 1e-3)
    err = np.abs(r.sample(t)["force"] - ref["forces"](t)).max(axis=0) / ref["static"]
    # dt = 1e-4 s against a 1e-10 rtol reference, the linear model's bound (0.2 %)
    assert err.max() < 2e-3, err
    kinds = {k for _, _, k in ref["element_events"]}
    assert {"bump on", "rebound on", "damper"} <= kinds, kinds


def test_stops_and_asymmetric_dampers_match_solve_ivp_switches(stop_crossing):
    prof, V, ref, r = stop_crossing
    want = sorted(liftoff_table(ref, V, CAR.wheelbase), key=lambda w: (w[0], w[3]))
    lo = r.liftoffs[r.liftoffs.closed]
    assert len(want) > 0 and len(lo) == len(want)
    got = sorted(zip((lo.axle == "rear").astype(int), lo.x_start_m, lo.x_end_m))
    for (ga, gx0, gx1), (wa, _, _, wx0, wx1) in zip(got, want):
        assert ga == wa
        assert gx0 == pytest.approx(wx0, abs=1e-3) and gx1 == pytest.approx(wx1, abs=1e-3)
    # stop contacts one-to-one within 1 mm of front-axle travel
    ref_stops = []
    for axle, name in ((0, "front"), (1, "rear")):
        ev = [(t, k) for t, a, k in ref["element_events"] if a == axle and k != "damper"]
        start = {}
        for t, k in ev:
            kind = k.split()[0]
            if k.endswith("on"):
                start[kind] = t
            elif kind in start:
                ref_stops.append((name, kind, start.pop(kind), t))
    sc = r.stop_contacts
    assert len(sc) == len(ref_stops) > 0
    for row, (name, kind, t0, t1) in zip(sc.itertuples(), sorted(
            ref_stops, key=lambda s: (s[0] != "front", s[2]))):
        assert (row.axle, row.kind) == (name, kind)
        assert abs(row.t_start_s - t0) * V < 1e-3 and abs(row.t_end_s - t1) * V < 1e-3
    summ = r.summary(comfort=False)
    assert len(summ["stop_contacts"]) == len(sc)
    assert set(summ["stop_contacts"][0]) == {"axle", "kind", "t_start_s", "t_end_s",
                                              "x_start_m", "x_end_m"}


def test_timeseries_stop_columns_follow_the_stop_state(stop_crossing):
    prof, V, ref, r = stop_crossing
    ts = r.timeseries
    assert list(ts.columns[-2:]) == ["stop_front", "stop_rear"]
    assert set(np.unique(ts.stop_front)) <= {-1, 0, 1} and (ts.stop_front == 1).any()
    # away from the switches the reference says the same
    t = ts.time_s.to_numpy()[::7]
    want = ref["stops"](t)
    got = ts[["stop_front", "stop_rear"]].to_numpy()[::7]
    assert np.mean(got == want) > 0.995


# --------------------------------------------------------------------------- physical
def test_energy_never_grows_with_stops_without_road_input():
    # released from a deflected state on a flat road, undamped suspension and tyres, with
    # stops engaged: the energy (kinetic + springs + stops + tyres + gravity) never grows
    und = dataclasses.replace(CAR_STOPS, Cs1=0.0, Cs2=0.0, Ct1=0.0, Ct2=0.0, Cs_rebound1=None,
                              Cs_rebound2=None)
    s = und.system()
    q0 = np.array([-0.05, 0.02, 0.0, 0.0])      # both suspensions compressed past the stops
    t = bumpsim._checks.time_grid(3.0, 1e-4)
    road = (np.array([-10.0, 200.0]), np.zeros(2))
    raw = newmark.integrate(s, [road, road], 20.0, t, 3.0, q0, dt=1e-4)
    assert raw.element_index.size > 0
    q, qd = raw.q, raw.qdot
    E = 0.5 * np.einsum("ni,ij,nj->n", qd, s.mass, qd) + 0.5 * np.einsum(
        "ni,ij,nj->n", q, s.stiffness, q)
    for el in s.elements:
        sdef = q @ np.array(el.g)
        E += 0.5 * el.bump_stiffness * np.maximum(sdef - el.bump_clearance, 0) ** 2
        E += 0.5 * el.rebound_stiffness * np.maximum(-sdef - el.rebound_clearance, 0) ** 2
    for i, ty in enumerate(s.tyres):
        delta = ty.static_load / ty.stiffness - q[:, ty.dof]
        E += ty.static_load * q[:, ty.dof] + 0.5 * ty.stiffness * np.maximum(delta, 0) ** 2 \
            - 0.5 * ty.static_load**2 / ty.stiffness
    # Newmark's average acceleration conserves the energy of each linear piece; the located
    # switches add round-off of ~1e-9 of it
    assert np.diff(E).max() <= 1e-7 * E[0], np.diff(E).max() / E[0]


def test_newmark_converges_at_second_order_through_stop_and_contact_switches():
    prof = rough_road(seed=3, height=0.08, length=24.0)
    V = 60 / 3.6
    ref = bumpsim.simulate(CAR_STOPS, prof, V, dt=2.5e-6)
    assert len(ref.liftoffs) > 0 and len(ref.stop_contacts) > 0
    tq = np.arange(0.05, ref.t_end - 0.05, 2e-3)
    want = ref.sample(tq)["force"]
    errs = []
    for dt in (4e-4, 2e-4, 1e-4):
        r = bumpsim.simulate(CAR_STOPS, prof, V, dt=dt)
        errs.append(np.sqrt(np.mean((r.sample(tq)["force"] - want) ** 2)))
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    # near 2 through the switches (1.6 allows for the switch location error at coarse steps)
    assert order.min() > 1.6, (errs, order)


# --------------------------------------------------------------------------- chunked runs
_CHUNK_CASES = {
    # (vehicle, speed [m/s]): lift-offs over the bump; stops hit and dampers switching
    "car-rough-liftoff": (CAR, 50 / 3.6),
    "car-stops": (CAR_STOPS, 40 / 3.6),
}


@pytest.mark.parametrize("case", list(_CHUNK_CASES), ids=list(_CHUNK_CASES))
def test_a_crossing_integrated_in_chunks_equals_one_call(case):
    # the state carried between calls of NewmarkRun.advance is the whole state: chunk ends
    # anywhere (here inside the lift-offs over the bump) change no bit of the result
    vehicle, V = _CHUNK_CASES[case]
    road = rough_road(seed=3, length=60.0, bump_at=25.0)
    sys_ = vehicle.system()
    x0 = road.start + vehicle.wheelbase
    dt = 2e-4
    t = bumpsim._checks.time_grid((road.end - x0) / V, dt)
    q0 = static_equilibrium(sys_, (road, road), x0)
    roads = [(road.x, road.z)] * 2
    whole = newmark.integrate(sys_, roads, V, t, x0, q0, dt=dt)
    assert whole.event_kind.size >= 2                     # the case does switch
    ev_t = whole.event_t
    # chunk ends: near the first switch, a few steps later, and elsewhere (uneven sizes)
    k = int(np.searchsorted(t, ev_t[0]))
    cuts = sorted({k, k + 1, k + 7, t.size // 3, t.size - 2})
    run = newmark.NewmarkRun(sys_, roads, V, x0, q0, dt=dt)
    parts, lo = [], 0
    for hi in cuts + [t.size - 1]:
        parts.append(run.advance(t[lo:hi + 1], event_capacity=1))   # tiny room: retries too
        lo = hi
    assert run.t == t[-1]
    for name in ("t", "q", "qdot", "qddot", "road", "force", "contact", "stop"):
        joined = np.concatenate([getattr(p, name) for p in parts])
        np.testing.assert_array_equal(joined, getattr(whole, name), err_msg=name)
    offs = np.cumsum([0] + [p.t.size for p in parts[:-1]])
    rows = np.concatenate([p.event_row + o for p, o in zip(parts, offs)])
    np.testing.assert_array_equal(rows, whole.event_row)


def test_a_run_refuses_a_grid_that_does_not_continue_it():
    road = flat()
    sys_ = CAR.system()
    run = newmark.NewmarkRun(sys_, [(road.x, road.z)] * 2, 10.0, 5.0, np.zeros(4), dt=1e-3)
    run.advance(np.arange(0.0, 0.0105, 1e-3))
    with pytest.raises(ValueError, match="the run is at"):
        run.advance(np.arange(0.02, 0.03, 1e-3))
