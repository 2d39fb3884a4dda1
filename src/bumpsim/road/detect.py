"""Speed bumps and humps found on a measured profile, against its roughness.

Method (documented in ``docs/road.md``, "Finding obstacles on a measured road"):

1. **Uniform samples** at ``dx`` (default the profile's median spacing weighted by length,
   kept within 1..10 cm);
   the work is done on the slopes, the first differences ``d`` of the samples.
2. **Roughness as Gaussian noise of the road's own spectrum.** Its level ``N`` [m] is measured
   locally from the increments over 1 m, robustly (``(1.4826 MAD)^2`` over a moving
   ``roughness_window``, about the moving median, the grade: :func:`slope_noise_level`); ISO
   8608 roughness of waviness 2 has a white slope of two-sided density ``N = 2 pi^2 Gd(n0)
   n0^2``. The *shape* ``r(nu)`` of the slope spectrum (``N dx r`` is the density of ``d``) is
   estimated from the data (:func:`slope_spectrum`: median of Hann-windowed segment
   periodograms of 12.8 m, away from the obstacle candidates), raised to a floor of
   :data:`SPECTRAL_FLOOR` = 1e-5 (a band without roughness, as bumpsim's synthetic roads above
   2.83 cycles/m, gets a finite weight).
3. **Matched filter.** For trapezoid (flat top a third) and parabolic templates of lengths from
   ``min_length`` to ``max_length`` (steps of 25 %), the generalised least-squares height of a
   bump at every start (``t^T R^-1 d / t^T R^-1 t``, ``R`` the covariance shape, applied in the
   frequency domain) and its standard error ``sqrt(N dx / t^T R^-1 t)``; where their ratio (the
   signal-to-noise ratio, SNR) exceeds 0.75 ``threshold``, the best position is a candidate.
   Candidates are taken strongest first, one per stretch of road, each stretch grown to the
   candidates that overlap it (templates that matched one end or ramp of a bump).
4. **Fit** by generalised least squares (:class:`_Window`: Cholesky whitening of the window's
   Toeplitz covariance by the Levinson recursion) with every standard shape of
   :mod:`bumpsim.road.obstacles` (trapezoid with its flat top free, circular, parabolic,
   sinusoidal) on a local baseline (grade and curvature: constant plus linear slope), in a
   window of the shape plus ``max(2 m, its length)`` on each side. Height and baseline are
   linear and projected out exactly; start, length (and the trapezoid's top) start from a scan
   that places every kink of the shape to the sample (:func:`_scan`) and end by Nelder-Mead.
   The start and end are those of the fitted shape: where it leaves and rejoins the baseline.
   The standard error of the height is the inverse Fisher information under that covariance.
5. **Choice.** The shape with the smallest Akaike criterion ``n ln(SSE/n) + 2 k`` (whitened
   residual) wins (a long trapezoid, over 2.5 m, is named a flat-top). A candidate is kept if
   its SNR is at least ``threshold`` (default 6), its height at least ``min_height`` and its
   steepest slope at least ``min_slope`` (traffic-calming ramps are 1:25 .. 1:8; the
   undulations of roughness are flatter). A preset of :data:`OBSTACLE_PRESETS` matches when
   its shape family is the fitted one (a linear flat-top is a trapezoid; circular and
   parabolic humps of real proportions differ by less than 0.1 mm and count as one family),
   its length and height are within ``max(15 cm, 10 %)`` and ``max(1 cm, 15 %)`` and, for
   polygons, its flat-top share within 25 %.
6. **Checks of the model.** Generalised least squares draws its precision from the frequencies
   where the roughness is weak; it is used only where the road behaves as Gaussian roughness of
   the estimated spectrum there: the whitened slopes, less the fitted shapes, must have an
   excess kurtosis of at most :data:`KURTOSIS_LIMIT` (:func:`whitened_kurtosis`; pavers and
   profiles interpolated from coarse stations fail), each fit's OLS and GLS heights must agree
   (:func:`_specification`, Hausman) and its OLS height must reach ``WHITE_SHARE * threshold``
   standard errors of the white model. Where the road fails, the white method is used: ordinary
   least squares on the slopes, exact when the slope is white (``spectrum="white"``, the method
   of bumpsim 0.1).

The height cannot be known better than the roughness under the bump allows. Under the white
model its standard error is ``sqrt(N / integral(b'^2 dx))`` (``b`` the unit shape): 0.6 .. 1.7
mm on class A and 4.5 .. 13.6 mm on class D for the presets. Under the coloured model it is
``(sum |B'(f)|^2 / S(f))^-1/2``: on bumpsim's synthetic roads (no roughness above 2.83
cycles/m, floor 1e-5) 0.004 .. 0.07 mm on class A and 0.03 .. 0.5 mm on class D (tables in
``docs/road.md``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import fft as sfft
from scipy import linalg, ndimage, optimize, signal

from ..errors import InputError
from .obstacles import OBSTACLE_PRESETS, OBSTACLE_SHAPES

__all__ = ["FoundObstacle", "find_obstacles", "FIT_SHAPES", "SlopeSpectrum", "slope_spectrum",
           "slope_noise_level", "whitened_kurtosis", "SPECTRUM_MODELS", "SPECTRAL_FLOOR"]

_ROUND = ("circular", "parabolic")
_POLYGONAL = ("trapezoid", "flat-top")
#: Shapes names that are only a default size, not a standard obstacle.
_GENERIC = set(OBSTACLE_SHAPES)


@dataclass(frozen=True)
class FoundObstacle:
    """An obstacle found on a profile.

    Attributes
    ----------
    start, end : float
        Where the fitted shape leaves and rejoins the local baseline [m].
    height : float
        Fitted height above the local baseline [m].
    shape : str
        Best-fitting shape (a key of ``OBSTACLE_SHAPES``).
    preset : str or None
        The closest matching preset (``it-50``, ``watts``, ...), None if none matches.
    presets : tuple of str
        All matching presets, closest first.
    fit_rms : float
        RMS of the fit residual over the fitted window [m] (the roughness left around the bump).
    roughness : float
        Standard error of the fitted height in the local roughness [m] (module docstring).
    score : float
        Signal-to-noise ratio: ``height / roughness`` [-].
    parameters : dict
        Shape options of the fit (e.g. ``top_length`` [m] for a trapezoid).
    rms_by_shape : dict
        RMS fit residual [m] of each shape tried.
    """

    start: float
    end: float
    height: float
    shape: str
    preset: str | None = None
    presets: tuple = ()
    fit_rms: float = 0.0
    roughness: float = 0.0
    score: float = 0.0
    parameters: dict = field(default_factory=dict)
    rms_by_shape: dict = field(default_factory=dict)

    @property
    def length(self) -> float:
        """Length along the road [m]."""
        return self.end - self.start

    @property
    def max_slope(self) -> float:
        """Steepest slope of the fitted shape [-] (height over ramp length for polygons)."""
        h, ell = self.height, self.length
        if self.shape == "trapezoid":
            return h / (0.5 * (ell - self.parameters.get("top_length", ell / 3.0)))
        if self.shape == "flat-top":
            return h / self.parameters.get("ramp_length", ell / 3.0)
        if self.shape == "sinusoidal":
            return math.pi * h / ell
        return 4.0 * h / ell  # parabolic; a circular segment of real proportions alike

    def obstacle(self):
        """The fitted shape as an obstacle object of :mod:`bumpsim.road.obstacles`."""
        cls = OBSTACLE_SHAPES[self.shape]
        return cls.from_size(self.start, self.length, self.height, **self.parameters)

    def as_dict(self) -> dict:
        """Plain-number summary (for JSON): positions [m], height [m], names."""
        return {"start_m": self.start, "end_m": self.end, "length_m": self.length,
                "height_m": self.height, "shape": self.shape, "preset": self.preset,
                "presets": list(self.presets), "fit_rms_m": self.fit_rms,
                "roughness_m": self.roughness, "score": self.score,
                "max_slope": self.max_slope,
                "parameters": dict(self.parameters)}


# ------------------------------------------------------------------------------ shape models
def _trapezoid(s, length, top):
    r = 0.5 * (length - top)
    return np.clip(np.minimum(s, length - s) / r, 0.0, 1.0) * ((s >= 0) & (s <= length))


def _parabolic(s, length):
    inside = (s >= 0) & (s <= length)
    return np.where(inside, 4.0 * s * (length - s) / (length * length), 0.0)


def _sinusoidal(s, length):
    inside = (s >= 0) & (s <= length)
    return np.where(inside, 0.5 * (1.0 - np.cos(2.0 * np.pi * s / length)), 0.0)


def _circular(s, length, height):
    h = min(max(height, 1e-4), 0.49 * length)
    r = (length * length / 4.0 + h * h) / (2.0 * h)
    inside = (s >= 0) & (s <= length)
    z = np.sqrt(np.maximum(r * r - (s - length / 2.0) ** 2, 0.0)) - (r - h)
    return np.where(inside, np.maximum(z, 0.0) / h, 0.0)


#: Shapes fitted: name -> number of nonlinear parameters beyond start and length.
FIT_SHAPES = {"trapezoid": 1, "circular": 0, "parabolic": 0, "sinusoidal": 0}


def _unit_shape(name, s, length, extra, height_guess):
    if name == "trapezoid":
        return _trapezoid(s, length, extra[0] * length)
    if name == "circular":
        return _circular(s, length, height_guess)
    if name == "parabolic":
        return _parabolic(s, length)
    return _sinusoidal(s, length)


def _inverse_cholesky(acov):
    """``L^-1`` of the Toeplitz matrix ``R = L L^T`` of the autocovariance ``acov`` [-].

    Levinson-Durbin recursion: row ``k`` of ``L^-1`` is the prediction-error filter of order
    ``k`` (reversed) over the square root of its error variance, so ``L^-1 d`` are the
    standardised innovations of ``d``. O(n^2) operations.
    """
    n = acov.size
    w = np.zeros((n, n))
    a = np.ones(1)
    var = float(acov[0])
    w[0, 0] = 1.0 / math.sqrt(var)
    for k in range(1, n):
        kappa = -float(a @ acov[k:0:-1]) / var
        a = np.r_[a, 0.0] + kappa * np.r_[0.0, a[::-1]]
        var *= 1.0 - kappa * kappa
        w[k, :k + 1] = a[::-1] / math.sqrt(var)
    return w


class _Window:
    """Generalised least squares of the slopes ``h * shape' + linear`` on one window.

    The fit is made on the first differences ``d`` of the samples, whose covariance is
    ``level * dx * R`` with ``R`` the Toeplitz matrix of :meth:`SlopeSpectrum.autocovariance`
    (``acov``; None: ``R = I``, white slope, ordinary least squares). With the Cholesky factor
    ``R = L L^T`` the slopes and every column of the model are whitened by ``L^-1``
    (:func:`_inverse_cholesky`), and the
    fit is least squares on the whitened values: the generalised least-squares (maximum
    likelihood) estimate under Gaussian roughness of that spectrum. The baseline (grade and
    curvature of the road under the bump) is a constant plus a linear term in the slopes; height
    and baseline are projected out exactly.
    """

    def __init__(self, x, z, acov=None):
        self.x = x
        self.d = np.diff(z)
        t = (x[:-1] - x[:-1].mean()) / max(float(np.ptp(x)), 1e-9)
        self.winv = None if acov is None else _inverse_cholesky(acov[:self.d.size])
        q, _ = np.linalg.qr(self._whiten(np.column_stack([np.ones_like(t), t])))
        self.q = q
        d = self._whiten(self.d)
        self.d_perp = d - q @ (q.T @ d)
        self.dd = float(self.d_perp @ self.d_perp)

    def _whiten(self, v):
        if self.winv is None:
            return v
        return self.winv @ v

    def _template(self, unit):
        t = np.diff(unit)
        if self.winv is not None:  # L^-1 is lower triangular: columns of the support only
            nz = np.flatnonzero(t)
            if nz.size == 0:
                return np.zeros_like(t)
            i0, i1 = nz[0], nz[-1] + 1
            w = np.zeros_like(t)
            w[i0:] = self.winv[i0:, i0:i1] @ t[i0:i1]
            t = w
        return t - self.q @ (self.q.T @ t)

    def solve(self, unit):
        """(sse, height, |template|) for the unit shape sampled at the window's positions.

        ``sse`` and ``|template|`` are whitened: the standard error of the height is
        ``sqrt(level dx) / |template|`` (inverse Fisher information of the height).
        """
        t_perp = self._template(unit)
        tt = float(t_perp @ t_perp)
        if tt <= 0.0:
            return math.inf, 0.0, 0.0
        h = float(t_perp @ self.d_perp) / tt
        return self.dd - h * h * tt, h, math.sqrt(tt)

    def residual_rms(self, unit, height):
        """RMS of the slope residual [m] (not whitened) of the fit ``height * unit``."""
        res = self.d_perp - height * self._template(unit)
        if self.winv is not None:
            res = linalg.solve_triangular(self.winv, res, lower=True, check_finite=False)
        return float(np.sqrt(np.mean(res * res)))

    def fit(self, name, p0, min_length, max_length, steps, xatol=1e-3, fatol=1e-14,
            maxiter=300, restarts=0):
        """Best (sse, start, length, extra, height, |template|) of shape ``name``.

        ``p0`` is ``(start, length, extra)``, ``steps`` the initial simplex steps of start,
        length [m] and the extra (relative) parameter; ``xatol`` [m] and ``fatol`` (of the
        whitened sum of squares) stop Nelder-Mead, at most ``maxiter`` iterations, restarted
        from its result up to ``restarts`` times while that lowers the cost by over ``fatol``.
        """
        n_extra = FIT_SHAPES[name]
        x = self.x
        state = {"h": 0.05}

        def unpack(p):
            extra = [float(np.clip(p[2], 0.0, 0.9))] if n_extra else []
            return float(p[0]), float(p[1]), extra

        def cost(p):
            start, length, extra = unpack(p)
            if not (min_length <= length <= max_length) or start < x[0] or \
                    start + length > x[-1]:
                return math.inf
            sse, h, _ = self.solve(_unit_shape(name, x - start, length, extra, state["h"]))
            if not h > 0:
                return math.inf
            if name == "circular":
                state["h"] = h
            return sse

        p0 = [p0[0], p0[1]] + (list(p0[2][:1]) or [1.0 / 3.0] if n_extra else [])
        if not math.isfinite(cost(p0)):
            return None
        step = list(steps[:2]) + ([steps[2]] if n_extra else [])
        res = None
        for _ in range(1 + restarts):  # a restart leaves a simplex that collapsed too soon
            init = np.array([p0] + [list(np.add(p0, np.eye(len(p0))[k] * step[k]))
                                    for k in range(len(p0))])
            new = optimize.minimize(cost, p0, method="Nelder-Mead",
                                    options={"initial_simplex": init, "xatol": xatol,
                                             "fatol": fatol, "maxiter": maxiter})
            if res is not None and not new.fun < res.fun - fatol:
                break
            res, p0 = new, list(new.x)
        start, length, extra = unpack(res.x)
        if name == "circular":  # the arc's curvature depends on its height: settle it
            for _ in range(2):
                _, state["h"], _ = self.solve(_unit_shape(name, x - start, length, extra,
                                                          state["h"]))
        sse, h, norm = self.solve(_unit_shape(name, x - start, length, extra, state["h"]))
        if not (math.isfinite(sse) and h > 0):
            return None
        return sse, start, length, extra, h, norm


# ------------------------------------------------------------------------------ slope spectrum
#: Smallest relative level of the slope spectrum used in the fit [-]: the estimated spectrum
#: ``r(nu)`` (relative to the in-band level ``N dx``) is raised to this floor, so that a band
#: without roughness (bumpsim's synthetic roads above 2.83 cycles/m) gets a finite weight, at
#: most ``1 / SPECTRAL_FLOOR`` times that of the roughness (docs/road.md, "Spectral floor").
SPECTRAL_FLOOR = 1e-5

#: Length of the segments of the spectrum estimate [m] (resolution 1 / 12.8 m = 0.078 cycles/m).
SPECTRUM_SEGMENT = 12.8


#: Median of a chi-square variable of one degree of freedom [-].
_CHI2_1_MEDIAN = 0.454936423119572


def _median_bias(n):
    """Expected median of ``n`` standard exponential variables (periodogram ordinates)."""
    if n <= 0:
        return 1.0
    harmonic = np.cumsum(1.0 / np.arange(1, n + 1))

    def order(j):  # E of the j-th smallest of n exponentials (1-based)
        return harmonic[n - 1] - (harmonic[n - j - 1] if n - j >= 1 else 0.0)
    if n % 2:
        return float(order((n + 1) // 2))
    return float(0.5 * (order(n // 2) + order(n // 2 + 1)))


@dataclass(frozen=True)
class SlopeSpectrum:
    """Shape of the spectrum of the road slopes, relative to the in-band level.

    The first differences ``d`` of the uniform samples (spacing ``dx``) have the two-sided
    spectral density ``level * dx * r(nu)`` [m^2 per cycle/sample], ``nu`` in cycles per sample
    (0 .. 0.5), ``level`` the local slope noise level ``N`` [m] of :func:`slope_noise_level`.
    For ISO 8608 roughness of waviness 2 up to the Nyquist frequency ``r = 1`` (white slope);
    bumpsim's synthetic roads have ``r ~ 1`` up to 2.83 cycles/m and no roughness above.

    Attributes
    ----------
    nu : ndarray
        Frequencies [cycles/sample], 0 .. 0.5.
    r : ndarray
        Relative density at ``nu`` [-], at least ``floor``.
    dx : float
        Sample spacing [m].
    floor : float
        Floor applied to ``r`` [-].
    white : bool
        True for the white spectrum ``r = 1`` (ordinary least squares).
    """

    nu: np.ndarray
    r: np.ndarray
    dx: float
    floor: float = SPECTRAL_FLOOR
    white: bool = False

    @classmethod
    def flat(cls, dx):
        """The white slope spectrum ``r = 1`` (ISO 8608 waviness 2 up to Nyquist)."""
        return cls(np.array([0.0, 0.5]), np.ones(2), float(dx), 1.0, True)

    @property
    def frequency(self):
        """Spatial frequencies of ``r`` [cycles/m]."""
        return self.nu / self.dx

    def on_grid(self, nfft):
        """``r`` at the ``nfft // 2 + 1`` frequencies of a real FFT of ``nfft`` samples [-]."""
        return np.interp(np.fft.rfftfreq(nfft), self.nu, self.r)

    def autocovariance(self, n):
        """Autocovariance of the slopes at lags ``0 .. n-1`` in units of ``level * dx`` [-].

        The inverse transform of ``r`` interpolated on a grid of at least ``2 n`` points: the
        ``n x n`` Toeplitz matrix it gives is a principal part of a circulant matrix whose
        eigenvalues are the values of ``r``, all at least ``floor``, so it is positive definite
        with a condition number of at most ``max(r) / floor``.
        """
        if self.white:
            return np.r_[1.0, np.zeros(n - 1)]
        nfft = 1 << int(math.ceil(math.log2(max(2 * n, 16))))
        return np.fft.irfft(self.on_grid(nfft), nfft)[:n]


