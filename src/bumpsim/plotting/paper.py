"""The source paper's figures 5-12 (:mod:`bumpsim.paper`, ``bumpsim paper``) and the
validation figures (reference comparison, convergence)."""
from __future__ import annotations

import numpy as np
from matplotlib.patches import Patch

from ._base import FIELD_BANDS as _FIELD_BANDS, FIELD_COLOURS, new_axes, tyre_index

__all__ = ["paper_comparison_plot", "paper_deficit_distance_plot", "paper_deficit_spread_plot",
           "paper_deficit_force_plot", "reference_comparison_plot", "convergence_plot",
           "paper_figures", "PAPER_WINDOW"]

PAPER_WINDOW = (-3.0, 12.0)
"""Distance window from the bump start drawn in the paper figures [m]."""

def _paper_slice(result, axle, x_b, window):
    """Indices of the full-resolution nodes whose axle position lies in ``x_b + window``."""
    i = tyre_index(result, axle)
    rel = result.x_axles[:, i] - x_b
    k0, k1 = np.searchsorted(rel, [window[0], window[1]])
    return i, slice(max(k0 - 1, 0), min(k1 + 1, rel.size)), rel


def _airborne_spans(ax, result, axle, x_b, color, alpha=0.15):
    lo = result.liftoffs
    return [ax.axvspan(r.x_start_m - x_b, r.x_end_m - x_b, color=color, alpha=alpha, lw=0)
            for r in lo[lo.axle == axle].itertuples()]


def paper_comparison_plot(entries, *, x_b, axes=None, window=PAPER_WINDOW, normalise=False,
                          title=None):
    """Contact force (top) and tyre displacement (bottom) of several crossings against the
    distance from the bump start, as in the paper's figures 5-10.

    Parameters
    ----------
    entries : list of (CrossingResult, str, str)
        ``(result, axle, label)`` for each curve.
    x_b : float
        Bump start [m]; the abscissa is the axle's own position minus ``x_b`` [m].
    axes : (Axes, Axes), optional
        Where to draw; a new figure with two panels if None.
    window : (float, float)
        Distance range drawn [m].
    normalise : bool
        Draw ``Fc / Fst`` [-] instead of ``Fc`` [N] (to set vehicles of different weight side by
        side) and the wheel displacement about its static position [m].
    title : str, optional

    Returns
    -------
    (Figure, dict)
        ``force``, ``static``, ``wheel``, ``road`` (lists of Line2D, one per entry) and
        ``spans`` (airborne spans, shaded in the entry's colour).
    """
    if axes is None:
        fig, axes = new_axes(2, 1, figsize=(9, 6.5), sharex=True)
    fig = axes[0].figure
    drawn = {"force": [], "static": [], "wheel": [], "road": [], "spans": []}
    for result, axle, label in entries:
        i, sl, rel = _paper_slice(result, axle, x_b, window)
        Fst = result.static_loads[i]
        f = result.forces[sl, i] / (Fst if normalise else 1.0)
        line, = axes[0].plot(rel[sl], f, lw=1.0, label=label)
        c = line.get_color()
        drawn["force"].append(line)
        drawn["static"].append(axes[0].axhline(1.0 if normalise else Fst, ls="--", lw=0.7,
                                               color=c, alpha=0.6))
        drawn["spans"] += _airborne_spans(axes[0], result, axle, x_b, c)
        road, = axes[1].plot(rel[sl], result.road[sl, i], lw=0.8, ls=":", color=c, alpha=0.8)
        wheel, = axes[1].plot(rel[sl], result.q[sl, 2 + i], lw=1.0, color=c, label=label)
        drawn["road"].append(road)
        drawn["wheel"].append(wheel)
    axes[0].set_ylabel("contact force Fc / Fst [-]" if normalise else "contact force Fc [N]")
    axes[1].set_ylabel("vertical displacement [m]")
    axes[1].set_xlabel("distance of the axle from the bump start x - x_b [m]")
    for ax in axes:
        ax.set_xlim(*window)
        ax.grid(True, alpha=0.3)
        ax.axvspan(0.0, 1.2, color="0.5", alpha=0.08, lw=0)
    axes[0].legend(fontsize="small", loc="upper right")
    axes[1].legend(fontsize="small", loc="upper right", title="wheel z (solid), road Z (dotted)",
                   title_fontsize="small")
    if title:
        axes[0].set_title(title)
    return fig, drawn


