"""The exact (matrix-exponential) integrator: closed forms, the solve_ivp reference, Newmark's
order of convergence against it, and the published reference case."""
import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest

import bumpsim
import bumpsim.integrators  # noqa: F401  (registers bumpsim.integrators.exact)

from reference_ivp import reference_solution

from oracles import params, rough_road, undamped

exact_integrate = sys.modules["bumpsim.integrators.exact"].integrate

CAR = bumpsim.vehicle_preset("passenger-car")
TRUCK = bumpsim.vehicle_preset("heavy-truck")
EXAMPLES = Path(__file__).parent / "data"      # the published case (tests/data/README.md)



def on_grid(r, step):
    """Indices of the non-switch rows of ``r`` at multiples of ``step`` [s]."""
    k = np.flatnonzero(~r.is_switch)
    n = r.t[k] / step
    return k[np.abs(n - np.rint(n)) < 1e-6]



# --------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize("mode", [0, 1, 2, 3], ids=["bounce", "pitch", "hop-front", "hop-rear"])
def test_free_vibration_in_a_mode_is_reproduced_to_round_off(mode):
    # closed form: q(t) = phi cos(omega t), omega^2 the eigenvalues of (K, M); the exact method
    # has no period error, so only round-off separates them (Newmark's test allows 2e-3)
    from scipy.linalg import eigh
    v = undamped(CAR)
    w2, phi = eigh(v.stiffness_matrix(), v.mass_matrix())
    q0 = 1e-4 / np.abs(phi[:, mode]).max() * phi[:, mode]
    t = np.arange(0, 2.0, 1e-3)
    x = np.array([0.0, 100.0])
    out = exact_integrate(v, [(x, np.zeros(2))] * 2, 10.0, t, 50.0, q0, dt=1e-3)
    want = np.outer(np.cos(np.sqrt(w2[mode]) * t), q0)
    assert out.event_t.size == 0
    # measured 4e-14 to 6e-14 of the amplitude over 2000 pieces
    np.testing.assert_allclose(out.q, want, rtol=0, atol=1e-11 * np.abs(q0).max())


