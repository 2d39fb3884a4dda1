"""Traffic: fleets of vehicle classes, their speed distributions, speed bands and the sampling of
(vehicle, speed, road) per crossing.

A fleet study answers the traffic engineer's question: of the traffic crossing this bump, what
share enters the critical field (D > 60 % on some 40 cm segment) or loses contact, and how many
such crossings happen per day. The traffic is a mixture of vehicle classes (``[[fleet]]``
entries, each with its share of the vehicles) and, for each class, a distribution of the
crossing speed (``normal``, ``p85``, ``lognormal`` or an observed ``histogram``).

Speeds are in km/h here, as in study files (key names end in ``_kmh``); the crossing itself is
run in SI units.

Sampling (:func:`batch_draws`) is stratified by default: a stratum is a (vehicle class, speed
band) pair whose probability (share x band mass) is known exactly; every batch gives each
stratum a fixed number of crossings (proportional allocation, at least ``min_per_stratum``),
and the speed of sample ``j`` of stratum ``(v, h)`` is the inverse CDF of a uniform number
inside the band. Every random number of a crossing comes from
``SeedSequence(study_seed, spawn_key=(key, v, h, j))``: it depends only on the study file and
the sample's place, never on the batch size actually run, the chunking or the executor.
"""
from __future__ import annotations

import csv
import math
import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.special import ndtr, ndtri

from ..errors import InputError, shown

__all__ = ["SpeedDistribution", "SPEED_DISTRIBUTIONS", "SpeedBands", "FleetClass",
           "MonteCarlo", "Fleet", "Draw", "fleet_from_dict", "speed_distribution",
           "batch_draws", "batch_size", "max_batches", "Z85", "FLEET_KEYS", "batch_plan",
           "ALLOCATIONS", "neyman_counts"]

#: Standard normal quantile of 0.85: ``mean = v85 - Z85 * std`` for a normal speed distribution.
Z85 = float(ndtri(0.85))   # 1.0364333894937898

#: Keys of ``[monte_carlo]`` that change no row, only how many batches run: left out of the
#: study hash, so a finished study can be continued in its folder with a larger cap or a
#: narrower target.
RESULT_NEUTRAL_MC_KEYS = ("target_halfwidth", "crossings")

#: Most crossings of one scenario (the stride of the crossing numbers).
MAX_SCENARIO_CROSSINGS = 10_000_000

#: Top-level study keys that make a study a fleet study.
FLEET_KEYS = ("fleet", "speed", "traffic", "monte_carlo")

_KEY_STRATIFIED = zlib.crc32(b"bumpsim-fleet-stratified")
_KEY_PLAIN = zlib.crc32(b"bumpsim-fleet-plain")


# ----------------------------------------------------------------------------- small checks
def _err(key, msg):
    return InputError(f"{key}: {msg}")


