"""One crossing: ``simulate(vehicle, profile, speed) -> CrossingResult`` (SPEC 3-6, 9)."""
from __future__ import annotations

import math
from functools import cached_property

import numpy as np
import pandas as pd

from . import metrics
from ._checks import RegularGrid, positive, run_parameters
from ._traces import ENVELOPE_BINS, envelope, node_span
from .errors import InputError
from .integrators import get_integrator
from .road.profile import Profile, TwoTrackProfile, line_profile
from .speedprofile import SpeedProfile
from .vehicles import Vehicle

__all__ = ["simulate", "check_inputs", "CrossingResult", "TIMESERIES_COLUMNS", "AXLES"]

AXLES = ("front", "rear")
ANGLE_COORDINATES = ("pitch", "roll")
"""Coordinates measured in radians (their time-series columns end in ``_rad``)."""
MAX_SPEED = 150.0
"""Largest accepted speed [m/s] (540 km/h): beyond it an input is a mistake, not a vehicle."""

TIMESERIES_COLUMNS = ["time_s", "x_front_m", "x_rear_m", "road_front_m", "road_rear_m", "heave_m",
                      "pitch_rad", "wheel_front_m", "wheel_rear_m", "force_front_N",
                      "force_rear_N", "contact_front", "contact_rear"]


def check_inputs(vehicle, profile, speed, dt=1e-4, output_dt=1e-3, beta=0.25, gamma=0.5, *,
                 system=None):
    """Validate the arguments of :func:`simulate`; return ``(speed, dt, output_dt, beta, gamma)``
    as floats. ``system``: ``vehicle.system()`` when the caller has it already.

    Raises
    ------
    InputError
        For a non-positive speed or step, a profile shorter than the wheelbase, or Newmark
        parameters that are not unconditionally stable.
    """
    if not callable(getattr(vehicle, "system", None)):
        raise InputError(f"vehicle must be a bumpsim.Vehicle (or another vehicle model with "
                         f".system()), got {type(vehicle).__name__}")
    profile = vehicle_profile(vehicle, profile)
    if not isinstance(profile, (Profile, TwoTrackProfile)):
        raise InputError(f"profile must be a bumpsim.Profile, got {type(profile).__name__}")
    if isinstance(speed, SpeedProfile):
        # the check is on the largest speed of the profile; the run takes the profile itself
        _, dt, beta, gamma = run_parameters(float(speed.v.max()), dt, beta, gamma)
        V = float(speed.v.max())
    else:
        V, dt, beta, gamma = run_parameters(speed, dt, beta, gamma)
    if V > MAX_SPEED:
        raise InputError(f"speed {V * 3.6:g} km/h is beyond any road vehicle (at most "
                         f"{MAX_SPEED * 3.6:g} km/h)")
    output_dt = positive("output step", output_dt, "s")
    wheelbase = (vehicle.system() if system is None else system).wheelbase
    if profile.end - profile.start <= wheelbase:
        raise InputError(f"the profile ({profile.end - profile.start:g} m) is not longer than the wheelbase "
                         f"({wheelbase:g} m)")
    duration = (profile.end - profile.start - wheelbase) / V
    if not dt < duration:
        raise InputError(f"the time step dt = {dt:g} s is not shorter than the crossing "
                         f"({duration:.3g} s at the highest speed)")
    return V, dt, output_dt, beta, gamma


def simulate(vehicle: Vehicle, profile: Profile, speed: float, *, dt: float = 1e-4,
             output_dt: float = 1e-3, beta: float = 0.25, gamma: float = 0.5,
             x_start: float | None = None, x_end: float | None = None,
             method="newmark", contact="point", tyre=None,
             lateral_offset=0.0) -> "CrossingResult":
    """Simulate one crossing of ``profile`` by ``vehicle`` at constant ``speed``.

    Parameters
    ----------
    vehicle : Vehicle
        Half-car parameters (paper Table 1 symbols).
    profile : Profile or TwoTrackProfile
        Road ``Z(x)`` [m], piecewise linear between samples; on a two-track road the half car
        rides its centre line (``profile.wheel_profile(0, "centre")``: the mean of the tracks).
    speed : float
        Forward speed V [m/s], > 0 (km/h appear only on the command line).
    dt : float
        Integration step [s], default 1e-4.
    output_dt : float
        Spacing of the thinned time series [s], default 1e-3; metrics use the full resolution.
    beta, gamma : float
        Newmark parameters [-], default 1/4 and 1/2 (average acceleration).
    x_start : float, optional
        Front-axle position at t = 0 [m]. Default: the rear axle on the first sample,
        ``x_first + L`` (SPEC 3).
    x_end : float, optional
        Front-axle position at which the run ends [m]. Default: the last sample.
    method : str or callable
        Integrator, a key of :data:`bumpsim.integrators.INTEGRATORS`.
    contact : str or ContactModel
        Tyre contact model, a key of :data:`bumpsim.enveloping.CONTACT_MODELS`: ``"point"``
        (the paper's, default), ``"footprint"`` or ``"tandem-cam"``. An enveloping model turns
        the profile into an effective road per axle (at that axle's static load) once, before
        the integration; the same solver then runs on it.
    tyre : str or TyreData, optional
        Tyre data of the enveloping models (default: the vehicle preset's tyre).
    lateral_offset : float
        Lateral position of the vehicle's centre line on the road [m], positive to the left,
        default 0 (the lane centre line; SPEC-vehicles V2): a full car's wheels run on the lines
        ``lateral_offset +- T/2``, a single-line vehicle on ``lateral_offset`` itself.

    Returns
    -------
    CrossingResult
        The whole crossing in memory: about 260 bytes per step for the half car (a 20 km
        crossing at 60 km/h with dt = 1e-4 s holds 12 million steps, about 3 GB). For long
        roads, :func:`bumpsim.output.simulate_to` integrates in chunks and writes the result
        folder in bounded memory; :func:`bumpsim.stream.stream_crossing` gives the results
        without the full histories.

    Raises
    ------
    InputError
        For a non-positive speed or step, a profile shorter than the wheelbase, or bad Newmark
        parameters.
    """
    run = prepare_run(vehicle, profile, speed, dt=dt, output_dt=output_dt, beta=beta,
                      gamma=gamma, x_start=x_start, x_end=x_end, method=method,
                      contact=contact, tyre=tyre, lateral_offset=lateral_offset)
    raw = get_integrator(method)(run.system, [(r.x, r.z) for r in run.roads], run.kin,
                                 RegularGrid(run.t_end, run.dt), run.x_start, run.q0, dt=run.dt,
                                 beta=run.beta, gamma=run.gamma)
    return CrossingResult(vehicle, run.profile, run.speed, run.dt, run.output_dt, run.beta,
                          run.gamma, run.x_start, run.t_end, raw, **run.result_options())


