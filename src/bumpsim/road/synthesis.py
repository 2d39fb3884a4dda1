"""Synthesis of random road profiles from a roughness spectrum (SPEC 7).

The profile is a stationary, zero-mean Gaussian process whose one-sided PSD is the spectrum's
``psd(n)`` [m^3] inside the band ``(n1, n2)`` [cycles/m] and zero outside. Two methods:

``"ifft"`` (default)
    Inverse real FFT on a periodic grid of ``M >= N`` points: harmonic superposition
    (Shinozuka & Jan 1972, J. Sound Vib. 25(1)) on a uniform frequency grid. The grid
    period ``M dx`` is at least 8 longest wavelengths of the band, so that the lowest octave is
    resolved whatever the profile length, and the first ``N`` samples are kept. Each frequency bin
    ``[n_k - dn/2, n_k + dn/2]`` carries the exact integral of the PSD over its part of the band
    (closed form), so the expected variance equals the band integral exactly.
``"cosines"``
    Sum of ``n_waves`` cosines (Shinozuka & Jan 1972) at frequencies drawn
    uniformly inside equal-width bins covering the band (bin width ``(n2 - n1) / n_waves``;
    2000 waves give 1.4e-3 cycles/m, finer than a Welch estimate over 100 m segments, and 13 %
    of the lowest frequency 0.011 cycles/m); the random positions inside the bins leave no
    common period, so long profiles do not repeat. Evaluated by blocked complex matrix products (BLAS), vectorised.

In both methods every harmonic has independent standard-normal cosine and sine coefficients
scaled by the square root of its bin's variance (Rayleigh amplitude, uniform phase), which makes
the profile exactly Gaussian at every point, with ``E[z(x)^2] = integral of psd over the band``
at every ``x``: the RMS does not depend on the profile length. The profile is smooth (a finite
sum of harmonics), without jumps. Frequencies above the Nyquist frequency ``1/(2 dx)`` cannot be
represented and are left out (the band is clipped there).
"""
from __future__ import annotations

import math

import numpy as np
# scipy.fft and scipy.special are imported where used: importing them costs more than
# reading and analysing a 1 km profile, which imports this module through bumpsim.road

from ..errors import InputError
from .profile import DEFAULT_TRACK_WIDTH, Profile, TwoTrackProfile
from .psd import Spectrum, spectrum as _lookup_spectrum, _check_band

__all__ = ["synthesize", "synthesize_two_track", "SYNTHESIS_METHODS", "COHERENCE_MODELS",
           "isotropic_coherence", "rng_from_seed", "right_track_rng"]

_MAX_SAMPLES = 50_000_000
_PERIOD_WAVELENGTHS = 8.0


