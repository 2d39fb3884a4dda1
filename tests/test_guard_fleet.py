"""The resource guard for fleet studies: estimated up to their cap of crossings, each vehicle
class at its share and its own speed law (a fleet study once ran unestimated).

Oracles: closed forms (exact path: pieces per crossing times crossings; Newmark: the mean
travel time of each class's law), the travel times of the crossings the study actually draws,
and the command line refusing a fleet study too large to run."""
from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy import integrate

from bumpsim import guard
from bumpsim.cli import main
from bumpsim.studies import study_from_dict
from bumpsim.studies.adaptive import plan_fleet_chunks
from bumpsim.studies.traffic import batch_draws, max_batches

FLEET = {
    "name": "guard-fleet",
    "roughness": ["very-good-principal", "average-principal"],
    "obstacles": ["it-50", "paper"],
    "seed": 4,
    "road": {"length": 120.0, "obstacle_at": 60.0},
    "speed": {"distribution": "p85", "v85_kmh": 40.0, "std_kmh": 6.0},
    "fleet": [{"vehicle": "passenger-car", "share": 0.7},
              {"vehicle": "heavy-truck", "share": 0.3,
               "speed": {"distribution": "lognormal", "mean_kmh": 28.0, "std_kmh": 5.0}}],
    "monte_carlo": {"crossings": 600, "batch_crossings": 200},
}


def fleet(**changes):
    d = copy.deepcopy(FLEET)
    d.update(changes)
    return d


def test_exact_fleet_counts_pieces_of_each_class_by_its_share():
    s = study_from_dict(fleet(method="exact"))
    est = guard.study_estimate(s)
    want = sum(s.n_crossings * c.share
               * guard.exact_pieces(c.vehicle.system(), s.road_length, s.road_dx)
               for c in s.fleet.classes)
    assert est.step_word == "pieces" and est.crossings == s.n_crossings == 2 * 2 * 3 * 200
    assert est.steps == pytest.approx(want, rel=1e-12)
    # two rows per crossing (half cars); a full car class gives four
    assert est.rows == 2 * s.n_crossings
    d = fleet(method="exact")
    d["fleet"][0]["vehicle"] = "passenger-car-full"
    full = study_from_dict(d)
    assert guard.study_estimate(full).rows == pytest.approx(
        full.n_crossings * (0.7 * 4 + 0.3 * 2), rel=1e-12)


def test_newmark_fleet_steps_follow_the_mean_travel_time_of_each_law():
    s = study_from_dict(fleet())
    est = guard.study_estimate(s)
    # closed form: n share E[(L - wheelbase) / V] / dt, E over the truncated law by quadrature
    want = 0.0
    for c in s.fleet.classes:
        travel = s.road_length - c.vehicle.wheelbase
        mean_time, _ = integrate.quad(lambda u: travel * 3.6 / float(c.speed.ppf(u)), 0, 1,
                                      limit=200)
        want += s.n_crossings * c.share * mean_time / s.dt
    assert est.step_word == "steps"
    assert est.steps == pytest.approx(want, rel=0.01)      # 32 quantile midpoints
    # the crossings the study draws (stratified, every batch up to the cap)
    drawn = 0.0
    for b in range(max_batches(s.fleet)):
        for d in batch_draws(s.fleet, s.seed, b):
            v = s.fleet.classes[d.iv].vehicle
            drawn += (s.road_length - v.wheelbase) * 3.6 / d.speed_kmh / s.dt
    drawn *= len(s.roughness) * len(s.obstacles)
    assert est.steps == pytest.approx(drawn, rel=0.03)
    assert est.chunks == len(plan_fleet_chunks(s))
    # the slowest crossing sets the memory of one crossing: a slower class costs more
    slow = fleet()
    slow["fleet"][1]["speed"] = {"distribution": "normal", "mean_kmh": 10.0, "std_kmh": 2.0}
    assert guard.study_estimate(study_from_dict(slow)).steps_per_crossing > \
        est.steps_per_crossing