class RunSetup:
    """The checked inputs of one crossing (:func:`prepare_run`): everything the integration
    needs, and the options of the :class:`CrossingResult` built from it.

    Attributes
    ----------
    profile : Profile
        The road as the vehicle sees it.
    speed : float
        [m/s] (the start speed of a speed profile).
    speed_profile : SpeedProfile or None
    kin : float or SpeedProfile
        The kinematics handed to the integrator.
    dt, output_dt : float
        [s].
    beta, gamma : float
        [-].
    system : MechanicalSystem
    roads : tuple of Profile
        The road under each tyre.
    x_start : float
        Front-axle position at t = 0 [m].
    t_end : float
        Duration [s].
    q0 : ndarray
        Static equilibrium at the start [m, rad].
    """

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def result_options(self) -> dict:
        """Keywords of :class:`CrossingResult` besides the positional ones."""
        return {"roads": self.roads, "contact_model": self.contact,
                "method": self.method if isinstance(self.method, str) else self.method.__name__,
                "system": self.system, "speed_profile": self.speed_profile,
                "lateral_offset": self.lateral_offset}


def prepare_run(vehicle, profile, speed, *, dt=1e-4, output_dt=1e-3, beta=0.25, gamma=0.5,
                x_start=None, x_end=None, method="newmark", contact="point", tyre=None,
                lateral_offset=0.0) -> RunSetup:
    """Check the inputs of one crossing (as :func:`simulate`) and set it up: the grid's
    duration, the roads under the tyres and the static equilibrium at the start.

    Returns
    -------
    RunSetup

    Raises
    ------
    InputError
        As :func:`simulate`.
    """
    lateral_offset = _offset(lateral_offset)
    profile = vehicle_profile(vehicle, profile, lateral_offset)
    # (check_inputs refuses a vehicle without a system in one line)
    system = vehicle.system() if callable(getattr(vehicle, "system", None)) else None
    V, dt, output_dt, beta, gamma = check_inputs(vehicle, profile, speed, dt, output_dt, beta,
                                                 gamma, system=system)
    L = system.wheelbase
    x0 = profile.start + L if x_start is None else float(x_start)
    x1 = profile.end if x_end is None else float(x_end)
    profile_speed = speed if isinstance(speed, SpeedProfile) else None
    if profile_speed is not None:
        if not (x1 > x0):
            raise InputError(f"the run must end ({x1:g} m) after it starts ({x0:g} m)")
        if not profile_speed.is_constant and method != "newmark":
            raise InputError("a varying speed profile needs the Newmark integrator (the exact "
                             "integrator needs a road input piecewise linear in time, i.e. a "
                             "constant speed)")
        t_end = float(profile_speed.time_at(x1, x0))
        V = float(profile_speed.speed_at(x0))
        kin = profile_speed
    else:
        t_end = run_duration(x0, x1, V)
        kin = V
    roads = tyre_roads(vehicle, system, profile, contact, tyre, lateral_offset)
    q0 = static_equilibrium(system, roads, x0)
    return RunSetup(vehicle=vehicle, profile=profile, speed=V, speed_profile=profile_speed,
                    kin=kin, dt=dt, output_dt=output_dt, beta=beta, gamma=gamma, system=system,
                    roads=roads, x_start=x0, t_end=t_end, q0=q0, method=method,
                    contact=contact, lateral_offset=lateral_offset)


