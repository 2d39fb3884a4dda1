"""Shared argument checks and the time grid of a crossing (used by every layer)."""
from __future__ import annotations

import math

import numpy as np

from .errors import InputError

__all__ = ["positive", "parameter", "newmark_parameters", "run_parameters", "time_grid",
           "run_grid", "finite_table", "finite_mapping"]


def positive(name, value, unit) -> float:
    """``value`` as a float, finite and > 0, else InputError naming ``name`` and its ``unit``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number [{unit}], got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name} must be finite and > 0 [{unit}], got {value!r}")
    return v


def parameter(label, value, unit, zero_ok=False) -> float:
    """A model parameter as a float: a number (not a bool), finite, > 0 (>= 0 if ``zero_ok``,
    e.g. a damper); else InputError naming ``label`` and its ``unit``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InputError(f"{label} must be a number [{unit}], got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not zero_ok):
        need = "finite and >= 0" if zero_ok else "finite and > 0"
        raise InputError(f"{label} must be {need} [{unit}], got {v!r}")
    return v


def newmark_parameters(beta, gamma) -> tuple[float, float]:
    """Newmark's ``(beta, gamma)`` [-], refused unless unconditionally stable
    (``gamma >= 1/2``, ``beta >= (gamma + 1/2)^2 / 4``; Newmark 1959)."""
    beta = positive("Newmark beta", beta, "-")
    gamma = positive("Newmark gamma", gamma, "-")
    if beta > 10 or gamma > 10:      # beyond any use of the scheme (and (1/2 + gamma)^2 overflows)
        raise InputError(f"Newmark beta and gamma must be <= 10 [-], got beta={beta:g}, "
                         f"gamma={gamma:g}")
    if gamma < 0.5 or beta < 0.25 * (0.5 + gamma) ** 2 * 0.999999:
        raise InputError(f"Newmark beta={beta}, gamma={gamma} is not unconditionally stable "
                         f"(need gamma >= 1/2 and beta >= (gamma + 1/2)^2 / 4)")
    return beta, gamma


def time_grid(t_end, dt) -> np.ndarray:
    """Grid instants ``0, dt, 2 dt, ...`` [s] up to ``t_end``, plus ``t_end`` itself when the
    run does not end on a multiple of ``dt`` (a last, shorter step)."""
    n_full = int(math.floor(t_end / dt * (1 + 1e-12)))
    t = np.arange(n_full + 1, dtype=float)
    t *= dt
    if t_end - t[-1] > 1e-9 * dt:
        t = np.append(t, t_end)
    return t


class RegularGrid:
    """The instants of :func:`time_grid` ``(t_end, dt)`` [s] without the array: the Newmark
    kernel computes them as it goes (``k dt``, then ``t_end``); anything else sees the array
    (``np.asarray(grid)``).

    Attributes
    ----------
    t_end, dt : float
        [s].
    n_full : int
        Whole steps of ``dt`` [-].
    extra : bool
        Whether a last, shorter step ends on ``t_end``.
    size : int
        Number of instants [-].
    last : float
        Last instant [s].
    """

    def __init__(self, t_end, dt):
        self.t_end = float(t_end)
        self.dt = float(dt)
        self.n_full = int(math.floor(self.t_end / self.dt * (1 + 1e-12)))
        self.extra = self.t_end - self.n_full * self.dt > 1e-9 * self.dt
        self.size = self.n_full + 1 + int(self.extra)
        self.last = self.t_end if self.extra else self.n_full * self.dt

    def __len__(self):
        return self.size

    def __array__(self, dtype=None, copy=None):
        t = time_grid(self.t_end, self.dt)
        return t if dtype is None else t.astype(dtype, copy=False)

    def __getitem__(self, key):
        return np.asarray(self)[key]


def run_parameters(speed, dt, beta, gamma) -> tuple[float, float, float, float]:
    """Checked ``(speed [m/s], dt [s], beta [-], gamma [-])`` of a constant-speed run."""
    return (positive("speed", speed, "m/s"), positive("time step dt", dt, "s"),
            *newmark_parameters(beta, gamma))


def run_grid(x_start, x_end, speed, dt) -> tuple[float, np.ndarray]:
    """Duration [s] and :func:`time_grid` of a run from ``x_start`` to ``x_end`` [m] at
    ``speed`` [m/s]; refuses a run that does not move forward."""
    if not (x_end > x_start):
        raise InputError(f"the run must end ({x_end:g} m) after it starts ({x_start:g} m)")
    t_end = (x_end - x_start) / speed
    return t_end, time_grid(t_end, dt)


def finite_table(df, what, first_row=1) -> None:
    """Refuse a table with a non-finite number before it is written: InputError naming
    ``what`` (the file), the column and the first bad row (``first_row``: the number of the
    table's first row in the file, for a table written in parts)."""
    import pandas as pd
    for col in df.columns:
        s = df[col]
        if not pd.api.types.is_numeric_dtype(s) or pd.api.types.is_bool_dtype(s):
            continue
        v = s.to_numpy(dtype=float, na_value=np.nan)
        bad = ~np.isfinite(v)
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(f"{what}: column {col} holds a non-finite value ({float(v[i])!r}) in "
                             f"row {i + first_row}; nothing was written")


def finite_mapping(data, what, path="") -> None:
    """Refuse a JSON-like mapping holding a non-finite float (NaN or infinity): InputError
    naming ``what`` and the key path (``deficit.segments[3].D_percent``)."""
    if isinstance(data, dict):
        for k, v in data.items():
            finite_mapping(v, what, f"{path}.{k}" if path else str(k))
    elif isinstance(data, (list, tuple)):
        for i, v in enumerate(data):
            finite_mapping(v, what, f"{path}[{i}]")
    elif isinstance(data, (float, np.floating)) and not math.isfinite(float(data)):
        raise InputError(f"{what}: {path} is {float(data)!r}, not a finite number; nothing "
                         f"was written")


#: A step is too coarse above this fraction of the shortest natural period [-].
STEP_PERIOD_FRACTION = 0.1


def shortest_period(vehicle) -> float:
    """Shortest undamped natural period [s] of the vehicle with its tyres on the road (its
    stiffest mode, :func:`bumpsim.vehicle_modes.modal_analysis`); +inf if it has none."""
    from .vehicle_modes import modal_analysis
    try:
        f = np.array([m.frequency_hz for m in modal_analysis(vehicle)], dtype=float)
    except (ValueError, TypeError, AttributeError, np.linalg.LinAlgError):
        return math.inf
    f = f[np.isfinite(f) & (f > 0)]
    return float(1.0 / f.max()) if f.size else math.inf


def step_advice(vehicle, dt) -> str | None:
    """None if ``dt`` [s] resolves the vehicle's stiffest mode, else a warning with the
    suggested step (a tenth of the shortest natural period, :data:`STEP_PERIOD_FRACTION`)."""
    T = shortest_period(vehicle)
    if not math.isfinite(T) or dt <= STEP_PERIOD_FRACTION * T:
        return None
    limit = STEP_PERIOD_FRACTION * T
    scale = 10.0 ** math.floor(math.log10(limit))
    suggested = float(f"{math.floor(limit / scale * (1 + 1e-12)) * scale:.1g}")   # rounded down
    return (f"dt = {dt:g} s is coarser than a tenth of the shortest natural period of "
            f"{getattr(vehicle, 'name', 'the vehicle')} ({T:.3g} s, its stiffest mode): the "
            f"results may change with dt; use dt <= {suggested:g} s")


#: Largest input file read [bytes]: a profile or TOML file beyond it is not a road or a study.
MAX_INPUT_BYTES = 2_000_000_000
#: Largest |x| of a profile sample [m] (10 000 km).
MAX_PROFILE_X = 1e7
#: A profile may not jump by more than this between two samples [m] ...
MAX_PROFILE_JUMP = 1.0
#: ... unless the jump is within this slope of the sample spacing [-] (63 degrees: steeper
#: than any road, ramp or kerb edge sampled at its own spacing).
MAX_PROFILE_SLOPE = 2.0


def read_input_file(path, what, max_bytes=MAX_INPUT_BYTES) -> bytes:
    """The bytes of an input file; refuses a missing file, something that is not a regular
    file (a folder, ``/dev/zero``, a pipe) and a file over ``max_bytes`` [bytes] with an
    InputError naming ``what`` and the path."""
    import os
    import stat
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{what} not found: {path}") from None
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise InputError(f"{what} {path} is {kind}")
    if st.st_size > max_bytes:
        raise InputError(f"{what} {path} has {st.st_size} bytes, more than the "
                         f"{max_bytes:.0e} accepted")
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise InputError(f"{what} {path} is larger than the {max_bytes:.0e} bytes accepted")
    return data


def plausible_profile(x, z, source) -> None:
    """Refuse a profile no road can have: InputError naming ``source`` and the sample.

    Limits: ``|x| <= MAX_PROFILE_X`` (10 000 km); between two samples, ``z`` changes by at
    most ``MAX_PROFILE_JUMP`` (1 m) or ``MAX_PROFILE_SLOPE`` times their spacing (200 %),
    whichever is larger (a kerb is 0.15 m, a steep grade 30 %; a spike of 1e6 m, or
    millimetres read as metres, is an error in the file).
    """
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.size and np.max(np.abs(x)) > MAX_PROFILE_X:
        i = int(np.argmax(np.abs(x) > MAX_PROFILE_X))
        raise InputError(f"{source}: sample {i + 1} has x = {x[i]:g} m, beyond "
                         f"{MAX_PROFILE_X:g} m (10 000 km); is the column in metres?")
    if x.size > 1:
        dz = np.abs(np.diff(z))
        bad = (dz > MAX_PROFILE_JUMP) & (dz > MAX_PROFILE_SLOPE * np.diff(x))
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(f"{source}: z jumps by {dz[i]:g} m between x = {x[i]:g} and "
                             f"{x[i + 1]:g} m (samples {i + 1} and {i + 2}); a road changes by "
                             f"at most {MAX_PROFILE_JUMP:g} m or {MAX_PROFILE_SLOPE:.0%} of "
                             f"the sample spacing; is the column in metres?")
