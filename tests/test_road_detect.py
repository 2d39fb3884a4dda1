"""Obstacles found on measured-like profiles: exact on smooth roads, against roughness A..D.

The default method fits by generalised least squares under the slope spectrum estimated from
the road; ``spectrum="white"`` is the white-slope method (ordinary least squares).
"""
import math
from pathlib import Path

import numpy as np
import pytest

import bumpsim
from bumpsim.errors import InputError
from bumpsim.road import ISO_CLASSES, add_obstacles, obstacle_preset, roughness_profile
from bumpsim.road.detect import (SPECTRAL_FLOOR, SlopeSpectrum, _Window, find_obstacles,
                                 slope_noise_level, slope_spectrum, whitened_kurtosis)
from bumpsim.road.psd import ISO_N0

DATA = Path(__file__).parent / "data" / "road"

PRESETS = ["it-50", "it-40", "it-30", "watts", "us-hump", "us-table", "sinusoidal"]


def _height_standard_error(obstacle, gd):
    """Smallest standard error [m] of a fitted height in ISO 8608 roughness of level ``gd``.

    With waviness 2 the road slope is white noise of two-sided density N = 2 pi^2 Gd(n0) n0^2;
    the least-squares height of a known shape b (unit height) then has the variance
    N / integral(b'^2 dx) (Cramer-Rao bound of the matched filter), computed here from the
    obstacle's own height function.
    """
    x = np.linspace(obstacle.start - 0.01, obstacle.end + 0.01, 200001)
    b = obstacle.height_at(x) / obstacle.height
    energy = float(np.sum(np.diff(b) ** 2 / np.diff(x)))
    return math.sqrt(2.0 * math.pi ** 2 * gd * ISO_N0 ** 2 / energy)


@pytest.mark.parametrize("name, shape, preset", [
    ("paper", "trapezoid", "paper"), ("it-50", "trapezoid", "it-50"),
    ("it-40", "trapezoid", "it-40"), ("watts", "circular", "watts"),
    ("us-hump", "parabolic", "us-hump"), ("us-table", "flat-top", "us-table"),
    ("sinusoidal", "sinusoidal", None)],
    ids=["paper", "it-50", "it-40", "watts", "us-hump", "us-table", "sinusoidal"])
def test_on_a_smooth_road_each_preset_is_found_exactly_with_its_shape(name, shape, preset):
    ob = obstacle_preset(name, 30.0)
    road = add_obstacles(roughness_profile("none", length=60.0, dx=0.05), [ob])
    found = find_obstacles(road)
    assert len(found) == 1
    f = found[0]
    # closed form: the fit reproduces the shape it was built from (Nelder-Mead to 1e-3 m)
    assert f.start == pytest.approx(ob.start, abs=2e-3)
    assert f.end == pytest.approx(ob.end, abs=2e-3)
    assert f.height == pytest.approx(ob.height, abs=2e-4)
    assert f.fit_rms < 1e-4
    assert f.shape == shape
    if preset is None:
        assert f.preset is None
    else:
        assert preset in f.presets
    # the paper's bump is the Italian 30 km/h bump: both names match
    if name == "paper":
        assert set(f.presets) == {"paper", "it-30"}
    rebuilt = f.obstacle()
    xs = np.linspace(ob.start, ob.end, 501)
    np.testing.assert_allclose(rebuilt.height_at(xs), ob.height_at(xs), atol=1e-3)


def _coloured_standard_error(name, gd, dx=0.05, band=(0.011, 2.83), floor=SPECTRAL_FLOOR):
    """Cramer-Rao bound [m] of the height of preset ``name`` under band-limited ISO roughness.

    Independent of the detector: the slope of ISO 8608 roughness of waviness 2 has the
    two-sided density N = 2 pi^2 Gd(n0) n0^2 inside the synthesis band and none outside, where
    the detector's spectrum floor (a fraction ``floor`` of N) stands in; the Fisher information
    of the height of the unit shape b is sum |B'(f)|^2 / S(f) over the frequencies of a long
    zero-padded transform of its sampled slopes.
    """
    ob = obstacle_preset(name, 10.0)
    b = ob.height_at(np.arange(0.0, 40.0, dx)) / ob.height
    n = 1 << 16
    slope_hat = np.fft.rfft(np.diff(b), n)
    f = np.fft.rfftfreq(n, dx)
    density = 2.0 * math.pi ** 2 * gd * ISO_N0 ** 2 * dx * np.where(
        (f >= band[0]) & (f <= band[1]), 1.0, floor)
    weight = np.full(f.size, 2.0)
    weight[[0, -1]] = 1.0
    return 1.0 / math.sqrt(float(np.sum(weight * np.abs(slope_hat) ** 2 / density)) / n)


