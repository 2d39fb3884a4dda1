"""Report of one or several crossings (folders written by ``bumpsim simulate``).

A crossing folder holds ``summary.json`` (written last), ``timeseries.csv`` and, when present,
``deficit.csv`` and ``liftoffs.csv``; where the two tables are absent they are read from the
summary. Several folders overlay in one report: forces of every run on one axis per axle, D(%)
bars side by side.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from ._figures import (AXLE_COLOURS, FIELD_COLOURS, FIELD_WORDS, finish_legend, hover,
                       new_figure, run_colours)
from ._page import esc, fmt, num, table_html

__all__ = ["Crossing", "read_crossing", "is_crossing", "crossing_sections"]

AXLES = ("front", "rear")
TS_COLUMNS = ("x_front_m", "x_rear_m", "road_front_m", "road_rear_m", "wheel_front_m",
              "wheel_rear_m", "force_front_N", "force_rear_N")


def is_crossing(folder: Path) -> bool:
    """A ``simulate`` folder: ``summary.json`` next to ``timeseries.csv``."""
    return (folder / "summary.json").is_file() and (folder / "timeseries.csv").is_file()


class Crossing:
    """One crossing read back from its folder.

    Attributes
    ----------
    folder : Path
    summary : dict
        ``summary.json``.
    timeseries : DataFrame
        ``timeseries.csv`` (SI units, see SPEC 8).
    deficit : DataFrame
        One row per obstacle, axle and segment: ``obstacle``, ``axle``, ``x_start_m``,
        ``x_end_m``, ``D_percent`` [%], ``field``.
    liftoffs : DataFrame
        One row per lift-off: ``axle``, ``x_start_m``, ``x_end_m``, ``length_m``, ...
    """

    def __init__(self, folder):
        self.folder = Path(folder)
        self.name_folder = False
        try:
            self.summary = json.loads((self.folder / "summary.json").read_text())
        except (OSError, ValueError) as exc:
            raise InputError(f"{self.folder}: cannot read the crossing results: {exc}") from None
        self.deficit = self._table("deficit.csv", self._deficit_from_summary)
        self.liftoffs = self._table("liftoffs.csv", self._liftoffs_from_summary)
        self.deficit = _normalise_deficit(self.deficit, self.summary)
        keep = [_detail_range(self, x_b) for _, x_b in self.obstacles()]
        self.timeseries = read_timeseries(self.folder / "timeseries.csv", keep)
        missing = [c for c in TS_COLUMNS if c not in self.timeseries]
        if missing:
            raise InputError(f"{self.folder}/timeseries.csv lacks the columns "
                             f"{', '.join(missing)}")
        if "length_m" not in self.liftoffs and len(self.liftoffs):
            self.liftoffs["length_m"] = self.liftoffs["x_end_m"] - self.liftoffs["x_start_m"]

    def _table(self, name, fallback):
        path = self.folder / name
        if path.is_file():
            return read_table(path)
        return fallback()

    def _deficit_from_summary(self):
        segs = self.summary.get("deficit", {}).get("segments", [])
        return pd.DataFrame(segs, columns=["axle", "x_start_m", "x_end_m", "D_percent", "field"]
                            if not segs else None)

    def _liftoffs_from_summary(self):
        lo = self.summary.get("liftoffs", [])
        return pd.DataFrame(lo) if lo else pd.DataFrame(
            columns=["axle", "x_start_m", "x_end_m", "length_m", "duration_s", "max_gap_m"])

    def source(self, axle):
        """The Bokeh data source of ``axle`` (position, force, road, wheel), built once and shared
        by every figure of the page so that the page carries the data once."""
        from bokeh.models import ColumnDataSource
        cache = self.__dict__.setdefault("_sources", {})
        if axle not in cache:
            ts = self.timeseries
            f4 = np.float32          # 7 digits: 0.02 mm at 200 m, 0.1 N at 1 MN; half the size
            road = ts[f"road_{axle}_m"].to_numpy() * 1e3
            wheel = ts[f"wheel_{axle}_m"].to_numpy() * 1e3
            cache[axle] = ColumnDataSource({
                "x": ts[f"x_{axle}_m"].to_numpy(f4),
                "F": (ts[f"force_{axle}_N"].to_numpy() / 1e3).astype(f4),
                "t": ts["time_s"].to_numpy(f4) if "time_s" in ts else np.zeros(len(ts), f4),
                "road": road.astype(f4), "wheel": wheel.astype(f4),
                "gap": (wheel - road).astype(f4)})
        return cache[axle]

    # ---- derived ---------------------------------------------------------------------------
    @property
    def vehicle(self) -> str:
        return str(self.summary.get("vehicle", "vehicle"))

    @property
    def speed_kmh(self) -> float:
        return float(self.summary.get("speed_kmh", float("nan")))

    @property
    def label(self) -> str:
        """``vehicle at speed``, with the folder name when that is not unique (see
        :func:`crossing_sections`)."""
        base = f"{self.vehicle} at {num(self.speed_kmh)} km/h"
        return f"{base} ({self.folder.name})" if self.name_folder else base

    @property
    def static_loads(self) -> dict:
        """Static load per axle [N]."""
        st = self.summary.get("static_load_N", {})
        return {a: float(st[a]) for a in AXLES if a in st}

    @property
    def thresholds(self):
        t = self.summary.get("deficit", {}).get("thresholds_percent", (20.0, 60.0))
        return float(t[0]), float(t[1])

    def obstacles(self) -> list:
        """``[(label, x_b [m])]`` of the obstacles D(%) was computed for."""
        if not len(self.deficit):
            return []
        col = "obstacle_start_m" if "obstacle_start_m" in self.deficit else "x_start_m"
        g = self.deficit.groupby("obstacle", sort=False)[col].min()
        return sorted(((str(k), float(v)) for k, v in g.items()), key=lambda kv: kv[1])

    def deficit_missing_reason(self) -> str:
        """Why D(%) is absent, in words (empty when it is present)."""
        if len(self.deficit):
            return ""
        d = self.summary.get("deficit", {})
        for key in ("reason", "not_computed", "note"):
            if isinstance(d.get(key), str) and d[key]:
                return f"D(%) was not computed: {d[key].rstrip('.')}."
        return ("D(%) was not computed: no obstacle position was given (--obstacle-start) and "
                "the road profile names no obstacle, so there is no segment to assess.")


def pos(x) -> str:
    """A position along the road [m] to the centimetre (``102.80``)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "–"
    return f"{v:.2f}" if np.isfinite(v) else "–"


