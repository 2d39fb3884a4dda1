"""The metrics-only exact path (``crossing_rows(..., method="exact")``): the per-tyre metrics
accumulated inside the compiled loop agree with the same exact solution marched on the 0.1 ms
grid of ``simulate`` (to 1e-9 of the static load), and with the reduction of
``simulate(..., method="exact")``'s rows by the row-based functions (D(%), forces, lift-offs,
fields), on rough roads with bumps, car and truck, several speeds, and the full car."""
import importlib

import numpy as np
import pytest

import bumpsim
from bumpsim import roadload
from bumpsim.fullcar import full_car_preset
from bumpsim.road import default_road
from bumpsim.road.obstacles import obstacle_preset
from bumpsim.road.profile import TwoTrackProfile
from bumpsim.simulate import static_equilibrium
from bumpsim.studies import crossing_rows

exact = importlib.import_module("bumpsim.integrators.exact")

CAR = bumpsim.vehicle_preset("passenger-car")
TRUCK = bumpsim.vehicle_preset("heavy-truck")
FULL = full_car_preset("passenger-car-full")
X_B = 30.0


def road(roughness="average-principal", seed=1, length=45.0, obstacle="paper"):
    """45 m of the paper's roughness with its trapezoid at X_B."""
    return default_road(roughness, seed=seed, length=length, dx=0.05, obstacle=obstacle,
                        obstacle_at=X_B)


def edges(n=15, dL=0.40):
    return X_B + dL * np.arange(n + 1)


def grid_metrics(system, roads, V, x0, x1, q0, e, dt=1e-4):
    """The in-loop metrics of the same exact solution marched on simulate's grid (pieces end
    at every grid instant as well as at the road samples and segment edges)."""
    model = exact.ExactModel.of(system)
    t_end = (x1 - x0) / V
    t_grid = bumpsim._checks.time_grid(t_end, dt)
    pieces = exact._pieces(model, roads, V, x0, t_end, t_grid=t_grid, edges=e)
    model.march(pieces, q0, rows=t_grid.size, n_segments=e.size - 1)
    acc, dseg, nlift = model.last_metrics
    return exact.CrossingMetrics(acc, dseg[:, :e.size - 1], nlift, t_end, V, model.Fst,
                                 np.diff(e)[None, :])


def crossing_inputs(vehicle, prof):
    """The system, the tyres' road lines, the start [m] and the static equilibrium."""
    s = vehicle.system()
    roads = vehicle.tyre_roads(prof) if hasattr(vehicle, "tyre_roads") else (prof, prof)
    x0 = prof.start + s.wheelbase
    return s, [(r.x, r.z) for r in roads], x0, static_equilibrium(s, roads, x0)


def metrics_pair(vehicle, prof, V):
    s, rr, x0, q0 = crossing_inputs(vehicle, prof)
    e = edges()
    a = exact.crossing_metrics(s, rr, V, x0, prof.end, q0, edges=e)
    b = grid_metrics(s, rr, V, x0, prof.end, q0, e)
    return s, a, b


CASES = [(CAR, 30), (CAR, 60), (CAR, 90), (TRUCK, 40), (TRUCK, 80)]
IDS = ["car-30", "car-60", "car-90", "truck-40", "truck-80"]


@pytest.mark.parametrize("vehicle, kmh", CASES, ids=IDS)
def test_metrics_path_equals_the_grid_march_to_1e9_of_the_static_load(vehicle, kmh):
    prof = road(seed=kmh)
    s, a, b = metrics_pair(vehicle, prof, kmh / 3.6)
    Fst = np.array([t.static_load for t in s.tyres])
    assert np.array_equal(a.n_liftoffs, b.n_liftoffs)
    # brief: 1e-9 of the static load (D(%) in points: 100 x 1e-9)
    np.testing.assert_allclose(a.D_percent, b.D_percent, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.max_force, b.max_force, rtol=0, atol=1e-9 * Fst.max())
    np.testing.assert_allclose(a.min_force, b.min_force, rtol=0, atol=1e-9 * Fst.max())
    np.testing.assert_allclose(a.airborne_time, b.airborne_time, rtol=0, atol=1e-11)
    # the Gauss rules of F^2, F^4 on 3 ms pieces against those on 0.1 ms pieces: 1e-8
    np.testing.assert_allclose(a.dlc(Fst), b.dlc(Fst), rtol=1e-8)
    np.testing.assert_allclose(a.stress_factor(Fst), b.stress_factor(Fst), rtol=1e-8)


@pytest.mark.parametrize("vehicle, kmh", [CASES[0], CASES[2], CASES[4]],
                         ids=[IDS[0], IDS[2], IDS[4]])