def run_duration(x_start, x_end, speed) -> float:
    """Duration [s] of a run from ``x_start`` to ``x_end`` [m] at constant ``speed`` [m/s]
    (as :func:`bumpsim._checks.run_grid`, without building the grid); refuses a run that does
    not move forward."""
    if not (x_end > x_start):
        raise InputError(f"the run must end ({x_end:g} m) after it starts ({x_start:g} m)")
    return (x_end - x_start) / speed


def _offset(value) -> float:
    """The lateral offset [m] as a finite float."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"lateral offset must be a number [m], got {value!r}") from None
    if not math.isfinite(v):
        raise InputError(f"lateral offset must be finite [m], got {value!r}")
    return v


def vehicle_profile(vehicle, profile, lateral_offset=0.0):
    """The road as ``vehicle`` sees it: a single-line vehicle (half car, quarter car) rides the
    centre line of a two-track road (:func:`bumpsim.road.profile.line_profile`); a vehicle
    with its own ``tyre_roads`` takes the profile as it is."""
    if callable(getattr(vehicle, "tyre_roads", None)):
        return profile
    return line_profile(profile, lateral_offset)


def static_equilibrium(system, roads, x_start):
    """Static equilibrium on the roads at the start, every tyre in contact (SPEC 3):
    ``K(c) q0 = sum_i e_i Kt_i Z_i(x_start - offset_i)`` [m, rad]."""
    F = np.zeros(system.n_dof)
    for t, r in zip(system.tyres, roads):
        F[t.dof] += t.stiffness * float(r.elevation(x_start - t.offset))
    return np.linalg.solve(system.tyre_stiffness_matrix([True] * len(system.tyres)), F)


def tyre_roads(vehicle, system, profile, contact="point", tyre=None, lateral_offset=0.0):
    """The road under each tyre of ``system``, in its order: for the half car
    :func:`axle_roads`; a vehicle model may provide its own ``tyre_roads(profile, contact,
    tyre)``; otherwise every tyre runs on ``profile``."""
    if isinstance(vehicle, Vehicle):
        return axle_roads(vehicle, profile, contact, tyre)
    own = getattr(vehicle, "tyre_roads", None)
    if callable(own):
        return tuple(own(profile, contact=contact, tyre=tyre, lateral_offset=lateral_offset))
    if not (isinstance(contact, str) and contact == "point"):
        raise InputError(f"contact model {contact!r} is available for the half car only")
    return tuple(profile for _ in system.tyres)


def axle_roads(vehicle, profile, contact="point", tyre=None):
    """The road under the front and the rear tyre: the profile itself for point contact, else
    each axle's effective road from an enveloping model (:mod:`bumpsim.enveloping`)."""
    if isinstance(contact, str) and contact == "point":
        return (profile, profile)
    from .enveloping import axle_contact_models
    front, rear = axle_contact_models(contact, vehicle, tyre)
    return (front.effective_profile(profile), rear.effective_profile(profile))