def read_table(path) -> pd.DataFrame:
    """A CSV table of a results folder; leading ``#`` lines (remarks in words) are skipped."""
    try:
        with open(path, encoding="utf-8") as fh:
            skip = 0
            for line in fh:
                if not line.startswith("#"):
                    break
                skip += 1
        return pd.read_csv(path, skiprows=skip)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read: {exc}") from None


REPORT_ROWS = 40_000
"""Rows of ``timeseries.csv`` a report draws at most away from the obstacles [-]: a longer
series is thinned to the minimum and maximum force of each axle per block of rows (every
lift-off stays visible), every row kept near the obstacles (:func:`read_timeseries`)."""


def read_timeseries(path, keep=(), max_rows=REPORT_ROWS, chunk_rows=200_000) -> pd.DataFrame:
    """``timeseries.csv`` for a report, in bounded memory.

    Up to ``max_rows`` rows the table is read whole. A longer one is read in chunks of
    ``chunk_rows`` and thinned: per block of rows (``max_rows / 6`` blocks) the first row and
    the rows of the minimum and the maximum force of each axle, and every row whose front or
    rear axle lies in one of the spans ``keep`` (``[(x0, x1)]`` [m], the detail views).
    """
    try:
        with open(path, encoding="utf-8") as fh:
            skip = 0
            n = -1
            for line in fh:
                if n < 0 and line.startswith("#"):
                    skip += 1
                    continue
                n += 1
        if n <= max_rows:
            return read_table(path)
        block = max(1, math.ceil(n / (max_rows / 6)))
        parts = []
        start = 0
        for chunk in pd.read_csv(path, skiprows=skip, chunksize=chunk_rows):
            rows = np.arange(start, start + len(chunk))
            mask = (rows % block == 0) | (rows == n - 1)
            for col in ("x_front_m", "x_rear_m"):
                if col in chunk:
                    x = chunk[col].to_numpy()
                    for x0, x1 in keep:
                        mask |= (x >= x0) & (x <= x1)
            for col in ("force_front_N", "force_rear_N"):
                if col in chunk:
                    f = chunk[col].to_numpy()
                    ids = rows // block
                    for b in np.unique(ids):
                        sel = np.flatnonzero(ids == b)
                        mask[sel[np.argmin(f[sel])]] = True
                        mask[sel[np.argmax(f[sel])]] = True
            parts.append(chunk[mask])
            start += len(chunk)
        return pd.concat(parts, ignore_index=True)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read: {exc}") from None


