"""The explorer's computation (:func:`run_case`), page (:func:`make_document`) and server."""
from __future__ import annotations

import dataclasses
import json
import math
import time

import numpy as np

from ..errors import InputError

__all__ = ["ExploreCase", "run_case", "make_document", "serve", "ROUGHNESS_CHOICES",
           "ROAD_LENGTHS", "is_full_car"]

#: Roughness levels offered: a flat road, the paper's two Dodds & Robson levels, ISO 8608 A-E.
ROUGHNESS_CHOICES = ["none", "very-good-principal", "average-principal", "A", "B", "C", "D", "E"]
#: Comfort weightings offered (ISO 2631-1 Wk for vertical whole-body vibration), or none.
COMFORT_CHOICES = ["Wk", "off"]
#: Road lengths offered [m]; the obstacle stays at ``obstacle_at`` (25 m), so a longer road
#: shows how the vehicle settles after it (the update time grows with the length).
ROAD_LENGTHS = [60.0, 100.0, 150.0]
#: Range of the lateral-offset slider [m]: the full car's centre line from the lane's.
OFFSET_RANGE = (-1.0, 1.0)


@dataclasses.dataclass
class ExploreCase:
    """One crossing as chosen in the explorer (speed in km/h as shown; everything else SI).

    Parameters
    ----------
    vehicle : str
        Preset name or TOML path.
    speed_kmh : float
        Forward speed [km/h].
    obstacle : str
        Obstacle preset (``paper``, ``it-50``, ...) or ``none``.
    obstacle_length, obstacle_height : float or None
        Resize the preset: length along the road [m], height [m] (None: the preset's).
    roughness : str
        One of :data:`ROUGHNESS_CHOICES`.
    seed : int
        Road generator seed.
    contact : str
        Tyre contact model (``bumpsim.enveloping.CONTACT_MODELS``).
    comfort : str
        ``"Wk"`` (ISO 2631-1) or ``"off"``.
    road_length : float
        Road length [m].
    obstacle_at : float
        Start ``x_b`` of the obstacle [m].
    dt : float
        Integration step [s].
    lateral_offset : float
        Full car only: the vehicle's centre line from the lane's [m], positive to the left
        (SPEC-vehicles V2: the left wheels run at ``offset + T/2``); 0 for a half car.
    """
    vehicle: str = "passenger-car"
    speed_kmh: float = 40.0
    obstacle: str = "paper"
    obstacle_length: float | None = None
    obstacle_height: float | None = None
    roughness: str = "very-good-principal"
    seed: int = 1
    contact: str = "point"
    comfort: str = "Wk"
    road_length: float = 60.0
    obstacle_at: float = 25.0
    dt: float = 1e-4
    lateral_offset: float = 0.0

    def profile(self, two_track=False):
        """The road: roughness plus the obstacle.

        Parameters
        ----------
        two_track : bool
            A road with its own left and right roughness tracks, each wheel line seeing the
            obstacles that cover it (a full car on a generated road, SPEC-vehicles V2, as
            ``bumpsim simulate`` makes it); else the one-track road of the half car.

        Returns
        -------
        Profile or TwoTrackProfile
        """
        from ..road import default_road
        opts = {k: v for k, v in (("length", self.obstacle_length),
                                  ("height", self.obstacle_height)) if v is not None}
        obstacle = None if self.obstacle == "none" else self.obstacle
        if not two_track:
            return default_road(self.roughness, int(self.seed), self.road_length, 0.05,
                                obstacle=obstacle, obstacle_at=self.obstacle_at, **opts)
        from ..road import TwoTrackProfile, obstacle_preset, roughness_profile, synthesize_two_track
        obstacles = [] if obstacle is None else [obstacle_preset(obstacle, self.obstacle_at,
                                                                 **opts)]
        if self.roughness == "none":
            flat = roughness_profile("none", int(self.seed), self.road_length, 0.05)
            return TwoTrackProfile.from_roughness(flat, None, obstacles)
        return synthesize_two_track(self.roughness, self.road_length, 0.05, int(self.seed),
                                    obstacles=obstacles)


