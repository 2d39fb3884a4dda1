"""Report of one or several studies (folders written by ``bumpsim study``).

What varies is shown, what does not is said: the probabilities of field 3 and of lift-off with
their 95 % Wilson intervals against speed (a curve per vehicle, roughness and obstacle), and the
distributions over the road realisations of the largest D(%) and of the airborne length per
vehicle and speed. A curve or distribution that never changes is named in words; a figure in
which nothing changes at all is replaced by that sentence.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from .crossing import _rel, read_table
from ._page import esc, fmt, kv_table, num, table_html
from ._stats import box_figure, constant_groups, describe_constant, probability_figure

__all__ = ["is_study", "study_sections", "read_study"]


def is_study(folder: Path) -> bool:
    """A ``study`` folder: ``summary.json`` (written last) with ``aggregate.csv``, ``rows.csv``."""
    return all((folder / n).is_file() for n in ("summary.json", "aggregate.csv", "rows.csv")) \
        and (folder / "study.json").is_file()


def read_study(folder):
    """``(description dict, aggregate DataFrame, rows DataFrame)`` of a study folder."""
    folder = Path(folder)
    try:
        meta = json.loads((folder / "study.json").read_text())
        agg = read_table(folder / "aggregate.csv")
        rows = read_table(folder / "rows.csv")
    except (OSError, ValueError) as exc:
        raise InputError(f"{folder}: cannot read the study results: {exc}") from None
    summary = json.loads((folder / "summary.json").read_text())
    meta["_summary"] = summary
    for col in ("vehicle", "roughness", "obstacle"):
        for f in (agg, rows):
            if col in f:
                f[col] = f[col].astype(str)
    return meta, agg, rows


def _group_label(frame, cols):
    return frame[cols].astype(str).agg(", ".join, axis=1) if cols else pd.Series(
        "all", index=frame.index)


def _inputs(meta, folder):
    st = meta.get("study", {})
    vehicles = [v.get("name", "?") if isinstance(v, dict) else str(v)
                for v in st.get("vehicles", [])]
    obstacles = []
    for o in st.get("obstacles", []):
        if isinstance(o, dict):
            extra = f" x{o['count']} every {fmt(o.get('spacing'))} m" if o.get("count", 1) > 1 \
                else ""
            obstacles.append(f"{o.get('label', o.get('name'))} at {fmt(o.get('at'))} m{extra}")
    road = st.get("road", {})
    d = st.get("deficit", {})
    pairs = [("study", st.get("name", Path(folder).name)),
             ("vehicles", ", ".join(vehicles)),
             ("approach speeds" if st.get("driver") else "speeds",
              ", ".join(num(v) for v in st.get("speeds_kmh", [])) + " km/h"),
             *_driver_inputs(st.get("driver")),
             ("roughness", ", ".join(map(str, st.get("roughness", [])))),
             ("obstacles", "; ".join(obstacles)),
             ("road realisations", f"{st.get('realisations', '?')} per roughness level "
                                   f"(base seed {st.get('seed', '?')})"),
             ("road", f"{num(road.get('length'))} m, samples every {num(road.get('dx'))} m, "
                      f"synthesis {road.get('method', '?')}"),
             ("integration step", f"{num(st.get('dt'))} s"),
             ("contact model", str(st.get("contact", "point"))),
             ("comfort computed", "yes" if st.get("comfort") else "no"),
             ("D(%)", f"segments of {num(d.get('segment_length'))} m over "
                      + (f"{num(d['covered_length'])} m" if d.get("covered_length") is not None
                         else "the window rule's length (6 m, or the obstacle's length + "
                              "4.8 m beyond 1.20 m)")
                      + "; fields at "
                      + " % and ".join(num(t) for t in d.get("thresholds", [])) + " %"),
             ("crossings", str(meta.get("n_crossings", "?"))),
             ("folder", str(folder))]
    return pairs


def _driver_inputs(driver):
    """The ``[driver]`` table of a study in words (none for constant speeds)."""
    if not isinstance(driver, dict):
        return []
    h = driver.get("h_cg")
    return [("driver", f"brakes at {num(driver.get('decel_m_s2'))} m/s^2 to "
                       f"{num(driver.get('bump_kmh'))} km/h at the obstacle, then accelerates "
                       f"at {num(driver.get('accel_m_s2'))} m/s^2 back to the approach speed; "
                       + (f"load transfer with h_cg = {num(h)} m" if h is not None
                          else "load transfer from each vehicle's own h_cg"))]


def _first_reaching(g, col, level=0.5):
    hit = g[g[col] >= level]
    return float(hit["speed_kmh"].min()) if len(hit) else None


def _verdict(agg, label_cols):
    lines = []
    agg = agg.copy()
    agg["_g"] = _group_label(agg, label_cols)
    for key, g in agg.groupby("_g", sort=False):
        g = g.sort_values("speed_kmh")
        parts = []
        for col, name in (("p_field3", "P(field 3)"), ("p_liftoff", "P(lift-off)")):
            v = g[col].to_numpy(float)
            if np.all(v == v[0]):
                parts.append(f"{name} = {fmt(100 * v[0])} % at every speed studied")
                continue
            s50 = _first_reaching(g, col)
            if s50 is None:
                parts.append(f"{name} stays below 50 % up to {fmt(g['speed_kmh'].max())} km/h "
                             f"(at most {fmt(100 * v.max())} %)")
            elif s50 == g["speed_kmh"].min():
                parts.append(f"{name} is already {fmt(100 * v[0])} % at the lowest speed, "
                             f"{fmt(s50)} km/h")
            else:
                parts.append(f"{name} reaches 50 % between "
                             f"{fmt(g.loc[g['speed_kmh'] < s50, 'speed_kmh'].max())} and "
                             f"{fmt(s50)} km/h")
        lines.append(f"{key}: " + "; ".join(parts) + ".")
    return lines


def study_sections(page, folders):
    """Add the sections of one study, or of several shown together, to ``page``."""
    metas, aggs, rows_all = [], [], []
    for f in folders:
        meta, agg, rows = read_study(f)
        run = meta.get("study", {}).get("name", Path(f).name)
        if len(folders) > 1:
            run = f"{run} ({Path(f).name})"
        agg["run"] = run
        rows["run"] = run
        metas.append((f, meta))
        aggs.append(agg)
        rows_all.append(rows)
    agg = pd.concat(aggs, ignore_index=True)
    rows = pd.concat(rows_all, ignore_index=True)
    varying = [c for c in ("run", "vehicle", "roughness", "obstacle") if agg[c].nunique() > 1]
    label_cols = [c for c in ("run", "vehicle", "roughness", "obstacle") if c in varying] or \
        ["vehicle"]

    page.heading("Inputs")
    for f, meta in metas:
        if len(metas) > 1:
            page.heading(str(f), level=3)
        page.raw(kv_table(_inputs(meta, f)))
        if not meta["_summary"].get("complete", True):
            page.note("This study is not complete: the figures and tables show the crossings "
                      "finished so far.")

    page.heading("Verdict")
    page.para("P(field 3): some 40 cm segment after the obstacle with D > 60 % on any axle "
              "(any wheel of a full car); P(lift-off): a tyre left the road. Speeds at which a "
              "probability reaches 50 %:")
    lines = _verdict(agg, label_cols)
    level = "bad" if (agg["p_field3"] >= 0.5).any() else (
        "warn" if (agg["p_liftoff"] > 0).any() else "ok")
    page.verdict(lines, level)

    page.heading("Probabilities against speed")
    agg["_g"] = _group_label(agg, label_cols)
    for col, name in (("field3", "P(field 3)"), ("liftoff", "P(lift-off)")):
        p = f"p_{col}"
        consts = constant_groups(agg, "_g", p)
        total = agg["_g"].nunique()
        words = describe_constant(name, " %", {k: 100 * v for k, v in consts.items()}, total)
        if consts and len(consts) == total and len(set(consts.values())) == 1:
            page.note(words)
            continue
        page.figure(probability_figure(
            agg, x="speed_kmh", p=p, low=f"{p}_low", high=f"{p}_high", group="_g",
            n="n_crossings", title=f"{name} against speed, 95 % Wilson intervals",
            y_label=f"{name} [%]"))
        if words:
            page.note(words)

    page.heading("Distributions over the road realisations")
    per = _per_crossing(rows)
    factors = [c for c in ("vehicle", "speed_kmh") if c in per]
    extra = [c for c in ("run", "roughness", "obstacle") if per[c].nunique() > 1]
    per["case"] = _group_label(per, extra) if extra else per["vehicle"]
    if extra:
        factors = ["vehicle", "speed_kmh", "case"]
    per["speed_kmh"] = per["speed_kmh"].map(lambda v: f"{num(v)} km/h")
    colour_by = "case" if extra else "vehicle"
    tips = (("realisation", "realisation"), ("seed", "seed"), ("case", "case"))
    for value, name, unit in (("max_D_percent", "largest D(%) of the crossing", "%"),
                              ("airborne_length_m", "airborne length, both axles", "m"),
                              ("vdv_cg_m_s1_75", "VDV at the centre of gravity",
                               "m/s^1.75")):
        if value not in per or per[value].isna().all():
            continue
        per["_k"] = per[factors].astype(str).agg(" / ".join, axis=1)
        consts = constant_groups(per, "_k", value)
        total = per["_k"].nunique()
        if consts and len(consts) == total and len(set(consts.values())) == 1:
            page.note(f"{name} = {fmt(next(iter(consts.values())))} {unit} in every crossing: "
                      "nothing varies (the figure is left out).")
            continue
        page.figure(box_figure(per, value=value, factors=factors, colour_by=colour_by,
                               title=f"{name} per vehicle and speed", y_label=f"{name} [{unit}]",
                               tooltips=tips))
        note = (f"Box: quartiles, bar: median, whiskers: smallest and largest; a dot per "
                f"crossing (hover for its realisation and seed).")
        if consts:
            note += " " + describe_constant(name, f" {unit}", consts, total)
        page.caption(note)

    page.heading("Tables")
    show = [c for c in ["run", "vehicle", "speed_kmh", "roughness", "obstacle", "n_crossings",
                        "p_field3", "p_field3_low", "p_field3_high", "p_liftoff", "p_liftoff_low",
                        "p_liftoff_high", "mean_max_D_percent", "mean_airborne_length_m"]
            if c in agg and (c != "run" or len(folders) > 1)]
    t = agg.copy()
    for c in show:
        if c.startswith("p_"):
            t[c] = 100 * t[c]
    page.raw("<h4>Probabilities per case</h4>")
    page.table(t, columns=show, headers={
        "speed_kmh": "speed [km/h]", "n_crossings": "n", "p_field3": "P(field 3) [%]",
        "p_field3_low": "low [%]", "p_field3_high": "high [%]", "p_liftoff": "P(lift-off) [%]",
        "p_liftoff_low": "low [%]", "p_liftoff_high": "high [%]",
        "mean_max_D_percent": "mean max D [%]", "mean_airborne_length_m": "mean airborne [m]"})
    page.details(f"All {len(rows)} rows (one per crossing and axle)",
                 table_html(rows.drop(columns=["run"] if len(folders) == 1 else []),
                            max_rows=2000))
    links = " ".join(f'<a href="{esc(_rel(Path(f) / n, page))}">{esc(Path(f).name)}/{n}</a>'
                     for f, _ in metas for n in ("rows.csv", "aggregate.csv")
                     if (Path(f) / n).is_file())
    page.raw(f'<p class="caption">Files: {links}</p>')


def _per_crossing(rows):
    """One row per crossing: largest D over both axles, airborne length summed over the axles."""
    keys = [c for c in ("run", "crossing", "vehicle", "speed_kmh", "roughness", "obstacle",
                        "realisation", "seed") if c in rows]
    agg = {"max_D_percent": "max", "airborne_length_m": "sum"}
    if "vdv_cg_m_s1_75" in rows:
        agg["vdv_cg_m_s1_75"] = "first"
    agg = {k: v for k, v in agg.items() if k in rows}
    return rows.groupby(keys, sort=False, dropna=False).agg(agg).reset_index()