def _normalise_deficit(frame, summary):
    frame = frame.copy()
    if "D_percent" not in frame:
        cand = [c for c in frame.columns if c.lower().startswith("d_") or "percent" in c]
        if cand:
            frame = frame.rename(columns={cand[0]: "D_percent"})
    if len(frame) and "D_percent" not in frame:
        raise InputError("deficit table has no D_percent column")
    if "obstacle" not in frame:
        x_b = summary.get("obstacle_start_m")
        frame["obstacle"] = (f"obstacle at x_b = {num(x_b)} m" if x_b is not None
                             else "obstacle")
    frame["obstacle"] = frame["obstacle"].astype(str)
    if "field" in frame:
        frame["field"] = frame["field"].astype(int)
    return frame


def read_crossing(folder) -> Crossing:
    """Read a ``simulate`` results folder."""
    return Crossing(folder)


# ---- words ---------------------------------------------------------------------------------
def verdict_lines(c: Crossing):
    """Plain-words findings of one crossing, and the severity (ok, warn, bad)."""
    lines = []
    worst_field = 0
    t1, t2 = c.thresholds
    if len(c.deficit):
        for ob, x_b in c.obstacles():
            for axle in AXLES:
                d = c.deficit[(c.deficit["obstacle"] == ob) & (c.deficit["axle"] == axle)]
                if not len(d):
                    continue
                w = d.loc[d["D_percent"].idxmax()]
                field = int(w["field"])
                worst_field = max(worst_field, field)
                n3 = int((d["field"] == 3).sum())
                lines.append(
                    f"{axle.capitalize()} axle, {ob}: worst D = {fmt(w['D_percent'])} % over "
                    f"{pos(w['x_start_m'])}–{pos(w['x_end_m'])} m, {FIELD_WORDS[field]}"
                    + (f"; {n3} of {len(d)} segments in field 3" if n3 else "") + ".")
    else:
        lines.append(c.deficit_missing_reason())
    lo = c.liftoffs
    if len(lo):
        per = ", ".join(f"{int((lo['axle'] == a).sum())} {a}" for a in AXLES)
        k = lo["length_m"].idxmax()
        lines.append(f"{len(lo)} lift-off(s) ({per}); longest airborne length "
                     f"{fmt(lo.loc[k, 'length_m'])} m ({lo.loc[k, 'axle']} axle, from x = "
                     f"{pos(lo.loc[k, 'x_start_m'])} m); total "
                     f"{fmt(lo['length_m'].sum())} m of road without tyre contact.")
    else:
        lines.append("No lift-off: both tyres stayed on the road over the whole run.")
    cg = c.summary.get("comfort", {}).get("cg")
    if cg:
        lines.append(f"Comfort at the centre of gravity (ISO 2631-1, Wk): VDV = "
                     f"{fmt(cg.get('vdv_m_s1_75'))} m/s^1.75, a_w = "
                     f"{fmt(cg.get('a_w_m_s2'))} m/s², rated '{cg.get('comfort_label', '–')}'.")
    for w in c.summary.get("warnings", []) or []:
        lines.append(f"Warning: {str(w).rstrip('.')}.")
    level = {0: "info", 1: "ok", 2: "warn", 3: "bad"}[worst_field]
    if len(lo) and level in ("info", "ok"):
        level = "warn"
    return lines, level