def is_full_car(vehicle) -> bool:
    """Whether ``vehicle`` has wheels on both sides (a :class:`bumpsim.FullCar`)."""
    from ..fullcar import FullCar
    return isinstance(vehicle, FullCar)


def run_case(case: ExploreCase):
    """Simulate ``case``: ``(CrossingResult, summary dict, seconds taken)``.

    Raises
    ------
    InputError
        Impossible inputs (unknown preset, bad TOML, speed <= 0, obstacle too close to the
        road's ends).
    """
    from ..io import load_vehicle
    from ..output.crossing import crossing_tables, crossing_windows, deficit_summary
    from ..simulate import check_inputs, simulate
    if not (math.isfinite(case.speed_kmh) and case.speed_kmh > 0):
        raise InputError(f"speed must be > 0 [km/h], got {case.speed_kmh!r}")
    from ..road import obstacle_names
    if case.obstacle != "none" and case.obstacle not in obstacle_names():
        raise InputError(f"unknown obstacle {case.obstacle!r}; known: "
                         f"{', '.join(obstacle_names())}, none")
    if not math.isfinite(case.lateral_offset):
        raise InputError(f"lateral offset must be finite [m], got {case.lateral_offset!r}")
    t0 = time.perf_counter()
    vehicle = load_vehicle(case.vehicle)
    full = is_full_car(vehicle)
    if not full and case.lateral_offset != 0.0:
        raise InputError("a lateral offset applies to a full car (a half car has no sides)")
    profile = case.profile(two_track=full)
    wheelbase = vehicle.A + vehicle.B
    x_b = None if case.obstacle == "none" else case.obstacle_at
    if x_b is not None and x_b < profile.start + wheelbase:
        raise InputError(f"the obstacle at {x_b:g} m must lie at least one wheelbase "
                         f"({wheelbase:g} m) from the road start")
    check_inputs(vehicle, profile, case.speed_kmh / 3.6, case.dt)
    # the D(%) windows of every command (bumpsim.metrics.deficit_window), checked before the run
    windows = crossing_windows(vehicle, profile, None if x_b is None else [x_b],
                               source="obstacle")
    extra = {"lateral_offset": case.lateral_offset} if full else {}
    result = simulate(vehicle, profile, case.speed_kmh / 3.6, dt=case.dt, contact=case.contact,
                      **extra)
    deficit, liftoffs = crossing_tables(result, windows)
    # the page shows the comfort at one point and no road-load figures: only those are
    # computed (the ISO 2631-1 evaluation of three body points and the road load took two
    # thirds of an update)
    summary = result.summary(None, comfort=False, road_load=False)
    if case.comfort != "off":
        summary["comfort"] = _comfort_shown(result, full)
    summary["obstacle_start_m"] = x_b
    summary["deficit"] = deficit_summary(deficit, windows, result.tyre_names)
    summary["explore_case"] = dataclasses.asdict(case)
    return result, summary, time.perf_counter() - t0


def _comfort_shown(result, full) -> dict:
    """ISO 2631-1 comfort (Wk) where the page shows it: ``{"seat": ...}`` at the driver's seat
    of a full car, ``{"cg": ...}`` at the CG of a half car; the values of
    :meth:`bumpsim.CrossingResult.comfort` there (the same evaluation of the same record)."""
    from ..comfort import seat_comfort
    a = result.qddot
    coords = result.system.coordinates
    heave, pitch = a[:, coords.index("heave")], a[:, coords.index("pitch")]
    if full:
        car = result.vehicle
        return {"seat": seat_comfort(result.t, heave, pitch, a[:, coords.index("roll")],
                                     car.seat_x, car.seat_y)}
    cg = seat_comfort(result.t, heave, pitch, np.zeros_like(heave), 0.0, 0.0)
    for key in ("seat_x_m", "seat_y_m"):
        cg.pop(key)
    return {"cg": cg}


