"""Profile analysis: Welch PSD, ISO 8608 level and class, RMS, and the IRI (SPEC 7).

PSD
    :func:`welch_psd` estimates the one-sided displacement PSD [m^3] per cycle/m by Welch's
    method (periodic Hann window, 50 % overlap, linear detrend per segment, mean of the modified
    periodograms), computed with :mod:`numpy.fft`; it equals :func:`scipy.signal.welch` with
    those options to round-off (tested), without importing :mod:`scipy.signal`, whose import
    alone costs several times the whole analysis of a 1 km profile. A profile
    with irregular spacing is first resampled linearly (it is piecewise linear by contract) at
    its median spacing. :func:`fit_level` fits the level of a given spectral shape by the
    **unbiased** estimator, the mean over the fitting band of the ratio ``G_welch(n) / shape(n)``;
    the mean of log-ratios would be biased low by about 10 % (for a chi-square periodogram with
    few degrees of freedom, ``E[log G] < log E[G]``). :func:`iso_class_of` turns the fitted
    ``Gd(n0)`` into the ISO 8608 class letter (the class whose range ``[Gd/2, 2 Gd)`` around its
    geometric mean contains the fit).

IRI (ASTM E1926-08; Sayers 1995, "On the calculation of International Roughness Index from
longitudinal road profile", TRR 1501; Sayers, Gillespie & Paterson 1986, World Bank TP 46)
    The golden-car quarter car (``k1 = 653``, ``k2 = 63.3`` [1/s^2], ``c = 6.0`` [1/s],
    ``mu = 0.15`` [-]) runs at 80 km/h over the profile; its state is the slope form of Sayers
    (``Z1`` sprung slope, ``Z3`` unsprung slope, ``Z2``, ``Z4`` their time derivatives) driven by
    the profile slope. The IRI is the mean rectified slope ``|Z1 - Z3|`` per metre [m/km].
    The profile between samples is linear (SPEC 3), so the slope input is constant over each
    interval and the discrete state-transition solution ``Z_{i+1} = ST Z_i + PR u_i`` with
    ``ST = expm(A dt)``, ``PR = A^-1 (ST - I) B``, ``dt = dx_i / V`` (Sayers 1995 Eqs. 10-11) is
    exact for any, even irregular, sample spacing. At ``dx = 0.25 m`` these matrices reproduce the
    constants printed by Sayers (1995) and ASTM E1926.

    Conventions (options, with their defaults):

    * ``init_length`` = 11.0 m (ASTM E1926 section 8.2.1): the initial state is
      ``Z1 = Z3 = (y(x0 + init_length) - y(x0)) / init_length``, ``Z2 = Z4 = 0``. The Sorel &
      Sroubek code uses 0.5 s at 80 km/h, 11.111 m; ``init_length=0`` gives the zero state.
    * ``moving_average`` = ``"astm"``: the 250 mm moving average of ASTM E1926 section 8.1: on a
      regular grid of spacing ``dx < 0.25 m`` the slope input is ``(y[i+k] - y[i]) / (k dx)`` with
      ``k = max(1, nint(0.25 / dx))``, halves rounded up (no smoothing at ``dx >= 0.167 m``); on an irregular grid
      each sample becomes the exact mean of the piecewise-linear profile over
      ``[x - 0.125, x + 0.125]`` (clipped at the ends), applied when some spacing is below
      0.25 m. ``"window"``: each sample becomes the mean of the samples within +-0.125 m,
      applied when some spacing is <= 0.125 m. ``"window-sequential"``: the same window rule as
      coded by Sorel & Sroubek (python/iri.py), which updates the samples in place, so that the
      samples before ``x`` enter the mean already smoothed; needed to reproduce their published
      IRI of irregularly sampled profiles. ``"none"``: no smoothing.
    * Rectified slope: the value at the end of each interval, weighted by the interval length;
      a segment's IRI is the sum of ``|Z1 - Z3| dx_i`` over the intervals ending inside it,
      divided by its length. Segment boundaries are inserted into the (smoothed) profile by
      linear interpolation; the simulation runs continuously through all segments.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from .psd import ISO8608, ISO_N0, iso_class_of

__all__ = ["GOLDEN_CAR", "IRI_SPEED", "golden_car_system", "golden_car_matrices",
           "golden_car_gain", "iri", "iri_segments", "cumulative_iri", "iri_response",
           "welch_psd", "welch_periodograms", "fit_level", "fit_waviness", "profile_rms", "analyze_profile",
           "uniform_samples"]

#: Golden-car parameters (Sayers 1995; ASTM E1926): k1 = kt/ms, k2 = ks/ms [1/s^2],
#: c = cs/ms [1/s], mu = mu/ms [-].
GOLDEN_CAR = {"k1": 653.0, "k2": 63.3, "c": 6.0, "mu": 0.15}
#: Simulated speed of the IRI, 80 km/h [m/s].
IRI_SPEED = 80.0 / 3.6
#: Moving-average base length of the IRI [m].
IRI_BASELENGTH = 0.25

_MOVING_AVERAGE_RULES = ("astm", "window", "window-sequential", "none")


# ---------------------------------------------------------------------------------------- IRI
def golden_car_system(k1=653.0, k2=63.3, c=6.0, mu=0.15):
    """State matrices ``(A, B)`` of the golden car, slope input (Sayers 1995 Eq. 9).

    Returns
    -------
    A : ndarray, shape (4, 4)
        [1/s]-scaled state matrix of ``Z = [Z1, Z2, Z3, Z4]`` (sprung slope, its rate, unsprung
        slope, its rate).
    B : ndarray, shape (4,)
        Input vector for the profile slope [-].
    """
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-k2, -c, k2, c],
                  [0.0, 0.0, 0.0, 1.0],
                  [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu]])
    B = np.array([0.0, 0.0, 0.0, k1 / mu])
    return A, B


#: Degree of the Taylor polynomial of :func:`_expm`, applied to matrices of 1-norm <= 1/2:
#: the truncation error is below 0.5^19 / 19! (about 2e-23) relative, far below round-off.
_TAYLOR_DEGREE = 18


def _expm(m):
    """Matrix exponentials of a stack of small matrices ``m`` (shape (k, n, n)) [-].

    Scaling and squaring (Moler & Van Loan 2003, "Nineteen dubious ways to compute the
    exponential of a matrix, twenty-five years later", SIAM Rev. 45(1), method 3): each matrix
    is divided by ``2^s``, with ``s`` the smallest integer giving a 1-norm <= 1/2, its
    exponential summed as a Taylor polynomial of degree :data:`_TAYLOR_DEGREE` (Horner), then
    squared ``s`` times. Equal to :func:`scipy.linalg.expm` to round-off (tested) without
    importing scipy.linalg, which would cost more than the whole IRI of a 1 km profile.
    """
    m = np.asarray(m, dtype=float)
    norm = np.abs(m).sum(axis=-2).max(axis=-1)                     # 1-norm of each matrix
    with np.errstate(divide="ignore"):
        s = np.where(norm > 0.5, np.ceil(np.log2(np.where(norm > 0, norm, 1.0) / 0.5)), 0.0)
    s = s.astype(int)
    a = m / (2.0 ** s)[:, None, None]
    eye = np.broadcast_to(np.eye(m.shape[-1]), m.shape)
    e = eye + a / _TAYLOR_DEGREE
    for k in range(_TAYLOR_DEGREE - 1, 0, -1):
        e = eye + (a @ e) / k
    for k in range(int(s.max(initial=0))):
        sel = s > k
        e[sel] = e[sel] @ e[sel]
    return e


def golden_car_matrices(dx, speed=IRI_SPEED, **car):
    """Discrete transition matrices ``ST`` and ``PR`` for intervals ``dx`` [m].

    ``ST = expm(A dx / V)``, ``PR = integral_0^dt expm(A s) B ds = A^-1 (ST - I) B`` (Sayers
    1995 Eq. 11), computed together from the exponential of the augmented matrix
    ``[[A, B], [0, 0]] dt`` (:func:`_expm`).

    Parameters
    ----------
    dx : float or array_like, shape (m,)
        Interval length(s) [m].
    speed : float, optional
        Simulated speed [m/s] (80 km/h).
    **car
        Golden-car parameters ``k1, k2, c, mu`` (defaults of :data:`GOLDEN_CAR`).

    Returns
    -------
    ST : ndarray, shape (4, 4) or (m, 4, 4)
    PR : ndarray, shape (4,) or (m, 4)
    """
    A, B = golden_car_system(**{**GOLDEN_CAR, **car})
    dxs = np.atleast_1d(np.asarray(dx, dtype=float))
    aug = np.zeros((dxs.size, 5, 5))
    aug[:, :4, :4] = A
    aug[:, :4, 4] = B
    aug *= (dxs / float(speed))[:, None, None]
    e = _expm(aug)
    st, pr = e[:, :4, :4], e[:, :4, 4]
    if np.ndim(dx) == 0:
        return st[0], pr[0]
    return st, pr


def golden_car_gain(wavelength, **car):
    """Steady-state gain ``|H|`` [-] of the golden car from profile slope to ``Z1 - Z3``.

    Parameters
    ----------
    wavelength : array_like
        Profile wavelength [m], at 80 km/h.
    """
    A, B = golden_car_system(**{**GOLDEN_CAR, **car})
    lam = np.atleast_1d(np.asarray(wavelength, dtype=float))
    out = np.empty(lam.size)
    C = np.array([1.0, 0.0, -1.0, 0.0])
    for i, wl in enumerate(lam):
        w = 2.0 * math.pi * IRI_SPEED / wl
        h = C @ np.linalg.solve(1j * w * np.eye(4) - A, B)
        out[i] = abs(h)
    return out if np.ndim(wavelength) else float(out[0])


# The recursion is a tight scalar loop. Importing numba and loading its compiled code takes
# longer than running the loop in plain Python over a few hundred thousand intervals (about
# 0.5 us per interval), so numba is used only for longer profiles or once it is loaded anyway;
# both paths do the same floating-point operations in the same order (tested equal).
_COMPILE_FROM = 400_000    # intervals from which the compiled loop pays for its import
_compiled = {}


def _jit(func):
    """``func`` compiled by numba (cached on disk), or ``func`` itself without numba."""
    if func not in _compiled:
        try:
            from numba import njit
        except ImportError:  # pragma: no cover - numba is a dependency
            _compiled[func] = func
        else:
            _compiled[func] = njit(cache=True)(func)
    return _compiled[func]


def _use_compiled(work):
    """Whether a loop of ``work`` iterations should run compiled."""
    import sys

    return work >= _COMPILE_FROM or "numba" in sys.modules


def _run_loop(st, pr, idx, u, z0):
    z0_, z1_, z2_, z3_ = z0[0], z0[1], z0[2], z0[3]
    out = np.empty(u.size)
    for i in range(u.size):
        s = st[idx[i]]
        p = pr[idx[i]]
        ui = u[i]
        a0 = s[0, 0] * z0_ + s[0, 1] * z1_ + s[0, 2] * z2_ + s[0, 3] * z3_ + p[0] * ui
        a1 = s[1, 0] * z0_ + s[1, 1] * z1_ + s[1, 2] * z2_ + s[1, 3] * z3_ + p[1] * ui
        a2 = s[2, 0] * z0_ + s[2, 1] * z1_ + s[2, 2] * z2_ + s[2, 3] * z3_ + p[2] * ui
        a3 = s[3, 0] * z0_ + s[3, 1] * z1_ + s[3, 2] * z2_ + s[3, 3] * z3_ + p[3] * ui
        z0_, z1_, z2_, z3_ = a0, a1, a2, a3
        out[i] = abs(a0 - a2)
    return out


def _run_python(st, pr, idx, u, z0):
    """:func:`_run_loop` on Python floats (the same operations, without numba)."""
    mats = [tuple(sum(s.tolist(), [])) + tuple(p.tolist()) for s, p in zip(st, pr)]
    z0_, z1_, z2_, z3_ = z0.tolist()
    out = [0.0] * u.size
    if len(mats) == 1:
        steps = ((mats[0], ui) for ui in u.tolist())
    else:
        steps = ((mats[k], ui) for k, ui in zip(idx.tolist(), u.tolist()))
    for i, ((s00, s01, s02, s03, s10, s11, s12, s13, s20, s21, s22, s23, s30, s31, s32, s33,
              p0, p1, p2, p3), ui) in enumerate(steps):
        a0 = s00 * z0_ + s01 * z1_ + s02 * z2_ + s03 * z3_ + p0 * ui
        a1 = s10 * z0_ + s11 * z1_ + s12 * z2_ + s13 * z3_ + p1 * ui
        a2 = s20 * z0_ + s21 * z1_ + s22 * z2_ + s23 * z3_ + p2 * ui
        a3 = s30 * z0_ + s31 * z1_ + s32 * z2_ + s33 * z3_ + p3 * ui
        z0_, z1_, z2_, z3_ = a0, a1, a2, a3
        out[i] = abs(a0 - a2)
    return np.array(out, dtype=float)


def _run(st, pr, idx, u, z0, compiled=None):
    """Rectified slopes ``|Z1 - Z3|`` [-] of the recursion ``Z <- ST[idx] Z + PR[idx] u``.

    ``compiled`` forces the numba (True) or the plain-Python loop (False); default by size.
    """
    if compiled is None:
        compiled = _use_compiled(u.size)
    return (_jit(_run_loop) if compiled else _run_python)(st, pr, idx, u, z0)


def _is_regular(x, rtol=1e-6):
    d = np.diff(x)
    return bool(np.all(np.abs(d - d.mean()) <= rtol * d.mean()))


def _window_average(x, y, base):
    """Mean of the samples within ``+-base/2`` of each sample (Sorel & Sroubek's box rule)."""
    lo = np.searchsorted(x, x - base / 2.0 - 1e-12, side="left")
    hi = np.searchsorted(x, x + base / 2.0 + 1e-12, side="right")
    c = np.concatenate([[0.0], np.cumsum(y)])
    return (c[hi] - c[lo]) / (hi - lo)


def _window_sequential_loop(x, y, base):
    y = y.copy()
    n = x.size
    lo = 0
    for i in range(n):
        while x[lo] < x[i] - base / 2.0:
            lo += 1
        hi = i
        while hi + 1 < n and x[hi + 1] <= x[i] + base / 2.0:
            hi += 1
        acc = 0.0
        for j in range(lo, hi + 1):
            acc += y[j]
        y[i] = acc / (hi - lo + 1)
    return y


def _window_sequential(x, y, base):
    """:func:`_window_sequential_loop`, compiled for long profiles (see :func:`_run`)."""
    work = x.size * max(1, int(np.count_nonzero(x - x[0] <= base)))
    return (_jit(_window_sequential_loop) if _use_compiled(work)
            else _window_sequential_loop)(x, y, base)


def _continuous_average(x, y, base):
    """Exact mean of the piecewise-linear profile over ``[x - base/2, x + base/2]`` (clipped)."""
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))])

    def integral(t):
        t = np.clip(t, x[0], x[-1])
        k = np.clip(np.searchsorted(x, t, side="right") - 1, 0, x.size - 2)
        yt = np.interp(t, x, y)
        return cum[k] + 0.5 * (y[k] + yt) * (t - x[k])

    a = np.clip(x - base / 2.0, x[0], x[-1])
    b = np.clip(x + base / 2.0, x[0], x[-1])
    return (integral(b) - integral(a)) / (b - a)