def inputs_pairs(c: Crossing):
    s = c.summary
    pairs = [("vehicle", c.vehicle), ("speed", f"{num(c.speed_kmh)} km/h "
                                             f"({fmt(s.get('speed_m_s'))} m/s)")]
    road = s.get("road") or s.get("profile")
    if isinstance(road, dict):
        pairs += [(f"road: {k}", fmt(v) if not isinstance(v, str) else v)
                  for k, v in road.items()]
    elif road is not None:
        pairs.append(("road profile", "generated from the road options (default: the paper's "
                       "road)" if road == "generated" else str(road)))
    integ = s.get("integrator", "newmark")
    nm = s.get("newmark")
    pairs.append(("integrator", integ + (f" (beta = {num(nm['beta'])}, gamma = "
                                         f"{num(nm['gamma'])})" if nm else "")))
    pairs.append(("contact model", str(s.get("contact_model", "point"))))
    pairs.append(("time step", f"{num(s.get('dt_s'))} s (output every "
                               f"{num(s.get('output_dt_s'))} s)"))
    st = c.static_loads
    pairs.append(("static loads", ", ".join(f"{a} {fmt(v / 1e3)} kN" for a, v in st.items())))
    obs = c.obstacles()
    pairs.append(("D(%) obstacles", "; ".join(f"{o} (from {num(x)} m)" for o, x in obs)
                  if obs else "none"))
    d = s.get("deficit", {})
    if obs:
        pairs.append(("D(%) segments", f"{num(d.get('segment_length_m', 0.4))} m; fields at "
                      f"{num(c.thresholds[0])} % and {num(c.thresholds[1])} %"))
    pairs.append(("folder", str(c.folder)))
    return pairs


# ---- figures -------------------------------------------------------------------------------
def _force_figure(runs, axle, title, x_range=None, width=1100, height=330):
    """Contact force [kN] of ``axle`` against its own position [m] for every run."""
    from bokeh.models import ColumnDataSource, Label, Span
    kw = {"x_range": x_range} if x_range is not None else {}
    p = new_figure(title, f"{axle} axle position x [m]", "contact force [kN]", width=width,
                   height=height, **kw)
    colours = run_colours()
    lines = []
    for c in runs:
        col = AXLE_COLOURS[axle] if len(runs) == 1 else next(colours)
        ts = c.timeseries
        src = c.source(axle)
        legend = f"{axle} axle" if len(runs) == 1 else c.label
        lines.append(p.line("x", "F", source=src, color=col, line_width=1.3, legend_label=legend))
        fst = c.static_loads.get(axle)
        if fst is not None:
            p.add_layout(Span(location=fst / 1e3, dimension="width", line_color=col,
                              line_dash="dashed", line_width=1))
            if len(runs) == 1:
                p.add_layout(Label(x=float(ts[f"x_{axle}_m"].iloc[0]), y=fst / 1e3,
                                   text=f"static load {fmt(fst / 1e3)} kN", text_font_size="9pt",
                                   text_color=col, y_offset=3))
        lo = c.liftoffs[c.liftoffs["axle"] == axle] if len(c.liftoffs) else c.liftoffs
        if len(lo):
            top = max(float(ts[f"force_{axle}_N"].max()) / 1e3, 1.0)
            q = p.quad(left="x_start_m", right="x_end_m", bottom=0, top=top,
                       source=ColumnDataSource(_liftoff_source(lo, c.label)), fill_color="#c0392b",
                       fill_alpha=0.18, line_alpha=0, legend_label="tyre airborne")
            p.segment(x0="x_start_m", x1="x_end_m", y0=0, y1=0, line_color="#c0392b",
                      line_width=5, source=q.data_source)
            hover(p, [q], [("run", "@run"), ("lift-off", "@x_start_m{0.00} – @x_end_m{0.00} m"),
                           ("airborne length", "@length_m{0.000} m"),
                           ("duration", "@duration_s{0.0000} s"),
                           ("largest gap", "@gap_mm{0.0} mm")])
        for ob, x_b in c.obstacles():
            p.add_layout(Span(location=x_b, dimension="height", line_color="#444",
                              line_dash="dotted", line_width=1.2))
            if c is runs[0]:
                p.add_layout(Label(x=x_b, y=0, y_units="data", text=ob, text_font_size="9pt",
                                   angle=np.pi / 2, x_offset=-4, y_offset=4, text_color="#333"))
    hover(p, lines, [("x", "@x{0.00} m"), ("force", "@F{0.00} kN"), ("t", "@t{0.000} s")],
          mode="vline")
    finish_legend(p)
    return p


