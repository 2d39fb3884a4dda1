"""Fleets and speed distributions: the laws against closed forms (p85 parameterisation,
lognormal moments, histogram CDF), speed bands, reproducible stratified and plain sampling, and
validation of the study keys."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from scipy import stats

from bumpsim.errors import InputError
from bumpsim.studies import study_from_dict
from bumpsim.studies.traffic import (Z85, SpeedBands, batch_draws, batch_size, max_batches,
                                     read_histogram, speed_distribution)

FLEET = {
    "roughness": ["very-good-principal"],
    "seed": 5,
    "road": {"length": 40.0, "obstacle_at": 15.0},
    "traffic": {"vehicles_per_day": 8000, "speed_bands": {"quantiles": [0.5, 0.85]}},
    "speed": {"distribution": "p85", "v85_kmh": 33.0, "std_kmh": 5.0},
    "fleet": [{"vehicle": "passenger-car", "share": 0.9},
              {"vehicle": "heavy-truck", "share": 0.1,
               "speed": {"distribution": "normal", "mean_kmh": 25.0, "std_kmh": 4.0}}],
    "monte_carlo": {"crossings": 200, "batch_crossings": 40},
}


def fleet_study(**changes):
    d = copy.deepcopy(FLEET)
    for k, v in changes.items():
        if k in ("traffic", "monte_carlo"):
            d[k].update(v)
        else:
            d[k] = v
    return d


# ----------------------------------------------------------------------------- speed laws
def test_p85_parameterisation():
    # standard-normal table: Phi^-1(0.85) = 1.0364 (mean = v85 - 1.0364 std)
    assert Z85 == pytest.approx(1.0364, abs=5e-5)
    d = speed_distribution({"distribution": "p85", "v85_kmh": 50.0, "std_kmh": 6.0,
                            "min_kmh": 1.0, "max_kmh": 150.0})
    # truncation at 8 std below and 16 above changes the quantiles by < 1e-12
    assert float(d.ppf(0.85)) == pytest.approx(50.0, abs=1e-9)
    assert float(d.ppf(0.5)) == pytest.approx(50.0 - 1.0364334 * 6.0, abs=1e-6)
    assert d.mean() == pytest.approx(50.0 - Z85 * 6.0, abs=1e-3)   # numerical mean, 4001 pts


def test_normal_truncation_is_a_renormalised_law():
    d = speed_distribution({"distribution": "normal", "mean_kmh": 30.0, "std_kmh": 10.0,
                            "min_kmh": 20.0, "max_kmh": 50.0})
    ref = stats.truncnorm((20 - 30) / 10, (50 - 30) / 10, loc=30, scale=10)
    v = np.linspace(20, 50, 31)
    np.testing.assert_allclose(d.cdf(v), ref.cdf(v), atol=1e-12)      # closed form
    u = np.linspace(0.001, 0.999, 50)
    np.testing.assert_allclose(d.ppf(u), ref.ppf(u), rtol=1e-9)
    assert d.cdf(10.0) == 0.0 and d.cdf(60.0) == 1.0


def test_lognormal_has_the_given_mean_and_std():
    d = speed_distribution({"distribution": "lognormal", "mean_kmh": 40.0, "std_kmh": 8.0,
                            "min_kmh": 0.5, "max_kmh": 300.0})
    u = (np.arange(200001) + 0.5) / 200001
    v = d.ppf(u)
    assert v.mean() == pytest.approx(40.0, rel=1e-3)   # quadrature over 2e5 quantiles
    assert v.std() == pytest.approx(8.0, rel=5e-3)     # the far tail is under-resolved
    sig = math.sqrt(math.log1p(0.2 ** 2))
    median = 40.0 / math.sqrt(1 + 0.2 ** 2)            # exp(mu), closed form
    assert float(d.ppf(0.5)) == pytest.approx(median, rel=1e-9)
    assert float(d.cdf(median * math.exp(sig))) == pytest.approx(stats.norm.cdf(1.0), abs=1e-9)


def test_histogram_cdf_is_piecewise_linear_through_the_counts(tmp_path):
    f = tmp_path / "speeds.csv"
    f.write_text("speed_kmh,count\n20,10\n30,30\n40,50\n50,10\n")
    d = speed_distribution({"distribution": "histogram", "file": "speeds.csv"},
                           base_dir=tmp_path)
    # classes extend half-way to the neighbours: edges 15, 25, 35, 45, 55 km/h
    np.testing.assert_allclose(d.cdf([15, 25, 35, 45, 55]), [0, 0.1, 0.4, 0.9, 1.0],
                               atol=1e-12)
    assert float(d.cdf(30.0)) == pytest.approx(0.25)
    assert float(d.ppf(0.65)) == pytest.approx(40.0)
    u = np.linspace(0.01, 0.99, 30)
    np.testing.assert_allclose(d.cdf(d.ppf(u)), u, atol=1e-12)


def test_histogram_with_an_empty_class(tmp_path):
    f = tmp_path / "s.csv"
    f.write_text("speed_kmh,count\n20,5\n30,0\n40,5\n")
    d = speed_distribution({"distribution": "histogram", "file": str(f)})
    v = d.ppf(np.linspace(0.001, 0.999, 999))
    assert not np.any((v > 25.0 + 1e-9) & (v < 35.0 - 1e-9))   # nothing in the empty class


BAD_HIST = [
    ("header", "speed,n\n20,1\n30,1\n", "header"),
    ("not-number", "speed_kmh,count\n20,x\n30,1\n", "data line 2"),
    ("negative", "speed_kmh,count\n20,-1\n30,1\n", "data line 2"),
    ("one-class", "speed_kmh,count\n20,1\n", "two speed classes"),
    ("descending", "speed_kmh,count\n30,1\n20,1\n", "ascending"),
    ("zero", "speed_kmh,count\n20,0\n30,0\n", "sum to 0"),
    ("nan", "speed_kmh,count\nnan,1\n30,1\n", "data line 2"),
]


@pytest.mark.parametrize("text, words", [b[1:] for b in BAD_HIST], ids=[b[0] for b in BAD_HIST])
def test_bad_histogram_files(tmp_path, text, words):
    f = tmp_path / "h.csv"
    f.write_text(text)
    with pytest.raises(InputError, match=words):
        read_histogram(f)


def test_transform_shifts_every_quantile():
    d = speed_distribution({"distribution": "p85", "v85_kmh": 40.0, "std_kmh": 5.0})
    s = d.transformed(shift_kmh=10.0)
    u = np.linspace(0.05, 0.95, 19)
    np.testing.assert_allclose(s.ppf(u), d.ppf(u) + 10.0, rtol=1e-13)
    k = d.transformed(scale=1.2)
    np.testing.assert_allclose(k.ppf(u), 1.2 * d.ppf(u), rtol=1e-13)
    np.testing.assert_allclose(k.cdf(1.2 * d.ppf(u)), u, atol=1e-12)


# ----------------------------------------------------------------------------- bands, sampling
def test_band_edges_by_speed_use_each_class_cdf():
    d = speed_distribution({"distribution": "normal", "mean_kmh": 30.0, "std_kmh": 5.0,
                            "min_kmh": 1.0, "max_kmh": 100.0})
    b = SpeedBands("edges_kmh", (30.0, 35.0))
    np.testing.assert_allclose(b.probability_edges(d),
                               [0, 0.5, stats.norm.cdf(1.0), 1.0], atol=1e-12)
    assert b.labels() == ["< 30 km/h", "30-35 km/h", ">= 35 km/h"]
    assert SpeedBands().labels() == ["0-50 %", "50-85 %", "85-95 %", "95-100 %"]


def test_stratified_allocation_and_speeds_inside_their_bands():
    s = study_from_dict(fleet_study())
    f = s.fleet
    alloc = f.allocation()
    # proportional to share x band mass, rounded, at least min_per_stratum = 2
    assert alloc == [(0, 0, 18), (0, 1, 13), (0, 2, 5), (1, 0, 2), (1, 1, 2), (1, 2, 2)]
    assert batch_size(f) == 42 and max_batches(f) == 4
    draws = batch_draws(f, s.seed, 1)
    assert len(draws) == 42
    for d in draws:
        dist = f.classes[d.iv].speed
        e = f.band_edges(d.iv)
        assert e[d.ih] <= float(dist.cdf(d.speed_kmh)) <= e[d.ih + 1] + 1e-12
    # batch 1 holds samples j = n .. 2n - 1 of every stratum
    assert [d.j for d in draws if (d.iv, d.ih) == (0, 0)] == list(range(18, 36))


def test_draws_depend_only_on_the_study_and_the_sample():
    a = study_from_dict(fleet_study())
    b = study_from_dict(fleet_study(monte_carlo={"crossings": 400, "batch_crossings": 40},
                                    obstacles=["it-50"]))
    da = batch_draws(a.fleet, a.seed, 2)
    db = batch_draws(b.fleet, b.seed, 2)
    assert da == db                       # cap and obstacle do not change the draws
    assert da == batch_draws(a.fleet, a.seed, 2)
    c = study_from_dict(fleet_study(seed=6))
    assert [d.speed_kmh for d in batch_draws(c.fleet, c.seed, 2)] != [d.speed_kmh for d in da]
    # independent re-derivation of one draw (the documented recipe)
    d = da[0]
    ss = np.random.SeedSequence(a.seed, spawn_key=(d_key("stratified"), d.iv, d.ih, d.j))
    w = ss.generate_state(3, np.uint64)
    e = a.fleet.band_edges(d.iv)
    u = e[d.ih] + ((int(w[0]) >> 11) + 0.5) * 2.0 ** -53 * (e[d.ih + 1] - e[d.ih])
    mean = 33.0 - 1.0364333894937898 * 5.0
    ref = stats.truncnorm((5 - mean) / 5, (150 - mean) / 5, loc=mean, scale=5).ppf(u)
    assert d.speed_kmh == pytest.approx(ref, rel=1e-10)
    assert d.road_seed == int(w[1]) >> 1


def d_key(kind):
    import zlib
    return zlib.crc32(f"bumpsim-fleet-{kind}".encode())


def test_plain_sampling_draws_classes_by_share_and_speeds_from_the_whole_law():
    s = study_from_dict(fleet_study(monte_carlo={"crossings": 4000, "batch_crossings": 4000,
                                                 "stratified": False}))
    draws = batch_draws(s.fleet, s.seed, 0)
    iv = np.array([d.iv for d in draws])
    # binomial(4000, 0.1): sd 19; 5 sd
    assert abs(np.count_nonzero(iv == 1) - 400) < 95
    car = np.array([d.speed_kmh for d in draws if d.iv == 0])
    # Kolmogorov-Smirnov against the car's law (p-value of a correct sampler is uniform)
    assert stats.kstest(car, lambda v: s.fleet.classes[0].speed.cdf(v)).pvalue > 1e-3
    bands = np.array([d.ih for d in draws if d.iv == 0])
    u = s.fleet.classes[0].speed.cdf(car)
    np.testing.assert_array_equal(bands, np.searchsorted([0.5, 0.85], u, side="right"))



@pytest.mark.parametrize("stratified", [True, False], ids=["stratified", "plain"])
@pytest.mark.parametrize("transform", [{"shift_kmh": -20.0}, {"shift_kmh": 25.0},
                                       {"scale": 0.5}], ids=["down-20", "up-25", "half"])
def test_a_transformed_fleet_keeps_the_study_strata_and_moves_only_the_speeds(transform,
                                                                              stratified):
    # Speed bands in km/h: under a moved law the bands would hold other probabilities (at
    # -20 km/h nearly every car is under 30 km/h), other strata and another batch size. The
    # critical speed limit runs the study's own samples at every limit (common random numbers):
    # the same classes, bands, sample numbers, roads, quantiles; only the speeds transformed.
    s = study_from_dict(fleet_study(
        traffic={"speed_bands": {"edges_kmh": [30.0, 35.0]}},
        monte_carlo={"crossings": 200, "batch_crossings": 40, "stratified": stratified}))
    f = s.fleet
    g = f.transformed(**transform)
    assert g.strata() == f.strata() and batch_size(g) == batch_size(f)
    for iv in range(len(f.classes)):
        np.testing.assert_array_equal(g.band_edges(iv), f.band_edges(iv))
    a, b = batch_draws(f, s.seed, 1), batch_draws(g, s.seed, 1)
    assert [(d.iv, d.ih, d.j, d.road_seed) for d in b] == [(d.iv, d.ih, d.j, d.road_seed)
                                                           for d in a]
    scale, shift = transform.get("scale", 1.0), transform.get("shift_kmh", 0.0)
    for da, db in zip(a, b):
        cls = f.classes[da.iv].speed
        assert db.speed_kmh == pytest.approx(max(scale * da.speed_kmh + shift, cls.min_kmh),
                                             rel=1e-12)
    # composed transforms keep the first design
    h = g.transformed(shift_kmh=3.0)
    assert all(c.strata_speed is f.classes[i].speed for i, c in enumerate(h.classes))
    # the study's own fleet: the strata of its laws, nothing recorded
    assert all(c.design_speed is None for c in f.classes)

# ----------------------------------------------------------------------------- validation
BAD = [
    ("share-range", fleet_study(fleet=[{"vehicle": "passenger-car", "share": 1.5}]),
     "fleet[0].share"),
    ("share-sum", fleet_study(fleet=[{"vehicle": "passenger-car", "share": 0.6},
                                     {"vehicle": "heavy-truck", "share": 0.3}]), "fleet"),
    ("vehicle", fleet_study(fleet=[{"vehicle": "tractor", "share": 1.0}]), "fleet[0].vehicle"),
    ("vehicle-twice", fleet_study(fleet=[{"vehicle": "passenger-car", "share": 0.5},
                                         {"vehicle": "passenger-car", "share": 0.5}]),
     "fleet[1].vehicle"),
    ("entry-key", fleet_study(fleet=[{"vehicle": "passenger-car", "share": 1.0, "n": 2}]),
     "fleet[0].n"),
    ("no-speed", {**{k: v for k, v in FLEET.items() if k != "speed"},
                  "fleet": [{"vehicle": "passenger-car", "share": 1.0}]}, "fleet[0].speed"),
    ("std", fleet_study(speed={"distribution": "p85", "v85_kmh": 30, "std_kmh": 0}),
     "speed.std_kmh"),
    ("kind", fleet_study(speed={"distribution": "weibull"}), "speed.distribution"),
    ("param", fleet_study(speed={"distribution": "normal", "mean_kmh": 30, "std_kmh": 3,
                                 "v85_kmh": 2}), "speed.v85_kmh"),
    ("truncation", fleet_study(speed={"distribution": "normal", "mean_kmh": 30,
                                      "std_kmh": 3, "min_kmh": 40, "max_kmh": 35}),
     "speed.max_kmh"),
    ("no-mass", fleet_study(speed={"distribution": "normal", "mean_kmh": 300,
                                   "std_kmh": 1, "max_kmh": 150}), "speed"),
    ("class-speed", fleet_study(fleet=[{"vehicle": "passenger-car", "share": 1.0,
                                        "speed": {"distribution": "normal",
                                                  "mean_kmh": -3, "std_kmh": 1}}]),
     "fleet[0].speed.mean_kmh"),
    ("hist-file", fleet_study(speed={"distribution": "histogram", "file": "nope.csv"}),
     "speed.file"),
    ("volume", fleet_study(traffic={"vehicles_per_day": -1}), "traffic.vehicles_per_day"),
    ("bands", fleet_study(traffic={"speed_bands": {"quantiles": [0.8, 0.5]}}),
     "traffic.speed_bands.quantiles"),
    ("bands-one", fleet_study(traffic={"speed_bands": {"quantiles": [1.0]}}),
     "traffic.speed_bands.quantiles"),
    ("bands-both", fleet_study(traffic={"speed_bands": {"quantiles": [0.5],
                                                       "edges_kmh": [30]}}),
     "traffic.speed_bands"),
    ("target", fleet_study(monte_carlo={"target_halfwidth": 0}), "monte_carlo.target_halfwidth"),
    ("batch", fleet_study(monte_carlo={"crossings": 10, "batch_crossings": 20}),
     "monte_carlo.batch_crossings"),
    ("cap-below-batch", fleet_study(monte_carlo={"crossings": 10, "batch_crossings": 10}),
     "monte_carlo.crossings"),
    ("stratified", fleet_study(monte_carlo={"stratified": "yes"}), "monte_carlo.stratified"),
    ("mc-key", fleet_study(monte_carlo={"realisations": 3}), "monte_carlo.realisations"),
    ("with-vehicles", fleet_study(vehicles=["passenger-car"]), "vehicles"),
    ("with-speeds", fleet_study(speeds_kmh=[30]), "speeds_kmh"),
    ("with-realisations", fleet_study(realisations=3), "realisations"),
    ("no-fleet", {**{k: v for k, v in FLEET.items() if k != "fleet"},
                  "vehicles": ["passenger-car"], "speeds_kmh": [30]}, "speed"),
]


@pytest.mark.parametrize("data, key", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_validation_names_the_key(data, key):
    with pytest.raises(InputError) as exc:
        study_from_dict(data)
    assert str(exc.value).startswith(f"{key}:"), str(exc.value)


def test_fleet_changes_the_hash_and_a_grid_study_keeps_its_hash():
    a = study_from_dict(fleet_study())
    b = study_from_dict(fleet_study(speed={"distribution": "p85", "v85_kmh": 34.0,
                                           "std_kmh": 5.0}))
    assert a.hash != b.hash and a.kind == "fleet"
    grid = study_from_dict({"vehicles": ["passenger-car"], "speeds_kmh": [30]})
    assert "fleet" not in grid.normalised() and grid.kind == "grid"
    assert a.n_crossings == 4 * 42      # the cap, whole batches


def test_a_range_of_a_batch_is_that_slice_of_the_batch():
    for strat in (True, False):
        s = study_from_dict(fleet_study(monte_carlo={"stratified": strat}))
        whole = batch_draws(s.fleet, s.seed, 3)
        for k0, k1 in ((0, 5), (17, 31), (40, 99)):
            assert batch_draws(s.fleet, s.seed, 3, k0, k1) == whole[k0:k1]