@pytest.mark.parametrize("cls", list("ABCD"))
@pytest.mark.parametrize("name", PRESETS)
def test_bumps_hidden_in_roughness_are_found_where_they_are(cls, name):
    # the issue's accuracy on every preset at every class A-D: bumpsim's roads have no
    # roughness above 2.83 cycles/m, where the ramps and ends of a bump do, so generalised
    # least squares measures the height to a fraction of a millimetre (docs/road.md)
    ob = obstacle_preset(name, 60.0)
    road = add_obstacles(roughness_profile(cls, seed=11, length=120.0, dx=0.05), [ob])
    found = find_obstacles(road)
    assert len(found) == 1, found
    f = found[0]
    assert f.start == pytest.approx(ob.start, abs=0.1)
    assert f.end == pytest.approx(ob.end, abs=0.1)
    assert f.height == pytest.approx(ob.height, abs=0.005)
    # the standard error reported is the coloured-noise one: 3 of them are within 5 mm, and
    # the height is within 3 of them (plus 0.3 mm: circular and parabolic humps of the same
    # data differ by 0.2 mm in height, and either may win the Akaike criterion)
    assert 3.0 * f.roughness < 0.005
    assert abs(f.height - ob.height) <= 3.0 * f.roughness + 3e-4
    assert f.score == pytest.approx(f.height / f.roughness)


@pytest.mark.parametrize("name", ["it-40", "watts", "us-table", "sinusoidal"],
                         ids=["it-40", "watts", "us-table", "sinusoidal"])
def test_the_reported_standard_error_is_the_coloured_noise_bound(name):
    # closed form: the Cramer-Rao bound of the band-limited ISO spectrum with the same floor,
    # computed in the frequency domain from the preset itself; the detector's comes from the
    # spectrum it estimated and the local roughness level (about the ISO level: +-20 %)
    ob = obstacle_preset(name, 60.0)
    f = find_obstacles(add_obstacles(roughness_profile("C", seed=3, length=120.0), [ob]))[0]
    bound = _coloured_standard_error(name, ISO_CLASSES["C"])
    assert f.roughness == pytest.approx(bound, rel=0.3)
    # ... and far below the white-slope bound sqrt(N / integral b'^2) of bumpsim 0.1
    white = _coloured_standard_error(name, ISO_CLASSES["C"], band=(0.0, 10.0))
    assert f.roughness < 0.2 * white


def test_heights_scatter_over_seeds_within_the_standard_error():
    # physical/statistical property: over independent roads the fitted heights scatter by no
    # more than the reported standard error (less: the floor stands for roughness that the
    # synthetic roads do not have above 2.83 cycles/m, so the error is an upper bound)
    ob = obstacle_preset("it-40", 30.0)
    fits = [find_obstacles(add_obstacles(roughness_profile("D", seed=seed, length=60.0),
                                         [ob]))[0] for seed in range(200, 206)]
    errors = np.array([f.height - ob.height for f in fits])
    sigma = np.mean([f.roughness for f in fits])
    assert np.sqrt(np.mean(errors ** 2)) < 1.5 * sigma  # 6 draws: chi-square margin


def test_the_white_method_is_kept_and_misses_what_the_roughness_hides():
    # spectrum="white" is the white-slope method (ordinary least squares): its standard error
    # is sqrt(N / integral b'^2) (closed form), 13.6 mm for the speed table on class D
    ob = obstacle_preset("it-40", 60.0)
    road = add_obstacles(roughness_profile("B", seed=11, length=120.0), [ob])
    f = find_obstacles(road, spectrum="white")[0]
    assert f.roughness == pytest.approx(_height_standard_error(ob, ISO_CLASSES["B"]), rel=0.25)
    assert f.start == pytest.approx(ob.start, abs=0.1)


