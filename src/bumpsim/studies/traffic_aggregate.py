"""Traffic-level risk of a fleet study: shares of crossings meeting a criterion per vehicle class
and for the whole traffic, with 95 % intervals, per-day counts and speed-band contributions.

Estimators
----------
Stratified sampling (strata ``h`` = (vehicle class, speed band), known weights ``W_h``, ``n_h``
crossings of which ``k_h`` meet the criterion)::

    p = sum_h W_h p_h,   p_h = k_h / n_h                    (Cochran 1977, Eq. 5.1)
    var(p) = sum_h W_h^2 p_h (1 - p_h) / n_h                (Cochran 1977, Eq. 5.3 with the
                                                             plug-in S_h^2 = p_h (1 - p_h))

The 95 % interval is Wilson's score interval at the *effective* sample size
``n_eff = p (1 - p) / var(p)`` (Korn & Graubard 1998, Survey Methodology 24, without their
truncation of ``n_eff`` at ``n``, so that the variance stratification removes shows in the
interval; with one stratum it is Wilson's interval itself); when ``var(p) = 0`` (every stratum all-0 or all-1) ``n_eff`` is Kish's
``1 / sum_h W_h^2 / n_h`` (``n`` for proportional allocation). Plain sampling uses
``p = k / n`` and Wilson's interval at ``n``.

A crossing meets ``field3`` when either axle has a 40 cm segment with D > T2 (60 %), and
``liftoff`` when either axle leaves the road (as :mod:`.aggregate`).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..escaping import csv_safe_frame, markdown_cell
from .aggregate import CRITERIA, wilson_interval

__all__ = ["stratified_share", "plain_share", "crossing_flags", "traffic_table", "band_table",
           "strata_table", "StratumCounts", "as_counts", "COUNT_KEYS", "exact_sum",
           "exact_mean",
           "traffic_markdown", "write_csv_with_units", "UNITS", "ALL_TRAFFIC"]

#: Group name of the whole traffic in :func:`traffic_table`.
ALL_TRAFFIC = "all traffic"


def stratified_share(k, n, weights, confidence=0.95) -> dict:
    """Stratified estimate of a proportion and its interval.

    Parameters
    ----------
    k : array_like of int
        Crossings meeting the criterion in each stratum [-]; or an array (strata, batches)
        of them per batch (Notes).
    n : array_like of int
        Crossings run in each stratum [-], > 0; or per stratum and batch (>= 0, some > 0 in
        every stratum).
    weights : array_like of float
        Probabilities of the strata [-] (normalised to sum to 1).
    confidence : float
        Two-sided confidence level [-].

    Returns
    -------
    dict
        ``p`` (estimate [-]), ``var`` (estimated variance [-]), ``n`` (crossings [-]),
        ``n_eff`` (effective sample size [-]), ``low``, ``high`` (Wilson interval at
        ``n_eff`` [-]), ``halfwidth`` (``(high - low) / 2`` [-]) and ``variance_ratio``
        (``var`` over the plain-sampling variance ``p (1 - p) / n`` at the same ``n``, nan
        when ``p`` is 0 or 1).

    Notes
    -----
    Counts per batch are for an allocation that changes between batches with the results of
    the batches before (Neyman): then ``p_h`` is the mean over the stratum's batches of
    ``k_hb / n_hb``. Each term is unbiased given the batches before it, so ``p_h`` is
    unbiased; the pooled ``sum_b k_hb / sum_b n_hb`` is not (a batch's size depends on the
    earlier outcomes; its bias is of order ``1 / n_h``). The variance of ``p_h`` is then
    ``p_h (1 - p_h) sum_b (1 / n_hb) / B_h^2`` (``B_h`` batches): the formulas above with the
    effective ``n_h = B_h^2 / sum_b (1 / n_hb)``. With equal ``n_hb`` both forms agree.
    """
    k = np.asarray(k, dtype=float)
    n = np.asarray(n, dtype=float)
    W = np.asarray(weights, dtype=float)
    if k.shape != n.shape or k.ndim not in (1, 2):
        raise ValueError("k and n must have one shape: (strata,) or (strata, batches)")
    if np.any(k < 0) or np.any(k > n) or np.any(W < 0) or W.sum() <= 0 or \
            np.any(n.sum(axis=-1) <= 0) or (k.ndim == 1 and np.any(n <= 0)):
        raise ValueError("need 0 <= k <= n, n > 0 and weights >= 0 in every stratum")
    W = W / W.sum()
    n_tot = float(n.sum())
    if k.ndim == 2:                          # per batch: the mean of the batch estimates
        run = n > 0
        safe = np.where(run, n, 1.0)
        n_b = run.sum(axis=1)
        ph = np.where(run, k / safe, 0.0).sum(axis=1) / n_b
        n = n_b ** 2 / np.where(run, 1.0 / safe, 0.0).sum(axis=1)      # effective n_h
    else:
        ph = k / n
    p = float(np.sum(W * ph))
    p = min(max(p, 0.0), 1.0)
    var = float(np.sum(W ** 2 * ph * (1.0 - ph) / n))                          # Cochran 5.3
    if var > 0:
        n_eff = p * (1.0 - p) / var
    else:
        n_eff = 1.0 / float(np.sum(W ** 2 / n))                                # Kish 1965
    low, high = wilson_interval(p * n_eff, n_eff, confidence)
    plain = p * (1.0 - p) / n_tot
    return {"p": p, "var": var, "n": int(n_tot), "n_eff": n_eff, "low": low, "high": high,
            "halfwidth": 0.5 * (high - low),
            "variance_ratio": var / plain if plain > 0 else float("nan")}


def plain_share(k, n, confidence=0.95) -> dict:
    """Plain (simple random sampling) estimate ``k / n`` with Wilson's interval; the keys of
    :func:`stratified_share` (``variance_ratio`` is 1)."""
    k, n = int(k), int(n)
    if n <= 0 or not 0 <= k <= n:
        raise ValueError("need 0 <= k <= n and n > 0")
    p = k / n
    low, high = wilson_interval(k, n, confidence)
    return {"p": p, "var": p * (1 - p) / n, "n": n, "n_eff": float(n), "low": low,
            "high": high, "halfwidth": 0.5 * (high - low), "variance_ratio": 1.0}


def crossing_flags(rows: pd.DataFrame) -> pd.DataFrame:
    """One line per crossing of a fleet study: its keys and the criteria met by either axle."""
    keys = ["crossing", "batch", "vehicle", "speed_band", "speed_kmh", "roughness", "obstacle"]
    out = rows[keys].drop_duplicates("crossing").set_index("crossing")
    for name, test in CRITERIA.items():
        out[name] = rows.assign(_hit=test(rows)).groupby("crossing")["_hit"].any()
    return out.reset_index()


# ----------------------------------------------------------------------------- count tables
#: Key columns of a count table (:class:`StratumCounts`): one line per
#: (scenario, batch, vehicle class, speed band) with crossings.
COUNT_KEYS = ["roughness", "obstacle", "batch", "vehicle", "speed_band"]
#: Binary exponent of the fixed point of :func:`exact_sum` (2**-1074: the smallest
#: subnormal double, so that every finite double is an integer multiple of it).
_FIXED = 1074


def exact_sum(values) -> int:
    """The exact sum of finite floats, as an integer multiple of ``2**-1074``.

    Sums of these integers are exact whatever the order or grouping of the terms, so a mean
    built from them (:func:`exact_mean`) does not depend on how the crossings were split into
    chunks or batches.
    """
    total = 0
    for v in values:
        num, den = float(v).as_integer_ratio()         # den = 2**e, e <= 1074
        total += num << (_FIXED + 1 - den.bit_length())
    return total


def exact_mean(total: int, n: int) -> float:
    """``total * 2**-1074 / n`` correctly rounded (nan for ``n = 0``), ``total`` from
    :func:`exact_sum`."""
    return total / (int(n) << _FIXED) if n else float("nan")


class StratumCounts:
    """What the traffic estimators need of a fleet study's crossings, in a table whose size
    depends on the numbers of scenarios, batches and strata, not on the crossings.

    One line per (``roughness, obstacle, batch, vehicle, speed_band``) with crossings:
    ``n`` (crossings [-]), per criterion ``c`` of :data:`CRITERIA` the crossings meeting it
    on either axle (as :func:`crossing_flags` says) [-], and ``speed_sum``, the exact sum of
    their speeds, an integer in units of ``2**-1074`` km/h (:func:`exact_sum`; the mean speeds
    of the band and strata tables).
    Lines keep the order in which their keys first appear (scenarios in study order).

    Build it from rows (:meth:`from_rows`, e.g. one batch of chunk files at a time) and add
    tables with :meth:`concat`; the tables of :func:`traffic_table`, :func:`band_table` and
    :func:`strata_table` computed from it are those of the rows themselves.
    """

    def __init__(self, table: pd.DataFrame):
        self.table = table

    @classmethod
    def empty(cls) -> "StratumCounts":
        cols = {k: pd.Series(dtype=object if k in ("roughness", "obstacle", "vehicle")
                             else np.int64) for k in COUNT_KEYS + ["n", *CRITERIA]}
        return cls(pd.DataFrame({**cols, "speed_sum": pd.Series(dtype=object)}))

    @classmethod
    def from_rows(cls, rows: pd.DataFrame) -> "StratumCounts":
        """The counts of the crossings of ``rows`` (one row per crossing and tyre; every
        crossing's rows together in one call)."""
        if not len(rows):
            return cls.empty()
        per = crossing_flags(rows)
        g = per.groupby(COUNT_KEYS, sort=False)
        table = g.size().rename("n").to_frame()
        for c in CRITERIA:
            table[c] = g[c].sum().astype(np.int64)
        table["speed_sum"] = g["speed_kmh"].agg(exact_sum).astype(object)
        return cls(table.reset_index())

    @classmethod
    def concat(cls, parts) -> "StratumCounts":
        """One table of the crossings of all ``parts`` (each crossing in one part only)."""
        tables = [p.table for p in parts if len(p.table)]
        if not tables:
            return cls.empty()
        both = pd.concat(tables, ignore_index=True)
        g = both.groupby(COUNT_KEYS, sort=False)
        table = g[["n", *CRITERIA]].sum()
        table["speed_sum"] = g["speed_sum"].agg(lambda s: sum(s.tolist())).astype(object)
        return cls(table.reset_index())

    def __add__(self, other: "StratumCounts") -> "StratumCounts":
        return StratumCounts.concat([self, other])

    def __len__(self) -> int:
        return len(self.table)

    def select(self, roughness, obstacle, batches=None) -> "StratumCounts":
        """The lines of one scenario (and of batches ``0 .. batches - 1``)."""
        t = self.table
        keep = (t["roughness"] == roughness) & (t["obstacle"] == obstacle)
        if batches is not None:
            keep &= t["batch"] < batches
        return StratumCounts(t[keep].reset_index(drop=True))


def as_counts(data) -> StratumCounts:
    """``data`` itself if a :class:`StratumCounts`, else the counts of its rows."""
    return data if isinstance(data, StratumCounts) else StratumCounts.from_rows(data)


def _scenarios(t):
    return list(dict.fromkeys(zip(t["roughness"], t["obstacle"])))


def _speed_mean(t) -> float:
    """Mean speed [km/h] of the crossings of count lines ``t``."""
    return exact_mean(sum(t["speed_sum"].tolist()), int(t["n"].sum()))


def _stratum_kn(sub, crit, batches):
    """``(k, n)`` of the count lines ``sub`` of one stratum: totals, or with ``batches`` (a
    list of batch numbers; an allocation that changes between batches) arrays over them."""
    if batches is None:
        return int(sub[crit].sum()), int(sub["n"].sum())
    g = sub.groupby("batch")
    return (g[crit].sum().reindex(batches, fill_value=0).to_numpy(),
            g["n"].sum().reindex(batches, fill_value=0).to_numpy())


def _batches(t, fleet):
    """The batch numbers of the count lines ``t`` when the fleet's allocation changes between
    batches (the estimator then works per batch, :func:`stratified_share`), else None."""
    if fleet.mc.stratified and fleet.mc.allocation != "proportional":
        return sorted(set(t.loc[t["n"] > 0, "batch"].tolist()))
    return None


def _estimate(sc, fleet, crit, classes, confidence):
    """Share of ``crit`` among the crossings of ``classes`` (indices) in the count lines
    ``sc`` of one scenario, by the fleet's design."""
    names = [fleet.classes[i].name for i in classes]
    sub = sc[sc["vehicle"].isin(names)]
    if not fleet.mc.stratified:
        return plain_share(int(sub[crit].sum()), int(sub["n"].sum()), confidence)
    batches = _batches(sub, fleet)
    k, n, w = [], [], []
    groups = dict(iter(sub.groupby(["vehicle", "speed_band"])))
    for iv in classes:
        c = fleet.classes[iv]
        e = fleet.band_edges(iv)
        for ih in range(fleet.bands.n):
            wt = c.share * (e[ih + 1] - e[ih])
            if wt <= 0:
                continue
            if (c.name, ih) not in groups:
                raise ValueError(f"stratum ({c.name}, band {ih}) has no crossing")
            s, m = _stratum_kn(groups[(c.name, ih)], crit, batches)
            k.append(s)
            n.append(m)
            w.append(wt)
    return stratified_share(k, n, w, confidence)


def traffic_table(rows, fleet, confidence=0.95) -> pd.DataFrame:
    """Shares of crossings in field 3 and with lift-off, per vehicle class and for the whole
    traffic, per (roughness, obstacle) scenario.

    Parameters
    ----------
    rows : pandas.DataFrame or StratumCounts
        The rows of a fleet study (one per crossing and axle), or their counts.
    fleet : Fleet
        The study's fleet (weights of the strata).
    confidence : float
        Confidence level of the intervals [-].

    Returns
    -------
    pandas.DataFrame
        ``roughness, obstacle, group`` (a vehicle name or ``all traffic``), ``share``
        (fraction of the vehicles [-]), ``n_crossings``, then per criterion ``c``:
        ``p_c, p_c_low, p_c_high, halfwidth_c`` [-], ``variance_ratio_c`` [-] and, with a
        traffic volume, ``c_per_day, c_per_day_low, c_per_day_high`` [1/day].
    """
    t = as_counts(rows).table
    groups = [(ALL_TRAFFIC, list(range(len(fleet.classes))), 1.0)]
    groups += [(c.name, [i], c.share) for i, c in enumerate(fleet.classes)]
    out = []
    for rough, obst in _scenarios(t):
        sc = t[(t["roughness"] == rough) & (t["obstacle"] == obst)]
        for name, members, share in groups:
            line = {"roughness": rough, "obstacle": obst, "group": name, "share": share,
                    "n_crossings": int(sc.loc[sc["vehicle"].isin(
                        [fleet.classes[i].name for i in members]), "n"].sum())}
            for crit in CRITERIA:
                est = _estimate(sc, fleet, crit, members, confidence)
                line.update({f"p_{crit}": est["p"], f"p_{crit}_low": est["low"],
                             f"p_{crit}_high": est["high"],
                             f"halfwidth_{crit}": est["halfwidth"],
                             f"variance_ratio_{crit}": est["variance_ratio"]})
                if fleet.vehicles_per_day is not None:
                    q = fleet.vehicles_per_day * share
                    line.update({f"{crit}_per_day": q * est["p"],
                                 f"{crit}_per_day_low": q * est["low"],
                                 f"{crit}_per_day_high": q * est["high"]})
            out.append(line)
    return pd.DataFrame(out)


def band_table(rows, fleet, confidence=0.95) -> pd.DataFrame:
    """Contribution of each speed band to the traffic's risk, per (roughness, obstacle).

    For band ``h``: its share of the traffic ``W_h = sum_v share_v P_v(band h)``, the share of
    its crossings meeting each criterion (over all classes, with interval), and its
    contribution ``sum_v W_vh p_vh / p``: the fraction of the traffic's crossings meeting the
    criterion that happen in this band (plain sampling: ``k_h / k``).

    Parameters
    ----------
    rows : pandas.DataFrame or StratumCounts
        The rows of a fleet study, or their counts.
    fleet : Fleet
    confidence : float
        Confidence level of the intervals [-].

    Returns
    -------
    pandas.DataFrame
        ``roughness, obstacle, band, band_label, traffic_share`` [-], ``n_crossings``,
        ``mean_speed_kmh`` [km/h] (of the crossings run), and per criterion ``c``:
        ``p_c, p_c_low, p_c_high`` [-], ``contribution_c`` [-] (nan when no crossing meets
        it), and with a volume ``c_per_day`` [1/day].
    """
    t = as_counts(rows).table
    labels = fleet.bands.labels()
    out = []
    for rough, obst in _scenarios(t):
        sc = t[(t["roughness"] == rough) & (t["obstacle"] == obst)]
        n_sc = int(sc["n"].sum())
        w_vh = np.array([[c.share * (fleet.band_edges(iv)[ih + 1] - fleet.band_edges(iv)[ih])
                          for ih in range(fleet.bands.n)]
                         for iv, c in enumerate(fleet.classes)])
        totals = {}
        for crit in CRITERIA:
            totals[crit] = _estimate(sc, fleet, crit, list(range(len(fleet.classes))),
                                     confidence)["p"]
        for ih in range(fleet.bands.n):
            band = sc[sc["speed_band"] == ih]
            n_band = int(band["n"].sum())
            W_h = float(w_vh[:, ih].sum())
            line = {"roughness": rough, "obstacle": obst, "band": ih, "band_label": labels[ih],
                    "traffic_share": W_h, "n_crossings": n_band,
                    "mean_speed_kmh": _speed_mean(band)}
            for crit in CRITERIA:
                if fleet.mc.stratified and W_h > 0:
                    k, n, w = [], [], []
                    batches = _batches(sc, fleet)
                    for iv, c in enumerate(fleet.classes):
                        if w_vh[iv, ih] > 0:
                            s, m = _stratum_kn(band[band["vehicle"] == c.name], crit, batches)
                            k.append(s)
                            n.append(m)
                            w.append(w_vh[iv, ih])
                    est = stratified_share(k, n, w, confidence)
                    contrib_abs = W_h * est["p"]
                elif n_band:
                    k_band = int(band[crit].sum())
                    est = plain_share(k_band, n_band, confidence)
                    k_all = int(sc[crit].sum())
                    contrib_abs = (k_band / n_sc) if k_all else 0.0
                else:
                    est = {"p": float("nan"), "low": float("nan"), "high": float("nan")}
                    contrib_abs = 0.0
                tot = totals[crit]
                line.update({f"p_{crit}": est["p"], f"p_{crit}_low": est["low"],
                             f"p_{crit}_high": est["high"],
                             f"contribution_{crit}": contrib_abs / tot if tot > 0
                             else float("nan")})
                if fleet.vehicles_per_day is not None:
                    line[f"{crit}_per_day"] = fleet.vehicles_per_day * contrib_abs
            out.append(line)
    return pd.DataFrame(out)


def strata_table(rows, fleet, confidence=0.95) -> pd.DataFrame:
    """Every (vehicle class, speed band) of every scenario: its weight, the crossings run and
    the share of them meeting each criterion with Wilson's interval.

    Parameters
    ----------
    rows : pandas.DataFrame or StratumCounts
        The rows of a fleet study, or their counts.
    fleet : Fleet
    confidence : float
        Confidence level of the intervals [-].

    Returns
    -------
    pandas.DataFrame
        ``roughness, obstacle, group`` (vehicle), ``band, band_label``, ``weight`` (share of
        the traffic in this class and band [-]), ``n_crossings``, ``mean_speed_kmh`` [km/h] and
        per criterion ``c``: ``k_c``, ``p_c, p_c_low, p_c_high`` [-].
    """
    t = as_counts(rows).table
    labels = fleet.bands.labels()
    out = []
    for rough, obst in _scenarios(t):
        sc = t[(t["roughness"] == rough) & (t["obstacle"] == obst)]
        for iv, c in enumerate(fleet.classes):
            e = fleet.band_edges(iv)
            for ih in range(fleet.bands.n):
                sub = sc[(sc["vehicle"] == c.name) & (sc["speed_band"] == ih)]
                n = int(sub["n"].sum())
                line = {"roughness": rough, "obstacle": obst, "group": c.name, "band": ih,
                        "band_label": labels[ih], "weight": c.share * (e[ih + 1] - e[ih]),
                        "n_crossings": n, "mean_speed_kmh": _speed_mean(sub)}
                for crit in CRITERIA:
                    k = int(sub[crit].sum())
                    est = plain_share(k, n, confidence) if n else \
                        {"p": float("nan"), "low": float("nan"), "high": float("nan")}
                    line.update({f"k_{crit}": k, f"p_{crit}": est["p"],
                                 f"p_{crit}_low": est["low"], f"p_{crit}_high": est["high"]})
                out.append(line)
    return pd.DataFrame(out)


#: Units of the columns of the traffic and band tables (CSV headers carry them).
UNITS = {"share": "-", "traffic_share": "-", "n_crossings": "-", "mean_speed_kmh": "km/h",
         "band": "-", "weight": "-"}
for _c in CRITERIA:
    for _s in ("", "_low", "_high"):
        UNITS[f"p_{_c}{_s}"] = "-"
        UNITS[f"{_c}_per_day{_s}"] = "1/day"
    UNITS[f"halfwidth_{_c}"] = "-"
    UNITS[f"k_{_c}"] = "-"
    UNITS[f"variance_ratio_{_c}"] = "-"
    UNITS[f"contribution_{_c}"] = "-"


def write_csv_with_units(table: pd.DataFrame, path) -> None:
    """Write a table as CSV with the unit in each numeric header (``p_field3 [-]``); empty
    cells for undefined values (nothing non-finite is written); text cells escaped
    (:func:`bumpsim.escaping.csv_safe_frame`: no cell starts a spreadsheet formula)."""
    out = csv_safe_frame(table).rename(columns={c: f"{c} [{UNITS[c]}]" for c in table.columns
                                                if c in UNITS})
    out.to_csv(path, index=False, float_format="%.6g", na_rep="")


def _pct(x):
    return "–" if not math.isfinite(x) else f"{100 * x:.2f}"


def traffic_markdown(traffic: pd.DataFrame, bands: pd.DataFrame, fleet, status: str = "",
                     confidence=0.95) -> str:
    """The traffic and band tables as Markdown (percentages, with their intervals)."""
    pct = int(round(confidence * 100))
    lines = []
    if status:
        lines += [status, ""]
    day = fleet.vehicles_per_day is not None
    for (rough, obst), t in traffic.groupby(["roughness", "obstacle"], sort=False):
        lines += [f"## Roughness {markdown_cell(rough)}, obstacle {markdown_cell(obst)}", ""]
        head = ["group", "share of vehicles [%]", "crossings",
                f"field 3 [%] ({pct} % CI)", f"lift-off [%] ({pct} % CI)"]
        if day:
            head += ["field 3 per day", "lift-off per day"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for _, r in t.iterrows():
            cells = [markdown_cell(r["group"]), f"{100 * r['share']:.1f}",
                     str(int(r["n_crossings"]))]
            for c in CRITERIA:
                cells.append(f"{_pct(r[f'p_{c}'])} ({_pct(r[f'p_{c}_low'])}–"
                             f"{_pct(r[f'p_{c}_high'])})")
            if day:
                for c in CRITERIA:
                    cells.append(f"{r[f'{c}_per_day']:.1f} ({r[f'{c}_per_day_low']:.1f}–"
                                 f"{r[f'{c}_per_day_high']:.1f})")
            lines.append("| " + " | ".join(cells) + " |")
        b = bands[(bands["roughness"] == rough) & (bands["obstacle"] == obst)]
        lines += ["", "Speed bands (quantiles of each class's speed distribution)"
                  if fleet.bands.kind == "quantiles" else "Speed bands", ""]
        head = ["band", "share of traffic [%]", "crossings", "mean speed [km/h]",
                f"field 3 in band [%] ({pct} % CI)", "share of all field-3 crossings [%]",
                "share of all lift-offs [%]"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for _, r in b.iterrows():
            ms = r["mean_speed_kmh"]
            lines.append("| " + " | ".join([
                markdown_cell(r["band_label"]), f"{100 * r['traffic_share']:.1f}",
                str(int(r["n_crossings"])), "–" if not math.isfinite(ms) else f"{ms:.1f}",
                f"{_pct(r['p_field3'])} ({_pct(r['p_field3_low'])}–{_pct(r['p_field3_high'])})",
                _pct(r["contribution_field3"]), _pct(r["contribution_liftoff"])]) + " |")
        lines.append("")
    return "\n".join(lines) + "\n"