def _smoothed(x, y, rule, base):
    """The profile after the moving-average rule, as piecewise-linear samples ``(x, y)``."""
    if rule not in _MOVING_AVERAGE_RULES:
        raise InputError(f"unknown moving-average rule {rule!r}; known: "
                         f"{', '.join(_MOVING_AVERAGE_RULES)}")
    d = np.diff(x)
    if rule == "none":
        return x, y
    if rule in ("window", "window-sequential"):
        if not np.any(d <= base / 2.0):
            return x, y
        if rule == "window":
            return x, _window_average(x, y, base)
        return x, _window_sequential(x, y, base)
    # ASTM E1926 section 8.1
    if _is_regular(x):
        dx = float(d.mean())
        k = max(1, int(math.floor(base / dx + 0.5 + 1e-9)))  # Fortran NINT, halves up
        if k == 1:
            return x, y
        s = (y[k:] - y[:-k]) / (k * dx)  # smoothed slopes, one per interval
        ys = np.concatenate([[y[0]], y[0] + np.cumsum(s * dx)])
        return x[: ys.size], ys
    if np.any(d < base):
        return x, _continuous_average(x, y, base)
    return x, y


def iri_response(profile, *, start=None, boundaries=(), init_length=11.0,
                 moving_average="astm", baselength=IRI_BASELENGTH, speed=IRI_SPEED, **car):
    """Golden-car rectified slope along a profile.

    Parameters
    ----------
    profile : Profile
        The road [m].
    start : float, optional
        Where the golden car starts [m] (default the first sample).
    boundaries : array_like, optional
        Positions [m] to insert as samples (segment ends).
    init_length : float, optional
        Initial-slope length [m] (module docstring); 0 for a zero initial state.
    moving_average : {"astm", "window", "window-sequential", "none"}, optional
        Moving-average rule (module docstring).
    baselength : float, optional
        Moving-average base length [m] (0.25).
    speed : float, optional
        Speed [m/s] (80 km/h).

    Returns
    -------
    x_end : ndarray, shape (m,)
        End of each interval [m].
    dx : ndarray, shape (m,)
        Interval lengths [m].
    rs : ndarray, shape (m,)
        Rectified slope ``|Z1 - Z3|`` at the end of each interval [m/m].
    """
    x, y = _smoothed(np.asarray(profile.x, float), np.asarray(profile.z, float),
                     moving_average, float(baselength))
    x0 = x[0] if start is None else float(start)
    if not (x[0] <= x0 < x[-1]):
        raise InputError(f"IRI start {x0:g} m is outside the profile {x[0]:g}..{x[-1]:g} m")
    extra = np.asarray(boundaries, dtype=float)
    extra = extra[(extra > x0) & (extra < x[-1])]
    xs = np.union1d(x[x > x0], np.concatenate([[x0], extra]))
    ys = np.interp(xs, x, y)
    if init_length > 0:
        xi = min(x0 + float(init_length), xs[-1])
        slope0 = (np.interp(xi, xs, ys) - ys[0]) / (xi - x0)
    else:
        slope0 = 0.0
    z0 = np.array([slope0, 0.0, slope0, 0.0])  # ASTM E1926 8.2.1: Z1 = Z3 = initial slope
    d = np.diff(xs)
    u = np.diff(ys) / d
    key = np.round(d, 12)
    uniq, idx = np.unique(key, return_inverse=True)
    st, pr = golden_car_matrices(uniq, speed=speed, **car)
    rs = _run(np.ascontiguousarray(st), np.ascontiguousarray(pr),
              idx.astype(np.int64).ravel(), u, z0)
    return xs[1:], d, rs