def slope_spectrum(d, level, dx, *, floor=SPECTRAL_FLOOR, exclude=(), segment=SPECTRUM_SEGMENT):
    """Robust estimate of the slope spectrum shape from the data (:class:`SlopeSpectrum`).

    The slopes are cut into Hann-windowed segments of about ``segment`` metres (a power of two
    of samples, at most a quarter of the profile), half overlapping, each detrended (the grade);
    the density at each frequency is the median of the segment periodograms, corrected for the
    median's bias, over the segments that overlap none of the ``exclude`` stretches (the
    obstacle candidates; all segments if fewer than 3 remain). The median ignores what a few
    segments hold (bumps the candidates missed). It is divided by ``2 median(level) dx`` (the
    white density of the in-band level, one-sided) and raised to ``floor``; the two lowest
    frequencies (zero and the first, within the window's main lobe of the grade removed from
    each segment) take the value of the third, and the Nyquist ordinate (real, chi-square of
    one degree of freedom) its own median's bias.

    Parameters
    ----------
    d : ndarray
        First differences of the uniform samples [m].
    level : ndarray
        Local slope noise level ``N`` [m] (:func:`slope_noise_level`).
    dx : float
        Sample spacing [m].
    floor : float, optional
        Smallest relative density [-] (default :data:`SPECTRAL_FLOOR`).
    exclude : sequence of (float, float), optional
        Stretches ``(first, last)`` of slope indices to leave out.
    segment : float, optional
        Segment length [m] (default 12.8).

    Returns
    -------
    SlopeSpectrum
    """
    n = d.size
    nper = 1 << int(round(math.log2(max(segment / dx, 16.0))))
    nper = max(16, min(nper, 1 << int(math.floor(math.log2(max(n // 4, 16))))))
    if nper > n:
        return SlopeSpectrum.flat(dx)
    nu, centres, pxx = signal.spectrogram(d, fs=1.0, window="hann", nperseg=nper,
                                          noverlap=nper // 2, detrend="constant",
                                          scaling="density", mode="psd")
    first = centres - nper / 2.0
    keep = np.ones(centres.size, bool)
    for a, b in exclude:
        keep &= (first + nper <= a) | (first > b)
    if keep.sum() < 3:
        keep[:] = True
    p = np.median(pxx[:, keep], axis=1) / _median_bias(int(keep.sum()))
    p[-1] *= math.log(2.0) / _CHI2_1_MEDIAN  # the Nyquist ordinate is real: chi-square 1
    ref = 2.0 * float(np.median(level)) * dx
    r = p / ref
    r[:2] = r[2]
    r = np.maximum(np.where(np.isfinite(r), r, floor), floor)
    return SlopeSpectrum(nu, r, float(dx), float(floor))


# ------------------------------------------------------------------------------ detection
def _spacing(x):
    """Typical sample spacing [m]: the median of the spacings weighted by their length.

    Dense breakpoints over a short stretch (an obstacle's curve added to a profile) do not
    count for more than the length they cover.
    """
    h = np.sort(np.diff(x))
    return float(h[np.searchsorted(np.cumsum(h), 0.5 * h.sum())])


def _uniform(profile, dx):
    x, z = np.asarray(profile.x, float), np.asarray(profile.z, float)
    if dx is None:
        dx = float(np.clip(_spacing(x), 0.01, 0.1))
    n = int(math.floor((x[-1] - x[0]) / dx)) + 1
    xu = x[0] + dx * np.arange(n)
    return xu, np.interp(xu, x, z), dx


def _odd(n):
    n = max(int(round(n)), 1)
    return n if n % 2 else n + 1


def _runs(mask):
    """(first, last) index pairs of the True runs of ``mask``."""
    d = np.diff(np.r_[0, mask.astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1))


def _check_positive(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name} must be finite and > 0, got {value!r}")
    return v


def slope_noise_level(x, z, *, lag=1.0, window=50.0):
    """Local level ``N`` [m] of the roughness slope noise: ``var(z(x + lag) - z(x)) / lag``.

    For ISO 8608 roughness of waviness 2 the slope is white with two-sided density ``N``
    (``N = 2 pi^2 Gd(n0) n0^2``) and the increments over ``lag`` have the variance ``N lag``
    (structure function of a random walk). The variance is estimated robustly,
    ``(1.4826 MAD)^2`` over a moving ``window`` [m], about the moving median (the grade), so
    that obstacles do not raise it.

    Parameters
    ----------
    x, z : ndarray
        Uniform samples [m].
    lag, window : float
        Increment length and moving-window length [m].

    Returns
    -------
    ndarray
        ``N`` at each sample [m].
    """
    dx = float(x[1] - x[0])
    k = max(1, int(round(lag / dx)))
    inc = z[k:] - z[:-k]
    w = min(_odd(window / dx), _odd(inc.size))
    centred = inc - ndimage.median_filter(inc, size=w, mode="reflect")
    mad = ndimage.median_filter(np.abs(centred), size=w, mode="reflect")
    level = (1.4826 * mad) ** 2 / (k * dx)
    level = np.r_[np.full(k // 2, level[0]), level, np.full(k - k // 2, level[-1])]
    return np.maximum(level, 1e-16)


def _templates(dx, min_length, max_length):
    """Matched-filter templates: (shape, length, extra, slope template) on a geometric grid."""
    out = []
    length = min_length
    while length <= max_length * (1 + 1e-9):
        m = max(int(round(length / dx)), 2)
        s = dx * np.arange(m + 1)
        ell = m * dx
        for name, extra in (("trapezoid", [1.0 / 3.0]), ("parabolic", [])):
            out.append((name, ell, extra, np.diff(_unit_shape(name, s, ell, extra, 0.05))))
        length *= 1.25
    return out


#: Roughness spectrum models of :func:`find_obstacles`: name -> description.
SPECTRUM_MODELS = {
    "estimated": "slope spectrum estimated from the profile (generalised least squares)",
    "white": "white slope spectrum, ISO 8608 waviness 2 up to Nyquist (ordinary least squares)",
}


#: Largest excess kurtosis of the whitened slopes for which the generalised least-squares
#: method is used (:func:`whitened_kurtosis`); above it the white method is used [-].
KURTOSIS_LIMIT = 2.0


def whitened_kurtosis(d, level, dx, spec):
    """Excess kurtosis [-] of the slopes whitened by the spectrum shape.

    ``d`` filtered by ``r^-1/2`` (frequency domain) and divided by ``sqrt(level dx)`` has unit
    variance under the model; generalised least squares draws most of its information from the
    frequencies where ``r`` is small, and its Gaussian significance holds only if the roughness
    is Gaussian there. :func:`find_obstacles` passes the slopes less the fitted shapes (whose
    kinks would ring in the whitened slopes). Gaussian roughness (bumpsim's synthetic roads)
    gives about 0; pavers with sharp joints and profiles interpolated from coarse stations give
    2 to 50. Samples within half a spectrum segment (:func:`slope_spectrum`) of either end of
    the road are left out. Infinite (the model cannot be checked) if fewer than 200 samples
    remain; 0 for a white spectrum.
    """
    if spec.white:
        return 0.0
    n = d.size
    margin = 2 * (spec.nu.size - 1)
    if n - margin < 200:
        return math.inf
    nfft = sfft.next_fast_len(n + 2 * margin, real=True)
    y = sfft.irfft(sfft.rfft(d - float(np.mean(d)), nfft) / np.sqrt(spec.on_grid(nfft)),
                   nfft)[:n] / np.sqrt(level[:n] * dx)
    v = y[margin // 2:n - margin // 2]
    v = v - float(np.mean(v))
    var = float(np.mean(v * v))
    return float(np.mean(v ** 4) / (var * var) - 3.0) if var > 0 else 0.0


class _Inverse:
    """``R^-1`` of the slope spectrum shape applied to the road's slopes (circulant).

    ``y = R^-1 d`` is computed once for the whole road in the frequency domain, on a grid with
    two spectrum segments of zeros after the road, from the slopes less their mean and faded over
    1 m at both ends; ``t^T R^-1 t`` of a template on a grid of its own length plus two segments
    (the inverse spectrum's kernel is about one segment long). With a white spectrum ``y = d``
    and ``t^T R^-1 t = t^T t``.
    """

    def __init__(self, d, dx, spec):
        self.spec = spec
        self.white = spec.white
        self.margin = 0 if spec.white else 2 * (spec.nu.size - 1)
        self._grids = {}
        if self.white:
            self.y = d
            return
        n = d.size
        nfft = sfft.next_fast_len(n + 2 * self.margin, real=True)
        fade = min(int(round(1.0 / dx)), n // 4)
        ramp = 0.5 * (1.0 - np.cos(np.pi * (np.arange(fade) + 0.5) / max(fade, 1)))
        dt = d - float(np.mean(d))
        dt[:fade] *= ramp
        dt[n - fade:] *= ramp[::-1]
        self.y = sfft.irfft(sfft.rfft(dt, nfft) / spec.on_grid(nfft), nfft)[:n]

    def energy(self, t):
        """``t^T R^-1 t`` [-] of the slope template ``t``."""
        if self.white:
            return float(t @ t)
        nfft = sfft.next_fast_len(t.size + 2 * self.margin, real=True)
        if nfft not in self._grids:
            weight = np.full(nfft // 2 + 1, 2.0)
            weight[0] = 1.0
            if nfft % 2 == 0:
                weight[-1] = 1.0
            self._grids[nfft] = weight / self.spec.on_grid(nfft) / nfft
        return float(np.sum(self._grids[nfft] * np.abs(sfft.rfft(t, nfft)) ** 2))


def _matched_filter(inv, level, dx, templates, threshold, min_height, x):
    """Candidates ``(snr, start, length)``: the template heights at every start and their SNR.

    For a template ``t`` the generalised least-squares height of a bump starting at ``k`` is
    ``t^T R^-1 d_k / (t^T R^-1 t)``, its variance ``level dx / (t^T R^-1 t)`` (:class:`_Inverse`);
    with a white spectrum, the plain correlation.
    """
    candidates = []
    for name, ell, extra, t in templates:
        if t.size >= inv.y.size:
            continue
        tt = inv.energy(t)
        if tt <= 0:
            continue
        h = signal.correlate(inv.y, t, mode="valid") / tt
        snr = h / np.sqrt(level[:h.size] * dx / tt)
        for a, b in _runs((snr > 0.75 * threshold) & (h > 0.5 * min_height)):
            k = a + int(np.argmax(snr[a:b + 1]))
            candidates.append((float(snr[k]), float(x[k]), ell))
    return candidates


def _stretches(candidates, grow):
    """Candidates taken strongest first, one per stretch of road: ``(start, end, snr)``.

    With ``grow`` a taken candidate's stretch is the union of it and every candidate that
    overlaps it (the templates that matched part of a bump: a ramp, one end), else its own
    extent.
    """
    candidates = sorted(candidates, reverse=True)
    taken = []
    for snr, start, ell in candidates:
        end = start + ell
        if any(start < b and end > a for a, b, _ in taken):
            continue
        a, b = start, end
        if grow:
            for _, s2, l2 in candidates:
                if s2 < end and s2 + l2 > start:
                    a, b = min(a, s2), max(b, s2 + l2)
        taken.append((a, b, snr))
    return taken


#: Flat-top shares of the trapezoids of the first scan of generalised least squares [-].
_SCAN_TOPS = (0.0, 0.2, 0.4, 0.6, 0.8)


def _slope_rows(name, ms, extras):
    """Slopes of unit shapes of ``ms`` samples (rows, zero after each shape's end) [-].

    The same values as ``np.diff(_unit_shape(name, dx * arange(m + 1), m dx, extra))`` (the
    circular arc is not scanned: the parabola stands for it).
    """
    ms = np.asarray(ms)
    k = np.arange(int(ms.max()) + 1)[None, :]
    u = k / ms[:, None].astype(float)
    if name == "trapezoid":
        ramp = 0.5 * (1.0 - np.array([e[0] for e in extras], float))[:, None]
        b = np.clip(np.minimum(u, 1.0 - u) / ramp, 0.0, 1.0)
    elif name == "parabolic":
        b = 4.0 * u * (1.0 - u)
    else:
        b = 0.5 * (1.0 - np.cos(2.0 * np.pi * u))
    return np.diff(np.where(k <= ms[:, None], b, 0.0), axis=1)


class _Scanner:
    """Likelihood gains of many shapes at every start in a stretch, by batches of FFTs.

    For slope templates ``t`` (rows, zero-padded) the gain of a bump starting at sample ``k``
    is ``(t^T y_k)^2 / (t^T R^-1 t)`` with ``y = R^-1 d`` (:class:`_Inverse`), both on one
    FFT grid long enough for the correlation and for the kernel of ``R^-1``.
    """

    def __init__(self, inv, x, lo, hi, m_max):
        self.x, self.lo = x, lo
        self.yw = inv.y[lo:hi]
        self.dx = float(x[1] - x[0])
        nfft = sfft.next_fast_len(max(self.yw.size + m_max, m_max + 2 * inv.margin), real=True)
        self.nfft = nfft
        self.y_hat = sfft.rfft(self.yw, nfft)
        weight = np.full(nfft // 2 + 1, 2.0)
        weight[0] = 1.0
        if nfft % 2 == 0:
            weight[-1] = 1.0
        self.weight = weight / nfft if inv.white else weight / inv.spec.on_grid(nfft) / nfft

    def best(self, name, ms, extras):
        """(gain, start [m], m, extra) of the best of shapes of ``ms`` samples and options."""
        t_hat = sfft.rfft(_slope_rows(name, ms, extras), self.nfft, axis=1)
        energy = (np.abs(t_hat) ** 2) @ self.weight
        corr = sfft.irfft(self.y_hat[None, :] * np.conj(t_hat), self.nfft, axis=1)
        k = np.arange(self.nfft)[None, :]
        valid = k <= (self.yw.size - np.asarray(ms))[:, None]
        gain = np.where(valid & (corr > 0), corr * corr, 0.0) / np.maximum(energy, 1e-300)[:, None]
        i, j = np.unravel_index(int(np.argmax(gain)), gain.shape)
        return float(gain[i, j]), float(self.x[self.lo + j]), int(ms[i]), list(extras[i])


#: Largest number of trapezoids (length, ramp) scanned in one pass [-].
_JOINT_ROWS = 2500


def _joint_trapezoids(scan, m_min, m_max):
    """Best trapezoid over lengths and ramps together: (gain, start [m], m, extra).

    Every length and ramp in samples if there are at most ``_JOINT_ROWS`` of them, else on a
    grid of ``step`` samples and then sample by sample within two steps of its best.
    """
    def grid(ms, ramp_range):
        pairs = [(m, r) for m in ms for r in ramp_range(m) if 1 <= r <= m // 2]
        best = (-1.0, 0.0, m_min, [1.0 / 3.0])
        for i in range(0, len(pairs), 500):
            chunk = pairs[i:i + 500]
            best = max(best, scan.best("trapezoid", [m for m, _ in chunk],
                                       [[(m - 2 * r) / m] for m, r in chunk]),
                       key=lambda v: v[0])
        return best

    full = sum(m // 2 for m in range(m_min, m_max + 1))
    step = max(1, int(math.ceil(math.sqrt(full / _JOINT_ROWS))))
    top = grid(range(m_min, m_max + 1, step), lambda m: range(1, m // 2 + 1, step))
    if step > 1:
        m0 = top[2]
        r0 = round(0.5 * m0 * (1.0 - top[3][0]))
        top = max(top, grid(range(max(m_min, m0 - 2 * step), min(m_max, m0 + 2 * step) + 1),
                            lambda m: range(r0 - 2 * step, r0 + 2 * step + 1)),
                  key=lambda v: v[0])
    return top


def _scan(inv, x, a, b, min_length, max_length):
    """Starting points of the fit in a stretch ``[a, b]`` [m]: shape -> (start, length, extra).

    The cost of generalised least squares is sharp: under a spectrum that is small at high
    frequencies, a kink of the shape (the ends, a ramp's ends) that misses the road's kink by
    more than a sample or two is as bad as one far away. The scan therefore places every kink
    to the sample: for every shape (trapezoids of the flat-top shares ``_SCAN_TOPS``,
    parabolic, sinusoidal; the circular arc starts from the parabola) every length from
    ``min_length`` to the stretch's length plus 1 m (every 5 cm, then sample by sample within
    30 cm of the best), at every start within 1 m of the stretch, the one of largest
    likelihood gain ``(t^T R^-1 d)^2 / (t^T R^-1 t)`` (:class:`_Scanner`, no baseline); the
    trapezoid's ramp is then scanned sample by sample at that length and at the parabola's
    (whose ends are the outer kinks), and the length again with each ramp; and lengths and
    ramps together (:func:`_joint_trapezoids`).
    """
    dx = float(x[1] - x[0])
    lo = max(0, int(np.searchsorted(x, a - 1.0)))
    hi = min(inv.y.size, int(np.searchsorted(x, b + 1.0)))
    m_min = max(2, int(math.ceil(min_length / dx)))
    m_max = min(int(math.floor(min(max_length, b - a + 1.0) / dx)), hi - lo)
    if m_max < m_min:
        return {}
    scan = _Scanner(inv, x, lo, hi, m_max)
    step = max(1, int(round(0.05 / dx)))
    near = int(round(0.3 / dx))

    def lengths(name, options, first=m_min):
        """Best over the lengths: every ``step`` samples, then sample by sample near it."""
        ms = list(range(first, m_max + 1, step))
        if not ms:
            return (-1.0, 0.0, first, options(first))
        top = scan.best(name, ms, [options(m) for m in ms])
        if step > 1:
            ms = list(range(max(first, top[2] - near), min(m_max, top[2] + near) + 1))
            top = max(top, scan.best(name, ms, [options(m) for m in ms]), key=lambda v: v[0])
        return top

    best = {name: lengths(name, lambda m: []) for name in ("parabolic", "sinusoidal")}
    coarse = max((lengths("trapezoid", lambda m, t=top: [t]) for top in _SCAN_TOPS),
                 key=lambda v: v[0])
    trapezoids = [coarse]
    # the parabola's ends are the trapezoid's outer kinks: its length is a second start
    for m in {coarse[2], best["parabolic"][2]}:
        ramps = list(range(1, m // 2 + 1))  # the ramp's inner kinks, to the sample
        g = scan.best("trapezoid", [m] * len(ramps), [[(m - 2 * r) / m] for r in ramps])
        ramp = round(0.5 * m * (1.0 - g[3][0]))  # the far end again, with that ramp
        trapezoids += [g, lengths("trapezoid", lambda m2, r=ramp: [(m2 - 2 * r) / m2],
                                  first=max(m_min, 2 * ramp + 1))]
    trapezoids.append(_joint_trapezoids(scan, m_min, m_max))
    gain, start, m, extra = max(trapezoids, key=lambda v: v[0])
    best["trapezoid"] = (gain, start, m, extra)
    out = {name: (v[1], v[2] * dx, v[3]) for name, v in best.items() if v[0] > 0}
    if "parabolic" in out:
        out["circular"] = out["parabolic"]
    return out


def find_obstacles(profile, *, min_length=0.4, max_length=8.0, min_height=0.015,
                   min_slope=0.03, threshold=6.0, roughness_window=50.0, dx=None,
                   spectrum="estimated", spectral_floor=SPECTRAL_FLOOR) -> list:
    """Speed bumps and humps on a measured profile (method in the module docstring).

    Parameters
    ----------
    profile : Profile
        The road [m].
    min_length, max_length : float, optional
        Range of obstacle lengths looked for [m] (default 0.4 .. 8).
    min_height : float, optional
        Smallest height reported [m] (default 0.015).
    min_slope : float, optional
        Smallest steepest slope of the fitted shape [-] (default 0.03; traffic-calming ramps
        run from about 1:25 to 1:8, 4 % to 12.5 %; undulations of the roughness are flatter).
    threshold : float, optional
        Signal-to-noise ratio a fitted height must reach: height over its standard error in the
        local roughness [-] (default 6).
    roughness_window : float, optional
        Length of the moving window of the roughness level estimate [m] (default 50).
    dx : float, optional
        Resampling step [m] (default the median spacing weighted by length, within
        0.01..0.1).
    spectrum : {"estimated", "white"} or SlopeSpectrum, optional
        Model of the roughness (:data:`SPECTRUM_MODELS`): its slope spectrum estimated from the
        profile (default; the fit is generalised least squares), white (ISO 8608 waviness 2
        up to the Nyquist frequency; ordinary least squares on the slopes, the method of
        bumpsim 0.1), or a given spectrum shape (for samples every ``dx``; e.g. estimated by
        :func:`slope_spectrum` on another survey of the road).
    spectral_floor : float, optional
        Floor of the estimated spectrum relative to the in-band level [-] (default
        :data:`SPECTRAL_FLOOR`, 1e-5; at most 1).

    Returns
    -------
    list of FoundObstacle
        Sorted by start.

    Raises
    ------
    InputError
        Bad parameters, or a profile shorter than ``max(3 min_length, 2 m)``.
    """
    if getattr(profile, "tracks", 1) != 1:
        raise InputError("find_obstacles takes one track: pass road.left, road.right or "
                         "road.wheel_profile(y, side) of a two-track road")
    min_length = _check_positive("min_length [m]", min_length)
    max_length = _check_positive("max_length [m]", max_length)
    min_height = _check_positive("min_height [m]", min_height)
    min_slope = _check_positive("min_slope [-]", min_slope)
    threshold = _check_positive("threshold [-]", threshold)
    roughness_window = _check_positive("roughness_window [m]", roughness_window)
    given = isinstance(spectrum, SlopeSpectrum)
    if not given and spectrum not in SPECTRUM_MODELS:
        raise InputError(f"spectrum must be one of {', '.join(SPECTRUM_MODELS)} or a "
                         f"SlopeSpectrum, got {spectrum!r}")
    spectral_floor = _check_positive("spectral_floor [-]", spectral_floor)
    if spectral_floor > 1.0:
        raise InputError(f"spectral_floor [-] must be at most 1, got {spectral_floor!r}")
    if dx is not None:
        dx = _check_positive("dx [m]", dx)
    if min_length >= max_length:
        raise InputError(f"min_length {min_length:g} m must be below max_length "
                         f"{max_length:g} m")
    if profile.length < max(3.0 * min_length, 2.0):
        raise InputError(f"profile of {profile.length:g} m is too short to look for obstacles "
                         f"(at least max(3 min_length, 2 m))")
    x, z, dx = _uniform(profile, dx)
    level = slope_noise_level(x, z, window=roughness_window)
    d = np.diff(z)
    if given:
        if not math.isclose(spectrum.dx, dx, rel_tol=1e-9):
            raise InputError(f"the spectrum is for samples every {spectrum.dx:g} m, the "
                             f"profile is resampled every {dx:g} m (pass dx=)")
        spec = spectrum
    elif spectrum == "white":
        spec = SlopeSpectrum.flat(dx)
    else:
        spec = slope_spectrum(d, level, dx, floor=spectral_floor)
    inv = _Inverse(d, dx, spec)
    # 1. matched filter of every template along the road: height estimate and its SNR
    templates = _templates(dx, min_length, min(max_length, 0.5 * profile.length))
    candidates = _matched_filter(inv, level, dx, templates, threshold, min_height, x)
    # 2. strongest first; one candidate per stretch of road
    taken = _stretches(candidates, grow=not spec.white)

    def kept(ob):
        return ob is not None and ob.height >= min_height and ob.score >= threshold \
            and ob.max_slope >= min_slope

    found = None
    if not spec.white:
        if taken and not given:  # the roughness spectrum again, away from the candidates
            pad = 2.0 / dx
            spec = slope_spectrum(d, level, dx, floor=spectral_floor,
                                  exclude=[((a - x[0]) / dx - pad, (b - x[0]) / dx + pad)
                                           for a, b, _ in taken])
        inv = _Inverse(d, dx, spec)
        # 3. generalised least squares of every shape in every stretch
        fits = [_fit_gls(x, z, level, inv, a, b, min_length, max_length, threshold)
                for a, b, _ in taken]
        residual = d.copy()
        for ob, (i0, slopes) in fits:  # the obstacles found out of the road
            if kept(ob):
                residual[i0:i0 + slopes.size] -= slopes
        if whitened_kurtosis(residual, level, dx, spec) <= KURTOSIS_LIMIT:
            found = [ob for ob, _ in fits]
        else:  # not Gaussian where whitened: the white method (ordinary least squares)
            spec = SlopeSpectrum.flat(dx)
            taken = _stretches(_matched_filter(_Inverse(d, dx, spec), level, dx, templates,
                                               threshold, min_height, x), grow=False)
    if found is None:  # 3. ordinary least squares of every shape for every candidate
        found = [_fit_candidate(x, z, level, a, b, min_length, max_length)
                 for a, b, _ in taken]
    found = [ob for ob in found if kept(ob)]
    found.sort(key=lambda o: o.start)
    kept = []
    for ob in found:  # a fit may have grown onto its neighbour's place: keep the stronger
        if kept and ob.start < kept[-1].end:
            if ob.score > kept[-1].score:
                kept[-1] = ob
            continue
        kept.append(ob)
    return kept


def _window_bounds(x, a, b, pad):
    lo = max(0, int(np.searchsorted(x, a - pad)))
    hi = min(x.size, int(np.searchsorted(x, b + pad)) + 1)
    return lo, hi


def _fit_candidate(x, z, level, a, b, min_length, max_length):
    """Ordinary least squares of every shape from the candidate's place and length (white)."""
    ell0 = b - a
    lo, hi = _window_bounds(x, a, b, max(2.0, ell0))
    if hi - lo < 8:
        return None
    win = _Window(x[lo:hi], z[lo:hi])
    length0 = min(max(ell0, min_length), max_length)
    start0 = 0.5 * (a + b) - 0.5 * length0
    fits = {}
    for name in FIT_SHAPES:
        fit = win.fit(name, (start0, length0, [1.0 / 3.0]), min_length, max_length,
                      (0.1 * length0, 0.15 * length0, 0.15))
        if fit is not None:
            fits[name] = fit
    chosen = _best_fit(x, level, win, fits)
    return None if chosen is None else chosen[0]


def _fit_gls(x, z, level, inv, a, b, min_length, max_length, threshold):
    """Generalised least squares of every shape in the stretch ``[a, b]`` [m].

    The starting points come from :func:`_scan` (the cost of generalised least squares is sharp
    where ramps and kinks carry high-frequency content, so it is searched on a grid first);
    the window is the best scanned shape plus ``max(2 m, its length)`` on each side. The best
    shape (Akaike) is checked against the ordinary least-squares height at the same shape
    (:func:`_specification`; if they disagree the white fit :func:`_fit_candidate` is used)
    and must reach ``WHITE_SHARE * threshold`` in that height's own signal-to-noise ratio.

    Returns
    -------
    (FoundObstacle or None, (int, ndarray))
        The obstacle (None if none is fitted or kept) and the slopes of the fitted shape
        [m] from slope index ``i0`` (empty if none), to take it out of the road.
    """
    nothing = (None, (0, np.zeros(0)))
    starts = _scan(inv, x, a, b, min_length, max_length)
    if not starts:
        return nothing
    dx = float(x[1] - x[0])
    s0 = min(v[0] for v in starts.values())
    e0 = max(v[0] + v[1] for v in starts.values())
    lo, hi = _window_bounds(x, s0, e0, max(2.0, max(v[1] for v in starts.values())))
    if hi - lo < 8:
        return nothing
    acov = inv.spec.autocovariance(hi - lo - 1)
    win = _Window(x[lo:hi], z[lo:hi], acov)
    centre0 = min((lo + hi) // 2, x.size - 1)
    fits = {}
    for name in FIT_SHAPES:
        if name not in starts:
            continue
        fit = win.fit(name, starts[name], min_length, max_length, (dx, dx, 0.02),
                      xatol=2e-4, fatol=1e-3 * float(level[centre0]) * dx + 1e-12 * win.dd,
                      maxiter=600, restarts=2)
        if fit is not None:
            fits[name] = fit
    chosen = _best_fit(x, level, win, fits)
    if chosen is None:
        return nothing
    found, name, (_, start, length, extra, h, _) = chosen
    unit = _unit_shape(name, win.x - start, length, extra, h)
    model = (lo, h * np.diff(unit))
    centre = int(np.clip(np.searchsorted(x, start + 0.5 * length), 0, x.size - 1))
    white = _Window(win.x, z[lo:hi])
    stat = _specification(white, acov, unit, h, found.roughness ** 2, level[centre] * dx)
    if stat > SPECIFICATION_LIMIT:  # the road is not the roughness of that spectrum here
        return _fit_candidate(x, z, level, found.start, found.end, min_length,
                              max_length), model
    _, h_white, norm_white = white.solve(unit)
    if h_white * norm_white / math.sqrt(level[centre] * dx) < WHITE_SHARE * threshold:
        return None, model
    return found, model


#: Share of ``threshold`` the signal-to-noise ratio of the ordinary least-squares height must
#: reach for a generalised least-squares fit to be reported [-] (docs/road.md).
WHITE_SHARE = 0.5

#: Largest specification statistic (chi-square of one degree of freedom, 5 standard errors)
#: for which the generalised least-squares fit is kept (:func:`_specification`).
SPECIFICATION_LIMIT = 25.0


def _specification(white, acov, unit, h_gls, var_gls, level_dx):
    """Hausman's specification statistic of the fitted shape: OLS and GLS heights compared.

    With the shape's nonlinear parameters fixed, the ordinary least-squares height ``h_ols``
    (white window ``white``) and the generalised one ``h_gls`` are both unbiased if the
    roughness has the spectrum of ``acov``; the GLS one is efficient, so the variance of their
    difference is ``var(h_ols) - var(h_gls)``, ``var(h_ols) = level dx a^T R a`` with ``a``
    the OLS weights. The statistic ``(h_ols - h_gls)^2 / (var(h_ols) - var(h_gls))`` is then
    chi-square with one degree of freedom; a large value says that the road under the shape
    is not roughness of that spectrum (non-Gaussian pavers with sharp joints, a shape that fits
    their edges), and the white fit is used instead.
    """
    t = white._template(unit)
    tt = float(t @ t)
    if tt <= 0:
        return math.inf
    h_ols = float(t @ white.d_perp) / tt
    a = t / tt
    var_ols = level_dx * float(a @ linalg.matmul_toeplitz(acov, a))
    diff = max(var_ols - var_gls, 1e-12 * var_ols, 1e-300)
    return (h_ols - h_gls) ** 2 / diff


def _best_fit(x, level, win, fits):
    """The fit of smallest Akaike criterion: (:class:`FoundObstacle`, shape, fit), or None."""
    dx = float(x[1] - x[0])
    n = win.d.size
    best = None
    rms_by_shape = {}
    for name, fit in fits.items():
        sse, start, length, extra, h, _ = fit
        rms_by_shape[name] = win.residual_rms(
            _unit_shape(name, win.x - start, length, extra, h), h)
        k = 2 + FIT_SHAPES[name] + 3
        aic = n * math.log(max(sse, 1e-300) / n) + 2 * k
        if best is None or aic < best[0]:
            best = (aic, name, fit)
    if best is None:
        return None
    _, name, (sse, start, length, extra, h, norm) = best
    centre = int(np.clip(np.searchsorted(x, start + 0.5 * length), 0, x.size - 1))
    sigma_h = math.sqrt(level[centre] * dx) / norm
    params = {}
    if name == "trapezoid":
        top = extra[0] * length
        params = {"top_length": top}
        if length > 2.5:  # a long trapezoid is a speed table (flat-top hump)
            name, params = "flat-top", {"ramp_length": 0.5 * (length - top),
                                        "plateau_length": top}
    presets = _matching_presets(name, length, h, params)
    return FoundObstacle(start=start, end=start + length, height=h, shape=name,
                         preset=presets[0] if presets else None, presets=tuple(presets),
                         fit_rms=rms_by_shape[best[1]], roughness=sigma_h,
                         score=h / sigma_h, parameters=params,
                         rms_by_shape=rms_by_shape), best[1], best[2]


def _family(shape):
    if shape in _ROUND:
        return "round"
    if shape in _POLYGONAL:
        return "polygonal"
    return shape


def _preset_top_fraction(shape, length, opts):
    if shape == "trapezoid":
        return opts.get("top_length", length / 3.0) / length
    if shape == "flat-top":
        ramp = opts.get("ramp_length", length / 3.0)
        return (length - 2.0 * ramp) / length
    return None


def _matching_presets(shape, length, height, params):
    """Presets whose family, length and height agree with the fit, closest first."""
    out = []
    top = _preset_top_fraction(shape, length, params)
    for name, (p_shape, p_len, p_h, p_opts) in OBSTACLE_PRESETS.items():
        if name in _GENERIC or _family(p_shape) != _family(shape):
            continue
        dl, dh = abs(length - p_len), abs(height - p_h)
        tol_l, tol_h = max(0.15, 0.10 * p_len), max(0.01, 0.15 * p_h)
        if dl > tol_l or dh > tol_h:
            continue
        p_top = _preset_top_fraction(p_shape, p_len, p_opts)
        if top is not None and p_top is not None and abs(top - p_top) > 0.25:
            continue
        out.append(((dl / tol_l) ** 2 + (dh / tol_h) ** 2, name))
    return [name for _, name in sorted(out)]