def test_a_white_spectrum_in_generalised_least_squares_is_ordinary_least_squares():
    # closed form: with R = I the whitening is the identity; the window of generalised least
    # squares given a white autocovariance reproduces ordinary least squares to rounding
    road = add_obstacles(roughness_profile("C", seed=2, length=20.0), [obstacle_preset(
        "it-40", 8.0)])
    x, z = road.x[100:300], road.z[100:300]
    ols, gls = _Window(x, z), _Window(x, z, np.r_[1.0, np.zeros(x.size - 2)])
    unit = obstacle_preset("it-40", 8.0).height_at(x) / 0.05
    for a, b in zip(ols.solve(unit), gls.solve(unit)):
        assert a == pytest.approx(b, rel=1e-10)
    assert gls.residual_rms(unit, 0.05) == pytest.approx(ols.residual_rms(unit, 0.05),
                                                         rel=1e-10)


def test_a_given_white_spectrum_finds_what_the_white_method_finds():
    # the method of generalised least squares with a flat spectrum is the white method: same
    # obstacle to the tolerance of Nelder-Mead (1 mm) and a tenth of the standard error
    ob = obstacle_preset("watts", 60.0)
    road = add_obstacles(roughness_profile("B", seed=5, length=120.0), [ob])
    flat = SlopeSpectrum(np.array([0.0, 0.5]), np.ones(2), 0.05)
    a, b = find_obstacles(road, spectrum="white")[0], find_obstacles(road, spectrum=flat)[0]
    assert (a.shape, a.preset) == (b.shape, b.preset)
    assert b.start == pytest.approx(a.start, abs=2e-3)
    assert b.end == pytest.approx(a.end, abs=2e-3)
    assert b.height == pytest.approx(a.height, abs=0.1 * a.roughness)
    assert b.roughness == pytest.approx(a.roughness, rel=0.02)  # windows differ


def test_the_estimated_spectrum_is_the_synthesis_band():
    # bumpsim's ISO roads: white slope (r = 1, the ISO level) from 0.011 to 2.83 cycles/m and
    # nothing above, where the floor stands
    road = roughness_profile("C", seed=4, length=1000.0, dx=0.05)
    d = np.diff(road.z)
    spec = slope_spectrum(d, slope_noise_level(road.x, road.z), 0.05)
    f = spec.frequency
    assert np.median(spec.r[(f > 0.2) & (f < 2.6)]) == pytest.approx(1.0, rel=0.15)
    assert np.all(spec.r[f > 3.3] == SPECTRAL_FLOOR)
    # a profile synthesised up to the Nyquist frequency (band to 10 cycles/m) has the white
    # slope of ISO 8608, and its first differences the density N dx sinc^2(nu) (closed form:
    # differencing is not differentiating), which the estimate follows
    white = roughness_profile("C", seed=4, length=1000.0, dx=0.05, band=(0.011, 10.0))
    spec = slope_spectrum(np.diff(white.z), slope_noise_level(white.x, white.z), 0.05)
    inner = (spec.frequency > 0.2) & (spec.frequency < 9.8)
    ratio = spec.r[inner] / np.sinc(spec.nu[inner]) ** 2
    assert np.median(ratio) == pytest.approx(1.0, rel=0.15)
    assert np.all((ratio > 0.5) & (ratio < 2.0))


def _random_walk(gd, seed, length=200.0, dx=0.05):
    """ISO 8608 roughness of waviness 2 to all frequencies: a random walk, white slope
    increments of variance N dx, N = 2 pi^2 Gd(n0) n0^2 [m]."""
    n = int(round(length / dx)) + 1
    steps = np.random.default_rng(seed).normal(
        0.0, math.sqrt(2.0 * math.pi ** 2 * gd * ISO_N0 ** 2 * dx), n - 1)
    return bumpsim.Profile(dx * np.arange(n), np.r_[0.0, np.cumsum(steps)])


