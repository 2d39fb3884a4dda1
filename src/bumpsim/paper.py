"""The paper's numerical study, regenerated: cases, runs, tables, spread and the claims checked.

The source study ("Analysis of the effects of speed bumps on vehicle vertical path", sections 5-7,
figures 5-12) runs the passenger car and the heavy truck of Table 1 at 35, 60 and 100 km/h over
its trapezoidal bump (1.20 m long, 0.40 m flat top, 7 cm high, first section at x = 100 m) on
200 m roads of two roughness levels, "very good" and "average" principal road (Dodds & Robson,
SPEC 7). This module

* builds the case grid (:func:`case_grid`) and the roads (:func:`paper_road`),
* runs every case on ``N`` road realisations (common random numbers: realisation ``k`` is the
  same road, seed ``seed + k``, for every vehicle and speed; the two roughness levels share the
  seed too, so the "average" road of realisation ``k`` is the "very good" one scaled by
  ``sqrt(10)``),
* reduces each crossing to one row per axle (:func:`axle_metrics`) and one row per D(%) segment
  (:func:`segment_metrics`),
* tabulates the single realisation (:func:`results_table`), the spread over realisations
  (:func:`spread_table`), the cross-tabulation of the D(%) field against lift-off
  (:func:`field_crosstab`) and evaluates each claim of the paper (:func:`evaluate_claims`),
* and writes everything into a folder (:func:`run_study`), which is ``bumpsim paper``.

Everything is SI inside ([m], [s], [N]); speeds are named in km/h only in case names and tables,
as the paper does.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import InputError

__all__ = ["VEHICLES", "SPEEDS_KMH", "ROUGHNESS", "ROAD_LENGTH", "ROAD_DX", "OBSTACLE",
           "OBSTACLE_AT", "SEGMENT_LENGTH", "COVERED_LENGTH", "THRESHOLDS", "ROUGH_WINDOW",
           "Case", "case_grid", "paper_road", "road_filename", "axle_metrics",
           "segment_metrics", "results_table", "spread_table", "field_crosstab",
           "evaluate_claims", "markdown_table", "run_study", "StudyResult", "RESULT_COLUMNS",
           "SPREAD_COLUMNS", "SEGMENT_COLUMNS"]

#: Vehicles of the study (paper Table 1).
VEHICLES = ("passenger-car", "heavy-truck")
#: Speeds of the study [km/h] (paper section 7).
SPEEDS_KMH = (35.0, 60.0, 100.0)
#: Roughness levels (paper section 5: G(Omega0) = 5e-6/4pi and 50e-6/4pi, SPEC 7).
ROUGHNESS = ("very-good-principal", "average-principal")
#: Road length [m] and roughness sample spacing [m].
ROAD_LENGTH = 200.0
ROAD_DX = 0.05
#: The paper's obstacle (trapezoid 1.20 m / 0.40 m / 0.07 m) and its first section x_b [m].
OBSTACLE = "paper"
OBSTACLE_AT = 100.0
#: D(%) segment length dL [m], road covered after x_b [m], field thresholds [%] (paper 6.1).
SEGMENT_LENGTH = 0.40
COVERED_LENGTH = 6.0   # = metrics.deficit_window(OBSTACLE_AT, 1.20).covered_length (tested)
THRESHOLDS = (20.0, 60.0)
#: Front-axle positions [m] between which both axles run on roughness alone (no bump yet):
#: the "rough section" over which force irregularity is measured.
ROUGH_WINDOW = (25.0, 95.0)

_CASE_COLUMNS = ["case", "vehicle", "speed_kmh", "roughness", "seed"]
#: Columns of the per-case, per-axle table (results.csv).
RESULT_COLUMNS = _CASE_COLUMNS + [
    "axle", "static_load_N", "max_D_percent", "n_field1", "n_field2", "n_field3",
    "n_liftoffs", "n_liftoffs_bump", "airborne_length_m", "airborne_length_bump_m",
    "min_force_N", "max_force_N", "dlc_rough", "dlc_bump", "tyre_rms_rough_m"]
#: Columns of the per-segment table (segments.csv).
SEGMENT_COLUMNS = _CASE_COLUMNS + ["axle", "segment", "x_start_m", "x_end_m", "D_percent",
                                   "field", "airborne_m", "left_road"]
#: Columns of the spread table (spread.csv).
SPREAD_COLUMNS = ["case", "vehicle", "speed_kmh", "roughness", "axle", "n_realisations",
                  "max_D_single", "max_D_median", "max_D_p05", "max_D_p95",
                  "n_liftoffs_single", "n_liftoffs_median", "n_liftoffs_p05",
                  "n_liftoffs_p95"]

_AXLES = ("front", "rear")


# ----------------------------------------------------------------------------- the case grid
@dataclass(frozen=True)
class Case:
    """One case of the study: a vehicle preset, a speed and a roughness level.

    Attributes
    ----------
    vehicle : str
        Preset name (``passenger-car`` or ``heavy-truck``).
    speed_kmh : float
        Forward speed [km/h], as the paper states it.
    roughness : str
        Roughness level name (SPEC 7).
    """

    vehicle: str
    speed_kmh: float
    roughness: str

    @property
    def speed(self) -> float:
        """Forward speed [m/s]."""
        return self.speed_kmh / 3.6

    @property
    def name(self) -> str:
        """Folder name ``<vehicle>_<speed>kmh_<roughness>``."""
        return f"{self.vehicle}_{self.speed_kmh:g}kmh_{self.roughness}"


def case_grid(vehicles=VEHICLES, speeds_kmh=SPEEDS_KMH, roughness=ROUGHNESS) -> list:
    """The study's cases, vehicle x speed x roughness (paper section 7: 2 x 3 x 2 = 12).

    Parameters
    ----------
    vehicles : sequence of str
        Preset names.
    speeds_kmh : sequence of float
        Speeds [km/h], each finite and > 0.
    roughness : sequence of str
        Roughness level names.

    Returns
    -------
    list of Case
    """
    from .vehicles import vehicle_preset
    from .road import spectrum

    for v in vehicles:
        vehicle_preset(v)                       # raises InputError for an unknown preset
    for r in roughness:
        spectrum(r)
    out = []
    for v in vehicles:
        for s in speeds_kmh:
            s = float(s)
            if not (math.isfinite(s) and s > 0):
                raise InputError(f"speed must be finite and > 0 [km/h], got {s!r}")
            for r in roughness:
                out.append(Case(v, s, r))
    return out


def paper_road(roughness: str, seed: int):
    """The paper's road: 200 m of roughness (dx 5 cm) plus the trapezoid at x_b = 100 m.

    Parameters
    ----------
    roughness : str
        Roughness level (``very-good-principal`` or ``average-principal``).
    seed : int
        Seed of the realisation.

    Returns
    -------
    Profile
    """
    from .road import Profile, default_road
    road = default_road(roughness, seed=seed, length=ROAD_LENGTH, dx=ROAD_DX, obstacle=OBSTACLE,
                        obstacle_at=OBSTACLE_AT)
    # Merging the obstacle's corners into the sample grid can leave two samples a round-off
    # apart (100.8 and 100.8 + 1.4e-14 m); such a pair cannot be written to a CSV file of
    # strictly increasing x_m, so the later one is dropped (the shape changes by < 1e-12 m).
    keep = np.concatenate(([True], np.diff(road.x) > 1e-9))
    if keep.all():
        return road
    return Profile(road.x[keep], road.z[keep], road.name, road.obstacles)


def road_filename(roughness: str, seed: int) -> str:
    """File name of a road realisation: ``<roughness>_seed<k>.csv``."""
    return f"{roughness}_seed{seed}.csv"


# ----------------------------------------------------------------------------- one crossing
def _airborne_overlap(liftoffs, axle, a, b) -> float:
    """Length [m] of ``[a, b]`` over which ``axle``'s tyre was airborne."""
    lo = liftoffs[liftoffs.axle == axle]
    if lo.empty:
        return 0.0
    ov = np.minimum(lo.x_end_m.to_numpy(), b) - np.maximum(lo.x_start_m.to_numpy(), a)
    return float(np.clip(ov, 0.0, None).sum())


