"""The exact integrator on any MechanicalSystem (quarter, half and full car, stops, asymmetric
dampers): closed forms, the solve_ivp reference of the full car, Newmark's second-order
convergence towards it, energy conservation, and its refusals."""
import dataclasses
import importlib

import numpy as np
import pytest
from scipy.linalg import expm

import bumpsim
from bumpsim.errors import InputError
from bumpsim.fullcar import full_car_preset
from bumpsim.road.obstacles import obstacle_preset
from bumpsim.road.profile import TwoTrackProfile
from bumpsim.system import MechanicalSystem, PointTyre

from oracles import rough_road
from reference_ivp_full import liftoff_table, reference_full, stop_table

exact = importlib.import_module("bumpsim.integrators.exact")
kernel = importlib.import_module("bumpsim.integrators._exact_kernel")

CAR = bumpsim.vehicle_preset("passenger-car")
STOPS = dict(bump_clearance1=0.025, bump_stiffness1=4e5, rebound_clearance1=0.03,
             rebound_stiffness1=4e5, Cs_rebound1=2500.0, bump_clearance2=0.025,
             bump_stiffness2=3e5, rebound_clearance2=0.035, rebound_stiffness2=3e5,
             Cs_rebound2=1800.0)
CAR_STOPS = dataclasses.replace(CAR, **STOPS)
FULL = full_car_preset("passenger-car-full")


def full_nonlinear():
    """The full car with anti-roll bars, a front bump stop, a rear rebound stop and asymmetric
    dampers."""
    return FULL.replace(Karb_f=15000.0, Karb_r=6000.0, bump_clearance_f=0.04,
                        bump_stiffness_f=3e5, rebound_clearance_r=0.03, rebound_stiffness_r=2e5,
                        Cs_rebound_f=1000.0, Cs_rebound_r=800.0)


def rough(seed, n=57, dx=0.25, rms=0.004):
    rng = np.random.default_rng(seed)
    x = np.arange(n) * dx
    w = np.convolve(rng.standard_normal(n + 20), np.ones(21) / 21, mode="valid")
    return bumpsim.Profile(x, rms * w / w.std())


def off_samples(res, roads, tol=1e-9):
    """Rows at which no tyre stands on a road sample (there the tyre-damper force jumps by
    Ct V dS and the side a row belongs to is a matter of round-off)."""
    ok = np.ones(res.t.size, dtype=bool)
    x = res.front_position(res.t)
    for ty, r in zip(res.system.tyres, roads):
        xs = np.asarray(r.x)
        k = np.clip(np.searchsorted(xs, x - ty.offset), 1, xs.size - 1)
        d = np.minimum(np.abs(xs[k] - (x - ty.offset)), np.abs(xs[k - 1] - (x - ty.offset)))
        ok &= d > tol * res.speed
    return ok


# --------------------------------------------------------------------------- the propagators
@pytest.mark.parametrize("state", ["contact", "airborne-front", "stops-on"],
                         ids=["contact", "airborne-front", "stops-on"])
def test_taylor_propagator_equals_scipy_expm(state):
    # the kernel's Taylor sum of e^{Abar h} at the longest piece (rho h = 1/2) against
    # scipy's Pade exponential: the same matrix to round-off
    s = CAR_STOPS.system()
    model = exact.ExactModel(s)
    c = {"contact": (1, 1), "airborne-front": (0, 1), "stops-on": (1, 1)}[state]
    st = (1, -1) if state == "stops-on" else (0, 0)
    dm = (1, 0) if state == "stops-on" else (0, 0)
    slot = model.slot(c, st, dm)
    h = model.h_max
    model.length_map(np.array([1]), np.array([99]))
    T, T2 = model._scratch[3:5]
    kernel.build_prop(slot, 0, h, model.Abar, model.FK, model.P, model.I1, model.GR,
                      kernel.HL_X, model.tdof, T, T2, s.n_dof)
    A = model.Abar[slot]
    want = expm(A * h)
    n2 = 2 * s.n_dof
    # measured 6e-15 of the largest entry
    np.testing.assert_allclose(model.P[slot, 0], want[:n2], rtol=0,
                               atol=1e-13 * np.abs(want).max())
    # the force integral row: int_0^h c e^{A s} ds from Van Loan's block exponential
    m = A.shape[0]
    big = np.zeros((2 * m, 2 * m))
    big[:m, :m] = A
    big[:m, m:] = np.eye(m)
    J = expm(big * h)[:m, m:]
    for t, ty in enumerate(s.tyres):
        c_row = np.zeros(m)
        c_row[ty.dof] = -ty.stiffness
        c_row[s.n_dof + ty.dof] = -ty.damping
        c_row[n2 + t] = 1.0
        c_row[-1] = ty.static_load
        np.testing.assert_allclose(model.I1[slot, 0, t], c_row @ J, rtol=0,
                                   atol=1e-13 * np.abs(c_row @ J).max())