def _liftoff_source(lo, label):
    n = len(lo)
    return {"x_start_m": lo["x_start_m"].to_numpy(float), "x_end_m": lo["x_end_m"].to_numpy(float),
            "length_m": lo["length_m"].to_numpy(float),
            "duration_s": (lo["duration_s"].to_numpy(float) if "duration_s" in lo
                           else np.full(n, np.nan)),
            "gap_mm": (lo["max_gap_m"].to_numpy(float) * 1e3 if "max_gap_m" in lo
                       else np.full(n, np.nan)),
            "run": [label] * n}


def _tyre_figure(runs, axle, x_range, width=1100, height=280):
    """Wheel (unsprung mass) and road under the tyre [mm] against the axle's position [m]."""
    p = new_figure(f"{axle} tyre path: wheel and road under it", f"{axle} axle position x [m]",
                   "vertical position [mm]", width=width, height=height, x_range=x_range)
    colours = run_colours()
    rends = []
    for c in runs:
        col = AXLE_COLOURS[axle] if len(runs) == 1 else next(colours)
        src = c.source(axle)
        if c is runs[0]:
            p.line("x", "road", source=src, color="#777", line_width=1.2,
                   legend_label="road Z")
        name = "wheel z" if len(runs) == 1 else f"wheel z, {c.label}"
        rends.append(p.line("x", "wheel", source=src, color=col, line_width=1.2,
                            legend_label=name))
    hover(p, rends, [("x", "@x{0.00} m"), ("wheel z", "@wheel{0.0} mm"),
                     ("road Z", "@road{0.0} mm"), ("wheel − road", "@gap{0.0} mm")],
          mode="vline")
    finish_legend(p)
    return p


