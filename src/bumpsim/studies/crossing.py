"""One crossing reduced to its summary rows.

:func:`crossing_rows` runs :func:`bumpsim.simulate` and reduces its full-resolution arrays
(every step and every switch instant, contact forces included) to a handful of numbers per
axle; the thinned time-series table is only built when it is kept. With ``method="exact"`` the
reduction happens inside the compiled loop of the exact integrator
(:func:`bumpsim.integrators.exact.crossing_metrics`): no rows are written at all.
"""
from __future__ import annotations

from collections import OrderedDict

import numpy as np

from .. import roadload
from .._checks import positive
from ..integrators.newmark import LIFTOFF
from ..metrics import obstacle_windows, risk_field
from ..simulate import simulate

__all__ = ["crossing_rows", "ROW_METRICS", "COMFORT_METRICS"]

#: Per-axle metric columns of a study row, with their units.
ROW_METRICS = {
    "static_load_N": "static axle load Fst [N] (paper Eq. 3)",
    "max_D_percent": "largest D(%) over the segments after the obstacle [%]",
    "n_field1": "segments in risk field 1 (D < T1) [-]",
    "n_field2": "segments in risk field 2 (T1 <= D <= T2) [-]",
    "n_field3": "segments in risk field 3 (D > T2) [-]",
    "n_liftoffs": "number of lift-offs over the whole crossing [-]",
    "airborne_length_m": "road length travelled airborne by the axle [m]",
    "min_force_N": "smallest contact force [N]",
    "max_force_N": "largest contact force [N]",
    "airborne_fraction": "fraction of the crossing time the tyre is airborne [-]",
    "peak_dynamic_factor": "max_force_N / static_load_N [-]",
    "dlc": "dynamic load coefficient std(Fc) / Fst, time-weighted [-] (bumpsim.roadload)",
    "fourth_power_factor": "weighted stress factor mean((Fc / Fst)^4) [-] (bumpsim.roadload)",
}


#: Comfort columns of a study row (``comfort = true`` in the study file), ISO 2631-1 Wk.
COMFORT_METRICS = {
    "a_w_m_s2": "weighted r.m.s. vertical acceleration of the body above the tyre (the axle of "
                "a half car, the wheel of a full car) [m/s^2]",
    "vdv_m_s1_75": "vibration dose value above the tyre [m/s^1.75]",
    "mtvv_m_s2": "maximum transient vibration value above the tyre (1 s) [m/s^2]",
    "comfort_label": "ISO 2631-1 Annex C label of a_w above the tyre",
    "a_w_cg_m_s2": "weighted r.m.s. acceleration at the centre of gravity [m/s^2]",
    "vdv_cg_m_s1_75": "vibration dose value at the centre of gravity [m/s^1.75]",
    "a_w_seat_m_s2": "weighted r.m.s. acceleration at the seat (seat_x, seat_y from the CG, "
                     "heave, pitch and roll; the CG when the vehicle gives no seat) [m/s^2]",
    "vdv_seat_m_s1_75": "vibration dose value at the seat [m/s^1.75]",
}