def _number(key, value, unit, *, minimum=None, strict=True, maximum=None):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _err(key, f"must be a number [{unit}], got {shown(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise _err(key, f"must be finite [{unit}], got {shown(value)}")
    if minimum is not None and (v < minimum or (strict and v == minimum)):
        raise _err(key, f"must be {'>' if strict else '>='} {minimum:g} [{unit}], "
                        f"got {shown(value)}")
    if maximum is not None and v > maximum:
        raise _err(key, f"must be <= {maximum:g} [{unit}], got {shown(value)}")
    return v


def _integer(key, value, minimum):
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise _err(key, f"must be an integer >= {minimum}, got {shown(value)}")
    return int(value)


def _table(key, value, allowed):
    if not isinstance(value, dict):
        raise _err(key, f"must be a table, got {shown(value)}")
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise _err(f"{key}.{unknown[0]}", f"unknown key (known: {', '.join(sorted(allowed))})")
    return value


# ----------------------------------------------------------------------------- speed laws
@dataclass(frozen=True)
class SpeedDistribution:
    """Distribution of the crossing speed of one vehicle class [km/h], truncated to
    ``[min_kmh, max_kmh]`` and optionally transformed ``v' = scale * v + shift_kmh``.

    Attributes
    ----------
    kind : str
        A key of :data:`SPEED_DISTRIBUTIONS`.
    params : dict
        Parameters of the kind, in km/h (``mean_kmh``, ``std_kmh``, ``v85_kmh``) or, for a
        histogram, ``speed_kmh`` (class centres) and ``count``.
    min_kmh, max_kmh : float
        Truncation of the untransformed law [km/h] (no vehicle crawls or flies through); a
        transform that would take speeds below ``min_kmh`` holds them at ``min_kmh``.
    scale : float
        Factor of the transform [-] (1: none).
    shift_kmh : float
        Offset of the transform [km/h] (0: none).
    """

    kind: str
    params: dict
    min_kmh: float = 5.0
    max_kmh: float = 150.0
    scale: float = 1.0
    shift_kmh: float = 0.0

    # the untransformed, untruncated law of the kind
    @property
    def _law(self):
        return SPEED_DISTRIBUTIONS[self.kind]

    def _mass(self):
        law = self._law
        return law.cdf(self.params, self.min_kmh), law.cdf(self.params, self.max_kmh)

    def cdf(self, speed_kmh):
        """P(V <= speed) of the truncated, transformed law [-]; ``speed_kmh`` in [km/h]."""
        v = (np.asarray(speed_kmh, dtype=float) - self.shift_kmh) / self.scale
        a, b = self._mass()
        c = (self._law.cdf(self.params, np.clip(v, self.min_kmh, self.max_kmh)) - a) / (b - a)
        c = np.where(np.asarray(speed_kmh, dtype=float) < self.min_kmh, 0.0, c)
        return np.clip(c, 0.0, 1.0)

    def ppf(self, u):
        """Speed [km/h] of the quantile ``u`` [-] of the truncated, transformed law."""
        u = np.asarray(u, dtype=float)
        a, b = self._mass()
        v = self._law.ppf(self.params, a + u * (b - a))
        v = np.clip(v, self.min_kmh, self.max_kmh)
        return np.maximum(self.scale * v + self.shift_kmh, self.min_kmh)

    def mean(self) -> float:
        """Mean speed of the truncated, transformed law [km/h] (numerical, 4001 quantiles)."""
        u = (np.arange(4001) + 0.5) / 4001
        return float(np.mean(self.ppf(u)))

    def transformed(self, *, scale=1.0, shift_kmh=0.0) -> "SpeedDistribution":
        """The law of ``scale * V + shift_kmh`` (composed with the present transform)."""
        return replace(self, scale=self.scale * scale,
                       shift_kmh=self.shift_kmh * scale + shift_kmh)

    def to_dict(self) -> dict:
        return {"distribution": self.kind, **{k: (list(v) if isinstance(v, tuple) else v)
                                              for k, v in sorted(self.params.items())},
                "min_kmh": self.min_kmh, "max_kmh": self.max_kmh, "scale": self.scale,
                "shift_kmh": self.shift_kmh}


class _Normal:
    """``normal``: mean ``mean_kmh`` and standard deviation ``std_kmh`` [km/h]."""

    keys = ("mean_kmh", "std_kmh")

    @classmethod
    def parse(cls, key, t, base_dir):
        """Each of :attr:`keys`: a speed [km/h] >= 0."""
        return {k: _number(f"{key}.{k}", _need(key, t, k), "km/h", minimum=0)
                for k in cls.keys}

    @staticmethod
    def _ms(p):
        return p["mean_kmh"], p["std_kmh"]

    @classmethod
    def cdf(cls, p, v):
        m, s = cls._ms(p)
        return ndtr((np.asarray(v, dtype=float) - m) / s)

    @classmethod
    def ppf(cls, p, u):
        m, s = cls._ms(p)
        return m + s * ndtri(u)


class _P85(_Normal):
    """``p85``: a normal law given by its 85th-percentile speed ``v85_kmh`` and ``std_kmh``
    [km/h]: ``mean = v85 - 1.0364 std`` (1.0364 = Phi^-1(0.85))."""

    keys = ("v85_kmh", "std_kmh")

    @staticmethod
    def _ms(p):
        return p["v85_kmh"] - Z85 * p["std_kmh"], p["std_kmh"]


class _Lognormal:
    """``lognormal``: a lognormal law of the speed with mean ``mean_kmh`` and standard
    deviation ``std_kmh`` [km/h] (``sigma^2 = ln(1 + (std/mean)^2)``,
    ``mu = ln(mean) - sigma^2 / 2``)."""

    keys = ("mean_kmh", "std_kmh")
    parse = classmethod(_Normal.parse.__func__)

    @staticmethod
    def _mu_sigma(p):
        s2 = math.log1p((p["std_kmh"] / p["mean_kmh"]) ** 2)
        return math.log(p["mean_kmh"]) - 0.5 * s2, math.sqrt(s2)

    @classmethod
    def cdf(cls, p, v):
        mu, sig = cls._mu_sigma(p)
        v = np.maximum(np.asarray(v, dtype=float), 1e-300)
        return ndtr((np.log(v) - mu) / sig)

    @classmethod
    def ppf(cls, p, u):
        mu, sig = cls._mu_sigma(p)
        return np.exp(mu + sig * ndtri(u))


class _Histogram:
    """``histogram``: an observed speed histogram, a CSV file ``speed_kmh,count`` (``file``,
    relative to the study file). ``speed_kmh`` are the class centres, ascending; each class
    extends half-way to its neighbours (the outer classes as far out as in), and the speeds
    are uniform inside a class (a piecewise-linear CDF)."""

    keys = ("file",)

    @staticmethod
    def parse(key, t, base_dir):
        ref = _need(key, t, "file")
        if not isinstance(ref, str) or not ref.strip():
            raise _err(f"{key}.file", f"must be a CSV file name, got {shown(ref)}")
        path = Path(ref)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        speeds, counts = read_histogram(path, f"{key}.file")
        return {"speed_kmh": tuple(speeds), "count": tuple(counts)}

    @staticmethod
    def _grid(p):
        c = np.asarray(p["speed_kmh"], dtype=float)
        n = np.asarray(p["count"], dtype=float)
        mid = 0.5 * (c[1:] + c[:-1])
        edges = np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])
        cum = np.concatenate([[0.0], np.cumsum(n)]) / n.sum()
        return edges, cum

    @classmethod
    def cdf(cls, p, v):
        edges, cum = cls._grid(p)
        return np.interp(v, edges, cum)

    @classmethod
    def ppf(cls, p, u):
        edges, cum = cls._grid(p)
        u = np.asarray(u, dtype=float)
        # the class i with cum[i] < u <= cum[i+1] (classes with no count are never chosen)
        i = np.clip(np.searchsorted(cum, u, side="left") - 1, 0, len(edges) - 2)
        frac = (u - cum[i]) / np.where(cum[i + 1] > cum[i], cum[i + 1] - cum[i], 1.0)
        return edges[i] + np.clip(frac, 0.0, 1.0) * (edges[i + 1] - edges[i])


