"""Study files: the TOML schema, its complete validation and the normalised study.

A study is every combination of vehicles x speeds x roughness levels x obstacles, each on
``realisations`` random roads. The file is validated completely before anything runs; every
error names the offending key (``speeds_kmh.step``, ``obstacles[2].height``, ...).

Speeds are in km/h in the study file (key ``speeds_kmh``), as on the command line; everything
else is SI: lengths [m], time steps [s].
"""
from __future__ import annotations

import hashlib
import json
import math
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..errors import InputError, shown
from ..vehicles import Vehicle

__all__ = ["Study", "ObstacleSpec", "DriverSpec", "load_study", "study_from_dict",
           "KEEP_CHOICES", "FLAT_ROUGHNESS", "road_seed"]

#: Default integration step of studies [s]. A tenth of the single-crossing default: with the
#: switch instants located inside the step, D(%) stays within 0.2 points and the lift-off count
#: is unchanged against dt = 1e-4 s on the 48 crossings of tests/test_study_options.py's check
#: (car and truck, 30-100 km/h, both paper roughness levels), at a fifth of the cost.
STUDY_DT = 1e-3

#: Values of ``keep_timeseries``.
KEEP_CHOICES = ("none", "first", "all")
#: Roughness name of a perfectly flat road (deterministic: one realisation only).
FLAT_ROUGHNESS = "none"

_TOP_KEYS = {"name", "description", "vehicles", "speeds_kmh", "roughness", "obstacles",
             "realisations", "seed", "dt", "output_dt", "keep_timeseries", "chunk_crossings",
             "contact", "comfort", "method",
             "road", "deficit", "driver",
             "fleet", "speed", "traffic", "monte_carlo"}   # the last four: docs/studies.md, fleets
_ROAD_KEYS = {"length", "dx", "obstacle_at", "method", "fade_in"}
_DEFICIT_KEYS = {"segment_length", "covered_length", "thresholds"}
_OBSTACLE_KEYS = {"preset", "shape", "label", "at", "length", "height", "top_length",
                  "ramp_length", "plateau_length", "ramp", "count", "spacing",
                  "width", "y", "skew_deg"}   # the last three: lateral extent, SPEC-vehicles V2
_SHAPE_OPTIONS = ("top_length", "ramp_length", "plateau_length", "ramp")

DEFAULT_CHUNK_CROSSINGS = 48
#: Accepted speeds [km/h]: from a walking pace to the fastest road vehicle (540 km/h, as
#: :data:`bumpsim.simulate.MAX_SPEED`).
MIN_SPEED_KMH, MAX_SPEED_KMH = 0.1, 540.0
#: At most this many speeds in one study.
MAX_SPEEDS = 100_000
#: Longest road of a study [m] and most road samples [-].
MAX_ROAD_LENGTH = 100_000.0
MAX_ROAD_SAMPLES = 1e8
#: Most obstacles in one series.
MAX_SERIES = 10_000
#: Smallest integration step of a study [s].
MIN_DT = 1e-7
#: Keys of the ``[driver]`` table (driver speed profiles, SPEC-vehicles V4).
_DRIVER_KEYS = {"approach_kmh", "bump_kmh", "decel_m_s2", "accel_m_s2", "h_cg"}
#: Largest braking deceleration and acceleration of a driver [m/s^2]: about 1 g, the adhesion
#: limit of a tyre on dry asphalt (friction coefficient near 1).
MAX_DRIVER_ACCEL = 10.0
#: Largest height of the centre of gravity above the road [m] (a tall truck is about 2 m).
MAX_H_CG = 5.0


# ----------------------------------------------------------------------------- small checks
def _err(key, msg):
    return InputError(f"{key}: {msg}")