def paper_deficit_distance_plot(entries, *, x_b, ax=None, title=None):
    """D(%) per segment against the distance from the bump start, several crossings side by
    side, over the risk fields shaded in the background (paper section 6.1, figure 11).

    Parameters
    ----------
    entries : list of (pandas.DataFrame, str, str)
        ``(deficit table, axle, label)``; the table of :meth:`CrossingResult.deficit`.
    x_b : float
        Bump start [m].

    Returns
    -------
    (Figure, dict)
        ``bars`` (one BarContainer per entry) and ``fields`` (the background bands).
    """
    if ax is None:
        _, ax = new_axes(figsize=(9, 4.2))
    fig = ax.figure
    fields = [ax.axhspan(lo, hi, color=FIELD_COLOURS[k], alpha=0.12, lw=0)
              for lo, hi, k in _FIELD_BANDS]
    bars = []
    n = max(len(entries), 1)
    for j, (d, axle, label) in enumerate(entries):
        s = d[d.axle == axle]
        w = (s.x_end_m - s.x_start_m).to_numpy()
        x0 = s.x_start_m.to_numpy() - x_b + w * (0.05 + 0.9 * j / n)
        bars.append(ax.bar(x0, s.D_percent.to_numpy(), width=0.9 * w / n, align="edge",
                           label=label, edgecolor="0.2", lw=0.4))
    for t in (20.0, 60.0):
        ax.axhline(t, ls=":", color="0.3", lw=0.8)
    ax.set_ylim(0, 105)
    ax.set_xlabel("distance of the segment from the bump start x - x_b [m]")
    ax.set_ylabel("deficit of adherent weight D [%]")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="small", loc="upper right", ncols=min(n, 3))
    if title:
        ax.set_title(title)
    return fig, {"bars": bars, "fields": fields}