def segment_metrics(result, x_b=OBSTACLE_AT, deficit=None, *,
                    covered_length=COVERED_LENGTH) -> pd.DataFrame:
    """One row per D(%) segment and axle: D(%), field and the airborne length inside it.

    Parameters
    ----------
    result : CrossingResult
    x_b : float
        Obstacle start [m] (paper section 6.1).
    deficit : pandas.DataFrame, optional
        ``result.deficit(x_b)`` if already computed.
    covered_length : float
        Road assessed after ``x_b`` [m] (default the paper's 6 m, the window rule of
        :func:`bumpsim.metrics.deficit_window` for its 1.20 m trapezoid).

    Returns
    -------
    pandas.DataFrame
        Columns ``axle, segment, x_start_m, x_end_m, D_percent, field, airborne_m, left_road``;
        ``airborne_m`` [m] is the part of the segment travelled with the tyre off the road,
        ``left_road`` whether it is > 0.
    """
    d = result.deficit(x_b, segment_length=SEGMENT_LENGTH, covered_length=covered_length,
                       thresholds=THRESHOLDS) if deficit is None else deficit
    lo = result.liftoffs
    rows = []
    for axle in _AXLES:
        da = d[d.axle == axle]
        for j, r in enumerate(da.itertuples()):
            air = _airborne_overlap(lo, axle, r.x_start_m, r.x_end_m)
            rows.append((axle, j + 1, r.x_start_m, r.x_end_m, float(r.D_percent), int(r.field),
                         air, air > 0.0))
    return pd.DataFrame(rows, columns=["axle", "segment", "x_start_m", "x_end_m", "D_percent",
                                       "field", "airborne_m", "left_road"])