#: Registry of the speed distributions: name -> law (``parse``, ``cdf``, ``ppf``).
SPEED_DISTRIBUTIONS = {"normal": _Normal, "p85": _P85, "lognormal": _Lognormal,
                       "histogram": _Histogram}


def _need(key, t, k):
    if k not in t:
        raise _err(f"{key}.{k}", "missing")
    return t[k]


def read_histogram(path, key="histogram"):
    """Read an observed speed histogram, a CSV file with the header ``speed_kmh,count``.

    Parameters
    ----------
    path : path
        The CSV file: class centres [km/h] (ascending, distinct, > 0) and counts [-] (>= 0,
        total > 0), at least two classes.
    key : str
        Name of the study key in error messages.

    Returns
    -------
    speeds, counts : list of float

    Raises
    ------
    InputError
        Unreadable file, wrong header, bad or non-finite values.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise _err(key, f"cannot read {path}: {exc.__class__.__name__}: "
                        f"{getattr(exc, 'strerror', None) or exc}") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    rows = list(csv.reader(lines))
    if not rows or [c.strip() for c in rows[0]] != ["speed_kmh", "count"]:
        raise _err(key, f"{path}: the first line must be the header 'speed_kmh,count'")
    speeds, counts = [], []
    for i, row in enumerate(rows[1:], start=2):
        try:
            if len(row) != 2:
                raise ValueError
            s, c = float(row[0]), float(row[1])
        except ValueError:
            raise _err(key, f"{path}: data line {i}: need two numbers 'speed_kmh,count', got "
                            f"{shown(','.join(row))}") from None
        if not (math.isfinite(s) and math.isfinite(c)) or s <= 0 or c < 0:
            raise _err(key, f"{path}: data line {i}: need speed_kmh > 0 and count >= 0, got "
                            f"{shown(','.join(row))}")
        speeds.append(s)
        counts.append(c)
    if len(speeds) < 2:
        raise _err(key, f"{path}: needs at least two speed classes")
    if any(b <= a for a, b in zip(speeds, speeds[1:])):
        raise _err(key, f"{path}: speed_kmh must be ascending and distinct")
    if sum(counts) <= 0:
        raise _err(key, f"{path}: the counts sum to 0")
    return speeds, counts


_SPEED_KEYS = {"distribution", "mean_kmh", "std_kmh", "v85_kmh", "file", "min_kmh", "max_kmh"}


def speed_distribution(table, key="speed", base_dir=None) -> SpeedDistribution:
    """Validate a speed-distribution table (``distribution`` and its keys) [km/h].

    Parameters
    ----------
    table : dict
        ``distribution`` (a key of :data:`SPEED_DISTRIBUTIONS`), its parameters and the
        optional truncation ``min_kmh`` (default 5) and ``max_kmh`` (default 150) [km/h].
    key : str
        Study key of the table, for error messages.
    base_dir : path, optional
        Folder of the study file (histogram files are relative to it).

    Raises
    ------
    InputError
        Naming the bad key.
    """
    _table(key, table, _SPEED_KEYS)
    kind = _need(key, table, "distribution")
    if kind not in SPEED_DISTRIBUTIONS:
        raise _err(f"{key}.distribution", f"must be one of {', '.join(SPEED_DISTRIBUTIONS)}, "
                                          f"got {shown(kind)}")
    law = SPEED_DISTRIBUTIONS[kind]
    extra = sorted(set(table) - {"distribution", "min_kmh", "max_kmh", *law.keys})
    if extra:
        raise _err(f"{key}.{extra[0]}", f"not a parameter of the {kind} distribution "
                                        f"(it takes {', '.join(law.keys)})")
    params = law.parse(key, table, base_dir)
    if kind == "histogram":
        edges, _ = _Histogram._grid(params)
        lo_d, hi_d = max(edges[0], 1e-3), edges[-1]
    else:
        lo_d, hi_d = 5.0, 150.0
    vmin = _number(f"{key}.min_kmh", table.get("min_kmh", lo_d), "km/h", minimum=0)
    vmax = _number(f"{key}.max_kmh", table.get("max_kmh", hi_d), "km/h", minimum=vmin,
                   maximum=300.0)
    dist = SpeedDistribution(kind, params, vmin, vmax)
    a, b = dist._mass()
    if not b - a > 1e-9:
        raise _err(key, f"the {kind} distribution has no probability between min_kmh "
                        f"({vmin:g}) and max_kmh ({vmax:g} km/h)")
    return dist


# ----------------------------------------------------------------------------- speed bands
@dataclass(frozen=True)
class SpeedBands:
    """Speed bands, by quantiles of each class's speed distribution or by fixed speeds.

    Attributes
    ----------
    kind : {"quantiles", "edges_kmh"}
    values : tuple of float
        Inner band limits: quantiles in (0, 1) [-] or speeds [km/h], ascending.
    """

    kind: str = "quantiles"
    values: tuple = (0.5, 0.85, 0.95)

    @property
    def n(self) -> int:
        """Number of bands."""
        return len(self.values) + 1

    def probability_edges(self, dist: SpeedDistribution) -> np.ndarray:
        """Band limits as cumulative probabilities of ``dist`` [-], shape (n + 1,)."""
        if self.kind == "quantiles":
            inner = np.asarray(self.values, dtype=float)
        else:
            inner = dist.cdf(np.asarray(self.values, dtype=float))
        return np.concatenate([[0.0], inner, [1.0]])

    def labels(self) -> list:
        """Readable band names (``0-50 %`` slowest..., or ``40-50 km/h``)."""
        if self.kind == "quantiles":
            e = [0.0, *self.values, 1.0]
            return [f"{100 * a:g}-{100 * b:g} %" for a, b in zip(e[:-1], e[1:])]
        v = self.values
        return ([f"< {v[0]:g} km/h"] + [f"{a:g}-{b:g} km/h" for a, b in zip(v[:-1], v[1:])]
                + [f">= {v[-1]:g} km/h"])

    def band_of(self, dist: SpeedDistribution, u: float, speed_kmh: float) -> int:
        """Band index of a speed drawn at quantile ``u`` [-], ``speed_kmh`` [km/h]."""
        x = u if self.kind == "quantiles" else speed_kmh
        return int(np.searchsorted(np.asarray(self.values), x, side="right"))

    def to_dict(self) -> dict:
        return {self.kind: list(self.values)}


def _bands(value) -> SpeedBands:
    key = "traffic.speed_bands"
    if value is None:
        return SpeedBands()
    _table(key, value, {"quantiles", "edges_kmh"})
    if len(value) != 1:
        raise _err(key, "give either quantiles = [...] or edges_kmh = [...]")
    kind, vals = next(iter(value.items()))
    if not isinstance(vals, list) or not vals:
        raise _err(f"{key}.{kind}", f"must be a non-empty list, got {shown(vals)}")
    unit = "-" if kind == "quantiles" else "km/h"
    out = [_number(f"{key}.{kind}[{i}]", v, unit, minimum=0) for i, v in enumerate(vals)]
    if kind == "quantiles" and any(v >= 1 for v in out):
        raise _err(f"{key}.{kind}",
                   f"quantiles must lie strictly between 0 and 1, got {shown(vals)}")
    if any(b <= a for a, b in zip(out, out[1:])):
        raise _err(f"{key}.{kind}", f"must be ascending and distinct, got {shown(vals)}")
    return SpeedBands(kind, tuple(out))


# ----------------------------------------------------------------------------- the fleet
@dataclass(frozen=True)
class FleetClass:
    """One vehicle class of the traffic.

    Attributes
    ----------
    vehicle : Vehicle
    share : float
        Fraction of the vehicles [-].
    speed : SpeedDistribution
        Its crossing speeds [km/h].
    design_speed : SpeedDistribution or None
        The law whose quantiles define the class's strata (its speed bands as probabilities)
        when ``speed`` is a monotone transform of it (:meth:`Fleet.transformed`); None:
        ``speed`` itself. A sample drawn at quantile ``u`` stays in its stratum whatever the
        transform, so the strata, their weights and the batch sizes are those of the study.
    """

    vehicle: object
    share: float
    speed: SpeedDistribution
    design_speed: SpeedDistribution | None = None

    @property
    def name(self) -> str:
        return self.vehicle.name

    @property
    def strata_speed(self) -> SpeedDistribution:
        """The law the class's speed bands are quantiles of (``design_speed`` or ``speed``)."""
        return self.speed if self.design_speed is None else self.design_speed

    def to_dict(self) -> dict:
        return {"vehicle": self.vehicle.to_dict(), "share": self.share,
                "speed": self.speed.to_dict()}


