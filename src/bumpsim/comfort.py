"""Whole-body vibration comfort: ISO 2631-1 frequency weightings and the evaluation metrics.

The frequency weightings are the standard's analog filters (ISO 2631-1:1997 Annex A, Table A.2;
the same definitions in ISO 8041-1:2017 5.6), a product of

* band limiting, high pass ``Hh`` (f1 = 0.4 Hz) times low pass ``Hl`` (f2 = 100 Hz), both
  second-order Butterworth (Q = 1/sqrt 2);
* acceleration-velocity transition ``Ht = (1 + p/w3) / (1 + p/(Q4 w4) + (p/w4)^2)``;
* upward step ``Hs = (1 + p/(Q5 w5) + (p/w5)^2) / (1 + p/(Q6 w6) + (p/w6)^2) * (w5/w6)^2``

with ``p = j 2 pi f`` and ``w_i = 2 pi f_i``. ``Wk`` (vertical, seated) has f3 = f4 = 12.5 Hz,
Q4 = 0.63, f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91; ``Wd`` (horizontal) has
f3 = f4 = 2 Hz, Q4 = 0.63 and no upward step. ``"band-limiting"`` is ``Hh Hl`` alone (the
ISO 8041-1 band-limiting filter, used by its test signals).

Digital realisation: each second-order section is mapped to the z-plane with the bilinear
transform, pre-warped at its own natural frequency (so that every corner frequency of the analog
filter is kept exactly). The bilinear map compresses frequencies towards Nyquist; to keep the
digital magnitude within 0.3 % of the analog one up to the 100 Hz band limit, signals sampled
below ``min_rate`` (default 4 kHz) are first interpolated to an integer multiple of their rate
with a polyphase anti-imaging filter (:func:`scipy.signal.resample_poly`), filtered there, and
the metrics are evaluated on that finer signal. The filter starts from rest (zero state), as
ISO 8041-1 prescribes for its test signals.

Metrics (ISO 2631-1:1997 clause 6): weighted r.m.s. ``a_w`` (Eq. 1), running r.m.s. with
integration time ``tau`` (Eq. 2, linear integration; ISO 8041-1 also defines the exponential
average) and its maximum, the MTVV (Eq. 3), the fourth-power vibration dose value VDV (Eq. 5),
the crest factor (6.2.1, peak over r.m.s.), and the comfort reactions of Annex C.2.3.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from ._checks import positive
from .errors import InputError

__all__ = [
    "WeightingParameters", "WEIGHTINGS", "weighting_response", "weighting_phase",
    "weighting_sos", "weight",
    "rms", "vdv", "running_rms", "mtvv", "crest_factor",
    "COMFORT_RANGES", "comfort_label", "comfort_labels", "comfort_metrics",
    "resample_uniform", "body_point_accelerations", "body_comfort", "seat_comfort",
]

SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class WeightingParameters:
    """Parameters of an ISO 2631-1 Annex A analog frequency weighting.

    Attributes
    ----------
    f1, f2 : float
        Band-limiting high-pass and low-pass corner frequencies [Hz] (Butterworth, Q = 1/sqrt 2).
    f3, f4, Q4 : float or None
        Acceleration-velocity transition ``Ht``: zero at f3 [Hz], pole pair at f4 [Hz] with
        quality factor Q4 [-]. None: no transition.
    f5, Q5, f6, Q6 : float or None
        Upward step ``Hs``: zero pair at f5 [Hz] (Q5 [-]), pole pair at f6 [Hz] (Q6 [-]).
        None: no step.
    """

    f1: float
    f2: float
    f3: float | None = None
    f4: float | None = None
    Q4: float | None = None
    f5: float | None = None
    Q5: float | None = None
    f6: float | None = None
    Q6: float | None = None

    def sections(self):
        """The analog filter as second-order sections in ``s`` [rad/s].

        Returns
        -------
        list of (b, a, w0)
            Numerator and denominator coefficients (highest power of ``s`` first) and the
            natural frequency ``w0`` [rad/s] at which the section is pre-warped.
        """
        w1, w2 = 2 * np.pi * self.f1, 2 * np.pi * self.f2
        out = [
            # ISO 2631-1 Annex A: Hh = 1 / (1 + sqrt2 w1/p + (w1/p)^2) = p^2 / (p^2 + sqrt2 w1 p + w1^2)
            (np.array([1.0, 0.0, 0.0]), np.array([1.0, SQRT2 * w1, w1 * w1]), w1),
            # Hl = 1 / (1 + sqrt2 p/w2 + (p/w2)^2)
            (np.array([w2 * w2]), np.array([1.0, SQRT2 * w2, w2 * w2]), w2),
        ]
        if self.f4 is not None:
            w3, w4 = 2 * np.pi * self.f3, 2 * np.pi * self.f4
            # Ht = (1 + p/w3) / (1 + p/(Q4 w4) + (p/w4)^2)
            out.append((np.array([w4 * w4 / w3, w4 * w4]),
                        np.array([1.0, w4 / self.Q4, w4 * w4]), w4))
        if self.f6 is not None:
            w5, w6 = 2 * np.pi * self.f5, 2 * np.pi * self.f6
            # Hs = (1 + p/(Q5 w5) + (p/w5)^2) / (1 + p/(Q6 w6) + (p/w6)^2) * (w5/w6)^2
            #    = (p^2 + w5/Q5 p + w5^2) / (p^2 + w6/Q6 p + w6^2)
            # pre-warped at the geometric mean of its two natural frequencies
            out.append((np.array([1.0, w5 / self.Q5, w5 * w5]),
                        np.array([1.0, w6 / self.Q6, w6 * w6]), math.sqrt(w5 * w6)))
        return out


# ISO 2631-1:1997 Annex A, Table A.2 (also ISO 8041-1:2017 Table 3)
WEIGHTINGS = {
    "Wk": WeightingParameters(f1=0.4, f2=100.0, f3=12.5, f4=12.5, Q4=0.63,
                              f5=2.37, Q5=0.91, f6=3.35, Q6=0.91),
    "Wd": WeightingParameters(f1=0.4, f2=100.0, f3=2.0, f4=2.0, Q4=0.63),
    "band-limiting": WeightingParameters(f1=0.4, f2=100.0),
}
"""Frequency weightings by name: ``"Wk"`` (vertical, z axis), ``"Wd"`` (horizontal, x and y
axes), ``"band-limiting"`` (0.4-100 Hz band limiting only)."""


def _parameters(kind) -> WeightingParameters:
    if isinstance(kind, WeightingParameters):
        return kind
    try:
        return WEIGHTINGS[kind]
    except (KeyError, TypeError):
        raise InputError(f"unknown frequency weighting {kind!r}; known weightings: "
                         f"{', '.join(WEIGHTINGS)}") from None


def weighting_response(f, kind="Wk"):
    """The analog weighting ``W(j 2 pi f)`` of ISO 2631-1:1997 Annex A.

    Parameters
    ----------
    f : array_like
        Frequencies [Hz], > 0.
    kind : str or WeightingParameters
        ``"Wk"``, ``"Wd"``, ``"band-limiting"`` (keys of :data:`WEIGHTINGS`).

    Returns
    -------
    complex or ndarray of complex
        The transfer function [-]. ``abs()`` is the weighting factor of ISO 2631-1 Table 3 /
        ISO 8041-1 Annex B; ``np.angle()`` its phase (ISO 8041-1 Annex B lists the continuous
        branch, +180 deg at low frequency: add 360 deg where needed to compare).
    """
    p = _parameters(kind)
    s = 2j * np.pi * np.asarray(f, dtype=float)
    h = np.ones_like(s)
    for b, a, _ in p.sections():
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return h[()] if h.ndim == 0 else h


def weighting_phase(f, kind="Wk"):
    """Phase of the analog weighting on the continuous branch of ISO 8041-1 Annex B [deg].

    The sum of the phases of the individual sections (each in (-180, 180]), so that it is
    continuous in frequency: +180 deg at f -> 0 (the second-order high pass), about -270 deg
    for Wk at f -> infinity.
    """
    p = _parameters(kind)
    s = 2j * np.pi * np.asarray(f, dtype=float)
    phase = np.zeros(s.shape)
    for b, a, _ in p.sections():
        phase = phase + np.angle(np.polyval(b, s) / np.polyval(a, s))
    return np.degrees(phase)


def weighting_sos(fs, kind="Wk") -> np.ndarray:
    """Digital second-order sections of the weighting at the sampling rate ``fs``.

    Bilinear transform of each analog section, pre-warped at the section's natural frequency
    (ISO 8041-1 allows any realisation that meets the Annex B tolerances; pre-warping keeps the
    corner frequencies exact). The magnitude error grows as ``(f/fs)^2``: about 0.8 % at 100 Hz
    for fs = 2 kHz, 0.2 % for 4 kHz, 0.03 % for 10 kHz; use :func:`weight`, which
    oversamples low rates, rather than these coefficients directly at rates below ~4 kHz.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz]; must exceed 2 * f2 (the 100 Hz band limit), i.e. > 200 Hz.
    kind : str or WeightingParameters
        Weighting name.

    Returns
    -------
    ndarray, shape (n_sections, 6)
        For :func:`scipy.signal.sosfilt`.
    """
    p = _parameters(kind)
    fs = _check_rate(fs)
    if fs <= 2.0 * p.f2:
        raise InputError(f"sampling rate {fs:g} Hz is below twice the {p.f2:g} Hz band limit")
    rows = []
    for b, a, w0 in p.sections():
        z, pk, k = signal.tf2zpk(b, a)
        # pre-warp: scale s so that w0 maps onto itself through the bilinear transform
        r = (2.0 * fs * math.tan(w0 / (2.0 * fs))) / w0
        z, pk, k = z * r, pk * r, k * r ** (len(pk) - len(z))
        zd, pd, kd = signal.bilinear_zpk(z, pk, k, fs)
        rows.append(signal.zpk2sos(zd, pd, kd))
    return np.vstack(rows)


def _check_rate(fs) -> float:
    return positive("sampling rate", fs, "Hz")


def _check_signal(acc, name="acceleration") -> np.ndarray:
    a = np.asarray(acc, dtype=float)
    if a.ndim != 1 or a.size < 2:
        raise InputError(f"{name} must be a 1-D array of at least 2 samples, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite")
    return a


def _weighted_fine(acc, fs, kind, min_rate):
    """Weighted signal at the (possibly oversampled) filtering rate: (a_w, rate, factor)."""
    a = _check_signal(acc)
    fs = _check_rate(fs)
    p = _parameters(kind)
    factor = max(1, int(math.ceil(float(min_rate) / fs))) if min_rate else 1
    if fs * factor <= 2.0 * p.f2:
        factor = int(math.floor(2.0 * p.f2 / fs)) + 1
    if factor > 1:
        # polyphase interpolation (Kaiser-windowed FIR anti-imaging filter); the signal is
        # taken as zero outside the record, consistent with filtering from rest
        a = signal.resample_poly(a, factor, 1)
    rate = fs * factor
    aw = signal.sosfilt(weighting_sos(rate, p), a)
    return aw, rate, factor


def weight(acc, fs, kind="Wk", *, min_rate=4000.0) -> np.ndarray:
    """Frequency-weighted acceleration, filtered from rest (ISO 2631-1 Annex A, ISO 8041-1).

    Parameters
    ----------
    acc : array_like, shape (n,)
        Acceleration sampled uniformly at ``fs`` [m/s^2].
    fs : float
        Sampling rate [Hz].
    kind : str
        ``"Wk"`` (default), ``"Wd"`` or ``"band-limiting"``.
    min_rate : float
        Signals sampled below this rate [Hz] are interpolated by the smallest integer factor
        that reaches it before filtering (see the module notes); the result is returned at the
        input rate. 0 or None: filter at the input rate (which must exceed 200 Hz).

    Returns
    -------
    ndarray, shape (n,)
        Weighted acceleration ``a_w(t)`` [m/s^2] at the input instants.
    """
    aw, _, factor = _weighted_fine(acc, fs, kind, min_rate)
    return aw[::factor]


# ---------------------------------------------------------------------------- metrics
def rms(aw) -> float:
    """Root-mean-square value [m/s^2] of a uniformly sampled signal (ISO 2631-1 Eq. 1)."""
    a = _check_signal(aw, "weighted acceleration")
    return float(np.sqrt(np.mean(a * a)))


def vdv(aw, fs) -> float:
    """Fourth-power vibration dose value ``(integral a_w^4 dt)^(1/4)`` [m/s^1.75] (ISO 2631-1 Eq. 5).

    The integral is the rectangle sum ``sum(a^4) / fs`` (exact for a periodic signal over an
    integer number of periods).
    """
    a = _check_signal(aw, "weighted acceleration")
    fs = _check_rate(fs)
    a2 = a * a                       # a**4 as two products: much faster than pow
    return float((np.sum(a2 * a2) / fs) ** 0.25)


def running_rms(aw, fs, tau=1.0, method="linear") -> np.ndarray:
    """Running r.m.s. with integration time ``tau`` [m/s^2] (ISO 2631-1 6.3.1, ISO 8041-1).

    Parameters
    ----------
    aw : array_like, shape (n,)
        Weighted acceleration [m/s^2], sampled at ``fs``.
    fs : float
        Sampling rate [Hz].
    tau : float
        Integration time [s]; the standard's value for the MTVV is 1 s.
    method : {"linear", "exponential"}
        ``"linear"``: ``sqrt(1/tau integral_{t0-tau}^{t0} a_w^2 dt)`` (ISO 2631-1 Eq. 2), the
        record being zero before its start; ``"exponential"``:
        ``sqrt(1/tau integral_{-inf}^{t0} a_w^2 exp((t - t0)/tau) dt)`` (ISO 8041-1 exponential
        averaging), computed exactly for a signal constant over each sample interval.

    Returns
    -------
    ndarray, shape (n,)
        The running r.m.s. at every sample [m/s^2].
    """
    a = _check_signal(aw, "weighted acceleration")
    fs = _check_rate(fs)
    tau = float(tau)
    if not (math.isfinite(tau) and tau > 0):
        raise InputError(f"integration time tau must be finite and > 0 [s], got {tau!r}")
    a2 = a * a
    if method == "linear":
        n = max(1, int(round(tau * fs)))
        c = np.concatenate(([0.0], np.cumsum(a2)))
        lo = np.maximum(np.arange(1, a.size + 1) - n, 0)
        ms = (c[1:] - c[lo]) / (n)           # window of n samples = tau, zeros before start
        # guard tiny negative round-off of the cumulative difference
        return np.sqrt(np.maximum(ms, 0.0))
    if method == "exponential":
        alpha = math.exp(-1.0 / (fs * tau))
        ms = signal.lfilter([1.0 - alpha], [1.0, -alpha], a2)
        return np.sqrt(np.maximum(ms, 0.0))
    raise InputError(f"unknown running r.m.s. method {method!r}; known: linear, exponential")


def mtvv(aw, fs, tau=1.0, method="linear") -> float:
    """Maximum transient vibration value, the maximum of :func:`running_rms` [m/s^2]
    (ISO 2631-1 Eq. 3)."""
    return float(np.max(running_rms(aw, fs, tau, method)))


def crest_factor(aw) -> float:
    """Crest factor [-]: maximum instantaneous peak of ``|a_w|`` over its r.m.s. (ISO 2631-1 6.2.1)."""
    a = _check_signal(aw, "weighted acceleration")
    r = rms(a)
    return float(np.max(np.abs(a)) / r) if r > 0 else float("nan")


# ---------------------------------------------------------------------------- Annex C labels
COMFORT_RANGES = (
    ("not uncomfortable", 0.0, 0.315),
    ("a little uncomfortable", 0.315, 0.63),
    ("fairly uncomfortable", 0.5, 1.0),
    ("uncomfortable", 0.8, 1.6),
    ("very uncomfortable", 1.25, 2.5),
    ("extremely uncomfortable", 2.0, math.inf),
)
"""ISO 2631-1:1997 Annex C.2.3 likely reactions to the overall vibration value [m/s^2]:
(label, lower, upper). The ranges overlap in the standard."""


def comfort_labels(a_w) -> list[str]:
    """Every ISO 2631-1 Annex C.2.3 label whose range contains ``a_w`` [m/s^2] (one or two)."""
    a_w = float(a_w)
    return [lab for lab, lo, hi in COMFORT_RANGES
            if (lo <= a_w < hi) or (lab == "not uncomfortable" and a_w < hi)]


def comfort_label(a_w) -> str:
    """One ISO 2631-1 Annex C.2.3 label for the weighted r.m.s. ``a_w`` [m/s^2].

    Where the standard's ranges overlap, the most severe applicable label is chosen, i.e. a
    label applies from its lower bound on: < 0.315 "not uncomfortable", 0.315-0.5 "a little
    uncomfortable", 0.5-0.8 "fairly uncomfortable", 0.8-1.25 "uncomfortable", 1.25-2
    "very uncomfortable", >= 2 "extremely uncomfortable". (A conservative reading for a bump
    that is meant to be felt: the label never understates the discomfort.)
    """
    a_w = float(a_w)
    if not math.isfinite(a_w) or a_w < 0:
        raise InputError(f"a_w must be finite and >= 0 [m/s^2], got {a_w!r}")
    label = COMFORT_RANGES[0][0]
    for lab, lo, _ in COMFORT_RANGES:
        if a_w >= lo:
            label = lab
    return label


def comfort_metrics(acc, fs, kind="Wk", *, tau=1.0, mtvv_method="linear",
                    min_rate=4000.0) -> dict:
    """ISO 2631-1 evaluation of one acceleration record.

    The acceleration is weighted from rest (:func:`weight`); the metrics are evaluated on the
    weighted signal at the filtering rate (the input rate, or the oversampled one when the
    input rate is below ``min_rate``), over the whole record ``T = n / fs``.

    Parameters
    ----------
    acc : array_like, shape (n,)
        Unweighted acceleration [m/s^2], uniformly sampled.
    fs : float
        Sampling rate [Hz].
    kind : str
        Frequency weighting, ``"Wk"`` for vertical seated comfort.
    tau : float
        Integration time of the running r.m.s. for the MTVV [s].
    mtvv_method : {"linear", "exponential"}
        Running r.m.s. averaging.
    min_rate : float
        See :func:`weight` [Hz].

    Returns
    -------
    dict
        ``a_w_m_s2`` weighted r.m.s. [m/s^2]; ``vdv_m_s1_75`` VDV [m/s^1.75]; ``mtvv_m_s2``
        MTVV [m/s^2]; ``crest_factor`` [-]; ``comfort_label`` (Annex C, :func:`comfort_label`);
        also ``duration_s`` [s], ``mtvv_ratio`` = MTVV / a_w [-] and ``vdv_ratio`` =
        VDV / (a_w T^(1/4)) [-] (ISO 2631-1 6.3.3: above 1.5 and 1.75 respectively the basic
        r.m.s. method underestimates the effect of shocks). When ``a_w = 0`` (no vibration,
        e.g. a flat road) the crest factor and both ratios are None and ``ratios_undefined``
        says why: nothing non-finite is returned.
    """
    aw, rate, _ = _weighted_fine(acc, fs, kind, min_rate)
    a_w = rms(aw)
    dose = vdv(aw, rate)
    peak_rms = mtvv(aw, rate, tau, mtvv_method)
    duration = aw.size / rate
    out = {
        "a_w_m_s2": a_w,
        "vdv_m_s1_75": dose,
        "mtvv_m_s2": peak_rms,
        "crest_factor": None,
        "comfort_label": comfort_label(a_w),
        "duration_s": duration,
        "mtvv_ratio": None,
        "vdv_ratio": None,
    }
    if a_w > 0:
        out.update(crest_factor=crest_factor(aw), mtvv_ratio=peak_rms / a_w,
                   vdv_ratio=dose / (a_w * duration ** 0.25))
    else:   # no vibration (a flat road): a ratio to a_w = 0 is undefined, not a number
        out["ratios_undefined"] = ("a_w = 0 (no weighted vibration): crest factor, MTVV and "
                                   "VDV ratios are undefined")
    return out


# ---------------------------------------------------------------------------- half-car body
def resample_uniform(time, values, fs):
    """Linear interpolation of an irregularly sampled record onto a uniform grid.

    Parameters
    ----------
    time : array_like, shape (n,)
        Instants [s], non-decreasing (repeated instants, e.g. a switch instant written twice,
        are allowed; the last value at an instant is kept).
    values : array_like, shape (n,) or (n, m)
        Samples.
    fs : float
        Target rate [Hz].

    Returns
    -------
    t_uniform : ndarray, shape (k,)
        ``time[0] + i / fs`` up to ``time[-1]`` [s].
    v_uniform : ndarray, shape (k,) or (k, m)
        Interpolated values.
    """
    t = np.asarray(time, dtype=float)
    v = np.asarray(values, dtype=float)
    fs = _check_rate(fs)
    if t.ndim != 1 or t.size < 2 or v.shape[0] != t.size:
        raise InputError("time must be 1-D with at least 2 samples, matching the values")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise InputError("time must be finite and non-decreasing")
    # keep the last sample of any repeated instant
    keep = np.concatenate((np.diff(t) > 0, [True]))
    t, v = t[keep], v[keep]
    n = int(math.floor((t[-1] - t[0]) * fs * (1 + 1e-12))) + 1
    tu = t[0] + np.arange(n) / fs
    if v.ndim == 1:
        return tu, np.interp(tu, t, v)
    return tu, np.column_stack([np.interp(tu, t, v[:, j]) for j in range(v.shape[1])])


def body_point_accelerations(time, heave_acc, pitch_acc, A, B) -> dict:
    """Vertical accelerations of the rigid body at the CG and above each axle.

    Parameters
    ----------
    time : array_like, shape (n,)
        Instants [s].
    heave_acc : array_like, shape (n,)
        Body heave acceleration ``z''`` at the CG [m/s^2], up positive.
    pitch_acc : array_like, shape (n,)
        Body pitch acceleration ``theta''`` [rad/s^2], nose up positive.
    A, B : float
        Distances from the CG to the front and rear axle [m].

    Returns
    -------
    dict
        ``time_s`` [s], ``cg`` = z'' , ``front`` = z'' + A theta'', ``rear`` = z'' - B theta''
        [m/s^2] (small-angle rigid-body kinematics, SPEC 2).
    """
    t = np.asarray(time, dtype=float)
    z2 = np.asarray(heave_acc, dtype=float)
    th2 = np.asarray(pitch_acc, dtype=float)
    if not (t.shape == z2.shape == th2.shape) or t.ndim != 1:
        raise InputError(f"time, heave and pitch accelerations must be 1-D arrays of equal "
                         f"length, got shapes {t.shape}, {z2.shape}, {th2.shape}")
    A, B = float(A), float(B)
    if not (A > 0 and B > 0 and math.isfinite(A) and math.isfinite(B)):
        raise InputError(f"A and B must be finite and > 0 [m], got {A!r}, {B!r}")
    return {"time_s": t, "cg": z2, "front": z2 + A * th2, "rear": z2 - B * th2}


def _evaluation_rate(t, fs):
    """The uniform rate [Hz] of an evaluation over the instants ``t`` [s]: ``fs`` if given,
    else the reciprocal of the median positive time step."""
    if t.size < 2:
        raise InputError("need at least 2 samples")
    if fs is None:
        dt = np.diff(t)
        dt = dt[dt > 0]
        if dt.size == 0:
            raise InputError("time must increase")
        fs = 1.0 / float(np.median(dt))
    return fs


def body_comfort(time, heave_acc, pitch_acc, A, B, *, fs=None, kind="Wk", tau=1.0,
                 mtvv_method="linear", min_rate=4000.0) -> dict:
    """:func:`comfort_metrics` of the body at the CG and above the front and rear axle.

    Parameters
    ----------
    time, heave_acc, pitch_acc, A, B
        As :func:`body_point_accelerations`; the time grid may be irregular (output instants
        plus switch instants): it is then resampled linearly onto a uniform grid.
    fs : float, optional
        Uniform rate [Hz] for the evaluation; default the reciprocal of the median time step.

    Returns
    -------
    dict
        ``{"cg": {...}, "front": {...}, "rear": {...}}``, each the dict of :func:`comfort_metrics`.
    """
    pts = body_point_accelerations(time, heave_acc, pitch_acc, A, B)
    t = pts["time_s"]
    fs = _evaluation_rate(t, fs)
    out = {}
    stacked = np.column_stack([pts["cg"], pts["front"], pts["rear"]])
    _, uni = resample_uniform(t, stacked, fs)
    for j, where in enumerate(("cg", "front", "rear")):
        out[where] = comfort_metrics(uni[:, j], fs, kind, tau=tau, mtvv_method=mtvv_method,
                                     min_rate=min_rate)
    return out


# ---------------------------------------------------------------------------- full-car seat
def seat_comfort(time, heave_acc, pitch_acc, roll_acc, seat_x, seat_y, *, fs=None, kind="Wk",
                 tau=1.0, mtvv_method="linear", min_rate=4000.0) -> dict:
    """:func:`comfort_metrics` at a seat of a rolling and pitching body (full car).

    The vertical acceleration of the body point at ``(seat_x, seat_y)`` from the CG is
    ``z'' + seat_x theta'' + seat_y phi''`` (small-angle rigid-body kinematics,
    SPEC-vehicles V1: pitch nose up, roll left side up).

    Parameters
    ----------
    time : array_like, shape (n,)
        Instants [s], non-decreasing (irregular grids are resampled linearly onto a uniform one).
    heave_acc, pitch_acc, roll_acc : array_like, shape (n,)
        ``z''`` [m/s^2], ``theta''`` [rad/s^2], ``phi''`` [rad/s^2].
    seat_x, seat_y : float
        Seat position from the CG [m]: ahead, and to the left.
    fs : float, optional
        Uniform rate [Hz] of the evaluation; default the reciprocal of the median time step.

    Returns
    -------
    dict
        :func:`comfort_metrics` of the seat acceleration, plus ``seat_x_m`` and ``seat_y_m``.
    """
    t = np.asarray(time, dtype=float)
    parts = [np.asarray(a, dtype=float) for a in (heave_acc, pitch_acc, roll_acc)]
    if t.ndim != 1 or any(p.shape != t.shape for p in parts):
        raise InputError("time and the heave, pitch and roll accelerations must be 1-D arrays "
                         "of equal length")
    x, y = float(seat_x), float(seat_y)
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"seat position must be finite [m], got {seat_x!r}, {seat_y!r}")
    fs = _evaluation_rate(t, fs)
    acc = parts[0] + x * parts[1] + y * parts[2]
    _, uni = resample_uniform(t, acc, fs)
    out = comfort_metrics(uni, fs, kind, tau=tau, mtvv_method=mtvv_method, min_rate=min_rate)
    out.update(seat_x_m=x, seat_y_m=y)
    return out