def axle_metrics(result, x_b=OBSTACLE_AT, segments=None, *,
                 covered_length=COVERED_LENGTH) -> pd.DataFrame:
    """One row per axle of the indicators of the results table (paper sections 6-7).

    Parameters
    ----------
    result : CrossingResult
    x_b : float
        Obstacle start [m].
    segments : pandas.DataFrame, optional
        :func:`segment_metrics` of the result, if already computed.

    Returns
    -------
    pandas.DataFrame
        Columns: ``axle``; ``static_load_N`` [N]; ``max_D_percent`` [%] and ``n_field1..3``
        (segment counts per risk field over the ``COVERED_LENGTH`` after ``x_b``);
        ``n_liftoffs`` (whole run, as in summary.json) and ``n_liftoffs_bump`` (those starting
        on ``[x_b, x_b + covered_length]``); ``airborne_length_m`` and ``airborne_length_bump_m``
        [m]; ``min_force_N``, ``max_force_N`` [N] (whole run); ``dlc_rough`` [-], the dynamic
        load coefficient ``std(Fc)/Fst`` while the front axle is in :data:`ROUGH_WINDOW` (both
        axles on roughness alone); ``dlc_bump`` [-], the same over ``[x_b, x_b + covered_length]``
        of the axle's own path; ``tyre_rms_rough_m`` [m], RMS of the wheel displacement about the
        road ``z - Z`` (the disturbance of the tyre trajectory) on the rough section.
    """
    seg = segment_metrics(result, x_b, covered_length=covered_length) \
        if segments is None else segments
    lo = result.liftoffs
    grid = ~result.is_switch                     # the regular time grid (equal weights)
    xf = result.x_axles[:, 0]
    rough = grid & (xf >= ROUGH_WINDOW[0]) & (xf <= ROUGH_WINDOW[1])
    rows = []
    for i, axle in enumerate(_AXLES):
        Fst = result.static_loads[i]
        F = result.forces[:, i]
        x = result.x_axles[:, i]
        s = seg[seg.axle == axle]
        la = lo[lo.axle == axle]
        bump = grid & (x >= x_b) & (x <= x_b + covered_length)
        in_bump = (la.x_start_m >= x_b) & (la.x_start_m <= x_b + covered_length)
        rel = result.q[:, 2 + i] - result.road[:, i]
        rows.append({
            "axle": axle, "static_load_N": Fst,
            "max_D_percent": float(s.D_percent.max()) if len(s) else float("nan"),
            "n_field1": int((s.field == 1).sum()), "n_field2": int((s.field == 2).sum()),
            "n_field3": int((s.field == 3).sum()),
            "n_liftoffs": int(len(la)), "n_liftoffs_bump": int(in_bump.sum()),
            "airborne_length_m": float(la.length_m.sum()),
            "airborne_length_bump_m": _airborne_overlap(lo, axle, x_b, x_b + covered_length),
            "min_force_N": float(F.min()), "max_force_N": float(F.max()),
            "dlc_rough": float(np.std(F[rough]) / Fst) if rough.any() else float("nan"),
            "dlc_bump": float(np.std(F[bump]) / Fst) if bump.any() else float("nan"),
            "tyre_rms_rough_m": (float(np.std(rel[rough])) if rough.any() else float("nan")),
        })
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------- tables
def results_table(axle_rows: pd.DataFrame, seed: int) -> pd.DataFrame:
    """The results table of one realisation (``seed``): one row per case and axle."""
    t = axle_rows[axle_rows.seed == seed]
    return t[RESULT_COLUMNS].reset_index(drop=True)


def spread_table(axle_rows: pd.DataFrame, seed: int) -> pd.DataFrame:
    """Spread over the realisations of max D(%) and of the lift-off count, per case and axle.

    Median and the 5-95 % band (numpy's linear percentile interpolation) beside the value of
    the single realisation ``seed``.
    """
    rows = []
    keys = ["case", "vehicle", "speed_kmh", "roughness", "axle"]
    for key, g in axle_rows.groupby(keys, sort=False):
        single = g[g.seed == seed]
        d = g.max_D_percent.to_numpy(float)
        n = g.n_liftoffs.to_numpy(float)
        rows.append(dict(zip(keys, key)) | {
            "n_realisations": int(len(g)),
            "max_D_single": float(single.max_D_percent.iloc[0]) if len(single) else np.nan,
            "max_D_median": float(np.median(d)), "max_D_p05": float(np.percentile(d, 5)),
            "max_D_p95": float(np.percentile(d, 95)),
            "n_liftoffs_single": int(single.n_liftoffs.iloc[0]) if len(single) else -1,
            "n_liftoffs_median": float(np.median(n)), "n_liftoffs_p05": float(np.percentile(n, 5)),
            "n_liftoffs_p95": float(np.percentile(n, 95))})
    return pd.DataFrame(rows, columns=SPREAD_COLUMNS)


def field_crosstab(segments: pd.DataFrame) -> pd.DataFrame:
    """Counts of segments by D(%) risk field (rows 1, 2, 3) and by whether the tyre left the road.

    Columns ``stayed_on_road``, ``left_road``, ``total``; every field appears, even if empty.
    """
    ct = pd.crosstab(segments.field, segments.left_road).reindex(index=[1, 2, 3],
                                                                 columns=[False, True],
                                                                 fill_value=0)
    ct = ct.fillna(0).astype(int)
    ct.columns = ["stayed_on_road", "left_road"]
    ct["total"] = ct.sum(axis=1)
    ct.index.name = "field"
    return ct


def _verdict(fraction, confirmed=0.95, partly=0.5) -> str:
    if not np.isfinite(fraction):
        return "not tested"
    if fraction >= confirmed:
        return "confirmed"
    if fraction >= partly:
        return "partly confirmed"
    return "not confirmed"