def iri(profile, *, start=None, end=None, **options) -> float:
    """IRI [m/km] of a profile, from ``start`` (default first sample) to ``end`` (last).

    Options as in :func:`iri_response` (``init_length``, ``moving_average``, ...).
    """
    x_end, d, rs = iri_response(profile, start=start,
                                boundaries=() if end is None else (end,), **options)
    stop = x_end[-1] if end is None else float(end)
    first = x_end[0] - d[0]
    mask = x_end <= stop + 1e-9
    return 1000.0 * float(np.sum(rs[mask] * d[mask])) / (stop - first)


def cumulative_iri(profile, **options):
    """IRI from the start to the end of every interval [m/km] (as in World Bank TP 46).

    Returns
    -------
    x_end : ndarray, shape (m,)
        Interval ends [m].
    iri : ndarray, shape (m,)
        Cumulative IRI [m/km].
    """
    x_end, d, rs = iri_response(profile, **options)
    first = x_end[0] - d[0]
    return x_end, 1000.0 * np.cumsum(rs * d) / (x_end - first)


def iri_segments(profile, segment_length=100.0, *, start=None, step=None, complete=True,
                 **options):
    """IRI [m/km] per segment, the golden car running continuously through all segments.

    Parameters
    ----------
    profile : Profile
    segment_length : float, optional
        Segment length [m] (default 100).
    start : float, optional
        Start of the first segment [m] (default the first sample).
    step : float, optional
        Shift between consecutive segments [m] for overlapping (sliding) segments; default
        ``segment_length`` (adjacent segments).
    complete : bool, optional
        Only complete segments (default); otherwise also the last, shorter one.
    **options
        As in :func:`iri_response`.

    Returns
    -------
    list of dict
        ``{"x_start_m", "x_end_m", "iri_m_per_km"}`` per segment.
    """
    seg = float(segment_length)
    if not np.isfinite(seg) or seg <= 0:
        raise InputError(f"segment length must be finite and > 0 [m], got {segment_length!r}")
    stp = seg if step is None else float(step)
    if not np.isfinite(stp) or stp <= 0:
        raise InputError(f"segment step must be finite and > 0 [m], got {step!r}")
    x0 = float(profile.x[0]) if start is None else float(start)
    last = float(profile.x[-1])
    n_full = int(math.floor((last - x0 - seg) / stp + 1e-9)) + 1 if last - x0 >= seg - 1e-9 else 0
    starts = list(x0 + stp * np.arange(max(n_full, 0)))
    ends = [s + seg for s in starts]
    if not complete:
        nxt = x0 + stp * len(starts)
        if nxt < last - 1e-9 and (not ends or ends[-1] < last - 1e-9):
            starts.append(nxt)
            ends.append(last)
    if not starts:
        return []
    bounds = np.union1d(starts, ends)
    x_end, d, rs = iri_response(profile, start=x0, boundaries=bounds, **options)
    cum = np.concatenate([[0.0], np.cumsum(rs * d)])
    xb = np.concatenate([[x_end[0] - d[0]], x_end])

    def c_at(v):
        k = int(np.argmin(np.abs(xb - v)))
        return cum[k]

    out = []
    for a, b in zip(starts, ends):
        # divide by the length the car covered inside the segment: the ASTM moving average
        # shortens the smoothed profile by one base length at its end
        a_eff, b_eff = max(a, xb[0]), min(b, xb[-1])
        val = 1000.0 * (c_at(b_eff) - c_at(a_eff)) / (b_eff - a_eff) if b_eff > a_eff else 0.0
        out.append({"x_start_m": float(a), "x_end_m": float(b), "iri_m_per_km": val})
    return out


