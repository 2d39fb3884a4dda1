"""Critical speed: the lowest speed at which a criterion occurs with at least a probability.

``p(V)`` is the fraction of ``N`` road realisations on which the crossing at speed ``V`` meets
the criterion (``field3``: some 40 cm segment after the bump with D > 60 %; ``liftoff``: a tyre
leaves the road). The realisations are the same roads at every speed (common random numbers,
the roads of a study with the same seed), so ``p(V)`` is a step function of ``V`` without
sampling noise between speeds.

Method: ``p`` is evaluated upwards from ``min_speed`` on a scan grid of ``scan_step``; the first
grid speed with ``p >= P`` and the one before it form the bracket, which bisection narrows to
``tolerance``. The answer is the upper end of the final bracket: a speed at which the criterion
is met, at most ``tolerance`` above one at which it is not. If ``p`` is not monotonic (a
criterion can come and go with speed), a window narrower than ``scan_step`` below the bracket
can be missed; refine ``scan_step`` to check. At each speed the realisations are run only until
the decision ``p >= P`` is certain either way.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import InputError
from .crossing import crossing_rows
from .aggregate import axle_of
from .run import study_road, two_track_vehicle
from .spec import MAX_SPEED_KMH, MIN_SPEED_KMH, study_from_dict

__all__ = ["critical_speed", "CriticalSpeed", "CRITERION_NAMES", "scan_bisect"]

CRITERION_NAMES = ("field3", "liftoff")
_AXLES = ("any", "front", "rear")


@dataclass
class CriticalSpeed:
    """Result of :func:`critical_speed`.

    Attributes
    ----------
    speed_kmh : float or None
        Lowest speed found with ``p >= probability`` [km/h]; None if not reached up to the
        maximum speed.
    bracket_kmh : (float or None, float or None)
        ``(lo, hi)`` [km/h]: ``p(lo) < probability <= p(hi)``; ``lo`` is None when the criterion
        is met already at the minimum speed, ``hi`` None when it is never met.
    n_crossings : int
        Crossings simulated.
    evaluations : list of dict
        ``speed_kmh``, ``k`` (realisations meeting the criterion), ``n`` (realisations run),
        ``met`` (decision), in the order evaluated.
    """

    criterion: str
    probability: float
    realisations: int
    speed_kmh: float | None
    bracket_kmh: tuple
    n_crossings: int
    evaluations: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"criterion": self.criterion, "probability": self.probability,
                "realisations": self.realisations, "speed_kmh": self.speed_kmh,
                "bracket_kmh": list(self.bracket_kmh), "n_crossings": self.n_crossings,
                "evaluations": self.evaluations}


def _check(name, value, unit, *, positive=True):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number [{unit}], got {value!r}") from None
    if not math.isfinite(v) or (positive and v <= 0):
        raise InputError(f"{name} must be finite{' and > 0' if positive else ''} [{unit}], "
                         f"got {value!r}")
    return v


def _choice(name, value, choices):
    """Refuse ``value`` unless it is one of ``choices`` (InputError naming them)."""
    if value not in choices:
        raise InputError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return value


def critical_speed(vehicle, obstacle="paper", *, criterion="field3", probability=0.05,
                   roughness="very-good-principal", realisations=20, seed=1,
                   min_speed_kmh=10.0, max_speed_kmh=120.0, tolerance_kmh=0.5,
                   scan_step_kmh=10.0, axle="any", dt=1e-3, road_length=200.0, dx=0.05,
                   obstacle_at=100.0, obstacle_options=None, segment_length=0.40,
                   covered_length=None, thresholds=(20.0, 60.0), contact="point",
                   method="newmark", on_start=None, on_evaluation=None) -> CriticalSpeed:
    """Lowest speed at which ``criterion`` occurs with probability >= ``probability``.

    Parameters
    ----------
    vehicle : str or Vehicle
        Preset name, TOML path or :class:`~bumpsim.Vehicle`.
    obstacle : str
        Obstacle preset or shape name (:func:`bumpsim.road.obstacle_preset`).
    criterion : {"field3", "liftoff"}
        D > 60 % on some segment, or a lift-off.
    probability : float
        Target probability ``P`` [-], 0 < P <= 1 (default 0.05).
    roughness : str
        Roughness level; ``"none"`` is a flat road (one realisation).
    realisations : int
        Road realisations ``N`` (common to every speed).
    seed : int
        Study seed (the roads are those of a study with this seed).
    min_speed_kmh, max_speed_kmh : float
        Search interval [km/h].
    tolerance_kmh : float
        Width of the final bracket [km/h].
    scan_step_kmh : float
        Step of the upward scan that finds the first bracket [km/h].
    axle : {"any", "front", "rear"}
        Which axle must meet the criterion.
    dt : float
        Integration step [s].
    road_length, dx, obstacle_at : float
        Road length, roughness sample spacing and obstacle start [m].
    obstacle_options : dict, optional
        ``length``, ``height`` [m] and shape options of the obstacle.
    segment_length : float
        D(%) segment length [m] (default 0.40).
    covered_length : float, optional
        Road assessed after the obstacle start [m]; default the window rule of
        :func:`bumpsim.metrics.deficit_window` (the same segments as every other command).
    thresholds : (float, float)
        Risk-field limits of D [%].
    contact : str
        Tyre contact model (:data:`bumpsim.enveloping.CONTACT_MODELS`).
    method : {"newmark", "exact"}
        Integrator of the crossings, as a study's ``method``: Newmark at ``dt`` (default) or
        the metrics-only exact path (``dt`` unused; exact between road samples and contact
        switches; the search of docs/studies.md takes 1.5 s against 9.1 s for Newmark at
        dt = 1e-4 s, with the same bracket).
    on_start : callable, optional
        Called with the validated one-speed :class:`~bumpsim.studies.Study` once every input
        is checked and before any crossing runs (the command line's resource guard).
    on_evaluation : callable, optional
        Called with each evaluation's dict (``speed_kmh``, ``k``, ``n``, ``met``) as soon as
        it is known (the command line's progress lines).

    Returns
    -------
    CriticalSpeed
    """
    _choice("criterion", criterion, CRITERION_NAMES)
    _choice("axle", axle, _AXLES)
    probability = _check("probability", probability, "-")
    if probability > 1:
        raise InputError(f"probability must be <= 1 [-], got {probability!r}")
    v_lo = _check("minimum speed", min_speed_kmh, "km/h")
    v_hi = _check("maximum speed", max_speed_kmh, "km/h")
    if v_lo < MIN_SPEED_KMH or v_hi > MAX_SPEED_KMH:
        raise InputError(f"the speeds searched must lie within {MIN_SPEED_KMH:g}.."
                         f"{MAX_SPEED_KMH:g} km/h, got {v_lo:g}..{v_hi:g} km/h")
    if v_hi <= v_lo:
        raise InputError(f"maximum speed ({v_hi:g} km/h) must exceed the minimum speed "
                         f"({v_lo:g} km/h)")
    tol = _check("tolerance", tolerance_kmh, "km/h")
    step = _check("scan step", scan_step_kmh, "km/h")
    ob = {"preset": obstacle, "at": obstacle_at, **(obstacle_options or {})}
    study = study_from_dict({
        "vehicles": [vehicle], "speeds_kmh": [v_lo], "roughness": [roughness],
        "obstacles": [ob], "realisations": realisations, "seed": seed, "dt": dt,
        "road": {"length": road_length, "dx": dx},
        "deficit": {"segment_length": segment_length, "thresholds": list(thresholds),
                    **({} if covered_length is None else {"covered_length": covered_length})},
        "contact": contact, "method": method},
        default_name="critical-speed")
    if on_start is not None:
        on_start(study)
    veh = study.vehicles[0]
    rough = study.roughness[0]
    n_real = study.n_realisations(rough)
    need = max(1, math.ceil(probability * n_real - 1e-9))   # k/N >= P  <=>  k >= need
    roads = {}
    used = {"n": 0}
    evaluations = []
    cache = {}

    two = two_track_vehicle(veh)

    def road(r):
        if r not in roads:
            roads[r] = study_road(study, rough, r, 0, two_track=two)
        return roads[r]

    def hit(rows):
        key = "n_field3" if criterion == "field3" else "n_liftoffs"
        # the front axle of a full car: either front wheel
        sel = [row for row in rows if axle == "any" or axle_of(row["axle"]) == axle]
        return any(row[key] > 0 for row in sel)

    def met(v_kmh):
        v_kmh = round(v_kmh, 9)
        if v_kmh in cache:
            return cache[v_kmh]
        k = n = 0
        for r in range(n_real):
            profile, x_b, _ = road(r)
            rows, _ = crossing_rows(veh, profile, v_kmh / 3.6, dt=study.dt, obstacle_start=x_b,
                                    contact=study.contact, method=study.method,
                                    **study.deficit)
            n += 1
            k += hit(rows)
            if k >= need or k + (n_real - n) < need:   # the decision is certain
                break
        used["n"] += n
        ok = k >= need
        evaluations.append({"speed_kmh": v_kmh, "k": k, "n": n, "met": ok})
        if on_evaluation is not None:
            on_evaluation(evaluations[-1])
        cache[v_kmh] = ok
        return ok

    def result(speed, bracket):
        return CriticalSpeed(criterion, probability, n_real, speed, bracket, used["n"],
                             evaluations)

    lo, hi = scan_bisect(met, v_lo, v_hi, step, tol)
    if lo is None:
        return result(v_lo, (None, v_lo))
    return result(hi, (lo, hi))


def scan_bisect(met, lo, hi, step, tol):
    """Bracket the first ``v`` in ``[lo, hi]`` at which ``met(v)`` holds: ``met`` at ``lo``,
    then upwards every ``step`` up to ``hi``; the last grid value where it fails and the first
    where it holds bracket the switch, and bisection narrows the bracket to ``tol``.

    Parameters
    ----------
    met : callable
        ``met(v) -> bool``; called in the order described (each value once is the caller's
        business).
    lo, hi, step, tol : float
        Search range, scan step and final bracket width (in the unit of ``v``).

    Returns
    -------
    (float or None, float or None)
        ``(a, b)``: ``met`` fails at ``a`` and holds at ``b``; ``a`` is None when it holds
        already at ``lo`` (then ``b = lo``), ``b`` None when it never holds on the grid (then
        ``a`` is the last grid value, ``hi``).
    """
    if met(lo):
        return None, lo
    a, b, v = lo, None, lo
    while v < hi:
        v = min(v + step, hi)
        if met(v):
            b = v
            break
        a = v
    if b is None:
        return a, None
    while b - a > tol:
        mid = 0.5 * (a + b)
        if met(mid):
            b = mid
        else:
            a = mid
    return a, b