def _deficit_figure(runs, ob, width=1100, height=300):
    """D(%) per segment of obstacle ``ob``, bars coloured by field, for both axles and runs."""
    from bokeh.models import ColumnDataSource, Label, Span
    t1, t2 = runs[0].thresholds
    p = new_figure(f"D(%) per segment: {ob}", "segment position x [m]",
                   "deficit of adherent weight D [%]", width=width, height=height,
                   y_range=(0, 105))
    groups = [(c, a) for c in runs for a in AXLES]
    hatches = [" ", "/", "x", ".", "\\", "+", "o", "-"]
    n = len(groups)
    rends = []
    for k, (c, axle) in enumerate(groups):
        d = c.deficit[(c.deficit["obstacle"] == ob) & (c.deficit["axle"] == axle)]
        if not len(d):
            continue
        dl = (d["x_end_m"] - d["x_start_m"]).to_numpy(float)
        w = dl * 0.9 / n
        x = d["x_start_m"].to_numpy(float) + dl * 0.05 + w * (k + 0.5)
        src = ColumnDataSource({
            "x": x, "w": w, "D": d["D_percent"].to_numpy(float),
            "field": d["field"].to_numpy(int),
            "colour": [FIELD_COLOURS[int(f)] for f in d["field"]],
            "x0": d["x_start_m"].to_numpy(float), "x1": d["x_end_m"].to_numpy(float),
            "axle": [axle] * len(d), "run": [c.label] * len(d)})
        rends.append(p.vbar(x="x", width="w", top="D", source=src, fill_color="colour",
                            line_color="#333" if axle == "front" else "white",
                            fill_alpha=0.9 if axle == "front" else 0.55, line_width=0.6,
                            hatch_pattern=hatches[runs.index(c) % len(hatches)],
                            hatch_color="white", hatch_alpha=0.8,
                            **({} if len(runs) == 1 else {"legend_label": f"{c.label}, {axle}"})))
    for t in (t1, t2):
        p.add_layout(Span(location=t, dimension="width", line_dash="dashed", line_color="#555"))
    x0 = float(min(c.deficit["x_start_m"].min() for c in runs if len(c.deficit)))
    for t, text in ((t1, "field 1 | 2"), (t2, "field 2 | 3")):
        p.add_layout(Label(x=x0, y=t, text=f"{text} ({fmt(t)} %)", text_font_size="8pt",
                           y_offset=2, text_color="#333"))
    hover(p, rends, [("run", "@run"), ("axle", "@axle"), ("segment", "@x0{0.00} – @x1{0.00} m"),
                     ("D", "@D{0.0} %"), ("field", "@field")])
    finish_legend(p)
    return p


def _detail_range(c, x_b, window=None):
    if window is not None:
        return window
    ob = c.deficit[c.deficit["obstacle"].astype(str) == next(
        (o for o, x in c.obstacles() if x == x_b), "")]
    end = float(ob["x_end_m"].max()) if len(ob) else x_b + 6.0
    return x_b - 5.0, end + 9.0


# ---- sections ------------------------------------------------------------------------------
def crossing_sections(page, folders):
    """Add the sections of one crossing, or of several overlaid, to ``page``."""
    from bokeh.models import Range1d
    runs = [read_crossing(f) for f in folders]
    labels = [c.label for c in runs]
    if len(set(labels)) < len(labels):            # same vehicle and speed: name the folder too
        for c in runs:
            c.name_folder = True
    single = len(runs) == 1
    page.heading("Inputs")
    if single:
        from ._page import kv_table
        page.raw(kv_table(inputs_pairs(runs[0])))
    else:
        frame = pd.DataFrame({c.label: dict(inputs_pairs(c)) for c in runs})
        frame.insert(0, "input", frame.index)
        page.raw(table_html(frame))
    page.heading("Verdict")
    for c in runs:
        lines, level = verdict_lines(c)
        if not single:
            page.heading(c.label, level=3)
        page.verdict(lines, level)

    page.heading("Contact forces over the whole run")
    x_min = min(float(c.timeseries[["x_front_m", "x_rear_m"]].min().min()) for c in runs)
    x_max = max(float(c.timeseries[["x_front_m", "x_rear_m"]].max().max()) for c in runs)
    whole = Range1d(x_min, x_max)
    for axle in AXLES:
        page.figure(_force_figure(runs, axle, f"{axle} axle contact force" +
                                  ("" if single else " (overlay)"), x_range=whole))
    page.caption("Each axle against its own position. Dashed: static load; red bands and the "
                 "thick red line on the axis: tyre airborne (hover for the lift-off); dotted: "
                 "the start x_b of each assessed obstacle. The figures share the x axis.")
    for axle in AXLES:
        page.figure(_tyre_figure(runs, axle, whole))
    obstacles = sorted({ob for c in runs for ob, _ in c.obstacles()},
                       key=lambda o: min(x for c in runs for n, x in c.obstacles() if n == o))
    page.heading("At each obstacle: forces and D(%)")
    if not obstacles:
        page.note(runs[0].deficit_missing_reason())
    for ob in obstacles:
        ref = next(c for c in runs if ob in dict(c.obstacles()))
        x_b = dict(ref.obstacles())[ob]
        lo, hi = _detail_range(ref, x_b)
        page.heading(ob if "x_b" in ob else f"{ob} (x_b = {num(x_b)} m)", level=3)
        rng = Range1d(lo, hi)
        for axle in AXLES:
            page.figure(_force_figure(runs, axle, f"{axle} axle contact force near {ob}",
                                      x_range=rng, height=280))
        page.figure(_deficit_figure(runs, ob), caption=(
            "Bars coloured by field (green: 1, amber: 2, red: 3); front axle dark outlined, "
            "rear axle lighter" + ("" if single else "; runs side by side, each with its own "
                                   "hatching (see the legend)") + "."))
    page.heading("Tables")
    for c in runs:
        if not single:
            page.heading(c.label, level=3)
        _tables(page, c)