def test_a_random_walk_has_a_flat_estimated_spectrum():
    road = _random_walk(ISO_CLASSES["C"], 4, length=1000.0)
    spec = slope_spectrum(np.diff(road.z), slope_noise_level(road.x, road.z), 0.05)
    assert np.median(spec.r) == pytest.approx(1.0, rel=0.1)
    assert np.all((spec.r > 0.6) & (spec.r < 1.6))


def test_where_the_spectrum_is_white_the_estimate_agrees_with_the_white_method():
    # on a random walk (white slope to all frequencies) the generalised fit has nothing more
    # to use: the same obstacle as the white method within a fraction of its standard error
    ob = obstacle_preset("it-30", 60.0)
    road = add_obstacles(_random_walk(ISO_CLASSES["B"], 8), [ob])
    a, b = find_obstacles(road, spectrum="white")[0], find_obstacles(road)[0]
    assert (a.shape, a.preset) == (b.shape, b.preset)
    assert b.start == pytest.approx(a.start, abs=0.03)
    assert b.height == pytest.approx(a.height, abs=0.5 * a.roughness)
    assert b.roughness == pytest.approx(a.roughness, rel=0.3)


@pytest.mark.parametrize("cls, seed", [("C", 1), ("C", 2), ("C", 3), ("D", 1)],
                         ids=["C-seed1", "C-seed2", "C-seed3", "D-seed1"])
def test_no_false_positive_on_a_kilometre_without_bumps(cls, seed):
    road = roughness_profile(cls, seed=seed, length=1000.0, dx=0.05)
    assert find_obstacles(road) == []


def test_a_series_of_bumps_is_found_one_by_one_in_order():
    obs = bumpsim.road.series("it-40", 30.0, 4, 25.0)
    road = add_obstacles(roughness_profile("B", seed=5, length=150.0, dx=0.05), obs)
    found = find_obstacles(road)
    assert [round(f.start, 1) for f in found] == [30.0, 55.0, 80.0, 105.0]
    assert all(f.preset == "it-40" for f in found)


def test_slope_noise_level_matches_the_iso_class():
    # published level: class C geometric mean Gd(n0) = 256e-6 m^3 (ISO 8608), so the slope
    # density is N = 2 pi^2 Gd n0^2; the robust estimate is within 15 % over 1 km
    road = roughness_profile("C", seed=4, length=1000.0, dx=0.05)
    level = slope_noise_level(road.x, road.z, window=1000.0)
    expected = 2.0 * math.pi ** 2 * ISO_CLASSES["C"] * ISO_N0 ** 2
    assert np.median(level) == pytest.approx(expected, rel=0.15)


def test_rougher_roads_need_higher_bumps():
    # physical property: the standard error of a height grows as the square root of the
    # roughness level, sqrt(1024 / 16) = 8 from class A to D, under either spectrum model;
    # with the white method the same 20 mm bump stands out on class A (36 standard errors)
    # and mostly not on class D (4.4, below the threshold of 6)
    ob = obstacle_preset("it-50", 60.0, height=0.020)
    roads = {cls: [add_obstacles(roughness_profile(cls, seed=seed, length=120.0, dx=0.05),
                                 [ob]) for seed in range(4)] for cls in "AD"}
    sigma = {cls: np.mean([find_obstacles(r)[0].roughness for r in roads[cls][:2]])
             for cls in "AD"}
    assert sigma["D"] / sigma["A"] == pytest.approx(8.0, rel=0.2)
    hits = {cls: sum(len(find_obstacles(r, spectrum="white")) for r in roads[cls])
            for cls in "AD"}
    assert hits["A"] == 4
    assert hits["D"] <= 1


def _pavers(seed, length=30.0, dx=0.02):
    """A paved road: 12 cm stones, each set up to +-8 mm off, on class B roughness [m]."""
    road = roughness_profile("B", seed=seed, length=length, dx=dx)
    stones = np.random.default_rng(seed).uniform(-0.008, 0.008, int(length / 0.12) + 2)
    return bumpsim.Profile(road.x, road.z + stones[(road.x / 0.12).astype(int)])