# --------------------------------------------------------------------------- closed forms
def _whole_piece_rule(g, dg, h):
    """The kernel's quadrature of F^2 and F^4 on a whole piece [0, h]."""
    x = kernel.HL_X * h
    return h * (kernel.HL_E * (g(0.0) + g(h)) + kernel.HL_D * h * (dg(0.0) - dg(h))
                + kernel.HL_W @ g(x))


@pytest.mark.parametrize("degree", range(9), ids=[f"x^{k}" for k in range(9)])
def test_whole_piece_quadrature_is_exact_to_degree_seven(degree):
    # closed form: int_0^h x^k dx = h^(k+1) / (k+1); the rule's first error is at degree 8,
    # h^9 g^(8) (1/sqrt 7 nodes, end derivatives): 1.41e-9 h^9 8! for x^8 on [0, h]
    h = 0.7
    got = _whole_piece_rule(lambda x: np.asarray(x, float) ** degree,
                            lambda x: degree * np.asarray(x, float) ** (degree - 1) if degree
                            else 0.0 * np.asarray(x, float), h)
    want = h ** (degree + 1) / (degree + 1)
    if degree <= 7:
        assert got == pytest.approx(want, rel=1e-14, abs=1e-16)
    else:
        assert (want - got) == pytest.approx(0.029025 / 2 ** 9 * h ** 9, rel=1e-3)


def test_whole_piece_quadrature_of_an_oscillating_force():
    # F^4 of a force oscillating at the wheel-hop frequency (74 rad/s, amplitude 0.5 Fst) over
    # the 3 ms pieces of 60 km/h: within 1e-12 of the closed-form integral
    w, A, h = 74.0, 0.5, 0.05 / (60 / 3.6)
    F = lambda t: 1.0 + A * np.sin(w * np.asarray(t, float))       # noqa: E731
    dF = lambda t: A * w * np.cos(w * np.asarray(t, float))          # noqa: E731
    got = _whole_piece_rule(lambda t: F(t) ** 4, lambda t: 4 * F(t) ** 3 * dF(t), h)
    ts = np.linspace(0.0, h, 20001)
    from scipy.integrate import simpson
    want = simpson(F(ts) ** 4, x=ts)
    assert got == pytest.approx(want, rel=1e-12)


def test_quarter_car_free_response_matches_the_eigen_solution():
    # a damped quarter car released from a small deflection on a flat road (tyre always in
    # contact): x(t) = V exp(L t) V^-1 x0 from the eigen-decomposition of the state matrix
    qc = bumpsim.QuarterCar.from_half_car(CAR, "front")
    s = qc.system()
    Kc = s.tyre_stiffness_matrix([True])
    Cc = s.tyre_damping_matrix([True])
    Minv = np.linalg.inv(s.mass)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ Kc, -Minv @ Cc]])
    lam, vec = np.linalg.eig(A)
    q0 = np.array([0.01, 0.002])
    x0 = np.concatenate([q0, np.zeros(2)])
    t = np.arange(0.0, 2.0, 1e-3)
    want = np.real((vec * np.exp(np.outer(t, lam))[:, None, :]) @ np.linalg.solve(vec, x0))
    road = (np.array([-100.0, 100.0]), np.zeros(2))
    out = exact.integrate(s, [road], 10.0, t, 0.0, q0)
    assert out.event_t.size == 0
    # measured 3e-15 m
    np.testing.assert_allclose(out.q, want[:, :2], rtol=0, atol=1e-10 * np.abs(q0).max())
    np.testing.assert_allclose(out.qdot, want[:, 2:], rtol=0, atol=1e-9 * np.abs(q0).max())