def _paired(rows, vary, a, b, metric, strict=True):
    """Compare ``metric`` between ``vary == a`` and ``vary == b`` with everything else equal.

    Returns (number of pairs, fraction where a > b (or >= if not strict), median ratio a/b).
    """
    keys = [k for k in ("vehicle", "speed_kmh", "roughness", "seed", "axle") if k != vary]
    A = rows[rows[vary] == a].set_index(keys)[metric]
    B = rows[rows[vary] == b].set_index(keys)[metric]
    A, B = A.align(B, join="inner")
    if A.empty:
        return 0, float("nan"), float("nan")
    wins = (A > B) if strict else (A >= B)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = (A / B).replace([np.inf, -np.inf], np.nan)
    return int(A.size), float(wins.mean()), float(np.nanmedian(ratio)) if ratio.notna().any() \
        else float("nan")


def _pct(fraction, spec=".0%") -> str:
    """A fraction in words for the evidence: ``"83%"``, or ``"an undefined share"``."""
    return format(fraction, spec) if np.isfinite(fraction) else "an undefined share"


def _times(ratio) -> str:
    """A median ratio for the evidence: ``"1.23"``, or ``"undefined"`` (no finite ratio, e.g.
    every value of the second member zero)."""
    return f"{ratio:.2f}" if np.isfinite(ratio) else "undefined"


def _not_tested(claim, source, reason) -> dict:
    """A claim the runs cannot test, the reason in words."""
    return {"claim": claim, "source": source, "verdict": "not tested", "numbers": {},
            "evidence": reason}


def _json_numbers(claim) -> dict:
    """``claim`` with every non-finite number replaced by None (JSON null): an undefined
    share or ratio, whose reason the evidence states."""
    def clean(v):
        if isinstance(v, (float, np.floating)):
            return float(v) if np.isfinite(v) else None
        if isinstance(v, np.integer):
            return int(v)
        return v
    return {**claim, "numbers": {k: clean(v) for k, v in claim["numbers"].items()}}


def _combine(verdicts) -> str:
    if all(v == "confirmed" for v in verdicts):
        return "confirmed"
    if all(v == "not confirmed" for v in verdicts):
        return "not confirmed"
    if all(v == "not tested" for v in verdicts):
        return "not tested"
    return "partly confirmed"