@dataclass(frozen=True)
class MonteCarlo:
    """How many crossings a fleet study runs, and how they are drawn.

    Attributes
    ----------
    crossings : int
        Cap on the crossings per (roughness, obstacle) scenario [-] (all of them are run when
        no ``target_halfwidth`` is given).
    batch_crossings : int
        Nominal crossings per batch [-] (the stratified allocation rounds it).
    target_halfwidth : float or None
        Stop when every reported share's 95 % interval half-width ``(high - low) / 2`` is at
        most this [-].
    stratified : bool
        Stratified sampling over (vehicle class, speed band) (default) or plain sampling.
    min_per_stratum : int
        Crossings of every stratum per batch, at least [-] (>= 2 for a variance estimate).
    allocation : str
        How a stratified batch is shared among the strata (:data:`ALLOCATIONS`):
        ``"proportional"`` (default) or ``"neyman"`` (after the first batch, in proportion to
        weight x estimated standard deviation).
    """

    crossings: int = 2000
    batch_crossings: int = 500
    target_halfwidth: float | None = None
    stratified: bool = True
    min_per_stratum: int = 2
    allocation: str = "proportional"

    def to_dict(self) -> dict:
        d = {"crossings": self.crossings, "batch_crossings": self.batch_crossings,
             "target_halfwidth": self.target_halfwidth, "stratified": self.stratified,
             "min_per_stratum": self.min_per_stratum}
        if self.allocation != "proportional":   # the hash of a proportional study is kept
            d["allocation"] = self.allocation
        return d