def test_metrics_path_rows_agree_with_simulate_exact(vehicle, kmh):
    # the study rows from the metrics path against those reduced from simulate's rows at
    # dt = 2e-5 s (whose trapezoid D(%) and sampled extrema carry an O(dt^2) error)
    prof = road(seed=kmh)
    V = kmh / 3.6
    rows, _ = crossing_rows(vehicle, prof, V, dt=2e-5, obstacle_start=X_B, method="exact")
    r = bumpsim.simulate(vehicle, prof, V, dt=2e-5, method="exact")
    d = r.deficit(X_B)
    lo = r.liftoffs
    for i, row in enumerate(rows):
        Fst = row["static_load_N"]
        dd = d[d.axle == row["axle"]]
        ll = lo[lo.axle == row["axle"]]
        assert row["n_liftoffs"] == len(ll)
        assert row["airborne_length_m"] == pytest.approx(ll.length_m.sum(), abs=1e-8)
        assert [row[f"n_field{k}"] for k in (1, 2, 3)] == [
            int((dd.field == k).sum()) for k in (1, 2, 3)]
        # the trapezoid rule of the rows at 2e-5 s: measured below 1e-4 points
        assert row["max_D_percent"] == pytest.approx(dd.D_percent.max(), abs=1e-3)
        F = r.forces[:, i]
        # a row on a road sample holds the force after it; the one before it differs by
        # Ct V dS (the tyre damper): the supremum is the larger of the two
        ty = r.system.tyres[i]
        c = r.contact[:, i].astype(bool)
        left = F[1:] + ty.damping * V * (r._raw.slope[:-1, i] - r._raw.slope[1:, i])
        sup = max(F.max(), left[c[1:] & c[:-1]].max())
        # rows miss the peak between two instants, and a sample instant off the grid by up
        # to one row step: the force may move by the largest step-to-step change there
        assert F.max() <= row["max_force_N"] + 1e-9 * Fst
        step = np.abs(np.diff(F)[c[1:] & c[:-1]]).max()
        assert sup <= row["max_force_N"] + 1e-9 * Fst
        assert row["max_force_N"] - sup <= step
        assert row["min_force_N"] <= F.min() + 1e-9 * Fst
        assert row["dlc"] == pytest.approx(roadload.dynamic_load_coefficient(F, Fst, r.t),
                                           rel=1e-4)
        assert row["fourth_power_factor"] == pytest.approx(
            roadload.stress_factor(F, Fst, r.t, exponent=4.0), rel=1e-4)


def test_rows_of_both_methods_have_the_same_columns():
    prof = road(seed=5)
    a, _ = crossing_rows(CAR, prof, 15.0, dt=1e-4, obstacle_start=X_B)
    b, _ = crossing_rows(CAR, prof, 15.0, dt=1e-4, obstacle_start=X_B, method="exact")
    assert [list(r) for r in a] == [list(r) for r in b]
    for ra, rb in zip(a, b):
        assert ra["n_liftoffs"] == rb["n_liftoffs"]
        # Newmark at 1e-4 s against exact: forces within its O(dt^2) error (0.2 %)
        assert ra["max_force_N"] == pytest.approx(rb["max_force_N"], rel=2e-3)


def test_full_car_metrics_path_equals_the_grid_march():
    tracks = TwoTrackProfile.from_roughness(road(seed=7, obstacle=None),
                                            road(seed=8, obstacle=None),
                                            [obstacle_preset("cushion", X_B + 0.5, y=-0.4)])
    s, a, b = metrics_pair(FULL, tracks, 40 / 3.6)
    Fst = np.array([t.static_load for t in s.tyres])
    assert len(Fst) == 4
    assert np.array_equal(a.n_liftoffs, b.n_liftoffs)
    np.testing.assert_allclose(a.D_percent, b.D_percent, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.max_force, b.max_force, rtol=0, atol=1e-9 * Fst.max())
    np.testing.assert_allclose(a.min_force, b.min_force, rtol=0, atol=1e-9 * Fst.max())


def test_study_key_method_selects_the_exact_path_and_keeps_old_hashes():
    from bumpsim.errors import InputError
    from bumpsim.studies import run_chunk, study_from_dict
    from bumpsim.studies.run import plan_chunks
    d = {"name": "s", "vehicles": ["passenger-car"], "speeds_kmh": [40],
         "roughness": ["average-principal"], "realisations": 1, "seed": 3}
    newmark, ex = study_from_dict(d), study_from_dict({**d, "method": "exact"})
    assert newmark.method == "newmark" and ex.method == "exact"
    assert "method" not in newmark.normalised() and ex.hash != newmark.hash
    with pytest.raises(InputError, match='method: must be "newmark" or "exact"'):
        study_from_dict({**d, "method": "rk4"})
    (chunk,) = plan_chunks(ex)
    rows = run_chunk(ex, chunk)["rows"]
    from bumpsim.studies import study_road
    road, x_b, _ = study_road(ex, "average-principal", 0, 0)
    want, _ = crossing_rows(CAR, road, 40 / 3.6, dt=ex.dt, obstacle_start=x_b, method="exact")
    assert list(rows.max_force_N) == [w["max_force_N"] for w in want]


def _metrics_with(model, vehicle, prof, V):
    """The metrics path marched on ``model`` (its own caches) over ``prof`` at ``V``."""
    s, rr, x0, q0 = crossing_inputs(vehicle, prof)
    e = edges()
    pieces = exact._road_pieces(model, rr, x0, prof.end, e).at_speed(model, V)
    acc, dseg, nlift = model.march(pieces, q0, n_segments=e.size - 1)
    return acc.copy(), dseg.copy(), nlift.copy()