# ---------------------------------------------------------------------------------------- PSD
def uniform_samples(profile, dx=None):
    """Samples of the piecewise-linear profile on a uniform grid.

    Parameters
    ----------
    profile : Profile
    dx : float, optional
        Spacing [m]; default the median spacing of the profile.

    Returns
    -------
    x, z : ndarray
        Positions and elevations [m]; the profile's own samples when it is already regular.
    """
    x = np.asarray(profile.x, float)
    if dx is None:
        if _is_regular(x):
            return x, np.asarray(profile.z, float)
        dx = float(np.median(np.diff(x)))
    n = int(math.floor((x[-1] - x[0]) / dx + 1e-9)) + 1
    xs = x[0] + dx * np.arange(n)
    return xs, profile.elevation(xs)


def _detrend_linear(segments):
    """``segments`` [m] minus their least-squares lines, row by row (shape (k, m))."""
    m = segments.shape[-1]
    t = np.arange(m, dtype=float) - 0.5 * (m - 1)          # centred: the fit decouples
    mean = segments.mean(axis=-1, keepdims=True)
    slope = (segments @ t)[:, None] / float(t @ t)
    return segments - mean - slope * t


def welch_periodograms(z, spacing, nperseg):
    """One-sided Welch PSD of uniformly spaced samples, with :mod:`numpy.fft`.

    The estimate of :func:`scipy.signal.welch` with ``window="hann"`` (periodic), ``noverlap =
    nperseg // 2``, ``detrend="linear"``, ``scaling="density"``, ``average="mean"`` (Welch 1967,
    "The use of fast Fourier transform for the estimation of power spectra", IEEE Trans. Audio
    Electroacoust. 15(2)): each segment of ``nperseg`` samples is detrended by its least-squares
    line, multiplied by the window ``w``, transformed; ``|X_k|^2 / (fs sum w^2)`` is doubled at
    every frequency but 0 and the Nyquist frequency (one-sided), and averaged over the segments.

    Parameters
    ----------
    z : array_like, shape (m,)
        Samples [m].
    spacing : float
        Sample spacing [m] (the sampling frequency is ``1 / spacing`` [cycles/m]).
    nperseg : int
        Samples per segment, ``2 <= nperseg <= m``.

    Returns
    -------
    n : ndarray, shape (nperseg // 2 + 1,)
        Spatial frequencies [cycles/m].
    G : ndarray, shape (nperseg // 2 + 1,)
        One-sided PSD [m^3] (m^2 per cycle/m).
    """
    z = np.asarray(z, dtype=float)
    nperseg = int(nperseg)
    if not 2 <= nperseg <= z.size:
        raise InputError(f"Welch segment of {nperseg} samples for {z.size} samples: need "
                         f"2 <= nperseg <= samples")
    step = nperseg - nperseg // 2
    count = (z.size - nperseg) // step + 1
    rows = np.arange(count)[:, None] * step + np.arange(nperseg)
    window = 0.5 - 0.5 * np.cos(2.0 * math.pi * np.arange(nperseg) / nperseg)  # periodic Hann
    spec = np.fft.rfft(_detrend_linear(z[rows]) * window, n=nperseg, axis=-1)
    fs = 1.0 / float(spacing)
    g = (spec.real ** 2 + spec.imag ** 2).mean(axis=0) / (fs * float(window @ window))
    if nperseg % 2:
        g[1:] *= 2.0
    else:
        g[1:-1] *= 2.0
    return np.fft.rfftfreq(nperseg, float(spacing)), g