def crossing_rows(vehicle, profile, speed, *, dt, obstacle_start, segment_length=0.40,
                  covered_length=None, thresholds=(20.0, 60.0), keep_timeseries=False,
                  output_dt=1e-3, contact="point", comfort=False, method="newmark"):
    """Summary metrics of one crossing, per axle, and optionally its thinned time series.

    Parameters
    ----------
    vehicle : Vehicle
    profile : Profile
        Road ``Z(x)`` [m].
    speed : float
        Forward speed [m/s], > 0.
    dt : float
        Integration step [s].
    obstacle_start : float
        ``x_b`` [m], start of the D(%) segments.
    segment_length, covered_length : float
        ``dL`` and the covered length of D(%) [m]; ``covered_length`` None (default) takes the
        window rule of :func:`bumpsim.metrics.deficit_window` for the profile's obstacle that
        starts at ``obstacle_start`` (the paper's 6 m, longer obstacles + 4.8 m).
    thresholds : (float, float)
        Risk-field limits [%].
    keep_timeseries : bool
        Also return :attr:`CrossingResult.timeseries` (costs a full result).
    output_dt : float
        Spacing of the kept time series [s].
    contact : str
        Tyre contact model (:data:`bumpsim.enveloping.CONTACT_MODELS`).
    comfort : bool
        Add the ISO 2631-1 columns of :data:`COMFORT_METRICS` (Wk-weighted, at 1 kHz).
    method : str
        ``"newmark"`` (default: :func:`bumpsim.simulate` at ``dt``, reduced from its rows) or
        ``"exact"``: the metrics-only exact path (``dt`` unused), or, when comfort or the time
        series are asked for, :func:`bumpsim.simulate` with the exact integrator (those need
        the accelerations on a grid).

    Returns
    -------
    rows : list of dict
        One dict per axle (``axle`` plus the keys of :data:`ROW_METRICS`).
    timeseries : pandas.DataFrame or None
    """
    if method == "exact" and not comfort and not keep_timeseries:
        return _exact_rows(vehicle, profile, speed, obstacle_start, segment_length,
                           covered_length, thresholds, contact), None
    result = simulate(vehicle, profile, speed, dt=dt, output_dt=output_dt, contact=contact,
                      method=method)
    (window,) = obstacle_windows(profile.obstacles, [obstacle_start],
                                 covered_length=covered_length, segment_length=segment_length)
    deficit = result.deficit(obstacle_start, segment_length=segment_length,
                             covered_length=window.covered_length, thresholds=thresholds)
    rows = [_tyre_row(result, i, deficit) for i in range(len(result.system.tyres))]
    if comfort:
        c = result.comfort(fs=1000.0)
        for row in rows:
            at = c[row["axle"]]
            row.update(a_w_m_s2=at["a_w_m_s2"], vdv_m_s1_75=at["vdv_m_s1_75"],
                       mtvv_m_s2=at["mtvv_m_s2"], comfort_label=at["comfort_label"],
                       a_w_cg_m_s2=c["cg"]["a_w_m_s2"], vdv_cg_m_s1_75=c["cg"]["vdv_m_s1_75"],
                       a_w_seat_m_s2=c["seat"]["a_w_m_s2"],
                       vdv_seat_m_s1_75=c["seat"]["vdv_m_s1_75"])
    ts = result.timeseries if keep_timeseries else None
    return rows, ts


def _tyre_row(result, i, deficit) -> dict:
    """The :data:`ROW_METRICS` of tyre ``i`` of a crossing (any vehicle, any speed law)."""
    raw = result._raw
    ty = result.system.tyres[i]
    Fst = ty.static_load
    F = result.forces[:, i]
    mine = raw.event_axle == i
    kinds = raw.event_kind[mine]
    times = raw.event_t[mine]
    n_lift = int(np.count_nonzero(kinds == LIFTOFF))
    airborne_t = 0.0
    airborne = 0.0
    varying = result.speed_profile is not None and not result.speed_profile.is_constant
    for j in np.nonzero(kinds == LIFTOFF)[0]:
        t1 = times[j + 1] if j + 1 < kinds.size and kinds[j + 1] != LIFTOFF else result.t_end
        airborne_t += t1 - times[j]
        # the road travelled while airborne: V dt at constant speed, x1(t1) - x1(t0) else
        airborne += (float(result.front_position(t1) - result.front_position(times[j]))
                     if varying else result.speed * (t1 - times[j]))
    d = deficit[deficit.axle == ty.name]
    fields = d["field"].to_numpy()
    D = d["D_percent"].to_numpy(dtype=float)
    f_max = float(F.max())
    return {
        "axle": ty.name,
        "static_load_N": float(Fst),
        "max_D_percent": float(D.max()) if D.size else float("nan"),
        "n_field1": int(np.count_nonzero(fields == 1)),
        "n_field2": int(np.count_nonzero(fields == 2)),
        "n_field3": int(np.count_nonzero(fields == 3)),
        "n_liftoffs": n_lift,
        "airborne_length_m": float(airborne),
        "min_force_N": float(F.min()),
        "max_force_N": f_max,
        "airborne_fraction": float(airborne / (result.speed * result.t_end)) if not varying
        else float(airborne_t / result.t_end),
        "peak_dynamic_factor": f_max / Fst,
        # road-load metrics over the full resolution (time-weighted, trapezoid rule)
        "dlc": roadload.dynamic_load_coefficient(F, Fst, result.t),
        "fourth_power_factor": roadload.stress_factor(F, Fst, result.t, exponent=4.0),
    }