def test_free_fall_of_an_airborne_quarter_car_is_a_parabola():
    # a wheel lifted 5 cm above its static position (2 cm above the road's touch point:
    # delta = Fst/Kt + 0 - 0.05 < 0) with a rigid body (huge Ks) falls freely under gravity
    # until it touches: z(t) = 0.05 - g t^2 / 2, landing at delta = 0
    m_b, m_w, kt = 300.0, 40.0, 2e5
    Fst = (m_b + m_w) * 9.81
    K = np.array([[1e9, -1e9], [-1e9, 1e9]])
    s = MechanicalSystem(np.diag([m_b, m_w]), K, np.zeros((2, 2)),
                         (PointTyre("wheel", 1, kt, 0.0, Fst, 0.0),))
    z0 = Fst / kt + 0.02
    t = np.arange(0.0, 0.1, 1e-3)
    road = (np.array([-100.0, 100.0]), np.zeros(2))
    q0 = np.array([z0, z0])
    out = exact.integrate(s, [road], 10.0, t, 0.0, q0)
    # the tyre is airborne from t = 0 (Fc = Kt delta < 0): the first switch is a lift-off
    # at once, then the landing when the body and wheel have fallen by 0.02 m
    kinds = list(out.event_kind)
    assert kinds[:2] == [0, 1]
    t_land = out.event_t[1]
    # the spring is stiff, not rigid: the fall is g t^2/2 to within the spring's static sag
    # (Fst / K ~ 3e-6 m over 0.02 m: 2e-4 of the time)
    assert t_land == pytest.approx(np.sqrt(2 * 0.02 / 9.81), rel=5e-4)
    sel = (out.t < 0.9 * t_land) & ~out.is_switch
    zc = (m_b * out.q[sel, 0] + m_w * out.q[sel, 1]) / (m_b + m_w)
    # the centre of mass falls exactly as g t^2 / 2 (no external force but gravity); measured
    # 3e-12 m over 600 pieces of the stiff system (rho = 5000 1/s)
    np.testing.assert_allclose(zc, z0 - 0.5 * 9.81 * out.t[sel] ** 2, rtol=0, atol=1e-10)


# --------------------------------------------------------------------------- solve_ivp
@pytest.fixture(scope="module")
def full_case():
    """The nonlinear full car at 40 km/h over independent tracks and a cushion 0.4 m right of
    the lane centre: the front right lifts off, hits its bump stop, the rear stops in
    rebound; the reference at its default rtol 1e-10."""
    road = TwoTrackProfile.from_roughness(rough(1), rough(2),
                                          [obstacle_preset("cushion", 5.0, y=-0.4)])
    v = full_nonlinear()
    V = 40 / 3.6
    res = bumpsim.simulate(v, road, V, dt=1e-3, method="exact")
    roads = v.tyre_roads(road)
    ref = reference_full(v.to_dict(), [(r.x, r.z) for r in roads], V, x_start=res.x_start,
                         t_end=res.t_end)
    return v, res, ref, V, roads


def test_full_car_forces_match_solve_ivp(full_case):
    v, res, ref, V, roads = full_case
    ok = off_samples(res, roads) & ~res._raw.is_switch
    err = np.abs(ref["forces"](res.t[ok]) - res.forces[ok]).max(axis=0)
    # brief: within 1e-6 of each wheel's static load; measured 3e-9
    assert np.all(err / np.array(v.static_loads) < 1e-6), err / np.array(v.static_loads)


def test_full_car_liftoffs_and_stops_match_solve_ivp(full_case):
    v, res, ref, V, roads = full_case
    expected = liftoff_table(ref, V, v.wheelbase)
    lo = res.liftoffs
    assert len(expected) >= 1 and len(lo) == len(expected)
    for (corner, t0, t1, _, _), row in zip(expected, lo.itertuples()):
        assert row.axle == corner
        # measured 2e-11 s: the reference's own event tolerance
        assert abs(row.t_start_s - t0) < 1e-9 and abs(row.t_end_s - t1) < 1e-9
    stops = stop_table(ref)
    sc = res.stop_contacts
    assert {k for _, k, _, _ in stops} == {"bump", "rebound"} and len(sc) == len(stops)
    for (corner, kind, t0, t1), row in zip(sorted(stops), sc.sort_values(
            ["axle", "t_start_s"]).itertuples()):
        assert (row.axle, row.kind) == (corner, kind)
        assert abs(row.t_start_s - t0) < 1e-9 and abs(row.t_end_s - t1) < 1e-9