class CrossingResult:
    """Results of one crossing, in SI units, for any vehicle model (generic over its tyres).

    The full-resolution histories (every step and every switch instant) are the arrays
    ``t``, ``q``, ``qdot``, ``qddot``, ``contact``; the thinned table is :attr:`timeseries`.
    Per-tyre arrays have one column per tyre of :attr:`system`, in its order (half car:
    front, rear); tables name the tyre in their ``axle`` column.

    Attributes
    ----------
    vehicle : Vehicle or another vehicle model
    system : bumpsim.system.MechanicalSystem
        The vehicle as integrated.
    profile : Profile
    speed : float
        [m/s] (the speed at the start when the run follows a speed profile).
    speed_profile : SpeedProfile or None
        The front axle's speed profile ``v(x)``, None at constant speed.
    dt, output_dt : float
        Integration and output steps [s].
    x_start : float
        Front-axle position at t = 0 [m].
    t_end : float
        Duration of the run [s].
    t : ndarray, shape (n,)
        Full-resolution instants [s] (grid and switch instants, ascending).
    q, qdot, qddot : ndarray, shape (n, n_dof)
        Coordinates (half car ``[z, theta, z1, z2]``) [m, rad], their rates and accelerations,
        from static equilibrium.
    contact : ndarray of bool, shape (n, n_tyres)
        Contact state of each tyre (after a switch at a switch instant).
    is_switch : ndarray of bool, shape (n,)
        Whether each instant is a switch (of a tyre or of a suspension element).
    """

    def __init__(self, vehicle, profile, speed, dt, output_dt, beta, gamma, x_start, t_end, raw,
                 *, roads=None, contact_model="point", method="newmark", system=None,
                 speed_profile=None, lateral_offset=0.0):
        self.lateral_offset = float(lateral_offset)
        self.vehicle = vehicle
        self.system = vehicle.system() if system is None else system
        self.method = method
        self.profile = profile
        self.roads = roads if roads is not None else tuple(profile for _ in self.system.tyres)
        self.contact_model = contact_model
        self.speed = speed
        self.speed_profile = speed_profile
        self.dt = dt
        self.output_dt = output_dt
        self.beta = beta
        self.gamma = gamma
        self.x_start = x_start
        self.t_end = t_end
        self._raw = raw
        self.t = raw.t
        self.q = raw.q
        self.qdot = raw.qdot
        self.qddot = raw.qddot

    @property
    def contact(self) -> np.ndarray:
        """Contact state of each tyre, bool, shape (n, n_tyres) (after a switch at a switch
        instant)."""
        return self._raw.contact.view(bool)

    @property
    def is_switch(self) -> np.ndarray:
        """Whether each instant is a switch, bool, shape (n,)."""
        return self._raw.is_switch

    # ------------------------------------------------------------------ the tyres
    @property
    def tyre_names(self) -> tuple:
        """Names of the tyres, in the column order of the per-tyre arrays."""
        return tuple(t.name for t in self.system.tyres)

    @property
    def offsets(self) -> np.ndarray:
        """Distance of each tyre behind the front axle [m], shape (n_tyres,)."""
        return np.array([t.offset for t in self.system.tyres])

    @property
    def static_loads(self) -> tuple:
        """Static wheel loads ``Fst`` of the tyres [N] (half car: ``(Fst1, Fst2)``, paper Eq. 3)."""
        return tuple(t.static_load for t in self.system.tyres)

    # ------------------------------------------------------------------ kinematics
    def front_position(self, t) -> np.ndarray:
        """Front-axle position ``x1(t)`` [m] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        if self.speed_profile is None or self.speed_profile.is_constant:
            return self.x_start + self.speed * t
        return self.speed_profile.position(t, self.x_start)

    def front_speed(self, t) -> np.ndarray:
        """Forward speed ``v(t)`` [m/s] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        if self.speed_profile is None:
            return np.full(t.shape, self.speed)
        return self.speed_profile.speed_at_time(t, self.x_start)

    def front_acceleration(self, t) -> np.ndarray:
        """Longitudinal acceleration ``a(t) = dv/dt`` [m/s^2] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        if self.speed_profile is None:
            return np.zeros(t.shape)
        return self.speed_profile.acceleration_at_time(t, self.x_start)

    def time_at_front_position(self, x) -> np.ndarray:
        """Instant [s] at which the front axle is at ``x`` [m]."""
        x = np.asarray(x, dtype=float)
        if self.speed_profile is None or self.speed_profile.is_constant:
            return (x - self.x_start) / self.speed
        return self.speed_profile.time_at(x, self.x_start)

    # ------------------------------------------------------------------ derived histories
    def axle_position(self, t) -> np.ndarray:
        """Positions of the tyres [m] at times ``t`` [s], shape (len(t), n_tyres)."""
        xf = self.front_position(t)
        return xf[..., None] - self.offsets

    @cached_property
    def x_axles(self) -> np.ndarray:
        """Tyre positions [m] at the full-resolution instants, shape (n, n_tyres)."""
        return self.axle_position(self.t)

    def _road_at(self, x):
        """Elevation [m] and slope [-] of each tyre's road at tyre positions ``x``."""
        z = np.stack([r.elevation(x[:, i]) for i, r in enumerate(self.roads)], axis=1)
        s = np.stack([r.slope(x[:, i]) for i, r in enumerate(self.roads)], axis=1)
        return z, s

    @property
    def road(self) -> np.ndarray:
        """Road elevation under each tyre [m], shape (n, n_tyres) (the effective road of an
        enveloping contact model)."""
        return self._raw.road

    def _road_rows(self, rows) -> np.ndarray:
        """Road elevation under each tyre [m] at the full-resolution rows ``rows`` (indices or
        a slice), computed for those rows only when the integrator derives the road on
        demand."""
        raw = self._raw
        own = getattr(raw, "road_rows", None)
        return own(rows) if own is not None else raw.road[rows]

    @property
    def road_rate(self) -> np.ndarray:
        """Road vertical rate ``dZ/dt = v dZ/dx`` under each tyre [m/s], shape (n, n_tyres)."""
        if self.speed_profile is None or self.speed_profile.is_constant:
            return self.speed * self._raw.slope
        return self.front_speed(self.t)[:, None] * self._raw.slope

    @property
    def forces(self) -> np.ndarray:
        """Contact forces of the tyres [N], shape (n, n_tyres) (SPEC 4)."""
        return self._raw.force

    def _forces(self, q, qdot, contact, road, road_rate):
        out = np.empty((q.shape[0], len(self.system.tyres)))
        for i, ty in enumerate(self.system.tyres):
            out[:, i] = metrics.contact_force(ty.static_load, ty.stiffness, ty.damping,
                                              road[:, i], road_rate[:, i], q[:, ty.dof],
                                              qdot[:, ty.dof], contact[:, i])
        return out

    @cached_property
    def compression(self) -> np.ndarray:
        """Tyre compression ``delta = Fst/Kt + Z - z`` [m], shape (n, n_tyres); negative
        airborne."""
        return np.stack([metrics.tyre_compression(ty.static_load, ty.stiffness, self.road[:, i],
                                                  self.q[:, ty.dof])
                         for i, ty in enumerate(self.system.tyres)], axis=1)

    def _force_extrema(self) -> dict:
        """``{tyre: {"min": [N], "max": [N]}}`` of the contact forces."""
        return {name: {"min": float(self.forces[:, i].min()),
                       "max": float(self.forces[:, i].max())}
                for i, name in enumerate(self.tyre_names)}

    # ------------------------------------------------------------------ views for figures
    def tyre_trace(self, tyre, xlim=None) -> dict:
        """The full-resolution history of one tyre against its own position, over ``xlim``
        (with one node beyond each end; the whole run when None).

        Parameters
        ----------
        tyre : int
            Column of the tyre (:attr:`tyre_names`).
        xlim : (float, float), optional
            Span of the tyre's positions [m].

        Returns
        -------
        dict
            ``x`` [m], ``force`` [N], ``road`` [m] and ``wheel`` (the tyre's coordinate) [m].
        """
        x = self.x_axles[:, tyre]
        sl = node_span(x, xlim)
        dof = self.system.tyres[tyre].dof
        return {"x": x[sl], "force": self.forces[sl, tyre],
                "road": self._road_rows(sl)[:, tyre],
                "wheel": self.q[sl, dof]}

    def force_envelope(self, tyre, bins=None):
        """``(x [m], force [N])`` of one tyre for a whole-run figure: :func:`envelope` of the
        force over ``bins`` equal spans of the tyre's path (default
        :data:`ENVELOPE_BINS`), so that no dip to zero is lost."""
        return envelope(self.x_axles[:, tyre], self.forces[:, tyre],
                        ENVELOPE_BINS if bins is None else bins)

    # ------------------------------------------------------------------ tables
    @cached_property
    def liftoffs(self) -> pd.DataFrame:
        """Lift-off intervals of every tyre (SPEC 6), columns :data:`metrics.LIFTOFF_COLUMNS`.

        Times [s], the tyre's own positions [m], duration [s], length [m], largest airborne gap
        ``max_gap_m = max(-delta)`` [m], ``closed`` False if the tyre was still airborne at the
        end. Tyres in the system's order (front before rear), each in time order.
        """
        raw = self._raw
        rows = []
        for i, ty in enumerate(self.system.tyres):
            sel = raw.event_axle == i

            def gap(i0, i1, i=i, ty=ty):
                return -metrics.tyre_compression(ty.static_load, ty.stiffness,
                                                 self._road_rows(slice(i0, i1))[:, i],
                                                 self.q[i0:i1, ty.dof])
            rows += metrics.liftoff_intervals(
                ty.name, raw.event_t[sel], raw.event_kind[sel], self.t, gap, self.t_end,
                lambda tt, off=ty.offset: float(self.front_position(tt)) - off, frame=False)
        return pd.DataFrame(rows, columns=metrics.LIFTOFF_COLUMNS)

    @cached_property
    def stop_contacts(self) -> pd.DataFrame:
        """Intervals on a bump or rebound stop (SPEC-vehicles V3): columns ``axle`` (the
        element's name), ``kind`` (``bump`` or ``rebound``), ``t_start_s, t_end_s`` [s],
        ``x_start_m, x_end_m`` [m] (front-axle positions shifted to the element's axle)."""
        from .integrators.newmark import BUMP_OFF, BUMP_ON, REBOUND_OFF, REBOUND_ON
        raw = self._raw
        rows = []
        offsets = self._element_offsets()
        for e, el in enumerate(self.system.elements):
            sel = raw.element_index == e
            kinds = raw.element_kind[sel]
            times = raw.element_t[sel]
            for on, off, label in ((BUMP_ON, BUMP_OFF, "bump"), (REBOUND_ON, REBOUND_OFF,
                                                                 "rebound")):
                start = None
                if raw.stop.shape[1] and raw.stop[0, e] == (1 if label == "bump" else -1):
                    start = 0.0
                for k, tt in zip(kinds, times):
                    if k == on:
                        start = float(tt)
                    elif k == off and start is not None:
                        rows.append((el.name, label, start, float(tt)))
                        start = None
                if start is not None:
                    rows.append((el.name, label, start, float(self.t_end)))
        rows.sort(key=lambda r: ([e.name for e in self.system.elements].index(r[0]), r[2]))
        out = []
        for name, kind, t0, t1 in rows:
            off = offsets[name]
            out.append({"axle": name, "kind": kind, "t_start_s": t0, "t_end_s": t1,
                        "x_start_m": float(self.front_position(t0)) - off,
                        "x_end_m": float(self.front_position(t1)) - off})
        return pd.DataFrame(out, columns=["axle", "kind", "t_start_s", "t_end_s", "x_start_m",
                                          "x_end_m"])

    def _element_offsets(self) -> dict:
        """Offset behind the front axle [m] of each element: that of the tyre of the same name,
        else 0."""
        by_name = {t.name: t.offset for t in self.system.tyres}
        return {el.name: by_name.get(el.name, 0.0) for el in self.system.elements}

    @property
    def has_stops(self) -> bool:
        """Whether any suspension element has a bump or a rebound stop."""
        return any(e.has_bump_stop or e.has_rebound_stop for e in self.system.elements)

    def deficit(self, obstacle_start=None, *, segment_length=0.40, covered_length=6.0,
                thresholds=(20.0, 60.0)) -> pd.DataFrame:
        """D(%) per segment and its risk field for every tyre (paper section 6.1, SPEC 6).

        Parameters
        ----------
        obstacle_start : float, optional
            ``x_b`` [m], first section of the obstacle; default: the first obstacle of the profile.
        segment_length : float
            ``dL`` [m], default 0.40.
        covered_length : float
            Road covered after ``x_b`` [m], default 6.0.
        thresholds : (float, float)
            Field limits [%], default (20, 60).

        Returns
        -------
        pandas.DataFrame
            Columns ``axle, x_start_m, x_end_m, D_percent, field``.
        """
        if obstacle_start is None:
            obstacle_start = self.profile.obstacle_start
            if obstacle_start is None:
                raise InputError("the profile has no obstacle: give obstacle_start [m]")
        x_b = float(obstacle_start)
        frames = []
        for i, ty in enumerate(self.system.tyres):
            # only the rows over the segments are needed: the tyre's own path x1(t) - offset
            t0, t1 = self.time_at_front_position(np.array([x_b, x_b + covered_length])
                                                 + ty.offset)
            j0 = max(int(np.searchsorted(self.t, t0)) - 1, 0)
            j1 = min(int(np.searchsorted(self.t, t1, side="right")) + 1, self.t.size)
            frames.append(metrics.deficit_segments(
                ty.name, self.front_position(self.t[j0:j1]) - ty.offset, self.forces[j0:j1, i],
                ty.static_load, x_b, segment_length=segment_length,
                covered_length=covered_length, thresholds=thresholds, frame=False))
        return pd.DataFrame({k: np.concatenate([f[k] for f in frames])
                             for k in metrics.DEFICIT_COLUMNS})

    def deficits(self, windows, *, thresholds=(20.0, 60.0)) -> pd.DataFrame:
        """D(%) of every tyre over several obstacle windows, as one long table.

        Parameters
        ----------
        windows : sequence of bumpsim.metrics.DeficitWindow
            One per obstacle (:func:`bumpsim.metrics.obstacle_windows`).
        thresholds : (float, float)
            Field limits [%].

        Returns
        -------
        pandas.DataFrame
            Columns :data:`bumpsim.metrics.DEFICIT_TABLE_COLUMNS` (``obstacle`` is the label).
        """
        frames = [metrics.label_deficit(self.deficit(
            w.obstacle_start, segment_length=w.segment_length, covered_length=w.covered_length,
            thresholds=thresholds), w) for w in windows]
        if not frames:
            return pd.DataFrame({c: [] for c in metrics.DEFICIT_TABLE_COLUMNS})
        return pd.concat(frames, ignore_index=True)

    @cached_property
    def output_times(self) -> np.ndarray:
        """Instants of :attr:`timeseries` [s]: every ``output_dt`` from 0, plus every tyre
        switch (and every stop switch when the vehicle has stops)."""
        grid = np.arange(int(math.floor(self.t_end / self.output_dt * (1 + 1e-12))) + 1) \
            * self.output_dt
        ev = self._raw.event_t
        if self.has_stops:
            from .integrators.newmark import COMPRESSION, EXTENSION
            raw = self._raw
            stops = raw.element_t[(raw.element_kind != EXTENSION)
                                  & (raw.element_kind != COMPRESSION)]
            ev = np.sort(np.concatenate([ev, stops]))
        pos = np.searchsorted(grid, ev, side="right")
        return np.insert(grid, pos, ev)

    def sample(self, times) -> dict:
        """States at arbitrary instants by cubic Hermite interpolation of the full solution.

        Returns a dict with ``t``, ``x`` (tyre positions), ``road``, ``q``, ``qdot``,
        ``contact``, ``force`` (shape (m, n_tyres)) and ``stop`` (shape (m, n_elements)).
        Instants that coincide with full-resolution nodes return the node values.
        """
        times = np.asarray(times, dtype=float)
        t = self.t
        # left node: the last node at or before the instant (switch nodes carry the new state)
        k = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 2)
        t0, t1 = t[k], t[k + 1]
        h = t1 - t0
        safe = h > 0
        s = np.where(safe, (times - t0) / np.where(safe, h, 1.0), 0.0)[:, None]
        hh = h[:, None]
        q0, q1 = self.q[k], self.q[k + 1]
        v0, v1 = self.qdot[k], self.qdot[k + 1]
        a0, a1 = self.qddot[k], self.qddot[k + 1]
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        q = h00 * q0 + h10 * hh * v0 + h01 * q1 + h11 * hh * v1
        qdot = h00 * v0 + h10 * hh * a0 + h01 * v1 + h11 * hh * a1
        exact_right = np.isclose(times, t1, rtol=0, atol=1e-12)[:, None]
        q = np.where(exact_right, q1, q)
        qdot = np.where(exact_right, v1, qdot)
        contact = np.where(exact_right, self.contact[k + 1], self.contact[k])
        stop = np.where(exact_right, self._raw.stop[k + 1], self._raw.stop[k])
        x = self.axle_position(times)
        road, slope = self._road_at(x)
        road_rate = self.front_speed(times)[:, None] * slope
        force = self._forces(q, qdot, contact, road, road_rate)
        return {"t": times, "x": x, "road": road, "q": q, "qdot": qdot, "contact": contact,
                "force": force, "stop": stop}

    @property
    def timeseries_columns(self) -> list:
        """Columns of :attr:`timeseries`: SPEC 8's for the half car (:data:`TIMESERIES_COLUMNS`),
        named from the tyres and coordinates for any system (SPEC-vehicles V5), then
        ``stop_<element>`` when the vehicle has stops and ``speed_m_s, accel_m_s2`` when the run
        follows a speed profile."""
        return [name for name, _ in self._column_sources()]

    def _column_sources(self):
        """``(column, function of the sampled states)`` pairs of :attr:`timeseries`."""
        sys_ = self.system
        cols = [("time_s", lambda d: d["t"])]
        # positions: one column per distinct offset (per axle), front and rear by name
        seen = []
        for i, ty in enumerate(sys_.tyres):
            if any(abs(ty.offset - o) <= 1e-12 for o, _ in seen):
                continue
            seen.append((ty.offset, i))
        wb = sys_.wheelbase
        for off, i in seen:
            label = ("front" if off == 0.0 else "rear" if off == wb else sys_.tyres[i].name)
            cols.append((f"x_{label}_m", lambda d, i=i: d["x"][:, i]))
        for i, ty in enumerate(sys_.tyres):
            cols.append((f"road_{ty.name}_m", lambda d, i=i: d["road"][:, i]))
        for j, name in enumerate(sys_.coordinates):
            unit = "rad" if name in ANGLE_COORDINATES else "m"
            cols.append((f"{name}_{unit}", lambda d, j=j: d["q"][:, j]))
        for i, ty in enumerate(sys_.tyres):
            cols.append((f"force_{ty.name}_N", lambda d, i=i: d["force"][:, i]))
        for i, ty in enumerate(sys_.tyres):
            cols.append((f"contact_{ty.name}", lambda d, i=i: d["contact"][:, i].astype(int)))
        if self.has_stops:
            for e, el in enumerate(sys_.elements):
                if el.has_bump_stop or el.has_rebound_stop:
                    cols.append((f"stop_{el.name}", lambda d, e=e: d["stop"][:, e].astype(int)))
        if self.speed_profile is not None:
            cols.append(("speed_m_s", lambda d: self.front_speed(d["t"])))
            cols.append(("accel_m_s2", lambda d: self.front_acceleration(d["t"])))
        return cols

    @cached_property
    def timeseries(self) -> pd.DataFrame:
        """The thinned table of SPEC 8 (half car: columns :data:`TIMESERIES_COLUMNS`; see
        :attr:`timeseries_columns`), SI units."""
        times = self.output_times
        # instants on full-resolution nodes are taken directly
        idx = np.searchsorted(self.t, times)
        idx = np.clip(idx, 0, self.t.size - 1)
        return self._thinned(times, bool((np.abs(self.t[idx] - times) <= 1e-12).all()))

    def _thinned(self, times, on_nodes) -> pd.DataFrame:
        """The rows of :attr:`timeseries` at ``times`` [s]: node values when every instant is
        a node (``on_nodes``), else :meth:`sample`."""
        if on_nodes:
            idx = np.clip(np.searchsorted(self.t, times), 0, self.t.size - 1)
        # a switch instant must take the switch node (the grid node before it has the old state)
        if on_nodes:
            d = {"t": times, "q": self.q[idx], "contact": self.contact[idx],
                 "force": self.forces[idx], "x": self.x_axles[idx],
                 "road": self._road_rows(idx), "stop": self._raw.stop[idx]}
        else:
            d = self.sample(times)
        cols = self._column_sources()
        return pd.DataFrame({name: f(d) for name, f in cols}, columns=[c for c, _ in cols])

    # ------------------------------------------------------------------ comfort and road load
    def comfort(self, *, kind="Wk", fs=None, seat=None) -> dict:
        """ISO 2631-1 ride comfort of the body at the CG, above each tyre and at the seat.

        Frequency-weighted (``kind``, default Wk) r.m.s. acceleration [m/s^2], VDV [m/s^1.75],
        MTVV [m/s^2], crest factor [-] and the comfort label, from the full-resolution body
        accelerations of the system's own coordinates (:func:`bumpsim.comfort.vehicle_comfort`:
        heave, pitch and roll where the vehicle has them), for any vehicle.

        Parameters
        ----------
        kind : str
            Frequency weighting (:data:`bumpsim.comfort.WEIGHTINGS`).
        fs : float, optional
            Uniform evaluation rate [Hz]; default the reciprocal of the median step.
        seat : (float, float), optional
            Seat position from the CG [m], ahead and to the left; default the vehicle's
            ``seat_x``, ``seat_y`` (full car), else the CG.

        Returns
        -------
        dict
            ``"cg"``, one key per tyre (``front``, ``rear``; ``fl`` ... ``rr``), ``"seat"``.
        """
        from .comfort import vehicle_comfort
        if seat is None:
            seat = (getattr(self.vehicle, "seat_x", None) or 0.0,
                    getattr(self.vehicle, "seat_y", None) or 0.0)
        return vehicle_comfort(self.system, self.t, self.qddot, seat=seat, fs=fs, kind=kind)

    def road_load(self) -> dict:
        """Road-load metrics per tyre (:func:`bumpsim.roadload.road_load_metrics`): dynamic load
        coefficient, peak dynamic factor, airborne fraction of time, fourth-power factor [-]."""
        from .roadload import road_load_metrics
        return {ty.name: road_load_metrics(self.forces[:, i], ty.static_load, self.t)
                for i, ty in enumerate(self.system.tyres)}

    # ------------------------------------------------------------------ summaries
    def summary(self, obstacle_start=None, *, comfort=True, road_load=True,
                **deficit_options) -> dict:
        """The ``summary.json`` content of SPEC 8, plus road-load and (``comfort=True``) ISO 2631
        comfort metrics; ``stop_contacts`` when the vehicle has stops (SPEC-vehicles V3) and
        ``speed_profile`` when the run follows one.

        Parameters
        ----------
        obstacle_start : float, optional
            ``x_b`` [m] for D(%); default the profile's first obstacle (no D(%) without one).
        comfort : bool
            Include the ISO 2631-1 metrics (a few milliseconds more).
        road_load : bool
            Include the road-load metrics per tyre (:meth:`road_load`).
        **deficit_options
            ``segment_length``, ``covered_length``, ``thresholds`` of :meth:`deficit`.
        """
        names = self.tyre_names
        Fst = self.static_loads
        if obstacle_start is None:
            obstacle_start = self.profile.obstacle_start
        lo = self.liftoffs
        out = {
            "vehicle": self.vehicle.name,
            "speed_kmh": self.speed * 3.6,
            "speed_m_s": self.speed,
            "dt_s": self.dt,
            "output_dt_s": self.output_dt,
            "integrator": self.method,
            **({"newmark": {"beta": self.beta, "gamma": self.gamma}}
               if self.method == "newmark" else {}),
            "contact_model": self.contact_model if isinstance(self.contact_model, str)
            else type(self.contact_model).__name__,
            "duration_s": self.t_end,
            "x_start_front_m": self.x_start,
            "lateral_offset_m": self.lateral_offset,
            "static_load_N": dict(zip(names, Fst)),
            "obstacle_start_m": obstacle_start,
            "liftoffs": [
                {"axle": r.axle, "t_start_s": r.t_start_s, "t_end_s": r.t_end_s,
                 "x_start_m": r.x_start_m, "x_end_m": r.x_end_m, "duration_s": r.duration_s,
                 "length_m": r.length_m, "max_gap_m": r.max_gap_m, "landed": bool(r.closed)}
                for r in lo.itertuples()],
            "force_N": self._force_extrema(),
        }
        if self.has_stops:
            out["stop_contacts"] = [
                {"axle": r.axle, "kind": r.kind, "t_start_s": r.t_start_s, "t_end_s": r.t_end_s,
                 "x_start_m": r.x_start_m, "x_end_m": r.x_end_m}
                for r in self.stop_contacts.itertuples()]
        if self.speed_profile is not None:
            out["speed_profile"] = self.speed_profile.describe()
        if road_load:
            out["road_load"] = self.road_load()
        if comfort:
            out["comfort"] = self.comfort()
        out["deficit"] = {"segment_length_m": deficit_options.get("segment_length", 0.40),
                          "thresholds_percent": list(deficit_options.get("thresholds",
                                                                         (20.0, 60.0))),
                          "segments": []}
        if obstacle_start is not None:
            d = self.deficit(obstacle_start, **deficit_options)
            out["deficit"] = {
                "segment_length_m": deficit_options.get("segment_length", 0.40),
                "thresholds_percent": list(deficit_options.get("thresholds", (20.0, 60.0))),
                "segments": [{"axle": r.axle, "x_start_m": r.x_start_m, "x_end_m": r.x_end_m,
                              "D_percent": r.D_percent, "field": int(r.field)}
                             for r in d.itertuples()]}
        return out

    def plot(self, **kwargs):
        """Draw the crossing: :func:`bumpsim.plotting.crossing_plot` (``kind="detail"`` around
        an obstacle, or ``kind="overview"`` for the whole run); unknown keywords raise
        TypeError. Returns ``(Figure, dict of artists)``."""
        from .plotting import crossing_plot
        return crossing_plot(self, **kwargs)

    def to_frame(self, kind="timeseries", **kwargs) -> pd.DataFrame:
        """The result as a table: ``"timeseries"`` (:attr:`timeseries`), ``"liftoffs"``
        (:attr:`liftoffs`) or ``"deficit"`` (:meth:`deficit`, keywords passed on)."""
        tables = {"timeseries": lambda: self.timeseries, "liftoffs": lambda: self.liftoffs,
                  "deficit": lambda: self.deficit(**kwargs)}
        if kind not in tables:
            raise ValueError(f"kind must be one of {', '.join(tables)}, got {kind!r}")
        if kwargs and kind != "deficit":
            raise TypeError(f"to_frame({kind!r}) takes no keyword arguments, got "
                            f"{', '.join(kwargs)}")
        return tables[kind]()

    def __repr__(self):
        return (f"<CrossingResult {self.vehicle.name} at {self.speed * 3.6:.1f} km/h, "
                f"{self.t.size} instants, {len(self.liftoffs)} lift-off(s)>")