def evaluate_claims(axle_rows: pd.DataFrame, segments: pd.DataFrame) -> list:
    """Evaluate each claim of the paper on the runs, with the numbers behind the verdict.

    Paired comparisons use common random numbers: the same road realisation, speed and axle.
    A comparison is "confirmed" when the claimed ordering holds in at least 95 % of the pairs,
    "partly confirmed" from 50 %, "not confirmed" below; a statement about every segment
    ("D stays under 20 %", "the tyre leaves the road") is confirmed from 99 %, partly from 80 %.

    Returns
    -------
    list of dict
        ``claim``, ``source`` (paper section/figures), ``verdict``, ``evidence`` (a sentence with
        the numbers) and ``numbers`` (dict).
    """
    out = []
    speeds = sorted(axle_rows.speed_kmh.unique())
    levels = set(axle_rows.roughness)
    names = set(axle_rows.vehicle)

    # 1. rougher roads give more irregular contact forces (paper section 7, figures 5-6)
    claim, source = "Rougher roads give more irregular contact forces", "section 7, figures 5-6"
    if not {"average-principal", "very-good-principal"} <= levels:
        out.append(_not_tested(claim, source, "it compares the average-principal with the "
                               "very-good-principal road, and only "
                               f"{', '.join(sorted(levels))} was run"))
    else:
        n1, f1, r1 = _paired(axle_rows, "roughness", "average-principal",
                             "very-good-principal", "dlc_rough")
        n1b, f1b, r1b = _paired(axle_rows, "roughness", "average-principal",
                                "very-good-principal", "dlc_bump")
        v = _combine([_verdict(f1), _verdict(f1b)])
        out.append({"claim": claim, "source": source, "verdict": v,
                    "numbers": {"pairs": n1, "frac_rough": f1, "ratio_rough": r1,
                                "frac_bump": f1b, "ratio_bump": r1b},
                    "evidence": (f"dynamic load coefficient std(Fc)/Fst on the rough section "
                                 f"is larger on the average road in {_pct(f1)} of {n1} paired "
                                 f"runs (median ratio {_times(r1)}); over the 6 m after the "
                                 f"bump in {_pct(f1b)} (median ratio {_times(r1b)})")})

    # 2. the car's tyre trajectory is more disturbed than the truck's (figure 7, front axles);
    # judged on the relative load fluctuation std(Fc)/Fst (the tyre deflection about its static
    # value, relative to the static deflection), axle by axle
    claim, source = "The car's tyre trajectory is more disturbed than the truck's", \
        "section 7, figure 7"
    if not {"passenger-car", "heavy-truck"} <= names:
        out.append(_not_tested(claim, source, "it compares the passenger car with the heavy "
                               f"truck on the same roads, and only {', '.join(sorted(names))} "
                               "was run"))
    else:
        front = axle_rows[axle_rows.axle == "front"]
        rear = axle_rows[axle_rows.axle == "rear"]
        n2, f2, r2 = _paired(front, "vehicle", "passenger-car", "heavy-truck", "dlc_rough")
        n2r, f2r, r2r = _paired(rear, "vehicle", "passenger-car", "heavy-truck", "dlc_rough")
        _, f2b, r2b = _paired(axle_rows, "vehicle", "passenger-car", "heavy-truck",
                              "tyre_rms_rough_m")
        _, f2c, _ = _paired(axle_rows, "vehicle", "passenger-car", "heavy-truck",
                            "airborne_length_m", strict=False)
        v = _combine([_verdict(f2), _verdict(f2r)])
        defl = _static_deflection_ratio(axle_rows)
        out.append({"claim": claim, "source": source, "verdict": v,
                    "numbers": {"pairs_front": n2, "frac_dlc_front": f2, "ratio_dlc_front": r2,
                                "pairs_rear": n2r, "frac_dlc_rear": f2r,
                                "ratio_dlc_rear": r2r, "frac_tyre_rms": f2b,
                                "ratio_tyre_rms": r2b, "frac_airborne_ge": f2c},
                    "evidence": (f"car vs truck on the same road at the same speed: "
                                 f"std(Fc)/Fst on the rough section larger for the car's front "
                                 f"axle in {_pct(f2)} of {n2} pairs (median ratio "
                                 f"{_times(r2)}), for its rear axle in {_pct(f2r)} of {n2r} "
                                 f"(median ratio {_times(r2r)}); in absolute terms the RMS of "
                                 f"the wheel about the road z - Z is larger for the car in only "
                                 f"{_pct(f2b)} (median ratio {_times(r2b)}; the truck's static "
                                 f"tyre deflection Fst/Kt is {defl[0]:.1f} (front) and "
                                 f"{defl[1]:.1f} (rear) times the car's); total airborne length "
                                 f"of the car at least the truck's in {_pct(f2c)}")})

    # 3. higher speed gives larger load oscillations and more detachment zones (figures 9-10)
    claim, source = ("Higher speed gives larger load oscillations and more detachment zones",
                     "section 7, figures 9-10")
    if len(speeds) >= 2:
        lo_s, hi_s = speeds[0], speeds[-1]
        n3, f3, r3 = _paired(axle_rows, "speed_kmh", hi_s, lo_s, "dlc_bump")
        _, f3b, r3b = _paired(axle_rows, "speed_kmh", hi_s, lo_s, "n_field3", strict=False)
        _, f3c, _ = _paired(axle_rows, "speed_kmh", hi_s, lo_s, "n_field3", strict=True)
        _, f3d, _ = _paired(axle_rows, "speed_kmh", hi_s, lo_s, "n_liftoffs_bump", strict=True)
        _, f3e, r3e = _paired(axle_rows, "speed_kmh", hi_s, lo_s, "airborne_length_bump_m",
                              strict=True)
        mono = _monotone_fraction(axle_rows, "dlc_bump")
        v = _combine([_verdict(f3), _verdict(f3c)])
        out.append({"claim": claim, "source": source, "verdict": v,
                    "numbers": {"pairs": n3, "frac_dlc": f3, "ratio_dlc": r3,
                                "frac_field3_ge": f3b, "frac_field3_gt": f3c,
                                "frac_liftoffs_gt": f3d, "frac_airborne_gt": f3e,
                                "frac_monotone": mono},
                    "evidence": (f"{hi_s:g} vs {lo_s:g} km/h ({n3} pairs): std(Fc)/Fst over "
                                 f"the 6 m after the bump larger at {hi_s:g} km/h in "
                                 f"{_pct(f3)} (median ratio {_times(r3)}; increasing over all "
                                 f"speeds in {_pct(mono)} of the road/axle series); more "
                                 f"field-3 segments in {_pct(f3c)} (at least as many in "
                                 f"{_pct(f3b)}); more lift-offs after the bump in only "
                                 f"{_pct(f3d)}, but a longer airborne length after the bump in "
                                 f"{_pct(f3e)}")})
    else:
        out.append(_not_tested(claim, source, f"it compares speeds, and only {speeds[0]:g} "
                               "km/h was run" if speeds else "no run"))

    # 4. without separation D stays under 20 % (section 6.1, figure 11)
    claim, source = "Without separation D stays under 20 %", "section 6.1, figures 11-12"
    stay = segments[~segments.left_road]
    if not len(stay):
        out.append(_not_tested(claim, source, f"the tyre left the road in every one of the "
                               f"{len(segments)} segments: none to test it on"))
    else:
        f4 = float((stay.D_percent < THRESHOLDS[0]).mean())
        dmax4 = float(stay.D_percent.max())
        n_over = int((stay.D_percent >= THRESHOLDS[0]).sum())
        out.append({"claim": claim, "source": source, "verdict": _verdict(f4, 0.99, 0.80),
                    "numbers": {"segments": int(len(stay)), "frac_under": f4, "max_D": dmax4,
                                "n_at_or_over": n_over},
                    "evidence": (f"of {len(stay)} segments where the tyre never left the road, "
                                 f"{f4:.1%} have D < 20 % ({n_over} do not; the largest D "
                                 f"without separation is {dmax4:.1f} %)")})

    # 5. above 60 % the tyre really leaves the road (section 6.1, figure 12)
    claim, source = "Above 60 % the tyre really leaves the road", "section 6.1, figure 12"
    f3seg = segments[segments.field == 3]
    left = segments[segments.left_road]
    if not len(f3seg):
        out.append(_not_tested(claim, source, f"no segment of the {len(segments)} reached "
                               f"D > 60 % (field 3)" + (f"; the tyre left the road in "
                                                         f"{len(left)} of them" if len(left)
                                                         else "; the tyre never left the road")))
    else:
        f5 = float(f3seg.left_road.mean())
        f5b = float((left.field == 3).mean()) if len(left) else float("nan")
        out.append({"claim": claim, "source": source, "verdict": _verdict(f5, 0.99, 0.80),
                    "numbers": {"segments_field3": int(len(f3seg)), "frac_left": f5,
                                "segments_left": int(len(left)), "frac_left_in_field3": f5b},
                    "evidence": (f"of {len(f3seg)} segments with D > 60 %, the tyre left the "
                                 f"road in {f5:.1%}; conversely, of {len(left)} segments where "
                                 f"the tyre left the road, {_pct(f5b, '.1%')} are in field 3")})
    return [_json_numbers(c) for c in out]