@pytest.mark.parametrize("vehicle", [CAR, TRUCK], ids=["car", "truck"])
def test_ramp_road_matches_particular_plus_modal_solution(vehicle):
    # A constant 3 % grade under both axles, sampled every 0.3 m (pieces end at every sample),
    # from static equilibrium on it (SPEC 3). Closed form: the load is affine in time,
    # F(t) = F0 + F1 t, so q_p = alpha + beta t with K beta = F1, K alpha + C beta = F0, plus the
    # free response from the eigen-decomposition of the state matrix (not a matrix exponential).
    G, V = 0.03, 20.0
    x = np.arange(0.0, 80.0 + 1e-9, 0.3)
    prof = bumpsim.Profile(x, G * x)
    r = bumpsim.simulate(vehicle, prof, V, dt=1e-3, method="exact", x_end=60.0)
    assert r.liftoffs.empty
    K, C, M = vehicle.stiffness_matrix(), vehicle.damping_matrix(), vehicle.mass_matrix()
    Kt = np.array([vehicle.Kt1, vehicle.Kt2])
    Ct = np.array([vehicle.Ct1, vehicle.Ct2])
    Z0 = G * np.array([r.x_start, r.x_start - vehicle.wheelbase])
    F0 = np.r_[0.0, 0.0, Kt * Z0 + Ct * V * G]
    F1 = np.r_[0.0, 0.0, Kt * V * G]
    beta = np.linalg.solve(K, F1)
    alpha = np.linalg.solve(K, F0 - C @ beta)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K, -Minv @ C]])
    lam, W = np.linalg.eig(A)
    coef = np.linalg.solve(W, np.r_[r.q[0] - alpha, -beta])
    free = np.real((W[None, :, :] * np.exp(np.outer(r.t, lam))[:, None, :]) @ coef)
    want_q = alpha + np.outer(r.t, beta) + free[:, :4]
    want_v = beta + free[:, 4:]
    scale = np.abs(want_q - want_q[0]).max()
    # measured 1e-14 (displacements) and 3e-13 (velocities) relative; the eigenvector basis
    # is conditioned to ~2e2, so 1e-11 leaves room for the round-off of the closed form
    np.testing.assert_allclose(r.q, want_q, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(r.qdot, want_v, rtol=0, atol=1e-11 * np.abs(want_v).max())


def test_solution_does_not_depend_on_the_output_grid():
    # exactness: the grid only says where rows are written; a 1 ms and a 0.1 ms grid give the
    # same state at their common instants (Newmark's would differ by its O(dt^2) error, ~1e-5)
    prof = rough_road(seed=3)
    V = 60 / 3.6
    a = bumpsim.simulate(CAR, prof, V, dt=1e-3, method="exact")
    b = bumpsim.simulate(CAR, prof, V, dt=1e-4, method="exact")
    np.testing.assert_allclose(a._raw.event_t, b._raw.event_t, rtol=0, atol=1e-12)
    ia, ib = on_grid(a, 1e-3), on_grid(b, 1e-3)
    np.testing.assert_allclose(a.t[ia], b.t[ib], rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.q[ia], b.q[ib], rtol=0, atol=1e-11)
    assert len(a.liftoffs) > 0


# --------------------------------------------------------------------------- independent reference
CASES = {
    "car-60-rough": (CAR, 60, dict(seed=3)),
    "car-100-rough-offset": (CAR, 100, dict(seed=5, offset=0.3)),
    "truck-60-rough": (TRUCK, 60, dict(seed=7, length=36.0, bump_at=18.0)),
}


@pytest.fixture(scope="module", params=list(CASES), ids=list(CASES))
def crossing(request):
    vehicle, kmh, road_kw = CASES[request.param]
    prof = rough_road(**road_kw)
    V = kmh / 3.6
    ref = reference_solution(params(vehicle), prof.x, prof.z, V)     # DOP853, rtol 1e-10
    return vehicle, prof, V, ref, bumpsim.simulate(vehicle, prof, V, method="exact")


def test_exact_matches_solve_ivp_forces(crossing):
    vehicle, prof, V, ref, r = crossing
    # rows where an axle stands on a road sample are left out: there the tyre-damper force
    # jumps by Ct V dS, and which side a floating-point position falls on is arbitrary
    xs = r.x_axles
    on_kink = np.zeros(r.t.size, bool)
    for i in range(2):
        k = np.clip(np.searchsorted(prof.x, xs[:, i]), 1, prof.x.size - 1)
        on_kink |= np.minimum(np.abs(prof.x[k] - xs[:, i]), np.abs(xs[:, i] - prof.x[k - 1])) < 1e-9
    sel = ~r.is_switch & ~on_kink
    assert sel.sum() > 0.9 * r.t.size
    err = np.abs(r.forces[sel] - ref["forces"](r.t[sel])).max(axis=0) / ref["static"]
    # measured 1e-9 to 2e-8 of the static load against a 1e-10 rtol reference (1e-11 at rtol
    # 1e-12, so the difference is the reference's): 1e-6 leaves a margin of 50
    assert err.max() < 1e-6, err


def test_exact_matches_solve_ivp_switches(crossing):
    vehicle, prof, V, ref, r = crossing
    want = np.array(ref["events"])
    assert len(want) >= 2, "each case is chosen to lift a tyre off and land it"
    raw = r._raw
    assert raw.event_t.size == len(want)
    np.testing.assert_array_equal(raw.event_axle, want[:, 1].astype(int))
    np.testing.assert_array_equal(raw.event_kind, want[:, 2].astype(int))
    # switch positions V t within 1e-6 m (measured 4e-10 to 5e-9 m at rtol 1e-10)
    np.testing.assert_allclose(V * raw.event_t, V * want[:, 0], rtol=0, atol=1e-6)
    # the switch state is the reference's at that instant, and the rule holds there: Fc = 0
    # at a lift-off, the tyre compression 0 at a re-contact
    st, _ = ref["state"](want[:, 0])
    np.testing.assert_allclose(r.q[raw.event_row], st[:, :4], rtol=0, atol=1e-9)
    for row, axle, kind in zip(raw.event_row, raw.event_axle, raw.event_kind):
        delta = r.compression[row, axle]
        if kind == 1:
            assert abs(delta) < 1e-12
        else:
            Fst, Kt, Ct = vehicle.static_loads[axle], (vehicle.Kt1, vehicle.Kt2)[axle], \
                (vehicle.Ct1, vehicle.Ct2)[axle]
            fc = Kt * delta + Ct * (r.road_rate[row, axle] - r.qdot[row, 2 + axle])
            assert abs(fc) < 1e-6 * Fst


# --------------------------------------------------------------------------- Newmark's order
@pytest.mark.parametrize("vehicle,kmh,road_kw", [(CAR, 60, dict(seed=3)),
                                                  (TRUCK, 60, dict(seed=7, length=36.0,
                                                                   bump_at=18.0))],
                         ids=["car-60", "truck-60"])
def test_newmark_converges_to_the_exact_solution_at_second_order(vehicle, kmh, road_kw):
    prof = rough_road(**road_kw)
    V = kmh / 3.6
    ex = bumpsim.simulate(vehicle, prof, V, dt=4e-4, method="exact")
    grid = on_grid(ex, 4e-4)
    n_lo = len(ex.liftoffs)
    assert n_lo > 0, "lift-off is part of the test"
    errors = []
    for dt in (4e-4, 2e-4, 1e-4):
        r = bumpsim.simulate(vehicle, prof, V, dt=dt)
        sel = on_grid(r, 4e-4)                                        # the common 0.4 ms grid
        np.testing.assert_allclose(r.t[sel], ex.t[grid], rtol=0, atol=1e-12)
        assert len(r.liftoffs) == n_lo
        e_q = np.abs(r.q[sel] - ex.q[grid]).max()
        e_f = (np.abs(r.forces[sel] - ex.forces[grid]) / vehicle.static_loads).max()
        e_x = max(np.abs(r.liftoffs.x_start_m - ex.liftoffs.x_start_m).max(),
                  np.abs(r.liftoffs.x_end_m - ex.liftoffs.x_end_m).max())
        errors.append((e_q, e_f, e_x))
    errors = np.array(errors)
    order = np.log2(errors[:-1] / errors[1:])
    # measured 1.94-2.00 (displacement, force, lift-off position) for both halvings
    assert (order > 1.8).all(), order


# --------------------------------------------------------------------------- published case
def test_published_reference_case_end_to_end():
    ref = json.loads((EXAMPLES / "reference_car_60kmh.json").read_text())
    prof = bumpsim.read_profile(EXAMPLES / "flat_trapezoid.csv")
    r = bumpsim.simulate(CAR, prof, 60 / 3.6, method="exact")
    summary = r.summary(obstacle_start=20.0)
    got = sorted(summary["liftoffs"], key=lambda e: (e["axle"], e["x_start_m"]))
    want = sorted(ref["liftoffs"], key=lambda e: (e["axle"], e["x_start_m"]))
    assert [g["axle"] for g in got] == [w["axle"] for w in want]
    for g, w in zip(got, want):
        # the reference is printed to 1e-5 m; 0.1 mm
        assert g["x_start_m"] == pytest.approx(w["x_start_m"], abs=1e-4)
        assert g["x_end_m"] == pytest.approx(w["x_end_m"], abs=1e-4)
    segs = {(s["axle"], round(s["x_start_m"], 3)): s for s in summary["deficit"]["segments"]}
    for w in ref["deficit"]["segments"]:
        g = segs[(w["axle"], round(w["x_start_m"], 3))]
        # D(%) within 0.05 points (the reference integrates a 0.05 ms solution, ours 0.1 ms)
        assert g["D_percent"] == pytest.approx(w["D_percent"], abs=0.05)
        assert g["field"] == w["field"]
    with open(EXAMPLES / "reference_car_60kmh_forces.csv", newline="") as f:
        rows = np.array([[float(c) for c in row] for row in list(csv.reader(f))[1:]])
    ts = r.timeseries
    ms = np.rint(ts.time_s.to_numpy() * 1000)
    on_ms = np.abs(ts.time_s.to_numpy() * 1000 - ms) < 1e-6
    table = dict(zip(ms[on_ms].astype(int),
                     ts[["force_front_N", "force_rear_N"]].to_numpy()[on_ms]))
    keys = np.rint(rows[:, 0] * 1000).astype(int)
    assert all(k in table for k in keys)
    got_f = np.array([table[k] for k in keys])
    err = np.abs(got_f - rows[:, 1:]).max(axis=0) / [ref["static_load_N"]["front"],
                                                     ref["static_load_N"]["rear"]]
    # within 0.05 % of the static load (the CSV is printed to 1e-3 N)
    assert err.max() < 5e-4, err