def paper_deficit_spread_plot(segments, selections, *, x_b, ax=None, title=None):
    """Median and 5-95 % band over road realisations of D(%) per segment.

    Parameters
    ----------
    segments : pandas.DataFrame
        The segment table of :func:`bumpsim.paper.run_study` (``segments.csv``).
    selections : list of (dict, str)
        ``({"case": ..., "axle": ...}, label)`` for each curve.
    x_b : float
        Bump start [m].

    Returns
    -------
    (Figure, dict)
        ``lines`` (medians) and ``bands`` (PolyCollections).
    """
    if ax is None:
        _, ax = new_axes(figsize=(9, 4.2))
    fig = ax.figure
    lines, bands = [], []
    for lo, hi, k in _FIELD_BANDS:
        ax.axhspan(lo, hi, color=FIELD_COLOURS[k], alpha=0.10, lw=0)
    for sel, label in selections:
        s = segments
        for key, val in sel.items():
            s = s[s[key] == val]
        if s.empty:
            continue
        g = s.groupby("x_start_m").D_percent
        xm = (g.mean().index.to_numpy() - x_b) + 0.2
        n_real = int(s.seed.nunique())
        ln, = ax.plot(xm, g.median().to_numpy(), marker="o", ms=3, lw=1.2,
                      label=f"{label} (median of {n_real})")
        bands.append(ax.fill_between(xm, g.quantile(0.05).to_numpy(),
                                     g.quantile(0.95).to_numpy(), color=ln.get_color(),
                                     alpha=0.18, lw=0))
        lines.append(ln)
    ax.set_ylim(0, 105)
    ax.set_xlabel("distance of the segment centre from the bump start x - x_b [m]")
    ax.set_ylabel("deficit of adherent weight D [%]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="upper right")
    if title:
        ax.set_title(title)
    return fig, {"lines": lines, "bands": bands}


def paper_deficit_force_plot(result, axle, *, x_b, axes=None, window=(-1.0, 7.0),
                             deficit=None, title=None):
    """Contact force (top) above D(%) per segment (bottom) on the same abscissa: where the tyre
    is airborne (shaded) against the field of each segment (paper figure 12).

    Returns
    -------
    (Figure, dict)
        ``force`` (Line2D), ``spans`` (airborne spans), ``bars`` (BarContainer, coloured by
        field) and ``airborne_marks`` (the hatched bars of segments where the tyre left the road).
    """
    if axes is None:
        fig, axes = new_axes(2, 1, figsize=(8, 6), sharex=True)
    fig = axes[0].figure
    i, sl, rel = _paper_slice(result, axle, x_b, window)
    force, = axes[0].plot(rel[sl], result.forces[sl, i], lw=1.0, color="C0",
                          label=f"{axle} axle contact force")
    axes[0].axhline(result.static_loads[i], ls="--", lw=0.7, color="C0", alpha=0.6)
    spans = _airborne_spans(axes[0], result, axle, x_b, "C3", alpha=0.2)
    axes[0].set_ylabel("contact force Fc [N]")
    axes[0].legend(handles=[force, Patch(color="C3", alpha=0.2, label="tyre off the road")],
                   fontsize="small", loc="upper right")
    d = result.deficit(x_b) if deficit is None else deficit
    s = d[d.axle == axle]
    w = (s.x_end_m - s.x_start_m).to_numpy()
    x0 = s.x_start_m.to_numpy() - x_b
    bars = axes[1].bar(x0, s.D_percent.to_numpy(), width=w * 0.92, align="edge",
                       color=[FIELD_COLOURS[int(f)] for f in s.field], edgecolor="0.2", lw=0.5)
    lo = result.liftoffs
    lo = lo[lo.axle == axle]
    left = np.array([bool(((np.minimum(lo.x_end_m, b) - np.maximum(lo.x_start_m, a)) > 0).any())
                     for a, b in zip(s.x_start_m, s.x_end_m)], dtype=bool)
    marks = axes[1].bar(x0[left], np.full(left.sum(), 104.0), width=w[left] * 0.92, align="edge",
                        fill=False, hatch="///", edgecolor="C3", lw=0.0)
    for sp in _airborne_spans(axes[1], result, axle, x_b, "C3", alpha=0.12):
        spans.append(sp)
    for t in (20.0, 60.0):
        axes[1].axhline(t, ls=":", color="0.3", lw=0.8)
    axes[1].set_ylim(0, 105)
    axes[1].set_ylabel("D [%]")
    axes[1].set_xlabel("distance of the axle from the bump start x - x_b [m]")
    axes[1].legend(handles=[Patch(color=c, label=f"field {k}") for k, c in FIELD_COLOURS.items()]
                   + [Patch(fill=False, hatch="///", edgecolor="C3",
                            label="tyre left the road")], fontsize="small", loc="upper right")
    for ax in axes:
        ax.set_xlim(*window)
        ax.grid(True, alpha=0.3)
    if title:
        axes[0].set_title(title)
    return fig, {"force": force, "spans": spans, "bars": bars, "airborne_marks": marks}


def reference_comparison_plot(t, force, force_ref, *, axle="front", axes=None, title=None):
    """Contact force of bumpsim over an independent reference (top) and their difference
    (bottom), against time.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Instants [s].
    force, force_ref : ndarray, shape (n,)
        Contact forces [N] of bumpsim and of the reference at ``t``.

    Returns
    -------
    (Figure, dict)
        ``force``, ``reference`` and ``difference`` (Line2D).
    """
    if axes is None:
        fig, axes = new_axes(2, 1, figsize=(9, 6), sharex=True)
    fig = axes[0].figure
    a, = axes[0].plot(t, force, lw=1.6, label="bumpsim (Newmark)")
    b, = axes[0].plot(t, force_ref, lw=0.9, ls="--", color="k", label="solve_ivp reference")
    c, = axes[1].plot(t, np.asarray(force) - np.asarray(force_ref), lw=0.9, color="C3")
    axes[0].set_ylabel(f"{axle} contact force Fc [N]")
    axes[1].set_ylabel("difference Fc - Fc_ref [N]")
    axes[1].set_xlabel("time t [s]")
    axes[0].legend(fontsize="small")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        axes[0].set_title(title)
    return fig, {"force": a, "reference": b, "difference": c}


def convergence_plot(dts, errors, *, ax=None, labels=None, order=2.0, title=None):
    """Error against time step on log axes with a reference slope.

    Parameters
    ----------
    dts : ndarray, shape (m,)
        Time steps [s].
    errors : dict of str -> ndarray, shape (m,)
        Error measures (any unit, named in the key) per step.
    order : float
        Slope of the reference line [-].

    Returns
    -------
    (Figure, dict)
        ``lines`` (one per error measure) and ``reference`` (the slope line).
    """
    if ax is None:
        _, ax = new_axes(figsize=(7, 5))
    fig = ax.figure
    dts = np.asarray(dts, float)
    lines = []
    for name, err in errors.items():
        ln, = ax.loglog(dts, err, marker="o", label=name)
        lines.append(ln)
    first = np.asarray(next(iter(errors.values())), float)
    ref, = ax.loglog(dts, first[-1] * (dts / dts[-1]) ** order, ls="--", color="0.4",
                     label=f"slope {order:g}")
    ax.set_xlabel("time step dt [s]")
    ax.set_ylabel("error against the converged solution")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    if title:
        ax.set_title(title)
    return fig, {"lines": lines, "reference": ref}


def paper_figures(results, cases, *, x_b, segments=None) -> dict:
    """The study's figures (paper figures 5-12): ``{file name: Figure}``.

    A figure whose cases were not run (a reduced grid) is left out.

    Parameters
    ----------
    results : dict
        ``{case name: CrossingResult}`` (the single realisation).
    cases : list of bumpsim.paper.Case
    x_b : float
        Bump start [m].
    segments : pandas.DataFrame, optional
        The segment table of every realisation, for the spread figure.
    """
    by = {(c.vehicle, c.speed_kmh, c.roughness): results[c.name] for c in cases
          if c.name in results}
    VG, AV, TR, CAR = "very-good-principal", "average-principal", "heavy-truck", "passenger-car"
    figs = {}

    def has(*keys):
        return all(k in by for k in keys)

    def save(fig, name):
        figs[name] = fig

    if has((TR, 60.0, VG), (TR, 60.0, AV)):
        fig, _ = paper_comparison_plot(
            [(by[TR, 60.0, VG], "front", "very good road"),
             (by[TR, 60.0, AV], "front", "average road")], x_b=x_b,
            title="Heavy truck, front axle, 60 km/h: very good vs average road (paper fig. 5-6)")
        save(fig, "fig05_truck_front_60kmh_roughness.png")
    if has((TR, 60.0, VG), (CAR, 60.0, VG)):
        fig, _ = paper_comparison_plot(
            [(by[TR, 60.0, VG], "front", "heavy truck"),
             (by[CAR, 60.0, VG], "front", "passenger car")], x_b=x_b, normalise=True,
            title="Front axle at 60 km/h, very good road: truck vs car (paper fig. 7)")
        save(fig, "fig07_truck_vs_car_front_60kmh.png")
    if has((TR, 60.0, VG)):
        fig, _ = paper_comparison_plot(
            [(by[TR, 60.0, VG], "front", "front axle"), (by[TR, 60.0, VG], "rear", "rear axle")],
            x_b=x_b, title="Heavy truck at 60 km/h, very good road: front vs rear axle "
                           "(paper fig. 8)")
        save(fig, "fig08_truck_front_vs_rear_60kmh.png")
    speeds = sorted(s for (v, s, r) in by if v == TR and r == VG)
    if len(speeds) >= 2:
        fig, _ = paper_comparison_plot(
            [(by[TR, s, VG], "front", f"{s:g} km/h") for s in speeds], x_b=x_b,
            title="Heavy truck, front axle, very good road: speeds (paper fig. 9-10)")
        save(fig, "fig09_truck_front_speeds.png")
    panels = [(v, a) for v in (CAR, TR) for a in ("front", "rear")
              if any(vv == v and r == VG for (vv, s, r) in by)]
    if panels:
        fig, axes = new_axes(len(panels), 1, figsize=(9, 2.6 * len(panels)), sharex=True,
                             squeeze=False)
        for ax, (v, a) in zip(axes[:, 0], panels):
            sp = sorted(s for (vv, s, r) in by if vv == v and r == VG)
            paper_deficit_distance_plot([(by[v, s, VG].deficit(x_b), a, f"{s:g} km/h")
                                         for s in sp], x_b=x_b, ax=ax,
                                        title=f"{v}, {a} axle, very good road")
        for ax in axes[:-1, 0]:
            ax.set_xlabel("")
        save(fig, "fig11_deficit_vs_distance.png")
    sels = []
    if segments is not None and segments.seed.nunique() > 1:
        # only the vehicle/roughness pairs run at 60 km/h: no empty curve, no empty figure
        sels = [({"vehicle": v, "speed_kmh": 60.0, "roughness": r, "axle": "front"},
                 f"{v}, {r.replace('-principal', '')}") for v in (CAR, TR) for r in (VG, AV)
                if ((segments.vehicle == v) & (segments.speed_kmh == 60.0)
                    & (segments.roughness == r)).any()]
    if sels:
        fig, _ = paper_deficit_spread_plot(
            segments, sels, x_b=x_b,
            title="Front axle at 60 km/h: D(%) over road realisations (band: 5-95 %)")
        save(fig, "fig11b_deficit_spread_60kmh.png")
    pair = [(v, by[v, 60.0, VG]) for v in (TR, CAR) if (v, 60.0, VG) in by]
    if pair:
        fig, axes = new_axes(2, len(pair), figsize=(6.5 * len(pair), 6), sharex=True,
                             squeeze=False)
        for j, (v, res) in enumerate(pair):
            paper_deficit_force_plot(res, "front", x_b=x_b, axes=axes[:, j],
                                     title=f"{v}, front axle, 60 km/h, very good road")
        save(fig, "fig12_deficit_beside_force.png")
    return figs