def test_exact_result_has_the_newmark_outputs(full_case):
    v, res, ref, V, roads = full_case
    nm = bumpsim.simulate(v, res.profile, V, dt=1e-3)
    assert list(res.timeseries.columns) == list(nm.timeseries.columns)
    assert res.t.size >= nm.t.size - 4 and res.summary(comfort=False)["integrator"] == "exact"


# --------------------------------------------------------------------------- Newmark's order
def test_newmark_converges_to_exact_at_second_order_through_stops_and_liftoff():
    prof = rough_road(seed=3, height=0.08, length=24.0)
    V = 60 / 3.6
    ex = bumpsim.simulate(CAR_STOPS, prof, V, dt=4e-4, method="exact")
    assert len(ex.liftoffs) > 0 and len(ex.stop_contacts) > 0
    tq = np.arange(0.05, ex.t_end - 0.05, 2e-3)
    want = ex.sample(tq)["force"]
    errs = []
    for dt in (4e-4, 2e-4, 1e-4):
        r = bumpsim.simulate(CAR_STOPS, prof, V, dt=dt)
        errs.append(np.sqrt(np.mean((r.sample(tq)["force"] - want) ** 2)))
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert order.min() > 1.8, (errs, order)


# --------------------------------------------------------------------------- physical
def test_energy_is_conserved_through_stops_and_liftoffs_without_damping():
    # undamped suspension and tyres, flat road, released from a deflected state hard enough to
    # hit the stops and to lift the wheels off: the exact solution conserves the energy
    # (kinetic + springs + stops + tyres + gravity) to round-off through every switch
    und = dataclasses.replace(CAR_STOPS, Cs1=0.0, Cs2=0.0, Ct1=0.0, Ct2=0.0, Cs_rebound1=None,
                              Cs_rebound2=None)
    s = und.system()
    q0 = np.array([-0.06, 0.02, 0.0, 0.0])
    t = np.arange(0.0, 3.0, 1e-3)
    road = (np.array([-10.0, 200.0]), np.zeros(2))
    raw = exact.integrate(s, [road, road], 20.0, t, 3.0, q0)
    assert raw.element_index.size > 0 and np.any(raw.event_kind == 0)
    q, qd = raw.q, raw.qdot
    E = 0.5 * np.einsum("ni,ij,nj->n", qd, s.mass, qd) + 0.5 * np.einsum(
        "ni,ij,nj->n", q, s.stiffness, q)
    for el in s.elements:
        sdef = q @ np.array(el.g)
        E += 0.5 * el.bump_stiffness * np.maximum(sdef - el.bump_clearance, 0) ** 2
        E += 0.5 * el.rebound_stiffness * np.maximum(-sdef - el.rebound_clearance, 0) ** 2
    for ty in s.tyres:
        delta = ty.static_load / ty.stiffness - q[:, ty.dof]
        E += ty.static_load * q[:, ty.dof] + 0.5 * ty.stiffness * np.maximum(delta, 0) ** 2 \
            - 0.5 * ty.static_load ** 2 / ty.stiffness
    # measured 4e-13 of the initial energy over 3 s (Newmark's bound in its test: 1e-7)
    assert np.abs(E - E[0]).max() <= 1e-10 * E[0], np.abs(E - E[0]).max() / E[0]


# --------------------------------------------------------------------------- refusals
def test_a_varying_speed_profile_is_refused_with_the_method_named():
    d = bumpsim.SpeedProfile.driver(60, 20, 3.0, 2.0, 20.0, 1.2, CAR.wheelbase)
    road = (np.array([0.0, 400.0]), np.zeros(2))
    with pytest.raises(InputError, match='method = "exact".*method = "newmark"'):
        exact.integrate(CAR.system(), [road, road], d, np.arange(0, 1, 1e-3), 5.0, np.zeros(4))