def test_a_one_piece_candidate_buffer_gives_the_same_extremes(monkeypatch):
    # interior extremes are evaluated at the end, or whenever the buffer overflows: the
    # skipped pieces cannot hold one, so the extremes are the same values either way
    prof = road(seed=11)
    ref = _metrics_with(exact.ExactModel(CAR.system()), CAR, prof, 70 / 3.6)
    monkeypatch.setattr(exact, "CANDIDATES", 1)
    one = _metrics_with(exact.ExactModel(CAR.system()), CAR, prof, 70 / 3.6)
    np.testing.assert_array_equal(one[0][:, 4:], ref[0][:, 4:])
    np.testing.assert_allclose(one[0], ref[0], rtol=1e-14)
    np.testing.assert_array_equal(one[2], ref[2])


def test_evicted_switch_states_give_the_same_metrics(monkeypatch):
    # a full car with stops and asymmetric dampers meets more switch states than a 3-slot
    # cache holds: slots are evicted (after the candidates that use them are evaluated)
    from test_exact_generic import full_nonlinear
    car = full_nonlinear()
    tracks = TwoTrackProfile.from_roughness(road(seed=7, obstacle=None),
                                            road(seed=8, obstacle=None),
                                            [obstacle_preset("cushion", X_B + 0.5, y=-0.4)])
    ref = _metrics_with(exact.ExactModel(car.system()), car, tracks, 40 / 3.6)
    monkeypatch.setattr(exact, "CACHE_SLOTS", 3)
    small = exact.ExactModel(car.system())
    got = _metrics_with(small, car, tracks, 40 / 3.6)
    assert small.meta[1] > 0 or small.meta[0] == 3      # the cache was full
    Fst = small.Fst
    np.testing.assert_array_equal(got[2], ref[2])
    assert got[2].sum() > 0
    np.testing.assert_allclose(got[0][:, 4:], ref[0][:, 4:], rtol=0, atol=1e-9 * Fst.max())
    np.testing.assert_allclose(got[1], ref[1], rtol=0, atol=1e-9 * Fst.max())


def test_road_pieces_at_speed_are_the_time_pieces():
    # the speed-independent structure (in distance) scaled by 1 / V equals the pieces built
    # in time at that speed
    s = CAR.system()
    prof = road(seed=3)
    model = exact.ExactModel.of(s)
    rr = [(prof.x, prof.z)] * 2
    x0 = prof.start + s.wheelbase
    V = 50 / 3.6
    a = exact._road_pieces(model, rr, x0, prof.end, edges()).at_speed(model, V)
    b = exact._pieces(model, rr, V, x0, (prof.end - x0) / V, edges=edges())
    assert a[0].size == b[0].size
    np.testing.assert_allclose(a[0], b[0], rtol=0, atol=1e-12)      # lengths [s]
    np.testing.assert_array_equal(a[1] >= 0, b[1] >= 0)              # cached lengths
    for k in (2, 3, 4):                                              # road, slope, segment
        np.testing.assert_allclose(a[k], b[k], rtol=0, atol=1e-12)
    np.testing.assert_allclose(a[6], b[6], rtol=0, atol=1e-10)       # boundaries [s]


def test_a_speed_slow_enough_to_split_pieces_takes_the_time_pieces():
    s = CAR.system()
    prof = road(seed=4)
    model = exact.ExactModel.of(s)
    rp = exact._road_pieces(model, [(prof.x, prof.z)] * 2, prof.start + s.wheelbase,
                            prof.end, edges())
    V = 0.5 * rp.hx_max / model.h_max
    assert rp.hx_max > model.h_max * V                  # the split path is taken
    s_, a, b = metrics_pair(CAR, prof, V)
    Fst = np.array([t.static_load for t in s_.tyres])
    np.testing.assert_allclose(a.D_percent, b.D_percent, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.max_force, b.max_force, rtol=0, atol=1e-9 * Fst.max())


def test_kept_set_ups_and_road_pieces_never_serve_another_road(monkeypatch):
    # the set-up and the road pieces are kept by identity of the vehicle and the road: rows
    # of road A, then B, then A again equal those computed with nothing kept
    import bumpsim.studies.crossing as crossing_module
    a, b = road(seed=21), road(seed=22)

    def rows(prof, kmh):
        return crossing_rows(TRUCK, prof, kmh / 3.6, dt=1e-4, obstacle_start=X_B,
                             method="exact")[0]

    kept = [rows(a, 50), rows(b, 50), rows(a, 70), rows(b, 70)]
    fresh = []
    for prof, kmh in ((a, 50), (b, 50), (a, 70), (b, 70)):
        crossing_module._SETUPS.clear()
        exact.ExactModel.of(TRUCK.system())._road_pieces.clear()
        fresh.append(rows(prof, kmh))
    assert kept == fresh
    assert kept[0] != kept[1]                    # the two roads differ