@dataclass(frozen=True)
class Fleet:
    """The traffic of a fleet study: vehicle classes, speed bands, volume, sampling.

    Attributes
    ----------
    classes : tuple of FleetClass
        Shares sum to 1.
    bands : SpeedBands
    vehicles_per_day : float or None
        Traffic volume over the bump [1/day].
    mc : MonteCarlo
    speed_limit_kmh : float or None
        Posted limit under which the speed distributions hold [km/h] (the critical speed
        limit moves them with the limit, :mod:`.critical_fleet`).
    """

    classes: tuple
    bands: SpeedBands = field(default_factory=SpeedBands)
    vehicles_per_day: float | None = None
    mc: MonteCarlo = field(default_factory=MonteCarlo)
    speed_limit_kmh: float | None = None

    @property
    def vehicles(self) -> tuple:
        return tuple(c.vehicle for c in self.classes)

    def band_edges(self, iv: int) -> np.ndarray:
        """Band limits of class ``iv`` as cumulative probabilities [-] (of its
        :attr:`FleetClass.strata_speed`)."""
        return self.bands.probability_edges(self.classes[iv].strata_speed)

    def strata(self) -> list:
        """The strata ``(iv, ih, weight [-])`` of positive weight, in order (class, band)."""
        out = []
        for iv, c in enumerate(self.classes):
            e = self.band_edges(iv)
            for ih in range(self.bands.n):
                w = c.share * (e[ih + 1] - e[ih])
                if w > 0:
                    out.append((iv, ih, float(w)))
        return out

    def allocation(self) -> list:
        """Crossings of each stratum per batch: ``(iv, ih, n)``, proportional to the stratum
        weight, rounded, at least ``min_per_stratum`` (stratified sampling only)."""
        b, m = self.mc.batch_crossings, self.mc.min_per_stratum
        return [(iv, ih, max(m, int(round(w * b)))) for iv, ih, w in self.strata()]

    def transformed(self, *, scale=1.0, shift_kmh=0.0) -> "Fleet":
        """The fleet with every class's speeds transformed ``scale * V + shift_kmh``, sampled
        by the strata of this one: the same quantiles, only the speeds moved (with speed bands
        in km/h, the bands keep their probabilities under this fleet's laws)."""
        classes = tuple(replace(c, speed=c.speed.transformed(scale=scale, shift_kmh=shift_kmh),
                                design_speed=c.strata_speed)
                        for c in self.classes)
        return replace(self, classes=classes)

    def to_dict(self) -> dict:
        return {"classes": [c.to_dict() for c in self.classes],
                "speed_bands": self.bands.to_dict(), "vehicles_per_day": self.vehicles_per_day,
                "monte_carlo": self.mc.to_dict(), "speed_limit_kmh": self.speed_limit_kmh}


