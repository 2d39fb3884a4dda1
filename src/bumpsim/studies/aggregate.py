"""Probabilities of the adherence criteria over road realisations, with Wilson intervals."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.special import ndtri

from ..escaping import markdown_cell

__all__ = ["wilson_interval", "crossing_table", "aggregate", "AggregateSums", "GROUP_COLUMNS",
           "CRITERIA", "aggregate_markdown", "axle_of", "AXLE_OF_TYRE"]

#: One aggregate row per combination of these columns.
GROUP_COLUMNS = ["vehicle", "speed_kmh", "roughness", "obstacle"]

#: Columns of a driver study's rows ([driver]) carried into the aggregate: the speed at the
#: obstacle [km/h], a function of the approach speed ``speed_kmh``.
DRIVER_COLUMNS = ["bump_speed_kmh"]

#: Criteria of a crossing: name -> per-axle row test.
CRITERIA = {
    "field3": lambda rows: rows["n_field3"] > 0,     # some 40 cm segment with D > 60 %
    "liftoff": lambda rows: rows["n_liftoffs"] > 0,  # the tyre left the road
}


def wilson_interval(k, n, confidence=0.95):
    """Wilson score interval of a binomial proportion (Wilson 1927, JASA 22).

    Parameters
    ----------
    k : int or array_like
        Number of crossings meeting the criterion [-].
    n : int or array_like
        Number of crossings [-], > 0.
    confidence : float
        Two-sided confidence level [-], default 0.95 (z = 1.95996).

    Returns
    -------
    (low, high) : float or ndarray
        Bounds of the interval for the probability [-], inside [0, 1].
    """
    k = np.asarray(k, dtype=float)
    n = np.asarray(n, dtype=float)
    if np.any(n <= 0) or np.any(k < 0) or np.any(k > n):
        raise ValueError("need 0 <= k <= n and n > 0")
    z = ndtri(0.5 + 0.5 * confidence)      # the normal quantile (scipy.stats.norm.ppf)
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2.0 * n)) / denom
    half = z * np.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denom
    low = np.clip(centre - half, 0.0, 1.0)
    high = np.clip(centre + half, 0.0, 1.0)
    # exact ends: k = 0 gives low = 0, k = n gives high = 1
    low = np.where(k == 0, 0.0, low)
    high = np.where(k == n, 1.0, high)
    if low.ndim == 0:
        return float(low), float(high)
    return low, high


#: The axle of a row's tyre: the half car's ``front``/``rear`` themselves, the full car's
#: wheels ``fl, fr`` on the front axle and ``rl, rr`` on the rear one (SPEC-vehicles V1).
AXLE_OF_TYRE = {"front": "front", "rear": "rear", "fl": "front", "fr": "front",
                "rl": "rear", "rr": "rear"}


def axle_of(tyre) -> str:
    """The axle (``front`` or ``rear``) of a row's ``axle`` value (a tyre name); another name
    is its own axle."""
    return AXLE_OF_TYRE.get(tyre, tyre)


def crossing_table(rows: pd.DataFrame) -> pd.DataFrame:
    """One line per crossing (all its tyres merged): criteria met by any tyre, and per axle
    (``*_front``: any tyre of the front axle, both front wheels of a full car)."""
    keys = ["crossing"] + GROUP_COLUMNS + [c for c in DRIVER_COLUMNS if c in rows] \
        + ["realisation"]
    out = rows[keys].drop_duplicates("crossing").set_index("crossing")
    axles = rows["axle"].map(axle_of)
    for name, test in CRITERIA.items():
        hit = rows.assign(_hit=test(rows), _axle=axles)
        out[name] = hit.groupby("crossing")["_hit"].any()
        for axle in ("front", "rear"):
            out[f"{name}_{axle}"] = hit[hit["_axle"] == axle].groupby("crossing")["_hit"].any()
    out["max_D_percent"] = rows.groupby("crossing")["max_D_percent"].max()
    out["airborne_length_m"] = rows.groupby("crossing")["airborne_length_m"].sum()
    return out.reset_index()


def aggregate(rows: pd.DataFrame, confidence=0.95) -> pd.DataFrame:
    """P(field 3) and P(lift-off) per vehicle, speed, roughness and obstacle.

    A crossing counts for a criterion when any of its tyres meets it (columns ``*_front`` and
    ``*_rear`` give each axle alone: its tyre, or either wheel of that axle of a full car). Probabilities are the fraction of realisations; the
    interval is Wilson's score interval at ``confidence``. The same table as
    :class:`AggregateSums` fed the rows in parts.

    Parameters
    ----------
    rows : pandas.DataFrame
        The study rows (one per crossing and tyre: two for a half car, four for a full car).
    confidence : float
        Confidence level of the interval [-].

    Returns
    -------
    pandas.DataFrame
        ``vehicle, speed_kmh, roughness, obstacle`` (a driver study: then ``bump_speed_kmh``,
        the speed at the obstacle [km/h] of the approach speed ``speed_kmh``),
        ``n_crossings``, then for each criterion
        ``k_<c>, p_<c>, p_<c>_low, p_<c>_high, p_<c>_front, p_<c>_rear``, and
        ``mean_max_D_percent`` [%], ``mean_airborne_length_m`` [m].
    """
    sums = AggregateSums()
    sums.add(rows)
    return sums.table(confidence)


class _Running:
    """Count of the values seen and their compensated (Kahan) sum, NaN skipped."""

    __slots__ = ("n", "total", "comp")

    def __init__(self):
        self.n = 0
        self.total = 0.0
        self.comp = 0.0

    def add(self, v):
        if v != v:                      # NaN: skipped, as pandas' mean
            return
        self.n += 1
        y = v - self.comp
        t = self.total + y
        self.comp = (t - self.total) - y
        self.total = t

    def mean(self) -> float:
        return self.total / self.n if self.n else float("nan")


class AggregateSums:
    """The aggregate of :func:`aggregate` from the rows given in parts (e.g. chunk by chunk),
    holding per (vehicle, speed, roughness, obstacle) only counts and running sums: memory in
    the number of those combinations, not in the number of crossings.

    Give every crossing's rows in one part, and the crossings of each combination in crossing
    order (as the chunk files of a study, in chunk order): the table is then that of
    :func:`aggregate` on all rows at once, bit for bit.
    """

    def __init__(self):
        self.index = {}
        self.order = {c: {} for c in GROUP_COLUMNS}      # first-seen values, in order
        self.dtypes = None
        self.driver = None
        self.n = []
        self.k = {name: [] for name in CRITERIA}
        self.axle = {f"{name}_{a}": [] for name in CRITERIA for a in ("front", "rear")}
        self.first = []
        self.max_D = []
        self.airborne = []

    def add(self, rows: pd.DataFrame) -> None:
        """Add the rows of some whole crossings."""
        if self.dtypes is None:
            self.dtypes = {c: rows[c].dtype for c in GROUP_COLUMNS}
            self.driver = [c for c in DRIVER_COLUMNS if c in rows]
        for c in GROUP_COLUMNS:
            self.order[c].update(dict.fromkeys(pd.unique(rows[c])))
        per = crossing_table(rows)
        keys = list(zip(*(per[c].tolist() for c in GROUP_COLUMNS)))
        crit = {name: per[name].to_numpy(dtype=bool) for name in CRITERIA}
        axle = {c: per[c].to_numpy(dtype=float, na_value=np.nan) for c in self.axle}
        driver = {c: per[c].to_numpy(dtype=float, na_value=np.nan) for c in self.driver}
        max_D = per["max_D_percent"].to_numpy(dtype=float)
        airborne = per["airborne_length_m"].to_numpy(dtype=float)
        for i, key in enumerate(keys):
            g = self.index.get(key)
            if g is None:
                g = self.index[key] = len(self.n)
                self.n.append(0)
                for lst in self.k.values():
                    lst.append(0)
                for lst in self.axle.values():
                    lst.append(_Running())
                self.first.append({c: float("nan") for c in self.driver})
                self.max_D.append(_Running())
                self.airborne.append(_Running())
            self.n[g] += 1
            for name, hit in crit.items():
                self.k[name][g] += int(hit[i])
            for c, v in axle.items():
                self.axle[c][g].add(v[i])
            first = self.first[g]
            for c, v in driver.items():
                if first[c] != first[c]:        # groupby first: the first non-NaN value
                    first[c] = v[i]
            self.max_D[g].add(max_D[i])
            self.airborne[g].add(airborne[i])

    def table(self, confidence=0.95) -> pd.DataFrame:
        """The aggregate table of the rows added so far (see :func:`aggregate`)."""
        index = pd.MultiIndex.from_tuples(list(self.index), names=GROUP_COLUMNS)
        out = pd.DataFrame({"n_crossings": np.array(self.n, dtype=np.int64)}, index=index)
        n = out["n_crossings"].to_numpy()
        for name in CRITERIA:
            k = np.array(self.k[name], dtype=np.int64)
            out[f"k_{name}"] = k
            out[f"p_{name}"] = k / n
            lo, hi = wilson_interval(k, n, confidence)
            out[f"p_{name}_low"] = lo
            out[f"p_{name}_high"] = hi
            for axle in ("front", "rear"):
                out[f"p_{name}_{axle}"] = [r.mean() for r in self.axle[f"{name}_{axle}"]]
        out["mean_max_D_percent"] = np.array([r.mean() for r in self.max_D], dtype=float)
        out["mean_airborne_length_m"] = np.array([r.mean() for r in self.airborne],
                                                 dtype=float)
        for c in self.driver:
            out.insert(0, c, np.array([f[c] for f in self.first], dtype=float))
        out = out.reset_index()
        # the study's own order (vehicles, roughness, obstacles as listed; speeds ascending)
        for c in GROUP_COLUMNS:
            out[c] = pd.Categorical(out[c], categories=list(self.order[c]), ordered=True)
        out = out.sort_values(["vehicle", "roughness", "obstacle", "speed_kmh"],
                              ignore_index=True)
        for c in GROUP_COLUMNS:
            out[c] = out[c].astype(self.dtypes[c])
        return out


def aggregate_markdown(table: pd.DataFrame, confidence=0.95) -> str:
    """The aggregate as a Markdown table (probabilities in %, with their interval)."""
    pct = int(round(confidence * 100))
    driver = "bump_speed_kmh" in table
    head = ["vehicle", "approach speed [km/h]" if driver else "speed [km/h]"] \
        + (["speed at the bump [km/h]"] if driver else []) + [
            "roughness", "obstacle", "n",
            f"P(field 3) [%] ({pct} % CI)", f"P(lift-off) [%] ({pct} % CI)", "mean max D [%]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def cell(r, c):
        return (f"{100 * r[f'p_{c}']:.1f} ({100 * r[f'p_{c}_low']:.1f}–"
                f"{100 * r[f'p_{c}_high']:.1f})")

    for _, r in table.iterrows():
        md = r["mean_max_D_percent"]
        lines.append("| " + " | ".join([
            markdown_cell(r["vehicle"]), f"{r['speed_kmh']:g}"] + (
            [f"{r['bump_speed_kmh']:g}"] if driver else []) + [markdown_cell(r["roughness"]),
            markdown_cell(r["obstacle"]),
            str(int(r["n_crossings"])), cell(r, "field3"), cell(r, "liftoff"),
            "" if not math.isfinite(md) else f"{md:.1f}"]) + " |")
    return "\n".join(lines) + "\n"
