"""Report of a fleet study (a folder written by ``bumpsim study`` for a study with ``[[fleet]]``).

What a traffic authority asks of a bump: which share of the traffic's crossings reaches field 3
or lifts a tyre, with its 95 % interval, how many such crossings a day, which vehicle class and
which speed band carry them. The page shows the traffic (classes, speed laws, volume), the
verdict in words, the shares per class and per speed band with their intervals, the largest
D(%) of every crossing per class and band, and the tables (``traffic.csv``, ``bands.csv``,
``strata.csv``, the rows).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from ._figures import hover, new_figure, run_colours
from ._page import esc, fmt, kv_table, num, table_html
from ._stats import box_figure
from .crossing import _rel, read_table

__all__ = ["is_fleet", "fleet_sections", "read_fleet", "FIELD3_TARGET"]

#: Share of the traffic's crossings in field 3 above which the verdict is red [-]: the default
#: target of ``critical-speed --fleet``.
FIELD3_TARGET = 0.01

_CRITERIA = (("field3", "field 3"), ("liftoff", "lift-off"))


def is_fleet(folder: Path) -> bool:
    """A fleet study folder: ``summary.json`` (written last) with ``traffic.csv``,
    ``bands.csv``, ``rows.csv`` and ``study.json``."""
    return all((folder / n).is_file()
               for n in ("summary.json", "traffic.csv", "bands.csv", "rows.csv", "study.json"))


def _unitless(frame):
    """Column names without their unit suffix (``p_field3 [-]`` -> ``p_field3``)."""
    return frame.rename(columns=lambda c: c.split(" [", 1)[0])


def read_fleet(folder):
    """``(description dict, traffic, bands, strata, rows)`` DataFrames of a fleet study folder
    (units dropped from the headers; ``strata`` empty if the file is absent)."""
    folder = Path(folder)
    try:
        meta = json.loads((folder / "study.json").read_text())
        meta["_summary"] = json.loads((folder / "summary.json").read_text())
        traffic = _unitless(read_table(folder / "traffic.csv"))
        bands = _unitless(read_table(folder / "bands.csv"))
        strata = (_unitless(read_table(folder / "strata.csv"))
                  if (folder / "strata.csv").is_file() else pd.DataFrame())
        rows = read_table(folder / "rows.csv")
    except (OSError, ValueError) as exc:
        raise InputError(f"{folder}: cannot read the fleet study results: {exc}") from None
    for f in (traffic, bands, strata, rows):
        for col in ("roughness", "obstacle", "group", "vehicle", "band_label"):
            if col in f:
                f[col] = f[col].astype(str)
    return meta, traffic, bands, strata, rows


def speed_law_words(law: dict) -> str:
    """A speed distribution of ``study.json`` in words [km/h]."""
    kind = law.get("distribution", "?")
    if kind == "histogram":
        v = law.get("speed_kmh", [])
        words = (f"measured histogram, {len(v)} classes of {num(v[0])} to {num(v[-1])} km/h"
                 if v else "measured histogram")
    elif kind == "p85":
        words = (f"normal, 85th percentile {num(law.get('v85_kmh'))} km/h, standard deviation "
                 f"{num(law.get('std_kmh'))} km/h")
    else:
        words = (f"{kind}, mean {num(law.get('mean_kmh'))} km/h, standard deviation "
                 f"{num(law.get('std_kmh'))} km/h")
    words += f", within {num(law.get('min_kmh'))}-{num(law.get('max_kmh'))} km/h"
    if law.get("scale", 1.0) != 1.0 or law.get("shift_kmh", 0.0) != 0.0:
        words += f", then x {num(law.get('scale'))} + {num(law.get('shift_kmh'))} km/h"
    return words


def count(value) -> str:
    """A number of vehicles or crossings for people: whole from 100 on or when whole
    (``1,191``, ``3``), else three digits (``99.5``); ``–`` when undefined."""
    if value is None or not np.isfinite(value):
        return "–"
    return f"{value:,.0f}" if abs(value) >= 100 or value == int(value) else fmt(value)


def _inputs(meta, folder):
    st = meta.get("study", {})
    fl = st.get("fleet", {})
    mc = fl.get("monte_carlo", {})
    bands = fl.get("speed_bands", {})
    pairs = [("study", st.get("name", Path(folder).name)), ("folder", str(folder))]
    for c in fl.get("classes", []):
        v = c.get("vehicle", {})
        name = v.get("name", "?") if isinstance(v, dict) else str(v)
        pairs.append((f"class {name}", f"{fmt(100 * c.get('share', 0))} % of the vehicles; "
                      f"speeds: {speed_law_words(c.get('speed', {}))}"))
    if fl.get("vehicles_per_day") is not None:
        pairs.append(("traffic volume", f"{count(fl['vehicles_per_day'])} vehicles per day"))
    if fl.get("speed_limit_kmh") is not None:
        pairs.append(("posted limit", f"{num(fl['speed_limit_kmh'])} km/h"))
    if "quantiles" in bands:
        pairs.append(("speed bands", "quantiles " + ", ".join(
            f"{100 * q:g} %" for q in bands["quantiles"]) + " of each class's law"))
    elif "edges_kmh" in bands:
        pairs.append(("speed bands", "limits " + ", ".join(
            num(e) for e in bands["edges_kmh"]) + " km/h"))
    pairs.append(("roughness", ", ".join(map(str, st.get("roughness", [])))))
    pairs.append(("obstacles", ", ".join(
        str(o.get("label", o.get("name", "?"))) if isinstance(o, dict) else str(o)
        for o in st.get("obstacles", []))))
    design = "stratified over class and speed band" if mc.get("stratified", True) else "plain"
    if mc.get("stratified", True):
        design += f", {mc.get('allocation', 'proportional')} allocation"
    target = mc.get("target_halfwidth")
    asked = mc.get("batch_crossings", "?")
    runs = [sc for sc in meta["_summary"].get("scenarios", []) if sc.get("batches")]
    size = runs[0]["crossings"] // runs[0]["batches"] if runs else asked
    batch = (f"batches of {size} crossings" if size == asked else
             f"batches of {size} crossings ({asked} asked, each stratum's share rounded)")
    pairs.append(("sampling", f"{design}; {batch}, at most {mc.get('crossings', '?')} per "
                  f"scenario" + (f", until every 95 % half-width <= {num(target)}"
                                 if target else "")))
    pairs.append(("crossings run", f"{meta['_summary'].get('n_crossings', '?')}"))
    method = st.get("method", "newmark")
    pairs.append(("integrator", "exact (metrics-only path: exact between road samples and "
                  "contact switches)" if method == "exact"
                  else f"{method}, dt = {num(st.get('dt'))} s"))
    return pairs


def _scenario(frame, runs):
    """The scenario label of each line: ``roughness, obstacle`` (and the run, with several)."""
    label = frame["roughness"] + ", " + frame["obstacle"]
    return frame["run"] + ": " + label if runs > 1 else label


def _verdict(traffic, bands):
    lines = []
    for sc, t in traffic.groupby("_sc", sort=False):
        a = t[t["group"] == "all traffic"].iloc[0]
        parts = []
        for crit, name in _CRITERIA:
            text = (f"{fmt(100 * a[f'p_{crit}'])} % of the crossings with {name} (95 %: "
                    f"{fmt(100 * a[f'p_{crit}_low'])}-{fmt(100 * a[f'p_{crit}_high'])} %)")
            if f"{crit}_per_day" in t and np.isfinite(a[f"{crit}_per_day"]):
                text += f", about {count(a[f'{crit}_per_day'])} a day"
            parts.append(text)
        line = f"{sc}: " + "; ".join(parts) + "."
        classes = t[t["group"] != "all traffic"]
        if len(classes) > 1 and classes["p_field3"].max() > 0:
            worst = classes.loc[classes["p_field3"].idxmax()]
            line += (f" The most exposed class is {worst['group']} "
                     f"({fmt(100 * worst['p_field3'])} % in field 3).")
        line += _fastest(bands[bands["_sc"] == sc])
        lines.append(line)
    return lines


def _fastest(b) -> str:
    """Words for the fastest speed bands that together carry most (over half) of the field-3
    crossings of a scenario, with their share of the traffic; empty if they are all the bands,
    carry no more than their share of the traffic, or there is no field-3 crossing."""
    b = b.sort_values("band", ascending=False)
    if len(b) < 2 or not b["contribution_field3"].sum() > 0:
        return ""
    carried = b["contribution_field3"].cumsum().to_numpy()
    k = int(np.searchsorted(carried, 0.5, side="right")) + 1
    top = b.iloc[:k]
    if k >= len(b) or carried[k - 1] <= top["traffic_share"].sum():
        return ""
    names = ", ".join(top["band_label"].iloc[::-1])
    return (f" The fastest {100 * top['traffic_share'].sum():.3g} % of the traffic (speed "
            f"band{'s' if k > 1 else ''} {names}) carr{'y' if k > 1 else 'ies'} "
            f"{100 * carried[k - 1]:.3g} % of the field-3 crossings.")


def share_figure(frame, *, x, p, low, high, colour, title, y_label, tooltips=(), markers=()):
    """Bars of a probability [-] (shown in %) per category ``x`` (a column of labels or of
    label tuples), its 95 % interval as whiskers; ``markers``: ``(column, legend)`` of other
    shares [-] drawn as dots on the same bars."""
    from bokeh.models import ColumnDataSource, FactorRange, Legend, Whisker
    cats = list(dict.fromkeys(frame[x]))
    fig = new_figure(title, "", y_label, width=1100, height=360 + 30 * bool(markers),
                     x_range=FactorRange(*cats), y_range=(-3, 103))
    if markers:         # below the plot: the bars reach 100 %
        fig.add_layout(Legend(orientation="horizontal", click_policy="hide",
                              label_text_font_size="9pt"), "below")
    palette = dict(zip(dict.fromkeys(frame[colour]), run_colours()))
    src = ColumnDataSource({
        "cat": list(frame[x]), "p": frame[p].to_numpy(float) * 100,
        "lo": frame[low].to_numpy(float) * 100, "hi": frame[high].to_numpy(float) * 100,
        "colour": [palette[c] for c in frame[colour]],
        **{c: frame[c].astype(str).tolist() for c, _ in tooltips},
        **{c: frame[c].to_numpy(float) * 100 for c, _ in markers}})
    bars = fig.vbar(x="cat", top="p", width=0.7, source=src, fill_color="colour",
                    fill_alpha=0.55, line_color="#333")
    fig.add_layout(Whisker(base="cat", lower="lo", upper="hi", source=src, line_color="#222"))
    rends = [bars]
    for (col, legend), shape in zip(markers, ("diamond", "triangle")):
        rends.append(fig.scatter("cat", col, source=src, marker=shape, size=11,
                                 color="#111", legend_label=legend))
    hover(fig, rends, [("", "@cat"), (y_label, "@p{0.00} %"),
                       ("95 % interval", "@lo{0.00} – @hi{0.00} %"),
                       *[(lab, f"@{c}") for c, lab in tooltips],
                       *[(lab, f"@{c}{{0.0}} %") for c, lab in markers]])
    fig.xaxis.major_label_orientation = 0.6 if len(cats) > 8 else 0.0
    return fig


def _key(frame, label, runs, scenarios):
    """Category of each line: ``label`` alone with one scenario, else (scenario, label)."""
    if scenarios > 1 or runs > 1:
        return list(zip(frame["_sc"], frame[label]))
    return list(frame[label])


def fleet_sections(page, folders):
    """Add the sections of one fleet study, or of several shown together, to ``page``."""
    parts = []
    for f in folders:
        meta, traffic, bands, strata, rows = read_fleet(f)
        run = meta.get("study", {}).get("name", Path(f).name)
        if len(folders) > 1:
            run = f"{run} ({Path(f).name})"
        for frame in (traffic, bands, strata, rows):
            frame["run"] = run
        parts.append((f, meta, traffic, bands, strata, rows))
    traffic = pd.concat([p[2] for p in parts], ignore_index=True)
    bands = pd.concat([p[3] for p in parts], ignore_index=True)
    strata = pd.concat([p[4] for p in parts], ignore_index=True)
    rows = pd.concat([p[5] for p in parts], ignore_index=True)
    runs = len(folders)
    for frame in (traffic, bands):
        frame["_sc"] = _scenario(frame, runs)
    if len(strata):
        strata["_sc"] = _scenario(strata, runs)
    n_sc = traffic["_sc"].nunique()

    page.heading("Inputs")
    for f, meta, *_ in parts:
        if runs > 1:
            page.heading(str(f), level=3)
        page.raw(kv_table(_inputs(meta, f)))
        for sc in meta["_summary"].get("scenarios", []):
            if sc.get("text"):
                page.caption(f"Stop: {sc['text']}.")

    page.heading("Verdict")
    page.para("Field 3: some 40 cm segment after the obstacle with D > 60 % on any axle (any "
              "wheel of a full car); lift-off: a tyre left the road. Shares of the traffic's "
              "crossings, each class in its share of the vehicles and at its own speeds, with "
              "95 % intervals:")
    allt = traffic[traffic["group"] == "all traffic"]
    level = "bad" if (allt["p_field3"] > FIELD3_TARGET).any() else (
        "warn" if ((allt["p_field3_high"] > FIELD3_TARGET)
                   | (allt["p_liftoff"] > FIELD3_TARGET)).any() else "ok")
    page.verdict(_verdict(traffic, bands), level)
    page.caption(f"Red: more than {100 * FIELD3_TARGET:g} % of the crossings reach field 3 "
                 f"(the default target of bumpsim critical-speed --fleet, which finds the "
                 f"speed limit that keeps the share under it); amber: the interval or the "
                 f"lift-off share exceeds it.")

    page.heading("Shares per vehicle class")
    t = traffic.copy()
    t["cat"] = _key(t, "group", runs, n_sc)
    t["n_label"] = t["n_crossings"].map(lambda v: f"{int(v)}")
    for crit, name in _CRITERIA:
        page.figure(share_figure(
            t, x="cat", p=f"p_{crit}", low=f"p_{crit}_low", high=f"p_{crit}_high",
            colour="group", title=f"Share of crossings with {name}, per class and for the "
            f"whole traffic, 95 % intervals", y_label=f"{name} [%]",
            tooltips=(("n_label", "crossings"),)))

    page.heading("Speed bands")
    page.para("Which speeds carry the risk: per speed band, the share of its crossings with "
              "the criterion (bar, 95 % interval), the band's share of all such crossings of "
              "the traffic (diamond) and its share of the traffic (triangle). A band that "
              "carries more of the risk than of the traffic is where a lower speed pays.")
    empty = bands[bands["n_crossings"] <= 0]
    if len(empty):
        page.note("Left out of the figures, no vehicle of the traffic at those speeds: "
                  + "; ".join(f"{sc}: {lab}" for sc, lab in zip(empty["_sc"],
                                                                 empty["band_label"])) + ".")
    b = bands[bands["n_crossings"] > 0].copy()
    b["cat"] = _key(b, "band_label", runs, n_sc)
    b["mean_speed"] = b["mean_speed_kmh"].map(lambda v: f"{fmt(v)} km/h")
    b["n_label"] = b["n_crossings"].map(lambda v: f"{int(v)}")
    for crit, name in _CRITERIA:
        page.figure(share_figure(
            b, x="cat", p=f"p_{crit}", low=f"p_{crit}_low", high=f"p_{crit}_high",
            colour="band_label", title=f"Crossings with {name} per speed band",
            y_label=f"{name} in band [%]",
            tooltips=(("mean_speed", "mean speed"), ("n_label", "crossings")),
            markers=((f"contribution_{crit}", f"share of all {name} crossings"),
                     ("traffic_share", "share of the traffic"))))

    page.heading("Largest D(%) of each crossing")
    per = _per_crossing(rows, bands)
    if len(per) and per["max_D_percent"].notna().any():
        factors = ["vehicle", "band"] + (["case"] if n_sc > 1 or runs > 1 else [])
        page.figure(box_figure(per, value="max_D_percent", factors=factors,
                               colour_by="vehicle", title="Largest D(%) of each crossing per "
                               "class and speed band", y_label="largest D(%) [%]",
                               tooltips=(("speed", "speed [km/h]"), ("seed", "road seed"))))
        page.caption("Box: quartiles, bar: median, whiskers: smallest and largest; a dot per "
                     "crossing (hover for its speed and road seed). The crossings of a "
                     "stratified study are not equally many per band: the shares above weigh "
                     "them by the traffic.")
    else:
        page.note("No crossing has a D(%) segment: nothing to show.")

    page.heading("Tables")
    pct = {f"p_{c}{s}": 100 for c, _ in _CRITERIA for s in ("", "_low", "_high")}
    headers = {"group": "group", "share": "share of vehicles [%]", "n_crossings": "crossings",
               "p_field3": "field 3 [%]", "p_field3_low": "low [%]", "p_field3_high": "high [%]",
               "p_liftoff": "lift-off [%]", "p_liftoff_low": "low [%]",
               "p_liftoff_high": "high [%]", "field3_per_day": "field 3 per day",
               "liftoff_per_day": "lift-off per day", "band_label": "band",
               "traffic_share": "share of traffic [%]", "mean_speed_kmh": "mean speed [km/h]",
               "contribution_field3": "share of field-3 crossings [%]",
               "contribution_liftoff": "share of lift-offs [%]", "weight": "weight [%]",
               "roughness": "roughness", "obstacle": "obstacle", "run": "run"}
    scale = {**pct, "share": 100, "traffic_share": 100, "contribution_field3": 100,
             "contribution_liftoff": 100, "weight": 100}
    lead = ["run"] if runs > 1 else []
    lead += ["roughness", "obstacle"]
    for title, frame, cols in (
            ("Traffic", traffic, ["group", "share", "n_crossings", "p_field3", "p_field3_low",
                                  "p_field3_high", "field3_per_day", "p_liftoff",
                                  "p_liftoff_low", "p_liftoff_high", "liftoff_per_day"]),
            ("Speed bands", bands, ["band_label", "traffic_share", "n_crossings",
                                    "mean_speed_kmh", "p_field3", "p_field3_low",
                                    "p_field3_high", "contribution_field3", "p_liftoff",
                                    "contribution_liftoff"]),
            ("Strata (class x band)", strata, ["group", "band_label", "weight", "n_crossings",
                                               "mean_speed_kmh", "p_field3", "p_liftoff"])):
        if not len(frame):
            continue
        show = [c for c in lead + cols if c in frame]
        f = frame[show].copy()
        for c in show:
            if c in scale:
                f[c] = scale[c] * f[c]
        page.raw(f"<h4>{esc(title)}</h4>")
        page.table(f, columns=show, headers=headers)
    page.details(f"All {len(rows)} rows (one per crossing and axle)",
                 table_html(rows.drop(columns=["run"] if runs == 1 else []), max_rows=2000))
    links = " ".join(f'<a href="{esc(_rel(Path(f) / n, page))}">{esc(Path(f).name)}/{n}</a>'
                     for f, *_ in parts
                     for n in ("rows.csv", "traffic.csv", "bands.csv", "strata.csv",
                               "traffic.md")
                     if (Path(f) / n).is_file())
    page.raw(f'<p class="caption">Files: {links}</p>')


def _per_crossing(rows, bands):
    """One line per crossing: its largest D(%) over the axles, class, band label, speed."""
    keys = [c for c in ("run", "crossing", "vehicle", "speed_band", "speed_kmh", "roughness",
                        "obstacle", "seed") if c in rows]
    per = rows.groupby(keys, sort=False, dropna=False)["max_D_percent"].max().reset_index()
    labels = bands.drop_duplicates(["run", "roughness", "obstacle", "band"])
    per = per.merge(labels[["run", "roughness", "obstacle", "band", "band_label"]],
                    left_on=["run", "roughness", "obstacle", "speed_band"],
                    right_on=["run", "roughness", "obstacle", "band"], how="left")
    per["band"] = per["band_label"].fillna(per["speed_band"].astype(str))
    per["case"] = per["roughness"] + ", " + per["obstacle"]
    if per["run"].nunique() > 1:
        per["case"] = per["run"] + ": " + per["case"]
    per["speed"] = per["speed_kmh"].map(fmt)
    per["seed"] = per["seed"].astype(str)
    return per.dropna(subset=["max_D_percent"])