_FLEET_ENTRY_KEYS = {"vehicle", "share", "speed"}
_TRAFFIC_KEYS = {"vehicles_per_day", "speed_bands", "speed_limit_kmh"}
_MC_KEYS = {"crossings", "batch_crossings", "target_halfwidth", "stratified",
            "min_per_stratum", "allocation"}


def fleet_from_dict(data: dict, base_dir=None) -> Fleet:
    """Validate the fleet part of a study file: ``[[fleet]]``, ``[speed]``, ``[traffic]``,
    ``[monte_carlo]`` (docs/studies.md).

    Parameters
    ----------
    data : dict
        The whole parsed study file.
    base_dir : path, optional
        Folder of the study file (vehicle TOML and histogram CSV paths are relative to it).

    Raises
    ------
    InputError
        Naming the bad key (``fleet[1].share``, ``speed.std_kmh``, ...).
    """
    from ..io import load_vehicle
    entries = data.get("fleet")
    if not isinstance(entries, list) or not entries:
        raise _err("fleet", "a fleet study needs [[fleet]] entries (vehicle, share)")
    default_speed = None
    if "speed" in data:
        default_speed = speed_distribution(data["speed"], "speed", base_dir)
    classes = []
    for i, e in enumerate(entries):
        key = f"fleet[{i}]"
        _table(key, e, _FLEET_ENTRY_KEYS)
        ref = _need(key, e, "vehicle")
        if not isinstance(ref, str) or not ref.strip():
            raise _err(f"{key}.vehicle", f"must be a preset name or a TOML file, got {shown(ref)}")
        ref = ref.strip()
        if ref.lower().endswith(".toml") and base_dir is not None \
                and not Path(ref).is_absolute():
            ref = str(Path(base_dir) / ref)
        try:
            veh = load_vehicle(ref)
        except InputError as exc:
            raise _err(f"{key}.vehicle", str(exc)) from None
        if any(c.name == veh.name for c in classes):
            raise _err(f"{key}.vehicle", f"vehicle name {shown(veh.name)} is used twice")
        share = _number(f"{key}.share", _need(key, e, "share"), "-", minimum=0, maximum=1)
        if "speed" in e:
            speed = speed_distribution(e["speed"], f"{key}.speed", base_dir)
        elif default_speed is not None:
            speed = default_speed
        else:
            raise _err(f"{key}.speed", "missing (give the class a speed table, or a [speed] "
                                       "table for every class)")
        classes.append(FleetClass(veh, share, speed))
    total = sum(c.share for c in classes)
    if abs(total - 1.0) > 1e-6:
        raise _err("fleet", f"the shares must sum to 1, they sum to {total:.6g}")
    traffic = _table("traffic", data.get("traffic", {}), _TRAFFIC_KEYS)
    volume = None
    if "vehicles_per_day" in traffic:
        volume = _number("traffic.vehicles_per_day", traffic["vehicles_per_day"], "1/day",
                         minimum=0)
    bands = _bands(traffic.get("speed_bands"))
    limit = None
    if "speed_limit_kmh" in traffic:
        limit = _number("traffic.speed_limit_kmh", traffic["speed_limit_kmh"], "km/h",
                        minimum=0, maximum=300.0)
    mc = _table("monte_carlo", data.get("monte_carlo", {}), _MC_KEYS)
    target = None
    if "target_halfwidth" in mc:
        target = _number("monte_carlo.target_halfwidth", mc["target_halfwidth"], "-",
                         minimum=0, maximum=0.5)
    crossings = _integer("monte_carlo.crossings",
                         mc.get("crossings", 20000 if target is not None else 2000), 1)
    if crossings > MAX_SCENARIO_CROSSINGS:
        raise _err("monte_carlo.crossings", f"{crossings} is too many (at most 10 000 000 per "
                                            f"scenario)")
    batch = _integer("monte_carlo.batch_crossings",
                     mc.get("batch_crossings", min(crossings, 500 if target else crossings)), 1)
    if batch > crossings:
        raise _err("monte_carlo.batch_crossings", f"must be <= monte_carlo.crossings "
                                                  f"({crossings}), got {batch}")
    strat = mc.get("stratified", True)
    if not isinstance(strat, bool):
        raise _err("monte_carlo.stratified", f"must be true or false, got {shown(strat)}")
    mps = _integer("monte_carlo.min_per_stratum", mc.get("min_per_stratum", 2), 1)
    alloc = mc.get("allocation", "proportional")
    if not isinstance(alloc, str) or alloc not in ALLOCATIONS:
        raise _err("monte_carlo.allocation", f"must be one of {', '.join(ALLOCATIONS)}, got "
                                             f"{shown(alloc)}")
    if alloc != "proportional" and not strat:
        raise _err("monte_carlo.allocation", f"{shown(alloc)} needs stratified sampling "
                                             f"(monte_carlo.stratified = true)")
    fleet = Fleet(tuple(classes), bands, volume,
                  MonteCarlo(crossings, batch, target, strat, mps, alloc), limit)
    if strat and batch_size(fleet) > crossings:
        raise _err("monte_carlo.crossings", f"{crossings} is fewer than one stratified batch "
                                            f"({batch_size(fleet)} crossings: "
                                            f"{len(fleet.strata())} strata x at least "
                                            f"{mps})")
    return fleet