def rng_from_seed(seed) -> np.random.Generator:
    """A :class:`numpy.random.Generator` (PCG64) from an integer seed >= 0 (or a Generator)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}")
    return np.random.default_rng(int(seed))


def _bin_variances(spec, edges_lo, edges_hi, n1, n2):
    """Integral of the PSD over each bin ``[lo, hi]`` clipped to ``[n1, n2]`` [m^2]."""
    lo = np.clip(edges_lo, n1, n2)
    hi = np.clip(edges_hi, n1, n2)
    return np.array([spec.band_integral(a, b) for a, b in zip(lo, hi)])


def _bin_variances_vec(spec, lo, hi, n1, n2):
    """Vectorised bin integrals [m^2]: closed-form integral of each power-law piece."""
    lo = np.clip(lo, n1, n2)
    hi = np.clip(hi, n1, n2)
    out = np.zeros(lo.shape)
    mask = hi > lo
    if not np.any(mask):
        return out
    # exact integral of a piecewise power law: integrate each power-law piece in closed form
    pieces = _power_pieces(spec)
    for c, n0, w, a_p, b_p in pieces:
        a = np.clip(lo[mask], a_p, b_p)
        b = np.clip(hi[mask], a_p, b_p)
        if abs(w - 1.0) < 1e-12:
            v = c * n0 * np.log(b / a)
        else:
            v = c * n0 ** w * (a ** (1.0 - w) - b ** (1.0 - w)) / (w - 1.0)
        out[mask] += np.where(b > a, v, 0.0)
    return out


def _power_pieces(spec):
    """The spectrum as power-law pieces ``(c, n0, w, a, b)``: ``c (n/n0)^-w`` on ``[a, b]``."""
    if hasattr(spec, "w1"):
        return [(spec.s_n0, spec.n0, spec.w1, 0.0, spec.n0),
                (spec.s_n0, spec.n0, spec.w2, spec.n0, np.inf)]
    if hasattr(spec, "w"):
        return [(spec.gd_n0, spec.n0, spec.w, 0.0, np.inf)]
    return None


def _variances(spec, lo, hi, n1, n2):
    if _power_pieces(spec) is not None:
        return _bin_variances_vec(spec, lo, hi, n1, n2)
    return _bin_variances(spec, lo, hi, n1, n2)


def _mixed(g, n, second):
    """Standard-normal coefficients of the second track: ``gamma g + sqrt(1 - gamma^2) g2``."""
    rng2, coherence = second
    g2 = rng2.standard_normal(g.shape)
    if coherence is None:
        return g2
    c = np.clip(coherence(n), -1.0, 1.0)
    return c * g + np.sqrt(1.0 - c * c) * g2


def _ifft(spec, n_samples, dx, n1, n2, rng, start, n_waves, second=None):
    from scipy.fft import irfft, next_fast_len

    m_min = max(n_samples, int(math.ceil(_PERIOD_WAVELENGTHS / (n1 * dx))))
    m = next_fast_len(m_min, real=True)
    dn = 1.0 / (m * dx)
    k = np.arange(m // 2 + 1)
    var = _variances(spec, (k - 0.5) * dn, (k + 0.5) * dn, n1, n2)
    var[0] = 0.0  # zero mean: no constant term
    g = rng.standard_normal((2, k.size))
    amp = np.sqrt(var)

    def track(g):
        c = 0.5 * m * amp * (g[0] - 1j * g[1])  # irfft: z_j = (2/M) sum Re(C_k e^{2 pi i k j/M})
        if m % 2 == 0:
            c[-1] = m * amp[-1] * g[0, -1]  # Nyquist bin: a real cosine (-1)^j
        return irfft(c, n=m)[:n_samples]
    if second is None:
        return track(g)
    return track(g), track(_mixed(g, k * dn, second))


def _cosines(spec, n_samples, dx, n1, n2, rng, start, n_waves, second=None):
    n_waves = int(n_waves)
    if n_waves < 1:
        raise InputError(f"n_waves must be >= 1, got {n_waves!r}")
    edges = np.linspace(n1, n2, n_waves + 1)
    freq = edges[:-1] + rng.random(n_waves) * np.diff(edges)
    var = _variances(spec, edges[:-1], edges[1:], n1, n2)
    g = rng.standard_normal((2, n_waves))
    # blocked evaluation: x_j = start + (b B + r) dx -> Z[b, r] = (coef e^{i w b B dx}) @ e^{i w r dx}
    block = int(math.ceil(math.sqrt(n_samples)))
    n_blocks = int(math.ceil(n_samples / block))
    omega = 2.0 * math.pi * freq
    shift = np.exp(1j * np.outer(start + np.arange(n_blocks) * (block * dx), omega))
    q = np.exp(1j * np.outer(omega, np.arange(block) * dx))

    def track(g):
        coef = np.sqrt(var) * (g[0] - 1j * g[1])  # z = Re(sum coef e^{2 pi i n x})
        return ((coef * shift) @ q).real.ravel()[:n_samples]
    if second is None:
        return track(g)
    return track(g), track(_mixed(g, freq, second))


#: Synthesis methods by name.
SYNTHESIS_METHODS = {"ifft": _ifft, "cosines": _cosines}


def synthesize(spectrum, length, dx, seed, *, band=None, method="ifft", start=0.0,
               fade_in=0.0, n_waves=2000, name=None) -> Profile:
    """Random road profile with the given spectrum, sampled at ``start + k dx``.

    Parameters
    ----------
    spectrum : Spectrum or str
        The roughness spectrum, or a name for :func:`bumpsim.road.psd.spectrum`.
    length : float
        Profile length [m]; samples ``k = 0 .. round(length/dx)``.
    dx : float
        Sample spacing [m].
    seed : int or numpy.random.Generator
        Seed of the PCG64 generator (same seed, same profile for the same arguments).
    band : tuple of float, optional
        Band ``(n1, n2)`` [cycles/m]; default the spectrum's own band (0.011..2.83 unless set).
        Clipped at the Nyquist frequency ``1/(2 dx)``.
    method : {"ifft", "cosines"}, optional
        Synthesis method (module docstring).
    start : float, optional
        Position of the first sample [m].
    fade_in : float, optional
        Length [m] over which the profile is faded in from zero by a raised-cosine taper
        ``(1 - cos(pi s / fade_in)) / 2`` (zero, with zero slope, at the first sample).
    n_waves : int, optional
        Number of cosines of the ``"cosines"`` method.
    name : str, optional
        Profile label (default the spectrum's name).

    Returns
    -------
    Profile
        Elevations [m], up positive.

    Raises
    ------
    InputError
        Bad length, spacing, band, seed or method.
    """
    spec, z, s = _synthesize(spectrum, length, dx, seed, band, method, start, fade_in, n_waves)
    label = getattr(spec, "name", "") if name is None else str(name)
    return Profile(float(start) + s, z, label)


def _synthesize(spectrum, length, dx, seed, band, method, start, fade_in, n_waves,
                second=None):
    """Checked arguments -> ``(spec, z, s)``; ``z`` a pair of tracks if ``second`` is given."""
    spec = _lookup_spectrum(spectrum) if not isinstance(spectrum, Spectrum) else spectrum
    length = _finite("length", length, positive=True)
    dx = _finite("dx", dx, positive=True)
    start = _finite("start", start)
    fade_in = _finite("fade_in", fade_in)
    if fade_in < 0:
        raise InputError(f"fade_in must be >= 0 [m], got {fade_in!r}")
    n_samples = int(round(length / dx)) + 1
    if n_samples < 2:
        raise InputError(f"length {length!r} m is shorter than one sample spacing {dx!r} m")
    if n_samples > _MAX_SAMPLES:
        raise InputError(f"{n_samples} samples requested (length/dx); the limit is "
                         f"{_MAX_SAMPLES}")
    n1, n2 = _check_band(spec.band if band is None else band)
    nyquist = 0.5 / dx
    if n1 >= nyquist:
        raise InputError(f"band starts at {n1:g} cycles/m, above the Nyquist frequency "
                         f"{nyquist:g} cycles/m of dx = {dx:g} m")
    n2 = min(n2, nyquist)
    try:
        func = SYNTHESIS_METHODS[method]
    except (KeyError, TypeError):
        raise InputError(f"unknown synthesis method {method!r}; known: "
                         f"{', '.join(SYNTHESIS_METHODS)}") from None
    rng = rng_from_seed(seed)
    if second is not None:
        second = (right_track_rng(seed), second(spec))
    z = func(spec, n_samples, dx, n1, n2, rng, start, n_waves, second)
    s = np.arange(n_samples) * dx
    if fade_in > 0:
        taper = np.where(s < fade_in, 0.5 * (1.0 - np.cos(np.pi * np.minimum(s, fade_in) / fade_in)),
                         1.0)
        z = tuple(t * taper for t in z) if second is not None else z * taper
    return spec, z, s


def right_track_rng(seed) -> np.random.Generator:
    """Generator of the right track of a two-track synthesis with ``seed``.

    The left track is drawn from ``default_rng(seed)`` exactly as a one-track road (so the left
    track of a two-track road is the one-track road of the same seed); the right track's own
    numbers come from the first child of ``SeedSequence(seed)``, a stream independent of the
    parent's (numpy's ``SeedSequence.spawn``).
    """
    if isinstance(seed, np.random.Generator):
        raise InputError("a two-track synthesis needs an integer seed (a Generator cannot be "
                         "split reproducibly into two tracks)")
    rng_from_seed(seed)  # checks the seed
    return np.random.default_rng(np.random.SeedSequence(int(seed)).spawn(1)[0])


def isotropic_coherence(n, track_width, w=2.0) -> np.ndarray:
    """Coherence of two parallel tracks of an isotropic surface with one-track PSD ``~ n^-w``.

    ``gamma(n) = 2 / Gamma(w/2) * (pi n b)^(w/2) * K_(w/2)(2 pi n b)``, ``b`` the track
    width, ``K`` the modified Bessel function of the second kind; for ``w = 2``
    ``gamma = 2 pi n b K_1(2 pi n b)``. This is the cross-spectral density of the two tracks
    divided by the one-track PSD (real, between 0 and 1, 1 at ``n = 0``); the squared
    coherence is ``gamma^2``. The isotropy hypothesis for road surfaces is that of Kamash and
    Robson (1978, "The application of isotropy in road surface modelling", J. Sound Vib.
    57(1)); the closed form follows from their construction of the two-track cross-spectrum
    for a power-law profile PSD (derivation in ``docs/road.md``).

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], >= 0.
    track_width : float
        Lateral distance between the tracks [m], > 0.
    w : float, optional
        Waviness of the one-track PSD [-], > 0 (ISO 8608: 2).
    """
    from scipy.special import gamma as gamma_function, kv

    n = np.asarray(n, dtype=float)
    nu = 0.5 * float(w)
    u = 2.0 * math.pi * np.abs(n) * float(track_width)
    with np.errstate(invalid="ignore", over="ignore"):
        g = 2.0 / gamma_function(nu) * (0.5 * u) ** nu * kv(nu, u)
    return np.where(u > 0, np.nan_to_num(g, nan=0.0, posinf=1.0), 1.0)


def _independent(track_width):
    return lambda spec: None


def _isotropic(track_width):
    def make(spec):
        w = getattr(spec, "w", None)
        if w is None or hasattr(spec, "w1"):
            raise InputError("the isotropic coherence model needs a single-slope spectrum "
                             "(ISO 8608); use coherence='independent' for Dodds & Robson")
        return lambda n: isotropic_coherence(n, track_width, w)
    return make


#: Coherence models between the two tracks of :func:`synthesize_two_track`.
COHERENCE_MODELS = {"independent": _independent, "isotropic": _isotropic}


def synthesize_two_track(spectrum, length, dx, seed, *, track_width=DEFAULT_TRACK_WIDTH,
                         coherence="independent", band=None, method="ifft", start=0.0,
                         fade_in=0.0, n_waves=2000, obstacles=(), name=None):
    """Random two-track road: a left and a right roughness track with the same spectrum.

    Parameters
    ----------
    spectrum, length, dx, band, method, start, fade_in, n_waves
        As :func:`synthesize` (every track has that spectrum, band and sampling) [m].
    seed : int
        Seed: the left track is the one-track road of :func:`synthesize` with this seed, the
        right track draws from :func:`right_track_rng` (same seed, same roads).
    track_width : float, optional
        Lateral distance between the wheel lines [m] (default 1.50): the nominal lines of the
        road's ``.left``/``.right`` and the separation of the coherence model.
    coherence : {"independent", "isotropic"}, optional
        ``"independent"`` (default): independent tracks. ``"isotropic"``: the coherence of an
        isotropic surface, :func:`isotropic_coherence` at ``track_width`` (ISO 8608 spectra).
    obstacles : sequence of Obstacle, optional
        Obstacles with their lateral extent; each wheel line sees those that cover it.
    name : str, optional
        Label (default the spectrum's name).

    Returns
    -------
    TwoTrackProfile
        A generated road (:meth:`TwoTrackProfile.from_roughness`).
    """
    try:
        model = COHERENCE_MODELS[coherence]
    except (KeyError, TypeError):
        raise InputError(f"unknown coherence model {coherence!r}; known: "
                         f"{', '.join(COHERENCE_MODELS)}") from None
    tw = _finite("track width", track_width, positive=True)
    spec, (zl, zr), s = _synthesize(spectrum, length, dx, seed, band, method, start, fade_in,
                                    n_waves, second=model(tw))
    label = getattr(spec, "name", "") if name is None else str(name)
    x = float(start) + s
    return TwoTrackProfile.from_roughness(Profile(x, zl, f"{label} left".strip()),
                                          Profile(x, zr, f"{label} right".strip()), obstacles,
                                          track_width=tw, name=label)


def _finite(what, value, positive=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number [m], got {value!r}") from None
    if not np.isfinite(v) or (positive and v <= 0):
        cond = "finite and > 0" if positive else "finite"
        raise InputError(f"{what} must be {cond} [m], got {value!r}")
    return v