def _number(key, value, unit, *, positive=True, allow_zero=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _err(key, f"must be a number [{unit}], got {shown(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise _err(key, f"must be finite [{unit}], got {shown(value)}")
    if positive and (v < 0 or (v == 0 and not allow_zero)):
        raise _err(key, f"must be {'>= 0' if allow_zero else '> 0'} [{unit}], got {shown(value)}")
    return v


def _integer(key, value, minimum):
    if isinstance(value, bool) or not isinstance(value, int):
        raise _err(key, f"must be an integer >= {minimum}, got {shown(value)}")
    if value < minimum:
        raise _err(key, f"must be an integer >= {minimum}, got {shown(value)}")
    return int(value)


def _table(key, value, allowed):
    if not isinstance(value, dict):
        raise _err(key, f"must be a table, got {shown(value)}")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise _err(f"{key}.{unknown[0]}" if key else unknown[0],
                   f"unknown key (known: {', '.join(sorted(allowed))})")
    return value


def _string_list(key, value):
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise _err(key, f"must be a non-empty list, got {shown(value)}")
    for i, v in enumerate(value):
        if not isinstance(v, str) or not v.strip():
            raise _err(f"{key}[{i}]", f"must be a non-empty string, got {shown(v)}")
    return [v.strip() for v in value]


# ----------------------------------------------------------------------------- the study
@dataclass(frozen=True)
class ObstacleSpec:
    """One obstacle design of a study: a preset or shape, its size and position.

    Attributes
    ----------
    label : str
        Name in the result rows.
    name : str
        Preset or shape name for :func:`bumpsim.road.obstacle_preset`.
    at : float
        Start ``x_b`` of the (first) obstacle's first section [m].
    options : dict
        ``shape``, ``length`` [m], ``height`` [m] and shape options passed on.
    count : int
        Number of identical obstacles (a series), default 1.
    spacing : float or None
        Series spacing, start to start [m].
    """

    label: str
    name: str
    at: float
    options: dict = field(default_factory=dict)
    count: int = 1
    spacing: float | None = None

    def build(self):
        """The obstacles, a list of :class:`bumpsim.road.Obstacle`."""
        from ..road import obstacle_preset, series
        if self.count == 1:
            return [obstacle_preset(self.name, self.at, **self.options)]
        return series(self.name, self.at, self.count, self.spacing, **self.options)

    def to_dict(self) -> dict:
        return {"label": self.label, "name": self.name, "at": self.at,
                "options": dict(sorted(self.options.items())), "count": self.count,
                "spacing": self.spacing}


@dataclass(frozen=True)
class DriverSpec:
    """The driver model of a study (``[driver]``, SPEC-vehicles V4): every crossing follows the
    speed profile of its approach speed (the study's speed axis, ``Study.speeds_kmh``).

    Attributes
    ----------
    bump_kmh : float
        Speed over the obstacle [km/h]. A driver approaching at or below it does not brake
        (constant speed).
    decel_m_s2, accel_m_s2 : float
        Braking deceleration and the acceleration back to the approach speed [m/s^2], > 0.
    h_cg : float or None
        Height of the centre of gravity above the road [m] for the longitudinal load transfer
        ``Ms a h_cg`` of every vehicle; None: each vehicle's own ``h_cg`` (none: no transfer).
    """

    bump_kmh: float
    decel_m_s2: float
    accel_m_s2: float
    h_cg: float | None = None

    def bump_speed_kmh(self, approach_kmh: float) -> float:
        """Speed at the obstacle [km/h] of a driver approaching at ``approach_kmh``."""
        return min(float(self.bump_kmh), float(approach_kmh))

    def profile(self, approach_kmh, obstacle_start, obstacle_length, wheelbase):
        """The :class:`bumpsim.SpeedProfile` of one crossing: braking at ``decel_m_s2`` so as
        to reach the bump speed when the front axle reaches ``obstacle_start`` [m], that speed
        until the rear axle has left the obstacle (``obstacle_length`` [m], ``wheelbase`` [m]),
        then accelerating back to ``approach_kmh``."""
        from ..speedprofile import SpeedProfile
        return SpeedProfile.driver(approach_kmh, self.bump_speed_kmh(approach_kmh),
                                   self.decel_m_s2, self.accel_m_s2, obstacle_start,
                                   obstacle_length, wheelbase)

    def braking_distance(self, approach_kmh) -> float:
        """Distance [m] from the braking point to the obstacle start at ``approach_kmh``."""
        va, vb = float(approach_kmh) / 3.6, self.bump_speed_kmh(approach_kmh) / 3.6
        return (va * va - vb * vb) / (2.0 * self.decel_m_s2)

    def travel_time(self, approach_kmh, distance, extent):
        """Duration [s] of a run of ``distance`` [m] of the front axle that holds the whole
        profile at ``approach_kmh`` [km/h] (a number or an array; ``extent`` [m]: obstacle
        length plus wheelbase, run at the bump speed): ``distance / va`` plus what braking,
        the slow stretch and accelerating add (a constant-acceleration ramp is run at the mean
        of its end speeds). An upper bound when the run ends before the driver is back to
        speed."""
        va = np.asarray(approach_kmh, dtype=float) / 3.6
        vb = np.minimum(float(self.bump_kmh) / 3.6, va)
        d2 = va * va - vb * vb
        ramps = (d2 / (2.0 * self.decel_m_s2) + d2 / (2.0 * self.accel_m_s2)) * (
            2.0 / (va + vb) - 1.0 / va)
        out = distance / va + ramps + extent * (1.0 / vb - 1.0 / va)
        return float(out) if out.ndim == 0 else out

    def to_dict(self) -> dict:
        return {"bump_kmh": self.bump_kmh, "decel_m_s2": self.decel_m_s2,
                "accel_m_s2": self.accel_m_s2, "h_cg": self.h_cg}


@dataclass(frozen=True)
class Study:
    """A validated, normalised study. Build it with :func:`load_study` or :func:`study_from_dict`.

    Attributes
    ----------
    name : str
    vehicles : tuple of Vehicle
        Distinct names.
    speeds_kmh : tuple of float
        Speeds [km/h], ascending, distinct.
    roughness : tuple of str
        Roughness level names (ISO 8608 classes ``A``..``H``, ``very-good-principal``,
        ``average-principal``, ``none``).
    obstacles : tuple of ObstacleSpec
    realisations : int
        Random roads per roughness level (``none`` always has one).
    seed : int
        Base seed of the study.
    dt, output_dt : float
        Integration step and spacing of kept time series [s].
    keep_timeseries : str
        ``none``, ``first`` (realisation 0 of every combination) or ``all``.
    chunk_crossings : int
        Target number of crossings per result chunk.
    road_length, road_dx : float
        Road length and roughness sample spacing [m].
    synthesis : dict
        ``method`` and ``fade_in`` [m] of the roughness synthesis.
    deficit : dict
        ``segment_length`` [m], ``covered_length`` [m], ``thresholds`` [%] of D(%).
    contact : str
        Tyre contact model, a key of :data:`bumpsim.enveloping.CONTACT_MODELS` (default point).
    comfort : bool
        Add the ISO 2631-1 comfort columns to the rows (about 25 ms more per crossing).
    driver : DriverSpec or None
        The driver model (``[driver]``): ``speeds_kmh`` are then the approach speeds and every
        crossing follows its driver speed profile; None: constant speeds.
    method : str
        Integrator of the crossings: ``"newmark"`` (default, at ``dt``) or ``"exact"`` (the
        metrics-only exact path, :func:`bumpsim.integrators.exact.crossing_metrics`; ``dt``
        then only matters for comfort and kept time series).
    """

    name: str
    vehicles: tuple
    speeds_kmh: tuple
    roughness: tuple
    obstacles: tuple
    realisations: int = 1
    seed: int = 1
    dt: float = 1e-3
    output_dt: float = 1e-3
    keep_timeseries: str = "none"
    chunk_crossings: int = DEFAULT_CHUNK_CROSSINGS
    road_length: float = 200.0
    road_dx: float = 0.05
    synthesis: dict = field(default_factory=lambda: {"method": "ifft", "fade_in": 0.0})
    deficit: dict = field(default_factory=lambda: {"segment_length": 0.40,
                                                   "covered_length": None,
                                                   "thresholds": (20.0, 60.0)})
    contact: str = "point"
    comfort: bool = False
    fleet: object = None
    driver: DriverSpec | None = None
    method: str = "newmark"

    # ------------------------------------------------------------------ derived
    @property
    def kind(self) -> str:
        """``"fleet"`` for a study of sampled traffic ([[fleet]], :mod:`.traffic`), else
        ``"grid"`` (every vehicle x speed x roughness x obstacle x realisation)."""
        return "grid" if self.fleet is None else "fleet"

    def n_realisations(self, roughness: str) -> int:
        """Realisations run for a roughness level (a flat road is deterministic: 1)."""
        return 1 if roughness == FLAT_ROUGHNESS else self.realisations

    @property
    def n_crossings(self) -> int:
        """Number of crossings of the whole study (a fleet study: its cap)."""
        if self.fleet is not None:
            from .traffic import batch_size, max_batches
            return (len(self.roughness) * len(self.obstacles) * max_batches(self.fleet)
                    * batch_size(self.fleet))
        per = len(self.vehicles) * len(self.speeds_kmh) * len(self.obstacles)
        return per * sum(self.n_realisations(r) for r in self.roughness)

    @staticmethod
    def tyres_of(vehicle) -> int:
        """Rows of one crossing of ``vehicle``: one per tyre (half car 2, full car 4)."""
        return len(vehicle.system().tyres)

    @property
    def n_rows(self) -> int:
        """Rows of the whole grid study: one per crossing and tyre (a full car gives four)."""
        per_vehicle = self.n_crossings // max(len(self.vehicles), 1)
        return per_vehicle * sum(self.tyres_of(v) for v in self.vehicles)

    def normalised(self) -> dict:
        """The study as plain JSON data (vehicle parameters resolved), the basis of the hash."""
        data = {
            "name": self.name,
            "vehicles": [v.to_dict() for v in self.vehicles],
            "speeds_kmh": list(self.speeds_kmh),
            "roughness": list(self.roughness),
            "obstacles": [o.to_dict() for o in self.obstacles],
            "realisations": self.realisations, "seed": self.seed,
            "dt": self.dt, "output_dt": self.output_dt,
            "keep_timeseries": self.keep_timeseries, "chunk_crossings": self.chunk_crossings,
            "road": {"length": self.road_length, "dx": self.road_dx, **self.synthesis},
            "deficit": {**self.deficit, "thresholds": list(self.deficit["thresholds"])},
            "contact": self.contact, "comfort": self.comfort,
        }
        if self.fleet is not None:   # absent otherwise: the hash of a grid study is unchanged
            data["fleet"] = self.fleet.to_dict()
        if self.driver is not None:  # likewise
            data["driver"] = self.driver.to_dict()
        if self.method != "newmark":   # likewise: the default keeps the hash of older studies
            data["method"] = self.method
        return data

    @property
    def hash(self) -> str:
        """SHA-256 of the normalised study (name excluded: renaming changes no result; nor, in a
        fleet study, do ``monte_carlo.target_halfwidth`` and ``monte_carlo.crossings``)."""
        data = self.normalised()
        data.pop("name")
        if self.fleet is not None:   # the stop rule and the cap change no row (extend in place)
            from .traffic import RESULT_NEUTRAL_MC_KEYS
            for k in RESULT_NEUTRAL_MC_KEYS:
                data["fleet"]["monte_carlo"].pop(k)
        text = json.dumps(data, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def road_seed(self, roughness: str, realisation: int) -> int:
        """The seed of realisation ``realisation`` of ``roughness`` (see :func:`road_seed`)."""
        return road_seed(self.seed, roughness, realisation)


def road_seed(study_seed: int, roughness: str, realisation: int) -> int:
    """Seed of one random road: from the study seed, the roughness name and the realisation.

    ``numpy.random.SeedSequence(study_seed, spawn_key=(crc32(roughness), realisation))``, whose
    first 63 bits are the seed given to the road synthesis. It depends on nothing else (not on the
    vehicle, the speed, the obstacle, the execution order or the chunking), so realisation ``r``
    of roughness ``R`` is the same road for every vehicle, speed and obstacle of the study
    (common random numbers), and the seed printed in a result row rebuilds that road with
    :func:`bumpsim.road.default_road`.
    """
    key = zlib.crc32(roughness.encode("utf-8"))
    ss = np.random.SeedSequence(int(study_seed), spawn_key=(key, int(realisation)))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


# ----------------------------------------------------------------------------- parsing
def load_study(path, *, covered_length=None) -> Study:
    """Read and validate a study TOML file; vehicle files are relative to the study file.

    ``covered_length`` [m] (the ``--covered-length`` option) replaces the file's
    ``[deficit] covered_length``; it is part of the study (and of its hash) like any key.

    Raises
    ------
    InputError
        Unreadable file, bad TOML, or any bad key (the message names it).
    """
    from ..io.vehicles import read_toml
    path = Path(path)
    data = read_toml(path, "study file")
    if covered_length is not None and isinstance(data.get("deficit", {}), dict):
        data["deficit"] = {**data.get("deficit", {}), "covered_length": covered_length}
    try:
        return study_from_dict(data, base_dir=path.parent, default_name=path.stem)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def _speeds(value, key="speeds_kmh"):
    if isinstance(value, dict):
        _table(key, value, {"start", "stop", "step"})
        for k in ("start", "stop", "step"):
            if k not in value:
                raise _err(f"{key}.{k}", "missing (a range needs start, stop and step [km/h])")
        start = _number(f"{key}.start", value["start"], "km/h")
        stop = _number(f"{key}.stop", value["stop"], "km/h")
        step = _number(f"{key}.step", value["step"], "km/h")
        if stop < start:
            raise _err(f"{key}.stop", f"must be >= start ({start:g} km/h), got {stop:g}")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > MAX_SPEEDS:
            raise _err(f"{key}.step", f"gives {n} speeds; at most {MAX_SPEEDS}")
        # stop is included when it lies on the grid; speeds rounded to 1e-9 km/h so that
        # 30 + k * 0.1 is stored as the decimal the engineer wrote
        speeds = [round(start + k * step, 9) for k in range(n)]
    elif isinstance(value, list):
        if not value:
            raise _err(key, "must not be empty")
        speeds = [_number(f"{key}[{i}]", v, "km/h") for i, v in enumerate(value)]
        if len(speeds) > MAX_SPEEDS:
            raise _err(key, f"gives {len(speeds)} speeds; at most {MAX_SPEEDS}")
    else:
        raise _err(key, f"must be a list of speeds [km/h] or a table {{start, stop, step}}, "
                        f"got {shown(value)}")
    for i, v in enumerate(speeds):
        if not MIN_SPEED_KMH <= v <= MAX_SPEED_KMH:
            where = f"{key}[{i}]" if isinstance(value, list) else key
            raise _err(where, f"{v:g} km/h is outside {MIN_SPEED_KMH:g}..{MAX_SPEED_KMH:g} km/h")
    if len(set(speeds)) != len(speeds):
        dup = next(s for s in speeds if speeds.count(s) > 1)
        raise _err(key, f"speed {dup:g} km/h is given twice")
    return tuple(sorted(speeds))


def _roughness(value):
    from ..road.psd import spectrum
    names = _string_list("roughness", value)
    out = []
    for i, name in enumerate(names):
        if name.lower() == FLAT_ROUGHNESS:
            norm = FLAT_ROUGHNESS
        else:
            try:
                spectrum(name)              # validates the name
            except InputError as exc:
                raise _err(f"roughness[{i}]", str(exc)) from None
            norm = name.upper() if len(name) == 1 else name.lower()
        if norm in out:
            raise _err(f"roughness[{i}]", f"{shown(norm)} is given twice")
        out.append(norm)
    return tuple(out)


def _vehicles(value, base_dir):
    from ..io import load_vehicle
    if isinstance(value, (list, tuple)) and value and all(
            isinstance(v, Vehicle) or callable(getattr(v, "tyre_roads", None)) for v in value):
        names = list(value)   # vehicle objects (half or full cars) given by a library caller
    else:
        names = _string_list("vehicles", value)
    out = []
    for i, spec in enumerate(names):
        ref = spec
        if isinstance(spec, str) and spec.lower().endswith(".toml") and base_dir is not None \
                and not Path(spec).is_absolute():
            ref = str(Path(base_dir) / spec)
        try:
            v = load_vehicle(ref)
        except InputError as exc:
            raise _err(f"vehicles[{i}]", str(exc)) from None
        if any(o.name == v.name for o in out):
            raise _err(f"vehicles[{i}]", f"vehicle name {shown(v.name)} is used twice (give each "
                                         f"vehicle file a distinct 'name')")
        out.append(v)
    return tuple(out)


def _obstacles(value, default_at):
    if value is None:
        return (ObstacleSpec("paper", "paper", default_at),)
    if isinstance(value, (str, dict)):
        value = [value]
    if not isinstance(value, list) or not value:
        raise _err("obstacles", f"must be a non-empty list of names or tables, got {shown(value)}")
    out = []
    for i, entry in enumerate(value):
        key = f"obstacles[{i}]"
        if isinstance(entry, str):
            entry = {"preset": entry}
        _table(key, entry, _OBSTACLE_KEYS)
        if "preset" not in entry and "shape" not in entry:
            raise _err(key, "needs 'preset' (a named obstacle) or 'shape' (with length and "
                            "height)")
        opts = {}
        if "preset" in entry:
            name = entry["preset"]
            if not isinstance(name, str):
                raise _err(f"{key}.preset", f"must be a string, got {shown(name)}")
            if "shape" in entry:
                if not isinstance(entry["shape"], str):
                    raise _err(f"{key}.shape", f"must be a string, got {shown(entry['shape'])}")
                opts["shape"] = entry["shape"]
        else:
            name = entry["shape"]
            if not isinstance(name, str):
                raise _err(f"{key}.shape", f"must be a string, got {shown(name)}")
            for k in ("length", "height"):
                if k not in entry:
                    raise _err(f"{key}.{k}", "missing (a shape needs length and height [m])")
        for k in ("length", "height", "top_length", "ramp_length", "plateau_length"):
            if k in entry:
                opts[k] = _number(f"{key}.{k}", entry[k], "m",
                                  allow_zero=(k in ("top_length", "plateau_length")))
        if "width" in entry:
            opts["width"] = _number(f"{key}.width", entry["width"], "m")
        for k, unit in (("y", "m"), ("skew_deg", "deg")):
            if k in entry:
                opts[k] = _number(f"{key}.{k}", entry[k], unit, positive=False)
        if "ramp" in entry:
            if not isinstance(entry["ramp"], str):
                raise _err(f"{key}.ramp", f"must be a string, got {shown(entry['ramp'])}")
            opts["ramp"] = entry["ramp"]
        at = _number(f"{key}.at", entry.get("at", default_at), "m", allow_zero=True)
        count = _integer(f"{key}.count", entry.get("count", 1), 1)
        if count > MAX_SERIES:
            raise _err(f"{key}.count", f"must be <= {MAX_SERIES} obstacles, got {count}")
        spacing = None
        if count > 1 or "spacing" in entry:
            if "spacing" not in entry:
                raise _err(f"{key}.spacing", "missing (a series of count > 1 needs it [m])")
            spacing = _number(f"{key}.spacing", entry["spacing"], "m")
        label = entry.get("label", name)
        if not isinstance(label, str) or not label.strip():
            raise _err(f"{key}.label", f"must be a non-empty string, got {shown(label)}")
        spec = ObstacleSpec(label.strip(), name, at, opts, count, spacing)
        try:
            spec.build()
        except InputError as exc:
            raise _err(key, str(exc)) from None
        if any(o.label == spec.label for o in out):
            raise _err(f"{key}.label", f"obstacle label {shown(spec.label)} is used twice (set "
                                       f"'label' to tell them apart)")
        out.append(spec)
    return tuple(out)


def _driver(value, vehicles, speeds, obstacles):
    """The ``[driver]`` table -> ``(DriverSpec, vehicles)`` (with the table's ``h_cg``, if
    given, set on every vehicle), after checking that every braking manoeuvre lies on the road."""
    import dataclasses
    key = "driver"
    _table(key, value, _DRIVER_KEYS)
    for k in ("bump_kmh", "decel_m_s2", "accel_m_s2"):
        if k not in value:
            raise _err(f"{key}.{k}", "missing (a driver needs approach_kmh, bump_kmh, "
                                     "decel_m_s2 and accel_m_s2)")
    bump = _number(f"{key}.bump_kmh", value["bump_kmh"], "km/h")
    if not MIN_SPEED_KMH <= bump <= MAX_SPEED_KMH:
        raise _err(f"{key}.bump_kmh", f"{bump:g} km/h is outside {MIN_SPEED_KMH:g}.."
                                      f"{MAX_SPEED_KMH:g} km/h")
    rates = {}
    for k in ("decel_m_s2", "accel_m_s2"):
        v = _number(f"{key}.{k}", value[k], "m/s^2")
        if v > MAX_DRIVER_ACCEL:
            raise _err(f"{key}.{k}", f"must be in 0..{MAX_DRIVER_ACCEL:g} m/s^2 (about 1 g, "
                                     f"the adhesion limit), got {v:g}")
        rates[k] = v
    h_cg = None
    if "h_cg" in value:
        h_cg = _number(f"{key}.h_cg", value["h_cg"], "m", allow_zero=True)
        if h_cg > MAX_H_CG:
            raise _err(f"{key}.h_cg", f"must be in 0..{MAX_H_CG:g} m (height of the centre "
                                      f"of gravity above the road), got {h_cg:g}")
        vehicles = tuple(v.replace(h_cg=h_cg) if hasattr(v, "replace")
                         else dataclasses.replace(v, h_cg=h_cg) for v in vehicles)
    driver = DriverSpec(bump, rates["decel_m_s2"], rates["accel_m_s2"], h_cg)
    # the braking must start on the road, after the run's start (the rear axle on the first
    # sample: the front axle at the wheelbase); the fastest approach brakes longest
    fastest = max(speeds)
    d_brake = driver.braking_distance(fastest)
    for i, ob in enumerate(obstacles):
        x_b = min(o.start for o in ob.build())
        for v in vehicles:
            room = x_b - v.wheelbase
            if d_brake > room:
                need = (fastest ** 2 - driver.bump_speed_kmh(fastest) ** 2) / 3.6 ** 2 / (
                    2.0 * room) if room > 0 else math.inf
                raise _err(f"{key}.decel_m_s2",
                           f"braking from {fastest:g} to {driver.bump_speed_kmh(fastest):g} "
                           f"km/h at {driver.decel_m_s2:g} m/s^2 takes {d_brake:.3g} m, but "
                           f"obstacles[{i}] starts {room:.3g} m after the {v.name}'s run "
                           f"starts: use decel_m_s2 >= {need:.3g} m/s^2 (at most "
                           f"{MAX_DRIVER_ACCEL:g}) or move the obstacle further along the "
                           f"road (its 'at', or road.obstacle_at)")
    return driver, vehicles


def study_from_dict(data: dict, *, base_dir=None, default_name="study") -> Study:
    """Validate a study given as a mapping (the parsed TOML) and return the :class:`Study`.

    Parameters
    ----------
    data : dict
        Top-level keys ``vehicles``, ``speeds_kmh`` (required), ``roughness``, ``obstacles``,
        ``realisations``, ``seed``, ``dt``, ``output_dt``, ``keep_timeseries``,
        ``chunk_crossings``, ``name``, ``description`` and the tables ``road`` and ``deficit``
        (docs/studies.md).
    base_dir : path, optional
        Folder against which vehicle TOML paths are resolved.
    default_name : str
        Study name if ``name`` is absent.

    Raises
    ------
    InputError
        Naming the first bad key.
    """
    _table("", data, _TOP_KEYS)
    fleet = None
    from .traffic import FLEET_KEYS, fleet_from_dict
    if any(k in data for k in FLEET_KEYS):
        if "fleet" not in data:
            k = next(k for k in FLEET_KEYS if k in data)
            raise _err(k, "belongs to a fleet study, which needs [[fleet]] entries (vehicle, "
                          "share)")
        for k in ("vehicles", "speeds_kmh", "realisations", "keep_timeseries"):
            if k in data:
                raise _err(k, "not used in a fleet study ([[fleet]] gives the vehicles, their "
                              "speed distributions and [monte_carlo] the crossings)")
        fleet = fleet_from_dict(data, base_dir)
    if "driver" in data:
        if fleet is not None:
            raise _err("driver", "not used in a fleet study (its [[fleet]] speed "
                                 "distributions give the speeds)")
        if "speeds_kmh" in data:
            raise _err("speeds_kmh", "not used with [driver]: driver.approach_kmh gives the "
                                     "study's speeds (the approach speeds)")
        if not isinstance(data["driver"], dict) or "approach_kmh" not in data["driver"]:
            _table("driver", data["driver"], _DRIVER_KEYS)
            raise _err("driver.approach_kmh", "missing (the approach speeds [km/h], a list or "
                                              "a table {start, stop, step})")
    for k in ("vehicles", "speeds_kmh"):
        if k == "speeds_kmh" and "driver" in data:
            continue
        if k not in data and fleet is None:
            raise _err(k, "missing (required)")
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise _err("name", f"must be a string, got {shown(name)}")
    if "description" in data and not isinstance(data["description"], str):
        raise _err("description", f"must be a string, got {shown(data['description'])}")
    road = _table("road", data.get("road", {}), _ROAD_KEYS)
    length = _number("road.length", road.get("length", 200.0), "m")
    if length > MAX_ROAD_LENGTH:
        raise _err("road.length", f"must be <= {MAX_ROAD_LENGTH:g} m (a crossing of one "
                                  f"road section), got {length:g}")
    dx = _number("road.dx", road.get("dx", 0.05), "m")
    if dx >= length:
        raise _err("road.dx", f"must be smaller than road.length ({length:g} m), got {dx:g}")
    if length / dx > MAX_ROAD_SAMPLES:
        raise _err("road.dx", f"gives {length / dx:.3g} road samples (road.length / road.dx); "
                              f"at most {MAX_ROAD_SAMPLES:.0e}: use dx >= "
                              f"{length / MAX_ROAD_SAMPLES:.2g} m")
    default_at = _number("road.obstacle_at", road.get("obstacle_at", 100.0), "m",
                         allow_zero=True)
    method = road.get("method", "ifft")
    from ..road.synthesis import SYNTHESIS_METHODS
    if not isinstance(method, str) or method not in SYNTHESIS_METHODS:
        raise _err("road.method", f"must be one of {', '.join(SYNTHESIS_METHODS)}, "
                                  f"got {shown(method)}")
    fade_in = _number("road.fade_in", road.get("fade_in", 0.0), "m", allow_zero=True)
    deficit = _table("deficit", data.get("deficit", {}), _DEFICIT_KEYS)
    seg = _number("deficit.segment_length", deficit.get("segment_length", 0.40), "m")
    covered = deficit.get("covered_length")      # None: the window rule, per obstacle
    if covered is not None:
        covered = _number("deficit.covered_length", covered, "m")
        if covered < seg:
            raise _err("deficit.covered_length", f"must be at least one segment ({seg:g} m), "
                                                 f"got {covered:g}")
    thr = deficit.get("thresholds", [20.0, 60.0])
    if not isinstance(thr, list) or len(thr) != 2:
        raise _err("deficit.thresholds", f"must be a list [T1, T2] [%], got {shown(thr)}")
    t1 = _number("deficit.thresholds[0]", thr[0], "%", allow_zero=True)
    t2 = _number("deficit.thresholds[1]", thr[1], "%", allow_zero=True)
    if not t1 <= t2 <= 100:
        raise _err("deficit.thresholds", f"must satisfy 0 <= T1 <= T2 <= 100 [%], got {shown(thr)}")

    if fleet is None:
        vehicles = _vehicles(data["vehicles"], base_dir)
        if "driver" in data:
            speeds = _speeds(data["driver"]["approach_kmh"], "driver.approach_kmh")
        else:
            speeds = _speeds(data["speeds_kmh"])
    else:
        vehicles, speeds = fleet.vehicles, ()
    roughness = _roughness(data.get("roughness", ["very-good-principal"]))
    obstacles = _obstacles(data.get("obstacles"), default_at)
    realisations = _integer("realisations", data.get("realisations", 1), 1)
    seed = _integer("seed", data.get("seed", 1), 0)
    dt = _number("dt", data.get("dt", STUDY_DT), "s")
    if dt < MIN_DT:
        raise _err("dt", f"must be >= {MIN_DT:g} s, got {dt:g}")
    output_dt = _number("output_dt", data.get("output_dt", 1e-3), "s")
    if output_dt < dt:
        raise _err("output_dt", f"must be >= dt ({dt:g} s), got {output_dt:g}")
    if dt > 0.01:
        raise _err("dt", f"{dt:g} s is far too coarse for tyre dynamics (use <= 0.01 s; the "
                         f"default is {STUDY_DT:g} s)")
    keep = data.get("keep_timeseries", "none")
    if not isinstance(keep, str) or keep not in KEEP_CHOICES:
        raise _err("keep_timeseries",
                   f"must be one of {', '.join(KEEP_CHOICES)}, got {shown(keep)}")
    chunk = _integer("chunk_crossings", data.get("chunk_crossings", DEFAULT_CHUNK_CROSSINGS), 1)
    from ..enveloping import CONTACT_MODELS
    contact = data.get("contact", "point")
    if not isinstance(contact, str) or contact not in CONTACT_MODELS:
        raise _err("contact", f"must be one of {', '.join(CONTACT_MODELS)}, got {shown(contact)}")
    driver = None
    if "driver" in data:
        driver, vehicles = _driver(data["driver"], vehicles, speeds, obstacles)
    if contact != "point":
        for i, v in enumerate(vehicles):
            if callable(getattr(v, "tyre_roads", None)):
                raise _err("contact", f"{shown(contact)} is available for the half car only; "
                                      f"vehicles[{i}] ({v.name}) is a full car with point "
                                      f"tyres (use contact = \"point\")")
    comfort = data.get("comfort", False)
    if not isinstance(comfort, bool):
        raise _err("comfort", f"must be true or false, got {shown(comfort)}")
    integrator = data.get("method", "newmark")
    if not isinstance(integrator, str) or integrator not in ("newmark", "exact"):
        raise _err("method", f'must be "newmark" or "exact", got {shown(integrator)}')
    if integrator == "exact" and driver is not None:
        raise _err("method", '"exact" needs a constant speed (a road input piecewise linear in '
                             'time); a study with [driver] runs with method = "newmark"')

    # geometry: every obstacle and its D(%) window (bumpsim.metrics.deficit_window, the rule
    # of every command) must be crossed by every tyre of every vehicle
    from ..metrics import check_deficit_window, obstacle_windows, tyre_reach
    for i, ob in enumerate(obstacles):
        built = ob.build()
        first = min(o.start for o in built)
        last = max(o.end for o in built)
        try:
            (window,) = obstacle_windows(built, [first], covered_length=covered,
                                         segment_length=seg)
            for v in vehicles:
                reach = tyre_reach(v, 0.0, length)
                check_deficit_window(window, reach, source=f"vehicle {v.name}: obstacle start")
                if last > min(r[1] for r in reach.values()):
                    raise InputError(f"the obstacle reaches {last:g} m, beyond what the "
                                     f"{v.name}'s rear tyre covers on a road of {length:g} m")
        except InputError as exc:
            raise _err(f"obstacles[{i}].at", str(exc)) from None
    return Study(name=name, vehicles=vehicles, speeds_kmh=speeds, roughness=roughness,
                 obstacles=obstacles, realisations=realisations, seed=seed, dt=dt,
                 output_dt=output_dt, keep_timeseries=keep, chunk_crossings=chunk,
                 road_length=length, road_dx=dx,
                 synthesis={"method": method, "fade_in": fade_in},
                 deficit={"segment_length": seg, "covered_length": covered,
                          "thresholds": (t1, t2)}, contact=contact, comfort=comfort,
                 fleet=fleet, driver=driver, method=integrator)


def study_version() -> str:
    """bumpsim version recorded with the results."""
    return __version__