def test_a_fleet_study_prints_its_estimate_and_an_enormous_one_is_refused(tmp_path, capsys):
    toml = tmp_path / "f.toml"
    toml.write_text(
        'name = "huge"\nroughness = ["very-good-principal"]\nobstacles = ["it-50"]\n'
        'dt = 1e-7\n[road]\nlength = 2000.0\nobstacle_at = 100.0\n'
        '[speed]\ndistribution = "normal"\nmean_kmh = 10.0\nstd_kmh = 2.0\n'
        '[[fleet]]\nvehicle = "passenger-car"\nshare = 1.0\n'
        '[monte_carlo]\ncrossings = 20000\nbatch_crossings = 1000\n')
    out = tmp_path / "out"
    assert main(["study", str(toml), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    (line,) = [e for e in err.splitlines() if "error" in e]
    assert "refused" in line and "steps per crossing" in line
    assert "the fleet's speed laws" in line and "Traceback" not in err
    assert not (out / "rows.csv").exists()
    small = tmp_path / "s.toml"
    small.write_text(toml.read_text().replace("dt = 1e-7", "dt = 1e-3")
                     .replace("length = 2000.0", "length = 40.0")
                     .replace("obstacle_at = 100.0", "obstacle_at = 15.0")
                     .replace("crossings = 20000", "crossings = 24")
                     .replace("batch_crossings = 1000", "batch_crossings = 20"))
    assert main(["study", str(small), "--out", str(tmp_path / "ok"), "--no-progress",
                 "--no-plots", "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert any(line.startswith("bumpsim study: estimate: ") and "(up to the cap)" in line
               for line in err.splitlines()), err


def test_the_fleet_limit_search_is_estimated_at_its_slowest_limit_and_every_point():
    from bumpsim.studies.critical_fleet import fleet_speed_limit
    d = fleet(traffic={"speed_limit_kmh": 30.0}, roughness=["very-good-principal"],
              obstacles=["it-50"])
    s = study_from_dict(d)
    seen = []

    def on_start(slowest):
        seen.append(slowest)
        raise KeyboardInterrupt           # stop before any crossing runs

    with pytest.raises(KeyboardInterrupt):
        fleet_speed_limit(s, min_limit_kmh=12.0, max_limit_kmh=50.0, scan_step_kmh=10.0,
                          tolerance_kmh=1.0, on_start=on_start)
    (slowest,) = seen
    # the shift model at 12 km/h: every class's speeds 18 km/h lower than at the posted 30
    for c0, c in zip(s.fleet.classes, slowest.fleet.classes):
        u = np.array([0.3, 0.5, 0.85])
        np.testing.assert_allclose(c.speed.ppf(u), np.maximum(c0.speed.ppf(u) - 18.0,
                                                              c0.speed.min_kmh), rtol=1e-12)
    est = guard.search_estimate(slowest, min_kmh=12.0, max_kmh=50.0, scan_step_kmh=10.0,
                                tolerance_kmh=1.0)
    one = guard.study_estimate(slowest, plots=False)
    n_limits = 5 + 4                      # scan 12, 22, 32, 42, 50; bisection 10 -> 1.25 km/h
    assert est.steps == pytest.approx(n_limits * one.steps, rel=1e-12)
    assert est.crossings == n_limits * one.crossings
    assert est.seconds == pytest.approx(guard.START_SECONDS
                                        + n_limits * (one.seconds - guard.START_SECONDS))
    # slower speeds, longer crossings: the search costs more than the study at its own speeds
    assert one.steps > guard.study_estimate(s, plots=False).steps


def test_an_enormous_fleet_limit_search_is_refused_in_one_line(tmp_path, capsys):
    toml = tmp_path / "f.toml"
    toml.write_text(
        'name = "huge"\nroughness = ["very-good-principal"]\nobstacles = ["it-50"]\n'
        'dt = 1e-6\n[road]\nlength = 2000.0\nobstacle_at = 100.0\n'
        '[traffic]\nspeed_limit_kmh = 30\n'
        '[speed]\ndistribution = "normal"\nmean_kmh = 30.0\nstd_kmh = 4.0\n'
        '[[fleet]]\nvehicle = "passenger-car"\nshare = 1.0\n'
        '[monte_carlo]\ncrossings = 2000\nbatch_crossings = 1000\n')
    assert main(["critical-speed", "--fleet", str(toml)]) == 2
    err = capsys.readouterr().err
    (line,) = [e for e in err.splitlines() if "error" in e]
    assert "critical-speed --fleet refused" in line and "use --force" in line
    assert "Traceback" not in err