def welch_psd(profile, *, nperseg=None, dx=None, segment_length=None):
    """One-sided displacement PSD of a profile by Welch's method (:func:`welch_periodograms`).

    Parameters
    ----------
    profile : Profile
    nperseg : int, optional
        Samples per Welch segment; default the power of 2 covering ``segment_length``.
    dx : float, optional
        Resampling spacing [m] (default: the profile's own, or its median spacing).
    segment_length : float, optional
        Welch segment length [m] when ``nperseg`` is not given: default 100 m (resolving
        wavelengths to about 30 m), limited to the profile length.

    Returns
    -------
    n : ndarray
        Spatial frequencies [cycles/m].
    G : ndarray
        One-sided PSD [m^3] (m^2 per cycle/m).
    """
    x, z = uniform_samples(profile, dx)
    h = float(x[1] - x[0])
    if nperseg is None:
        seg = 100.0 if segment_length is None else float(segment_length)
        nperseg = 2 ** int(math.ceil(math.log2(max(seg / h, 8))))
    nperseg = int(min(nperseg, z.size))
    return welch_periodograms(z, h, nperseg)


def _fit_mask(n, band, nperseg_len):
    lo = max(band[0], 3.0 / nperseg_len)
    hi = min(band[1], 0.8 * n[-1])
    return (n >= lo) & (n <= hi)