def worst_deficit(summary, tyres=None) -> dict:
    """``{tyre: (D [%], field, x_start [m], x_end [m])}`` of the worst segment per tyre (the
    axles ``front``, ``rear`` of a half car, the wheels ``fl`` ... of a full car), of
    ``tyres`` only if given."""
    out = {}
    for s in summary.get("deficit", {}).get("segments", []):
        if tyres is not None and s["axle"] not in tyres:
            continue
        if s["axle"] not in out or s["D_percent"] > out[s["axle"]][0]:
            out[s["axle"]] = (float(s["D_percent"]), int(s["field"]), float(s["x_start_m"]),
                              float(s["x_end_m"]))
    return out


# ---- the page ------------------------------------------------------------------------------
_AXLES = ("front", "rear")
_AXLE_COLOURS = {"front": "#1f5fa8", "rear": "#c8471b"}
_FIELD_COLOURS = {1: "#3a9a4f", 2: "#e6a117", 3: "#c0392b"}
_WHEEL_WORDS = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right"}
_SLOTS = 2       # curves per figure: the two axles of a half car, or the chosen wheel


def _axle_of(tyre) -> str:
    """The axle (``front``/``rear``) of a tyre name (``front``, ``fl``, ``rr`` ...)."""
    return "front" if tyre in ("front", "fl", "fr") else "rear"


def shown_tyres(result, wheel) -> tuple:
    """The tyres a view shows: both axles of a half car; the chosen ``wheel`` of a full car."""
    names = tuple(result.tyre_names)
    if len(names) == 2:
        return names
    if wheel not in names:
        raise InputError(f"unknown wheel {wheel!r}; the full car has {', '.join(names)}")
    return (wheel,)


_DOWNLOAD_CSV = """
const d = src.data;
const cols = Object.keys(d).filter(k => k !== 'index');
const n = cols.length ? d[cols[0]].length : 0;
const lines = [cols.join(',')];
for (let i = 0; i < n; i++) { lines.push(cols.map(c => d[c][i]).join(',')); }
const blob = new Blob([lines.join('\\n') + '\\n'], {type: 'text/csv'});
const a = document.createElement('a');
a.href = URL.createObjectURL(blob); a.download = name.text || 'bumpsim-run.csv';
document.body.appendChild(a); a.click(); a.remove();
"""

_DOWNLOAD_JSON = """
const blob = new Blob([js.data['text'][0]], {type: 'application/json'});
const a = document.createElement('a');
a.href = URL.createObjectURL(blob); a.download = (name.text || 'bumpsim-run') + '.json';
document.body.appendChild(a); a.click(); a.remove();
"""