def test_non_gaussian_roughness_falls_back_to_the_white_method():
    # pavers have sharp joints: whitened, their slopes are far from Gaussian (closed form:
    # excess kurtosis 0 for Gaussian roughness) and the detector uses the white method there
    level_d = {}
    for name, road in (("iso", roughness_profile("C", seed=3, length=200.0, dx=0.02)),
                       ("pavers", _pavers(3, length=200.0))):
        d = np.diff(road.z)
        level = slope_noise_level(road.x, road.z)
        level_d[name] = whitened_kurtosis(d, level, 0.02, slope_spectrum(d, level, 0.02))
    assert abs(level_d["iso"]) < 1.0
    assert level_d["pavers"] > 5.0
    road = add_obstacles(_pavers(4, length=20.0), [obstacle_preset("it-40", 10.0)])
    assert find_obstacles(road) == find_obstacles(road, spectrum="white")


def test_measured_profiles_give_what_the_white_method_gives():
    # a measured asphalt profile (Sorel, 0.25 m stations, linearly resampled) is not Gaussian
    # where whitened: the white method's detections, no more
    # (docs/scripts/detection_rates.py --measured runs every line of the Belgian block)
    xz = np.loadtxt(DATA / "sorel_profile_1.txt")
    sorel = bumpsim.Profile(xz[:, 0], xz[:, 1])
    assert find_obstacles(sorel) == find_obstacles(sorel, spectrum="white")


def test_the_obstacle_dictionary_is_plain_numbers():
    ob = obstacle_preset("watts", 30.0)
    found = find_obstacles(add_obstacles(roughness_profile("A", seed=2, length=60.0), [ob]))
    d = found[0].as_dict()
    assert d["preset"] == "watts"
    assert all(math.isfinite(d[k]) for k in ("start_m", "end_m", "length_m", "height_m",
                                             "score", "max_slope"))


@pytest.mark.parametrize("kwargs, match", [
    ({"min_length": -1}, "min_length"), ({"threshold": float("nan")}, "threshold"),
    ({"min_length": 5.0, "max_length": 2.0}, "below max_length"),
    ({"dx": 0}, "dx"), ({"min_height": "x"}, "min_height"),
    ({"spectrum": "pink"}, "spectrum must be one of"), ({"spectral_floor": 0.0}, "floor"),
    ({"spectral_floor": 2.0}, "at most 1"),
    ({"spectrum": SlopeSpectrum(np.array([0.0, 0.5]), np.ones(2), 0.02)}, "resampled")],
    ids=["neg-length", "nan-threshold", "lengths", "dx", "height", "spectrum", "floor-0",
         "floor-2", "spectrum-dx"])
def test_bad_parameters_are_refused(kwargs, match):
    road = roughness_profile("A", seed=1, length=50.0)
    with pytest.raises(InputError, match=match):
        find_obstacles(road, **kwargs)


def test_too_short_a_profile_is_refused():
    with pytest.raises(InputError, match="too short"):
        find_obstacles(bumpsim.Profile([0.0, 0.5, 1.0], [0.0, 0.0, 0.0]))


def test_a_two_track_road_is_refused_with_the_way_to_pass_one_track():
    from bumpsim.road.profile import TwoTrackProfile
    r = roughness_profile("A", seed=1, length=50.0)
    with pytest.raises(InputError, match="one track"):
        find_obstacles(TwoTrackProfile(r.x, r.z, r.z))


def test_dense_breakpoints_of_a_curved_bump_do_not_set_the_resampling_step():
    # a 10 cm profile with a circular hump added has 5 mm breakpoints over 3.7 m: the step is
    # the spacing of most of the road's length, not the median count, and the hump is fitted
    # by generalised least squares at 10 cm (sub-millimetre standard error)
    from bumpsim.road.detect import _spacing
    ob = obstacle_preset("watts", 60.0)
    road = add_obstacles(roughness_profile("C", seed=11, length=120.0, dx=0.1), [ob])
    assert np.median(np.diff(road.x)) < 0.01
    assert _spacing(road.x) == pytest.approx(0.1)
    f = find_obstacles(road)[0]
    assert f.roughness < 0.001
    assert f.height == pytest.approx(ob.height, abs=0.001)
    assert f.start == pytest.approx(ob.start, abs=0.01)