def fit_level(profile, shape=None, *, band=(0.011, 2.83), **welch_options):
    """Unbiased fitted level of a spectral shape: mean of ``G_welch / shape`` over the band.

    Parameters
    ----------
    profile : Profile
    shape : Spectrum, optional
        Target spectrum (its ``shape(n)`` is the PSD over its level); default ISO 8608, w = 2,
        so the result is ``Gd(n0)`` at ``n0 = 0.1 cycles/m`` [m^3].
    band : tuple of float, optional
        Fitting band [cycles/m], further limited to frequencies above 3 Welch bins and below
        80 % of the Nyquist frequency.

    Returns
    -------
    float
        Fitted level [m^3].
    """
    spec = ISO8608(1e-6) if shape is None else shape
    n, g = welch_psd(profile, **welch_options)
    seg_len = 1.0 / (n[1] - n[0])
    mask = _fit_mask(n, band, seg_len)
    if not np.any(mask):
        raise InputError("the profile is too short or too coarse for a PSD fit in the band "
                         f"{band[0]:g}..{band[1]:g} cycles/m")
    return float(np.mean(g[mask] / spec.shape(n[mask])))


def fit_waviness(profile, *, band=(0.011, 2.83), **welch_options):
    """Waviness ``w`` [-]: least-squares slope of ``log G`` versus ``log n`` over the band.

    The log bias of the periodogram is a constant offset, so the slope is unbiased.
    """
    n, g = welch_psd(profile, **welch_options)
    mask = _fit_mask(n, band, 1.0 / (n[1] - n[0]))
    if np.count_nonzero(mask) < 3:
        raise InputError("the profile is too short for a waviness fit")
    if not np.all(g[mask] > 0):
        raise InputError("the profile has no roughness in the band: no waviness to fit")
    slope = np.polyfit(np.log(n[mask]), np.log(g[mask]), 1)[0]
    return float(-slope)