class _ExactSetup:
    """What the metrics-only path needs of a (vehicle, road, obstacle window), whatever the
    speed: the system, the tyres' roads, the static equilibrium, the D(%) edges."""

    def __init__(self, vehicle, profile, obstacle_start, segment_length, covered_length,
                 contact):
        from ..simulate import static_equilibrium, tyre_roads, vehicle_profile
        # held: the key is their identity (and the contact model's, if not a name)
        self.vehicle, self.given, self.contact = vehicle, profile, contact
        profile = vehicle_profile(vehicle, profile)
        self.profile = profile
        self.system = system = vehicle.system()
        self.x0 = profile.start + system.wheelbase
        roads = tyre_roads(vehicle, system, profile, contact)
        self.roads = [(r.x, r.z) for r in roads]
        self.q0 = static_equilibrium(system, roads, self.x0)
        (window,) = obstacle_windows(profile.obstacles, [obstacle_start],
                                     covered_length=covered_length,
                                     segment_length=segment_length)
        nseg = int(round(window.covered_length / window.segment_length))
        self.edges = float(obstacle_start) + window.segment_length * np.arange(nseg + 1)
        self.Fst = np.array([t.static_load for t in system.tyres])
        # segments a tyre does not reach by the end of the run are left out (as simulate)
        self.reach = [self.edges[1:] <= profile.end - t.offset + 1e-9 for t in system.tyres]


_SETUPS = OrderedDict()
_SETUP_SLOTS = 8


def _exact_setup(vehicle, profile, speed, obstacle_start, segment_length, covered_length,
                 contact):
    """The :class:`_ExactSetup` of these arguments, kept for the next speeds of a study (the
    inputs are checked, at ``speed`` [m/s], when it is made)."""
    key = (id(vehicle), id(profile), float(obstacle_start), segment_length, covered_length,
           contact if isinstance(contact, str) else id(contact))
    hit = _SETUPS.get(key)
    if (hit is not None and hit.vehicle is vehicle and hit.given is profile
            and (isinstance(contact, str) or hit.contact is contact)):
        _SETUPS.move_to_end(key)
        return hit
    from ..simulate import check_inputs
    check_inputs(vehicle, profile, speed)
    hit = _ExactSetup(vehicle, profile, obstacle_start, segment_length, covered_length,
                      contact)
    _SETUPS[key] = hit
    while len(_SETUPS) > _SETUP_SLOTS:
        _SETUPS.popitem(last=False)
    return hit


def _exact_rows(vehicle, profile, speed, obstacle_start, segment_length, covered_length,
                thresholds, contact):
    """The rows of :func:`crossing_rows` from the metrics-only exact path."""
    from ..integrators.exact import crossing_metrics
    from ..simulate import MAX_SPEED, check_inputs
    su = _exact_setup(vehicle, profile, speed, obstacle_start, segment_length, covered_length,
                      contact)
    if np.isscalar(speed):              # the road and the vehicle were checked with the setup
        V = positive("speed", speed, "m/s")
        if V > MAX_SPEED:
            check_inputs(vehicle, profile, speed)
    else:
        V = check_inputs(vehicle, profile, speed)[0]
    system, edges, Fst = su.system, su.edges, su.Fst
    m = crossing_metrics(system, su.roads, V, su.x0, su.profile.end, su.q0, edges=edges)
    dlc = m.dlc(Fst)
    sf = m.stress_factor(Fst)
    rows = []
    for i, ty in enumerate(system.tyres):
        D = m.D_percent[i][su.reach[i]]
        fields = risk_field(D, thresholds)
        f_max = float(m.max_force[i])
        airborne = float(V * m.airborne_time[i])
        rows.append({
            "axle": ty.name,
            "static_load_N": float(Fst[i]),
            "max_D_percent": float(D.max()) if D.size else float("nan"),
            "n_field1": int(np.count_nonzero(fields == 1)),
            "n_field2": int(np.count_nonzero(fields == 2)),
            "n_field3": int(np.count_nonzero(fields == 3)),
            "n_liftoffs": int(m.n_liftoffs[i]),
            "airborne_length_m": airborne,
            "min_force_N": float(m.min_force[i]),
            "max_force_N": f_max,
            "airborne_fraction": float(m.airborne_time[i] / m.duration),
            "peak_dynamic_factor": f_max / Fst[i],
            "dlc": float(dlc[i]),
            "fourth_power_factor": float(sf[i]),
        })
    return rows