def _static_deflection_ratio(rows):
    """Truck over car static tyre deflection ``Fst/Kt`` (front, rear) [-], nan if not run."""
    from .vehicles import vehicle_preset
    names = set(rows.vehicle)
    if not {"heavy-truck", "passenger-car"} <= names:
        return (float("nan"), float("nan"))
    tr, car = vehicle_preset("heavy-truck"), vehicle_preset("passenger-car")
    return tuple((ft / kt) / (fc / kc) for ft, kt, fc, kc in
                 zip(tr.static_loads, (tr.Kt1, tr.Kt2), car.static_loads, (car.Kt1, car.Kt2)))


def _monotone_fraction(rows, metric) -> float:
    """Fraction of (vehicle, roughness, seed, axle) series in which ``metric`` increases with
    speed."""
    keys = ["vehicle", "roughness", "seed", "axle"]
    fr = []
    for _, g in rows.groupby(keys):
        y = g.sort_values("speed_kmh")[metric].to_numpy()
        if y.size >= 2:
            fr.append(bool(np.all(np.diff(y) > 0)))
    return float(np.mean(fr)) if fr else float("nan")


def markdown_table(df: pd.DataFrame, floatfmt: str = ".3g", index: bool = False) -> str:
    """A GitHub Markdown table of ``df`` (floats formatted with ``floatfmt``)."""
    if index:
        df = df.reset_index()

    def fmt(v):
        if isinstance(v, (bool, np.bool_)):
            return "yes" if v else "no"
        if isinstance(v, (float, np.floating)):
            return "" if np.isnan(v) else format(float(v), floatfmt)
        return str(v)

    head = "| " + " | ".join(map(str, df.columns)) + " |"
    sep = "|" + "|".join("---" for _ in df.columns) + "|"
    body = ["| " + " | ".join(fmt(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, sep] + body) + "\n"


# ----------------------------------------------------------------------------- the study
@dataclass
class StudyResult:
    """What :func:`run_study` computed.

    Attributes
    ----------
    out : Path
        The output folder.
    cases : list of Case
    seeds : list of int
        Road realisations run; ``seeds[0]`` is the single realisation of the results table.
    axle_rows : pandas.DataFrame
        :func:`axle_metrics` of every run, with the case columns (``RESULT_COLUMNS``).
    segments : pandas.DataFrame
        :func:`segment_metrics` of every run (``SEGMENT_COLUMNS``).
    results, spread, crosstab : pandas.DataFrame
        The tables written.
    claims : list of dict
        :func:`evaluate_claims`.
    results_by_case : dict
        ``{case name: CrossingResult}`` of the single realisation (used for the figures).
    figures : list of str
        PNG files written (relative to ``out``).
    """

    out: Path
    cases: list
    seeds: list
    axle_rows: pd.DataFrame
    segments: pd.DataFrame
    results: pd.DataFrame
    spread: pd.DataFrame
    crosstab: pd.DataFrame
    claims: list
    results_by_case: dict
    figures: list


def _case_values(case, seed):
    return {"case": case.name, "vehicle": case.vehicle, "speed_kmh": case.speed_kmh,
            "roughness": case.roughness, "seed": seed}


def run_study(out, *, realisations: int = 20, seed: int = 1, dt: float = 1e-4,
              figures: bool = True, cases=None, progress: bool = True,
              covered_length=None) -> StudyResult:
    """Run the paper's study and write it into ``out`` (the ``bumpsim paper`` command).

    Parameters
    ----------
    out : str or Path
        Output folder (created).
    realisations : int
        Road realisations per case, >= 1 (seeds ``seed .. seed + realisations - 1``, the same
        for every vehicle, speed and roughness level: common random numbers).
    seed : int
        Seed of the first realisation, >= 0; it is the "single realisation" whose crossings are
        written in full and drawn.
    dt : float
        Newmark step [s].
    covered_length : float, optional
        Road assessed by D(%) after the bump start [m]; default the window rule
        (:func:`bumpsim.metrics.deficit_window`: the paper's 6 m for its 1.20 m trapezoid).
    figures : bool
        Draw the figures into ``out/figures``.
    cases : list of Case, optional
        Default :func:`case_grid` (the paper's 12 cases).
    progress : bool
        Show a tqdm progress bar on stderr.

    Returns
    -------
    StudyResult

    Notes
    -----
    Files written: ``roads/<roughness>_seed<k>.csv`` (every road used, ``x_m,z_m``);
    ``cases/<case>/timeseries.csv`` and ``summary.json`` (the single realisation);
    ``results.csv``/``.md``, ``spread.csv``/``.md``, ``realisations.csv`` (every run and axle),
    ``segments.csv`` (every D(%) segment of every run), ``crosstab.csv``, ``claims.json``,
    ``validation_tables.md`` and, last, ``study.json`` (the manifest, whose presence says the
    folder is complete).
    """
    from tqdm import tqdm

    from .io import read_profile, write_profile_csv
    from .io.files import atomic_path, prepare_folder, write_json
    from .output.crossing import write_crossing
    from .simulate import simulate
    from .vehicles import vehicle_preset

    if isinstance(realisations, bool) or not isinstance(realisations, (int, np.integer)) \
            or realisations < 1:
        raise InputError(f"realisations must be an integer >= 1, got {realisations!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}")
    dt = float(dt)
    if not (math.isfinite(dt) and 0 < dt <= 1e-2):
        raise InputError(f"dt must be finite, > 0 and at most 1e-2 [s], got {dt!r}")
    cases = case_grid() if cases is None else list(cases)
    if not cases:
        raise InputError("no cases to run")
    from .metrics import check_deficit_window, deficit_window, tyre_reach
    window = deficit_window(OBSTACLE_AT, 1.20, covered_length, SEGMENT_LENGTH,
                            label="paper trapezoid")
    for name in dict.fromkeys(c.vehicle for c in cases):
        check_deficit_window(window, tyre_reach(vehicle_preset(name), 0.0, ROAD_LENGTH),
                             source="covered length: bump start")
    covered = window.covered_length
    out = prepare_folder(out)
    manifest = out / "study.json"
    manifest.unlink(missing_ok=True)           # an old manifest must not vouch for new files
    roads_dir = prepare_folder(out / "roads")
    cases_dir = prepare_folder(out / "cases")
    seeds = [int(seed) + k for k in range(int(realisations))]
    levels = list(dict.fromkeys(c.roughness for c in cases))
    vehicles = {c.vehicle: vehicle_preset(c.vehicle) for c in cases}

    axle_frames, seg_frames, kept = [], [], {}
    bar = tqdm(total=len(seeds) * len(cases), desc="bumpsim paper", unit="run",
               file=sys.stderr, disable=not progress, dynamic_ncols=True,
               mininterval=0.5)
    try:
        for k in seeds:
            roads = {}
            for level in levels:
                path = roads_dir / road_filename(level, k)
                write_profile_csv(path, paper_road(level, k), comment=(
                    f"bumpsim paper road: {level} roughness (Dodds & Robson, SPEC 7), seed {k}, "
                    f"{ROAD_LENGTH:g} m at dx {ROAD_DX:g} m, paper trapezoid 1.20 m / 0.40 m / "
                    f"0.07 m starting at x_b = {OBSTACLE_AT:g} m"))
                # the run uses the road as written, so the file reproduces it exactly
                roads[level] = read_profile(path)
            for case in cases:
                res = simulate(vehicles[case.vehicle], roads[case.roughness], case.speed, dt=dt)
                seg = segment_metrics(res, OBSTACLE_AT, covered_length=covered)
                ax = axle_metrics(res, OBSTACLE_AT, seg, covered_length=covered)
                vals = _case_values(case, k)
                axle_frames.append(ax.assign(**vals))
                seg_frames.append(seg.assign(**vals))
                if k == seeds[0]:
                    road_rel = f"roads/{road_filename(case.roughness, k)}"
                    write_crossing(res, cases_dir / case.name, windows=[window],
                                   plots=False, summary_extra={
                                       "case": case.name, "roughness": case.roughness,
                                       "seed": k, "profile": road_rel,
                                       "rerun": (f"bumpsim simulate --vehicle {case.vehicle} "
                                                 f"--speed {case.speed_kmh:g} --profile "
                                                 f"{road_rel} --obstacle-start {OBSTACLE_AT:g} "
                                                 f"--dt {dt:g} --out DIR")})
                    kept[case.name] = res
                bar.update(1)
    finally:
        bar.close()

    axle_rows = pd.concat(axle_frames, ignore_index=True)[RESULT_COLUMNS]
    segments = pd.concat(seg_frames, ignore_index=True)[SEGMENT_COLUMNS]
    results = results_table(axle_rows, seeds[0])
    spread = spread_table(axle_rows, seeds[0])
    crosstab = field_crosstab(segments)
    claims = evaluate_claims(axle_rows, segments)

    def csv(df, name, index=False):
        with atomic_path(out / name) as tmp:
            df.to_csv(tmp, index=index, float_format="%.6g")

    def text(s, name):
        with atomic_path(out / name) as tmp:
            tmp.write_text(s)

    csv(results, "results.csv")
    text(_results_markdown(results), "results.md")
    csv(spread, "spread.csv")
    text(markdown_table(spread, ".3g"), "spread.md")
    csv(axle_rows, "realisations.csv")
    csv(segments, "segments.csv")
    csv(crosstab, "crosstab.csv", index=True)
    write_json(out / "claims.json", claims)

    fig_names = []
    if figures:
        from .output.paper import write_paper_figures
        fig_dir = prepare_folder(out / "figures")
        fig_names = [f"figures/{n}" for n in write_paper_figures(kept, cases, fig_dir,
                                                                x_b=OBSTACLE_AT,
                                                                segments=segments)]
    text(validation_tables_markdown(results, spread, crosstab, claims, seeds, dt,
                                    figures=fig_names, covered_length=covered),
         "validation_tables.md")
    write_json(manifest, {
        "command": "bumpsim paper", "cases": [c.name for c in cases], "seeds": seeds,
        "dt_s": dt, "road_length_m": ROAD_LENGTH, "road_dx_m": ROAD_DX,
        "obstacle": {"name": OBSTACLE, "start_m": OBSTACLE_AT, "length_m": 1.20,
                     "top_length_m": 0.40, "height_m": 0.07},
        "deficit": {"segment_length_m": SEGMENT_LENGTH, "covered_length_m": covered,
                    "thresholds_percent": list(THRESHOLDS)},
        "figures": fig_names,
        "verdicts": {c["claim"]: c["verdict"] for c in claims}})
    return StudyResult(out, cases, seeds, axle_rows, segments, results, spread, crosstab,
                       claims, kept, fig_names)


_MD_COLUMNS = {"case": None, "axle": "axle", "max_D_percent": "max D [%]",
               "n_field1": "f1", "n_field2": "f2", "n_field3": "f3",
               "n_liftoffs": "lift-offs", "n_liftoffs_bump": "after bump",
               "airborne_length_m": "airborne [m]", "min_force_N": "min Fc [N]",
               "max_force_N": "max Fc [N]", "dlc_rough": "DLC rough", "dlc_bump": "DLC bump"}


def _results_markdown(results) -> str:
    t = results.copy()
    t["case"] = [f"{v} {s:g} km/h {r.replace('-principal', '')}" for v, s, r in
                 zip(t.vehicle, t.speed_kmh, t.roughness)]
    t = t[list(_MD_COLUMNS)].rename(columns={k: v for k, v in _MD_COLUMNS.items() if v})
    for c in ("min Fc [N]", "max Fc [N]"):
        t[c] = t[c].round(0).astype(int)
    return markdown_table(t, ".3g")


def validation_tables_markdown(results, spread, crosstab, claims, seeds, dt, figures=(), *,
                               covered_length=COVERED_LENGTH) -> str:
    """The Markdown of the study's tables and verdicts (pasted into docs/validation.md)."""
    lines = [f"Generated by `bumpsim paper` (seeds {seeds[0]}..{seeds[-1]}, "
             f"{len(seeds)} realisation(s), dt = {dt:g} s).", "",
             "### Verdicts on the paper's claims", "",
             "| claim | paper | verdict | evidence |", "|---|---|---|---|"]
    for c in claims:
        lines.append(f"| {c['claim']} | {c['source']} | **{c['verdict']}** | {c['evidence']} |")
    ct = crosstab.copy()
    lines += ["", "### D(%) field against lift-off, all segments of all runs", "",
              f"Segments of {SEGMENT_LENGTH:g} m over {covered_length:g} m after x_b, both "
              f"axles, every case and realisation ({int(ct.total.sum())} segments). "
              f"Field 1: D < {THRESHOLDS[0]:g} %, field 2: {THRESHOLDS[0]:g}-{THRESHOLDS[1]:g} %,"
              f" field 3: D > {THRESHOLDS[1]:g} %. \"left road\": the tyre was airborne over part "
              f"of the segment.", "", markdown_table(ct, "d", index=True),
              f"### Results of the single realisation (seed {seeds[0]})", "",
              "f1/f2/f3: segments per risk field; lift-offs over the whole 200 m run and those "
              "starting in the 6 m after the bump; airborne: total airborne length [m]; DLC: "
              "std(Fc)/Fst on the rough section (front axle 25-95 m) and over the 6 m after the "
              "bump.", "", _results_markdown(results),
              f"### Spread over {len(seeds)} road realisations", "",
              "max D(%) and lift-off count: the single realisation, the median and the 5-95 % "
              "band.", ""]
    sp = spread.copy()
    sp["case"] = [f"{v} {s:g} km/h {r.replace('-principal', '')}" for v, s, r in
                  zip(sp.vehicle, sp.speed_kmh, sp.roughness)]
    sp["max D single"] = sp.max_D_single.map(lambda v: f"{v:.1f}")
    sp["max D median [5-95 %]"] = [f"{m:.1f} [{a:.1f}-{b:.1f}]" for m, a, b in
                                   zip(sp.max_D_median, sp.max_D_p05, sp.max_D_p95)]
    sp["lift-offs single"] = sp.n_liftoffs_single
    sp["lift-offs median [5-95 %]"] = [f"{m:g} [{a:g}-{b:g}]" for m, a, b in
                                       zip(sp.n_liftoffs_median, sp.n_liftoffs_p05,
                                           sp.n_liftoffs_p95)]
    lines.append(markdown_table(sp[["case", "axle", "max D single", "max D median [5-95 %]",
                                    "lift-offs single", "lift-offs median [5-95 %]"]]))
    if figures:
        lines += ["### Figures", ""] + [f"* `{f}`" for f in figures] + [""]
    return "\n".join(lines)