def _tables(page, c):
    if len(c.deficit):
        d = c.deficit.copy()
        page.raw("<h4>D(%) per segment</h4>")
        page.table(d, columns=["obstacle", "axle", "x_start_m", "x_end_m", "D_percent", "field"],
                   headers={"x_start_m": "from [m]", "x_end_m": "to [m]", "D_percent": "D [%]"})
    page.raw("<h4>Lift-offs</h4>")
    if len(c.liftoffs):
        lo = c.liftoffs.copy()
        if "max_gap_m" in lo:
            lo["max_gap_mm"] = lo["max_gap_m"] * 1e3
        page.table(lo, columns=["axle", "x_start_m", "x_end_m", "length_m", "t_start_s",
                                "duration_s", "max_gap_mm", "landed"],
                   headers={"x_start_m": "from [m]", "x_end_m": "to [m]",
                            "length_m": "length [m]", "t_start_s": "start [s]",
                            "duration_s": "duration [s]", "max_gap_mm": "largest gap [mm]"})
    else:
        page.para("No lift-off.")
    comfort = c.summary.get("comfort")
    if comfort:
        rows = pd.DataFrame(comfort).T.reset_index().rename(columns={"index": "where"})
        page.raw("<h4>Comfort (ISO 2631-1, Wk)</h4>")
        page.table(rows, columns=["where", "a_w_m_s2", "vdv_m_s1_75", "mtvv_m_s2",
                                  "crest_factor", "comfort_label"],
                   headers={"a_w_m_s2": "a_w [m/s²]", "vdv_m_s1_75": "VDV [m/s^1.75]",
                            "mtvv_m_s2": "MTVV [m/s²]", "crest_factor": "crest factor [-]",
                            "comfort_label": "rating"})
    rl = c.summary.get("road_load")
    if rl:
        rows = pd.DataFrame(rl).T.reset_index().rename(columns={"index": "axle"})
        page.raw("<h4>Road load</h4>")
        page.table(rows, headers={"dlc": "DLC [-]", "peak_dynamic_factor": "peak / static [-]",
                                  "airborne_fraction": "airborne fraction [-]",
                                  "fourth_power_factor": "4th-power factor [-]",
                                  "static_load_N": "static load [N]",
                                  "mean_load_N": "mean load [N]"})
    links = [n for n in ("summary.json", "timeseries.csv", "deficit.csv", "liftoffs.csv")
             if (c.folder / n).is_file()]
    page.raw('<p class="caption">Files of this run (relative links): ' + ", ".join(
        f'<a href="{esc(_rel(c.folder / n, page))}">{esc(n)}</a>' for n in links) + "</p>")


def _rel(path, page):
    base = getattr(page, "base", None)
    if base is None:
        return path.as_posix()
    import os
    return Path(os.path.relpath(path.resolve(), base.resolve())).as_posix()