def make_document(doc, defaults: ExploreCase | None = None, wheel: str = "fl"):
    """Build the explorer page in the Bokeh document ``doc``.

    A half car shows both axles in every view; a full car the chosen ``wheel`` (``fl``, ``fr``,
    ``rl``, ``rr``) in the force, tyre-path and D(%) views, its lateral offset on a slider.
    Changing the wheel redraws the last crossing without simulating it again.
    """
    from bokeh.core.properties import value as literal
    from bokeh.layouts import column, row
    from bokeh.models import (Button, ColumnDataSource, CustomJS, Div, HoverTool, NumericInput,
                              Select, Slider, Span, Spinner, TextInput)
    from bokeh.plotting import figure

    from ..enveloping import CONTACT_MODELS
    from ..fullcar import CORNERS, FULL_CAR_PRESETS
    from ..road import obstacle_names
    from ..vehicles import PRESETS

    presets = list(PRESETS) + list(FULL_CAR_PRESETS)
    case = dataclasses.replace(defaults or ExploreCase())
    w = {}
    w["vehicle"] = Select(title="vehicle", value=case.vehicle if case.vehicle in presets else
                          "TOML file", options=presets + ["TOML file"], width=170,
                          css_classes=["bumpsim-vehicle"])
    w["toml"] = TextInput(title="vehicle TOML path", value="" if case.vehicle in presets else
                          case.vehicle, width=230, css_classes=["bumpsim-toml"])
    w["speed"] = Spinner(title="speed [km/h]", value=case.speed_kmh, low=1, high=250, step=5,
                         width=110, css_classes=["bumpsim-speed"])
    w["obstacle"] = Select(title="obstacle", value=case.obstacle,
                           options=obstacle_names() + ["none"], width=130,
                           css_classes=["bumpsim-obstacle"])
    w["length"] = NumericInput(title="length [m] (blank: preset)", value=case.obstacle_length,
                               mode="float", low=0.05, width=150, css_classes=["bumpsim-length"])
    w["height"] = NumericInput(title="height [m] (blank: preset; < 0: a dip)",
                               value=case.obstacle_height, mode="float", width=230,
                               css_classes=["bumpsim-height"])
    w["roughness"] = Select(title="roughness", value=case.roughness, options=ROUGHNESS_CHOICES,
                            width=170, css_classes=["bumpsim-roughness"])
    w["seed"] = Spinner(title="road seed", value=case.seed, low=0, step=1, mode="int", width=90,
                        css_classes=["bumpsim-seed"])
    w["road"] = Select(title="road length [m]", value=f"{case.road_length:g}",
                       options=sorted({f"{v:g}" for v in ROAD_LENGTHS + [case.road_length]},
                                      key=float),
                       width=110, css_classes=["bumpsim-road-length"])
    w["contact"] = Select(title="tyre contact", value=case.contact,
                          options=sorted(CONTACT_MODELS), width=120,
                          css_classes=["bumpsim-contact"])
    w["comfort"] = Select(title="comfort weighting", value=case.comfort,
                          options=COMFORT_CHOICES, width=120, css_classes=["bumpsim-comfort"])
    # full car only: the wheel shown, the lateral offset (disabled for a half car)
    wheel_w = Select(title="wheel shown (full car)", value=wheel, options=list(CORNERS),
                     width=150, css_classes=["bumpsim-wheel"])
    offset_w = Slider(title="lateral offset [m] (full car, + left)", value=case.lateral_offset,
                      start=OFFSET_RANGE[0], end=OFFSET_RANGE[1], step=0.05, width=260,
                      css_classes=["bumpsim-offset"])

    verdict = Div(text="", width=1100, css_classes=["bumpsim-verdict"])
    status = Div(text="", width=1100, css_classes=["bumpsim-status"])
    ts_src = ColumnDataSource({})
    json_src = ColumnDataSource({"text": ["{}"]})
    name_div = Div(text="bumpsim-run.csv", visible=False)

    empty = {"x": [], "F": [], "road": [], "wheel": []}
    srcs = [ColumnDataSource(dict(empty)) for _ in range(_SLOTS)]
    lo_srcs = [ColumnDataSource({"x0": [], "x1": [], "top": [], "length": []})
               for _ in range(_SLOTS)]
    d_src = ColumnDataSource({"x": [], "D": [], "colour": [], "axle": [], "seg": [], "w": [],
                              "line": [], "alpha": []})

    tools = "pan,wheel_zoom,box_zoom,reset,save"
    f_force = figure(title="contact force against the tyre's own position", width=1100,
                     height=300, tools=tools, x_axis_label="tyre position x [m]",
                     y_axis_label="contact force [kN]", active_scroll="wheel_zoom")
    f_tyre = figure(title="tyre path: wheel (unsprung mass) and road under it", width=1100,
                    height=260, tools=tools, x_range=f_force.x_range,
                    x_axis_label="tyre position x [m]", y_axis_label="vertical position [mm]",
                    active_scroll="wheel_zoom")
    f_d = figure(title="D(%) per segment", width=1100, height=260, tools=tools,
                 x_axis_label="segment position x [m]", y_axis_label="D [%]", y_range=(0, 105),
                 active_scroll="wheel_zoom")
    statics, lines, hovers, labels = [], [], [], {}
    for k, a in enumerate(_AXLES):
        col = _AXLE_COLOURS[a]
        ln = f_force.line("x", "F", source=srcs[k], color=col, line_width=1.4,
                          legend_label=f"{a} axle")
        h_force = HoverTool(renderers=[ln], mode="vline", tooltips=[
            ("tyre", f"{a} axle"), ("x", "@x{0.00} m"), ("force", "@F{0.00} kN")])
        f_force.add_tools(h_force)
        q = f_force.quad(left="x0", right="x1", bottom=0, top="top", source=lo_srcs[k],
                         fill_color="#c0392b", fill_alpha=0.18, line_alpha=0,
                         legend_label="tyre airborne")
        f_force.add_tools(HoverTool(renderers=[q], tooltips=[
            ("lift-off", "@x0{0.00} – @x1{0.00} m"), ("length", "@length{0.000} m")]))
        statics.append(Span(location=0, dimension="width", line_color=col, line_dash="dashed"))
        f_force.add_layout(statics[k])
        rl = f_tyre.line("x", "road", source=srcs[k], color="#888", line_width=1,
                         legend_label=f"road under {a} tyre")
        wl = f_tyre.line("x", "wheel", source=srcs[k], color=col, line_width=1.3,
                         legend_label=f"{a} wheel")
        h_tyre = HoverTool(renderers=[wl], mode="vline", tooltips=[
            ("tyre", f"{a} axle"), ("x", "@x{0.00} m"), ("wheel", "@wheel{0.0} mm"),
            ("road", "@road{0.0} mm")])
        f_tyre.add_tools(h_tyre)
        lines.append((ln, rl, wl))
        hovers.append((h_force, h_tyre))
    bars = f_d.vbar(x="x", width="w", top="D", source=d_src, fill_color="colour",
                    line_color="line", fill_alpha="alpha")
    f_d.add_tools(HoverTool(renderers=[bars], tooltips=[("tyre", "@axle"), ("segment", "@seg"),
                                                        ("D", "@D{0.0} %")]))
    for t in (20, 60):
        f_d.add_layout(Span(location=t, dimension="width", line_dash="dashed", line_color="#555"))
    for f in (f_force, f_tyre):
        f.legend.click_policy = "hide"
        f.legend.location = "top_right"
        f.toolbar.logo = None
    f_d.toolbar.logo = None

    def legend_item(fig, renderer):
        return next(i for i in fig.legend.items if renderer in i.renderers)

    b_csv = Button(label="Download CSV (time series)", width=220,
                   css_classes=["bumpsim-download-csv"])
    b_csv.js_on_click(CustomJS(args={"src": ts_src, "name": name_div}, code=_DOWNLOAD_CSV))
    b_json = Button(label="Download JSON (summary)", width=220,
                    css_classes=["bumpsim-download-json"])
    b_json.js_on_click(CustomJS(args={"js": json_src, "name": name_div}, code=_DOWNLOAD_JSON))

    def chosen_vehicle():
        veh = w["vehicle"].value
        if veh == "TOML file":
            veh = (w["toml"].value or "").strip()
            if not veh:
                raise InputError("give the path of a vehicle TOML file")
        return veh

    def current_case(full):
        return dataclasses.replace(
            case, vehicle=chosen_vehicle(), speed_kmh=float(w["speed"].value or 0),
            obstacle=w["obstacle"].value,
            obstacle_length=(None if w["length"].value in (None, "") else float(w["length"].value)),
            obstacle_height=(None if w["height"].value in (None, "") else float(w["height"].value)),
            roughness=w["roughness"].value, seed=int(w["seed"].value or 0),
            road_length=float(w["road"].value),
            contact="point" if full else w["contact"].value, comfort=w["comfort"].value,
            lateral_offset=float(offset_w.value) if full else 0.0)

    last = {}

    def draw():
        """The views of the last crossing for the tyres chosen."""
        t0 = time.perf_counter()
        result, summary, c = last["result"], last["summary"], last["case"]
        tyres = shown_tyres(result, wheel_w.value)
        full = len(result.tyre_names) == 4
        ts = result.timeseries
        for k in range(_SLOTS):
            ln, rl, wl = lines[k]
            if k >= len(tyres):
                srcs[k].data = dict(empty)
                lo_srcs[k].data = {"x0": [], "x1": [], "top": [], "length": []}
                statics[k].visible = False
                for fig, r in ((f_force, ln), (f_tyre, rl), (f_tyre, wl)):
                    legend_item(fig, r).visible = False
                continue
            tyre = tyres[k]
            axle = _axle_of(tyre)
            words = f"{_WHEEL_WORDS[tyre]} wheel" if full else f"{tyre} axle"
            srcs[k].data = {"x": ts[f"x_{axle}_m"].to_numpy(),
                            "F": ts[f"force_{tyre}_N"].to_numpy() / 1e3,
                            "road": ts[f"road_{tyre}_m"].to_numpy() * 1e3,
                            "wheel": ts[f"wheel_{tyre}_m"].to_numpy() * 1e3}
            if labels.get(k) != words:      # labels only when they change: each change
                labels[k] = words            # re-lays the figure out in the page
                for hover in hovers[k]:      # the tyre in words: no column of strings to send
                    hover.tooltips = [("tyre", words)] + hover.tooltips[1:]
                for fig, r, text in ((f_force, ln, words),
                                     (f_tyre, rl, f"road under the {words}"),
                                     (f_tyre, wl, words)):
                    legend_item(fig, r).label = literal(text)
            statics[k].location = summary["static_load_N"][tyre] / 1e3
            statics[k].visible = True
            lo = [r for r in summary["liftoffs"] if r["axle"] == tyre]
            top = float(ts[f"force_{tyre}_N"].max()) / 1e3
            lo_srcs[k].data = {"x0": [r["x_start_m"] for r in lo],
                               "x1": [r["x_end_m"] for r in lo], "top": [top] * len(lo),
                               "length": [r["length_m"] for r in lo]}
            for fig, r in ((f_force, ln), (f_tyre, rl), (f_tyre, wl)):
                legend_item(fig, r).visible = True
        segs = [s for s in summary["deficit"]["segments"] if s["axle"] in tyres]
        shift = {tyres[0]: -0.1, tyres[-1]: 0.1} if len(tyres) == 2 else {tyres[0]: 0.0}
        d_src.data = {
            "x": [0.5 * (s["x_start_m"] + s["x_end_m"]) + shift[s["axle"]] for s in segs],
            "w": [0.18 if len(tyres) == 2 else 0.36] * len(segs),
            "D": [s["D_percent"] for s in segs],
            "colour": [_FIELD_COLOURS[int(s["field"])] for s in segs],
            "axle": [s["axle"] for s in segs],
            "line": ["#222" if s["axle"] == tyres[0] else "#fff" for s in segs],
            "alpha": [0.95 if s["axle"] == tyres[0] else 0.55 for s in segs],
            "seg": [f"{s['x_start_m']:.2f}–{s['x_end_m']:.2f} m" for s in segs]}
        f_d.title.text = ("D(%) per segment, front axle dark outlined, rear lighter (green: "
                          "field 1, amber: 2, red: 3)" if not full else
                          f"D(%) per segment, {_WHEEL_WORDS[tyres[0]]} wheel (green: field 1, "
                          f"amber: 2, red: 3)")
        last["views"] = last.get("views", 0) + 1
        verdict.text = _verdict_html(c, summary, tyres, last["views"])
        return time.perf_counter() - t0

    def report(drawn, redrawn=False):
        c, ts, seconds = last["case"], last["result"].timeseries, last["seconds"]
        what = (f"redrawn in {drawn * 1e3:.0f} ms (the crossing was computed in "
                f"{seconds * 1e3:.0f} ms)" if redrawn else
                f"computed in {seconds * 1e3:.0f} ms, drawn in {drawn * 1e3:.0f} ms")
        status.text = (f'<span class="bumpsim-timing" data-compute-ms="{seconds * 1e3:.0f}" '
                       f'data-draw-ms="{drawn * 1e3:.0f}" data-road-m="{c.road_length:g}" '
                       f'data-view="{last["views"]}">'
                       f'{what}</span> ({len(ts)} output '
                       f"instants, "
                       f"dt = {c.dt:g} s, road {c.road_length:g} m with the obstacle at "
                       f"{c.obstacle_at:g} m"
                       + (f", lateral offset {c.lateral_offset:+.2f} m" if
                          len(last["result"].tyre_names) == 4 else "") + ")")

    def update():
        try:
            from ..io import load_vehicle
            full = is_full_car(load_vehicle(chosen_vehicle()))
            wheel_w.disabled = offset_w.disabled = not full
            w["contact"].disabled = full          # the full car has point tyres only
            c = current_case(full)
            result, summary, seconds = run_case(c)
        except (InputError, ValueError) as exc:
            status.text = f'<span class="error" style="color:#b00">Not computed: ' \
                          f'{_esc(str(exc))}</span>'
            return
        last.update(result=result, summary=summary, case=c, seconds=seconds)
        drawn = draw()
        ts = result.timeseries
        ts_src.data = {k: ts[k].to_numpy() for k in ts.columns}
        json_src.data = {"text": [json.dumps(_finite(summary), indent=1)]}
        name_div.text = (f"bumpsim-{_slug(c.vehicle)}-{c.speed_kmh:g}kmh-{_slug(c.obstacle)}-"
                         f"{_slug(c.roughness)}-seed{c.seed}"
                         + (f"-offset{c.lateral_offset:g}m" if full else "") + ".csv")
        report(drawn)

    def redraw():
        if "result" in last:
            report(draw(), redrawn=True)

    def changed(attr, old, new):
        update()

    for widget in w.values():
        widget.on_change("value", changed)
    offset_w.on_change("value_throttled", changed)     # once the handle is released
    wheel_w.on_change("value", lambda attr, old, new: redraw())
    update()
    controls = column(row(w["vehicle"], w["toml"], w["speed"], w["contact"], w["comfort"]),
                      row(w["obstacle"], w["length"], w["height"], w["roughness"], w["seed"],
                          w["road"]),
                      row(wheel_w, offset_w),
                      row(b_csv, b_json, name_div))
    intro = Div(text="<h2 style='margin:4px 0'>bumpsim explore</h2><p style='margin:0'>One "
                     "crossing of a half car (both axles shown) or a full car (the wheel "
                     "chosen, its lateral offset on the slider); change any input and the "
                     "figures follow. Drag to pan, wheel to zoom, hover for values.</p>",
                width=1100)
    doc.add_root(column(intro, controls, verdict, status, f_force, f_tyre, f_d))
    doc.title = "bumpsim explore"