# ----------------------------------------------------------------------------- sampling
@dataclass(frozen=True)
class Draw:
    """One sampled crossing: class ``iv``, speed band ``ih``, sample number ``j`` (in its stratum
    for stratified sampling, in the scenario for plain sampling), speed [km/h], road seed."""

    iv: int
    ih: int
    j: int
    speed_kmh: float
    road_seed: int


def batch_size(fleet: Fleet) -> int:
    """Crossings of one batch of one scenario [-]."""
    if fleet.mc.stratified:
        return sum(n for _, _, n in fleet.allocation())
    return fleet.mc.batch_crossings


def max_batches(fleet: Fleet) -> int:
    """Batches of one scenario up to the cap ``crossings`` [-]."""
    return max(1, fleet.mc.crossings // batch_size(fleet))


def _words(seed, key):
    ss = np.random.SeedSequence(int(seed), spawn_key=key)
    return ss.generate_state(3, np.uint64)


def _unit(word) -> float:
    """A uniform number in (0, 1) from 64 random bits (53-bit mantissa, never 0 or 1)."""
    return (float(int(word) >> 11) + 0.5) * 2.0 ** -53


def batch_draws(fleet: Fleet, seed: int, batch: int, k0: int = 0, k1: int | None = None,
                plan=None) -> list:
    """The crossings ``k0 <= k < k1`` of batch ``batch`` of a scenario, in order (a function of
    the study only; default: the whole batch).

    Stratified: the batch gives stratum ``(iv, ih)`` ``n`` crossings, the samples ``j = j0 ...
    j0 + n - 1`` of the stratum (``plan``: the ``(iv, ih, n, j0)`` of every stratum, from
    :func:`batch_plan`; default the proportional allocation, ``j0 = batch n``); the speed is
    the quantile ``e_h + u (e_h+1 - e_h)`` of the class's law (``e`` the band limits as
    probabilities). Plain: crossings ``j = batch * B ... (batch + 1) * B - 1``, the class drawn
    by its share, the speed from its whole law. Random numbers: ``SeedSequence(seed,
    spawn_key=(key, iv, ih, j))`` (stratified) or ``(key, j)`` (plain).

    Returns
    -------
    list of Draw
    """
    bs = batch_size(fleet)
    k1 = bs if k1 is None else min(k1, bs)
    out = []
    if fleet.mc.stratified:
        if plan is None:
            plan = batch_plan(fleet, batch)
        start = 0                                   # position of the stratum in the batch
        for iv, ih, n, j0 in plan:
            a, b = max(k0, start), min(k1, start + n)
            if a < b:
                e = fleet.band_edges(iv)
                js = range(j0 + a - start, j0 + b - start)
                words = [_words(seed, (_KEY_STRATIFIED, iv, ih, j)) for j in js]
                u = np.array([e[ih] + _unit(w[0]) * (e[ih + 1] - e[ih]) for w in words])
                v = fleet.classes[iv].speed.ppf(u)
                out += [Draw(iv, ih, j, float(x), int(w[1] >> np.uint64(1)))
                        for j, x, w in zip(js, v, words)]
            start += n
        return out
    cum = np.cumsum([c.share for c in fleet.classes])
    B = fleet.mc.batch_crossings
    for j in range(batch * B + k0, batch * B + k1):
        w = _words(seed, (_KEY_PLAIN, j))
        iv = min(int(np.searchsorted(cum, _unit(w[0]) * cum[-1], side="right")),
                 len(cum) - 1)
        c = fleet.classes[iv]
        u = _unit(w[2])
        v = float(c.speed.ppf(u))
        design = v if c.design_speed is None else float(c.design_speed.ppf(u))
        out.append(Draw(iv, fleet.bands.band_of(c.strata_speed, u, design), j, v,
                        int(w[1] >> np.uint64(1))))
    return out


# ----------------------------------------------------------------------------- allocation
def _proportional(fleet: Fleet, counts) -> list:
    return [n for _, _, n in fleet.allocation()]


def neyman_counts(weights, stds, total: int, floor: int) -> list:
    """Neyman allocation of ``total`` crossings: ``n_h`` proportional to ``W_h S_h``, at least
    ``floor`` in every stratum, summing to ``total`` exactly.

    Strata whose share falls below the floor get the floor and the rest is shared among the
    others in proportion to ``W_h S_h`` (repeated until no share is below the floor); the
    shares are rounded by largest remainders. Where every ``W_h S_h`` is 0 the shares follow
    ``W_h``.

    Parameters
    ----------
    weights : array_like of float
        Stratum probabilities ``W_h`` [-].
    stds : array_like of float
        Standard deviations ``S_h`` of the indicator in each stratum [-].
    total, floor : int
        Crossings to allocate and the least per stratum [-] (``total >= floor x strata``).

    Returns
    -------
    list of int
    """
    w = np.asarray(weights, dtype=float)
    a = w * np.asarray(stds, dtype=float)
    if not a.sum() > 0:
        a = w.copy()
    H = len(a)
    if total < floor * H:
        raise ValueError(f"{total} crossings cannot give {H} strata {floor} each")
    fixed = np.zeros(H, dtype=bool)
    while True:
        free = ~fixed
        rest = total - floor * int(fixed.sum())
        x = np.full(H, float(floor))
        if a[free].sum() > 0:
            x[free] = rest * a[free] / a[free].sum()
        else:
            x[free] = rest / max(1, int(free.sum()))
        low = free & (x < floor)
        if not low.any():
            break
        fixed |= low
    n = np.floor(x + 1e-9).astype(int)
    n[fixed] = floor
    short = total - int(n.sum())
    order = [i for i in np.argsort(-(x - n), kind="stable") if not fixed[i]]
    for i in order[:max(0, short)]:
        n[i] += 1
    return [int(v) for v in n]


def _neyman(fleet: Fleet, counts) -> list:
    """After the first batch: :func:`neyman_counts` with ``S_h`` the larger of the estimated
    standard deviations of the reported indicators (field 3, lift-off) in the stratum,
    ``sqrt(q (1 - q))`` with ``q = (k + 1/2) / (n + 1)`` (never 0: a stratum with no hit yet
    keeps a share)."""
    if counts is None:                              # the first batch: proportional
        return _proportional(fleet, None)
    stds = []
    for c in counts:
        q = [(k + 0.5) / (c["n"] + 1.0) for k in c["k"]]
        stds.append(max(math.sqrt(v * (1.0 - v)) for v in q) if q else 0.5)
    return neyman_counts([w for _, _, w in fleet.strata()], stds, batch_size(fleet),
                         fleet.mc.min_per_stratum)


#: How a stratified batch is shared among the strata: name -> ``f(fleet, counts)`` -> crossings
#: per stratum (in the order of :meth:`Fleet.strata`), ``counts`` those of the batches so far
#: (None for the first batch; see :func:`batch_plan`).
ALLOCATIONS = {"proportional": _proportional, "neyman": _neyman}


def batch_plan(fleet: Fleet, batch: int, counts=None) -> tuple:
    """The strata of batch ``batch``: ``((iv, ih, n, j0), ...)`` in the order of
    :meth:`Fleet.strata`, ``n`` crossings from sample number ``j0`` on.

    Parameters
    ----------
    fleet : Fleet
        Stratified.
    batch : int
    counts : list of dict, optional
        Per stratum, of the batches before ``batch``: ``n`` (crossings) and ``k`` (crossings
        meeting each reported criterion). Needed by an allocation that depends on the results
        (``"neyman"``) after the first batch; the proportional allocation ignores it.

    Returns
    -------
    tuple of (int, int, int, int)
    """
    strata = fleet.strata()
    name = fleet.mc.allocation
    if name == "proportional" or batch == 0:
        return tuple((iv, ih, n, batch * n) for iv, ih, n in fleet.allocation())
    if counts is None or len(counts) != len(strata):
        raise ValueError(f"the {name} allocation of batch {batch} needs the counts of the "
                         f"batches before it")
    ns = ALLOCATIONS[name](fleet, counts)
    return tuple((iv, ih, n, int(c["n"])) for (iv, ih, _), n, c in zip(strata, ns, counts))