def profile_rms(profile, *, detrend="linear"):
    """RMS elevation [m] of the uniformly resampled profile about its mean or linear trend.

    Parameters
    ----------
    detrend : {"linear", "constant", "none"}
        What is removed first: the least-squares line (default; measured profiles carry grade),
        the mean, or nothing.
    """
    x, z = uniform_samples(profile)
    if detrend == "linear":
        z = z - np.polyval(np.polyfit(x - x[0], z, 1), x - x[0])
    elif detrend == "constant":
        z = z - z.mean()
    elif detrend != "none":
        raise InputError(f"unknown detrend {detrend!r}; known: linear, constant, none")
    return float(np.sqrt(np.mean(z * z)))


def analyze_profile(profile, *, segment_length=100.0, **iri_options) -> dict:
    """Summary of a profile: length, samples, RMS, fitted ``Gd(n0)``, ISO class, IRI.

    Returns
    -------
    dict
        ``length_m``, ``samples``, ``x_start_m``, ``x_end_m``, ``rms_m`` (about the linear
        trend), ``gd_n0_m3`` (ISO 8608 w = 2 fit at n0 = 0.1 cycles/m, or None when the profile
        is too short), ``iso_class``, ``waviness``, ``iri_m_per_km``, ``iri_segments``.
    """
    try:
        gd = fit_level(profile)
        cls = iso_class_of(gd)
    except InputError:
        gd, cls = None, None
    try:
        w = fit_waviness(profile)
    except InputError:
        w = None
    return {
        "length_m": profile.length,
        "samples": len(profile),
        "x_start_m": profile.start,
        "x_end_m": profile.end,
        "rms_m": profile_rms(profile),
        "gd_n0_m3": gd,
        "n0_cycles_per_m": ISO_N0,
        "iso_class": cls,
        "waviness": w,
        "iri_m_per_km": iri(profile, **iri_options),
        "iri_segment_length_m": float(segment_length),
        "iri_segments": iri_segments(profile, segment_length, **iri_options),
    }