def _esc(text):
    import html
    return html.escape(text, quote=True)


def _slug(text):
    import re
    return re.sub(r"[^A-Za-z0-9.]+", "-", str(text).rsplit("/", 1)[-1]).strip("-") or "run"


def _finite(obj):
    """``obj`` with every non-finite float replaced by None (JSON has no nan)."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _verdict_html(case, summary, tyres=None, view=0):
    """The verdict line of the page: the worst D(%) of the tyres shown (``#worst-d``, its value,
    speed, tyres, lateral offset and the view's number as data attributes), every wheel's worst
    for a full car, the lift-offs and the comfort (at the seat of a full car, at the CG of a
    half car)."""
    worst = worst_deficit(summary, tyres)
    every = worst_deficit(summary)
    full = len(summary.get("static_load_N", {})) == 4
    shown = ",".join(tyres or sorted(every))
    parts = []
    if worst:
        d_max = max(v[0] for v in worst.values())
        whose = f" ({_WHEEL_WORDS.get(tyres[0], tyres[0])} wheel)" if full and tyres else ""
        parts.append(f'worst D{whose} = <b><span id="worst-d" data-value="{d_max!r}" '
                     f'data-speed="{case.speed_kmh:g}" data-tyres="{shown}" '
                     f'data-offset="{case.lateral_offset:g}" data-view="{view}">'
                     f'{d_max:.1f} %</span></b>')
        for a, (d, field, x0, x1) in worst.items():
            parts.append(f"{a}: {d:.1f} % over {x0:.2f}–{x1:.2f} m (field {field})")
        if full:
            parts.append("all wheels: " + ", ".join(f"{a} {v[0]:.1f} %"
                                                    for a, v in every.items()))
    else:
        parts.append(f'<span id="worst-d" data-value="" data-speed="{case.speed_kmh:g}" '
                     f'data-tyres="{shown}" data-offset="{case.lateral_offset:g}" '
                     f'data-view="{view}">D(%) not computed: no obstacle on this road</span>')
    lo = summary["liftoffs"]
    if lo:
        k = max(lo, key=lambda r: r["length_m"])
        parts.append(f'<span id="liftoffs" data-count="{len(lo)}">{len(lo)} lift-off(s)</span>, '
                     f"longest {k['length_m']:.2f} m ({k['axle']})")
    else:
        parts.append('<span id="liftoffs" data-count="0">no lift-off</span>')
    comfort = summary.get("comfort", {})
    where, at = ("seat", "the driver's seat") if "seat" in comfort else ("cg", "the CG")
    point = comfort.get(where)
    if point:
        parts.append(f'comfort at {at}: <span id="vdv" data-value="{point["vdv_m_s1_75"]!r}">'
                     f'VDV {point["vdv_m_s1_75"]:.2f} m/s<sup>1.75</sup></span>, a<sub>w</sub> '
                     f'{point["a_w_m_s2"]:.2f} m/s², {_esc(point["comfort_label"])}')
    else:
        parts.append("comfort not computed")
    return ("<div style='font-size:14px;padding:4px 8px;background:#f4f4f4;"
            "border-left:4px solid #555'>" + " &nbsp;·&nbsp; ".join(parts) + "</div>")


def serve(port=5006, *, defaults: ExploreCase | None = None, show=print, warm=True):
    """Run the explorer on ``http://127.0.0.1:PORT/`` until SIGINT or SIGTERM; return 0.

    Parameters
    ----------
    port : int
        TCP port; 0 picks a free one.
    defaults : ExploreCase, optional
        The first case shown.
    show : callable
        Called with the URL once the server listens.
    warm : bool
        Run the first case once before listening (compiles the kernel: the first view is fast).
    """
    import signal

    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server
    from tornado.ioloop import IOLoop

    if warm:
        run_case(defaults or ExploreCase())
    app = Application(FunctionHandler(lambda doc: make_document(doc, defaults)))
    loop = IOLoop.current()
    try:
        server = Server({"/": app}, io_loop=loop, address="127.0.0.1", port=int(port),
                        allow_websocket_origin=["127.0.0.1", "localhost"])
    except OSError as exc:
        raise InputError(f"cannot listen on 127.0.0.1:{port}: {exc.strerror or exc}") from None
    server.start()
    url = f"http://127.0.0.1:{server.port}/"

    def stop(*_):
        loop.add_callback_from_signal(loop.stop)

    old = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    show(url)
    try:
        loop.start()
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        server.stop()
        server.unlisten()
    return 0
