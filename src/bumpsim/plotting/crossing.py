"""Crossing figures: contact force, tyre path, D(%) bars, the whole-run overview and the
detail view of one obstacle. Every function draws on ``ax`` (a new figure if None) and returns
what it drew."""
from __future__ import annotations

import numpy as np
from matplotlib.patches import Patch

from .._traces import ENVELOPE_BINS, envelope
from ._base import FIELD_BANDS, FIELD_COLOURS, new_axes, tyre_index, tyre_names

__all__ = ["contact_force_plot", "tyre_displacement_plot", "deficit_plot", "crossing_plot",
           "overview_plot", "obstacle_detail_plot", "crossing_figures", "iter_crossing_figures",
           "detail_span"]

OVERVIEW_POINTS = ENVELOPE_BINS
"""Bins of the min/max envelope drawn in the whole-run overview (a 5 km run has millions of
nodes; the envelope keeps every dip to zero visible)."""
_envelope = envelope


def contact_force_plot(result, axle="front", ax=None, *, label=None, xlim=None,
                       mark_liftoffs=True, **line_kw):
    """Contact force [N] of one axle against the axle's own position [m].

    The static load is drawn as a dashed line and every lift-off span is shaded.

    Returns
    -------
    dict
        ``line`` (the force curve), ``static`` (the static-load line), ``spans`` (lift-off
        patches).
    """
    if ax is None:
        _, ax = new_axes()
    i = tyre_index(result, axle)
    tr = result.tyre_trace(i, xlim)
    line, = ax.plot(tr["x"], tr["force"], lw=1.0, label=label or f"{axle} axle", **line_kw)
    static = ax.axhline(result.static_loads[i], ls="--", lw=0.8, color=line.get_color(),
                        alpha=0.7)
    spans = []
    if mark_liftoffs:
        lo = result.liftoffs
        for r in lo[lo.axle == axle].itertuples():
            spans.append(ax.axvspan(r.x_start_m, r.x_end_m, color=line.get_color(), alpha=0.15,
                                    lw=0))
    ax.set_xlabel(f"{axle} axle position x [m]")
    ax.set_ylabel("contact force Fc [N]")
    if xlim is not None:
        ax.set_xlim(*xlim)
    ax.grid(True, alpha=0.3)
    return {"line": line, "static": static, "spans": spans}


def tyre_displacement_plot(result, axle="front", ax=None, *, xlim=None, label=None):
    """Unsprung-mass displacement [m] and the road under the tyre [m] against position [m]."""
    if ax is None:
        _, ax = new_axes()
    i = tyre_index(result, axle)
    tr = result.tyre_trace(i, xlim)
    road, = ax.plot(tr["x"], tr["road"], color="0.4", lw=1.0, label="road Z")
    wheel, = ax.plot(tr["x"], tr["wheel"], lw=1.0, label=label or f"{axle} wheel z")
    ax.set_xlabel(f"{axle} axle position x [m]")
    ax.set_ylabel("vertical displacement [m]")
    if xlim is not None:
        ax.set_xlim(*xlim)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return {"road": road, "wheel": wheel}


def deficit_plot(deficit, axle="front", ax=None, *, thresholds=(20.0, 60.0), relative_to=None):
    """D(%) bars per segment coloured by risk field (paper section 6.1).

    Parameters
    ----------
    deficit : pandas.DataFrame
        The table of :meth:`CrossingResult.deficit`.
    relative_to : float, optional
        Subtract this position [m] (the obstacle start) from the segment positions.

    Returns
    -------
    dict
        ``bars`` (the BarContainer) and ``thresholds`` (the threshold lines).
    """
    if ax is None:
        _, ax = new_axes()
    d = deficit[deficit.axle == axle]
    x0 = d.x_start_m.to_numpy() - (relative_to or 0.0)
    width = (d.x_end_m - d.x_start_m).to_numpy()
    bars = ax.bar(x0, d.D_percent.to_numpy(), width=width * 0.9, align="edge",
                  color=[FIELD_COLOURS[int(f)] for f in d.field], edgecolor="0.2", lw=0.5)
    lines = [ax.axhline(t, ls=":", color="0.3", lw=0.8) for t in thresholds]
    ax.set_ylim(0, 105)
    ax.set_ylabel("D [%]")
    ax.set_xlabel(f"{axle} axle position {'from the bump start ' if relative_to else ''}x [m]")
    ax.legend(handles=[Patch(color=c, label=f"field {k}") for k, c in FIELD_COLOURS.items()],
              loc="upper right", fontsize="small")
    ax.grid(True, axis="y", alpha=0.3)
    return {"bars": bars, "thresholds": lines}




def _static_label(ax, value, colour, text):
    """Label a static-load line at the right end of the axes."""
    return ax.annotate(text, xy=(1.0, value), xycoords=("axes fraction", "data"),
                       xytext=(-4, 3), textcoords="offset points", ha="right", va="bottom",
                       fontsize="small", color=colour)


def _mark_obstacles(ax, windows, *, label=True):
    """Shade every obstacle (its known length, else its first segment) and label it at the top
    of the axes; return the patches and the texts."""
    spans, texts = [], []
    for w in windows:
        length = w.obstacle_length if w.obstacle_length else w.segment_length
        spans.append(ax.axvspan(w.obstacle_start, w.obstacle_start + length, color="0.35",
                                alpha=0.25, lw=0))
        if label:
            texts.append(ax.annotate(w.label, xy=(w.obstacle_start, 1.0),
                                     xycoords=("data", "axes fraction"), xytext=(0, -2),
                                     textcoords="offset points", rotation=90, ha="right",
                                     va="top", fontsize="x-small", color="0.2"))
    return spans, texts


def overview_plot(result, windows=(), *, axes=None, bins=OVERVIEW_POINTS):
    """Whole-run overview: each tyre's contact force [N] against its own position [m] over
    the whole road, every lift-off marked, every obstacle shaded and labelled, the static load
    drawn and labelled.

    Parameters
    ----------
    result : CrossingResult
    windows : sequence of DeficitWindow
        The obstacles assessed (:func:`bumpsim.metrics.deficit_window`).
    axes : sequence of Axes, optional
        One per tyre; default a new figure with one panel per tyre.
    bins : int
        Bins of the min/max envelope of long runs (every dip to zero is kept).

    Returns
    -------
    (Figure, dict)
        ``force`` (Line2D per tyre), ``static`` (static-load lines), ``static_labels`` (their
        texts), ``liftoff_marks`` (one Line2D of markers per tyre, at the lift-off starts),
        ``liftoff_spans`` (airborne spans), ``obstacle_spans`` and ``obstacle_labels``.
    """
    names = tyre_names(result)
    if axes is None:
        fig, axes = new_axes(len(names), 1, figsize=(12, 2.6 * len(names) + 0.6), sharex=True,
                             squeeze=False)
        axes = axes[:, 0]
    fig = axes[0].figure
    lo = result.liftoffs
    drawn = {k: [] for k in ("force", "static", "static_labels", "liftoff_marks",
                             "liftoff_spans", "obstacle_spans", "obstacle_labels")}
    for ax, name in zip(axes, names):
        i = tyre_index(result, name)
        x, f = result.force_envelope(i, bins)
        line, = ax.plot(x, f, lw=0.7, color=f"C{i}", label=f"{name} contact force")
        Fst = float(result.static_loads[i])
        drawn["force"].append(line)
        drawn["static"].append(ax.axhline(Fst, ls="--", lw=0.8, color="0.3"))
        drawn["static_labels"].append(_static_label(ax, Fst, "0.2",
                                                    f"static load {Fst:,.0f} N"))
        mine = lo[lo.axle == name]
        for r in mine.itertuples():
            drawn["liftoff_spans"].append(ax.axvspan(r.x_start_m, r.x_end_m, color="C3",
                                                     alpha=0.35, lw=0))
        marks, = ax.plot(mine.x_start_m.to_numpy(), np.zeros(len(mine)), ls="none",
                         marker="v", ms=5, color="C3",
                         label=f"lift-off ({len(mine)})")
        drawn["liftoff_marks"].append(marks)
        spans, texts = _mark_obstacles(ax, windows)
        drawn["obstacle_spans"] += spans
        drawn["obstacle_labels"] += texts
        ax.set_ylabel(f"{name} Fc [N]")
        ax.set_ylim(bottom=min(-0.04 * Fst, ax.get_ylim()[0]))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize="small", ncols=2)
        ax.set_xlim(result.profile.start, result.profile.end)
    axes[-1].set_xlabel("position of the tyre along the road x [m]")
    n = len(lo)
    axes[0].set_title(f"{result.vehicle.name} at {result.speed * 3.6:.0f} km/h over "
                      f"{result.profile.length:g} m: {n} lift-off(s)"
                      + (f", {len(windows)} obstacle(s) shaded" if windows else
                         ", no obstacle position given"))
    return fig, drawn


def detail_span(window, span=None):
    """Road span [m] of the detail view of one obstacle: ``span`` (relative to the obstacle
    start ``x_b``) or 5 m before ``x_b`` to 5 m past the D(%) window."""
    if span is None:
        return (window.obstacle_start - 5.0, window.end + 5.0)
    return (window.obstacle_start + span[0], window.obstacle_start + span[1])


def obstacle_detail_plot(result, window, deficit=None, *, span=None, axes=None,
                         thresholds=(20.0, 60.0)):
    """Detail of one obstacle: contact force with lift-offs (top), tyre and road (middle) and
    D(%) per segment over the risk fields (bottom), one column per tyre.

    Parameters
    ----------
    result : CrossingResult
    window : DeficitWindow
    deficit : pandas.DataFrame, optional
        The D(%) rows of this obstacle (columns of :data:`bumpsim.metrics.DEFICIT_COLUMNS`);
        default computed from ``result``.
    span : (float, float), optional
        Span drawn, relative to the obstacle start [m]; default :func:`detail_span`.
    axes : ndarray of Axes, shape (3, n_tyres), optional

    Returns
    -------
    (Figure, dict)
        ``force_<tyre>``, ``wheel_<tyre>``, ``deficit_<tyre>`` (what each panel function drew)
        and ``xlim`` [m].
    """
    names = tyre_names(result)
    if axes is None:
        fig, axes = new_axes(3, len(names), figsize=(6 * len(names), 8.5), squeeze=False)
    fig = axes[0, 0].figure
    if deficit is None:
        deficit = result.deficit(window.obstacle_start, segment_length=window.segment_length,
                                 covered_length=window.covered_length, thresholds=thresholds)
    xlim = detail_span(window, span)
    drawn = {"xlim": xlim}
    for j, name in enumerate(names):
        i = tyre_index(result, name)
        drawn[f"force_{name}"] = contact_force_plot(result, name, axes[0, j], xlim=xlim)
        Fst = float(result.static_loads[i])
        _static_label(axes[0, j], Fst, "0.2", f"static load {Fst:,.0f} N")
        drawn[f"wheel_{name}"] = tyre_displacement_plot(result, name, axes[1, j], xlim=xlim)
        for ax in axes[:2, j]:
            _mark_obstacles(ax, [window], label=False)
        ax = axes[2, j]
        for lo_, hi_, k in ((0.0, thresholds[0], 1), (thresholds[0], thresholds[1], 2),
                            (thresholds[1], 105.0, 3)):
            ax.axhspan(lo_, hi_, color=FIELD_COLOURS[k], alpha=0.08, lw=0)
        drawn[f"deficit_{name}"] = deficit_plot(deficit, name, ax, thresholds=thresholds)
        ax.set_xlim(*xlim)
        d = deficit[deficit.axle == name]
        worst = float(d.D_percent.max()) if len(d) else 0.0
        ax.set_title(f"D(%) per {window.segment_length:g} m: worst {worst:.1f} %",
                     fontsize="medium")
        axes[0, j].set_title(f"{name} tyre", fontsize="medium")
    fig.suptitle(f"{window.label}: {result.vehicle.name} at {result.speed * 3.6:.0f} km/h "
                 f"(obstacle from x_b = {window.obstacle_start:g} m; D(%) over "
                 f"{window.obstacle_start:g}..{window.end:g} m)")
    return fig, drawn


def crossing_figures(result, windows=(), deficit=None, *, span=None,
                     thresholds=(20.0, 60.0)) -> dict:
    """The figures of one crossing: ``{file name: Figure}``.

    ``overview.png`` (the whole run) and one ``obstacle_<k>.png`` detail per obstacle window
    (``k`` from 1, in the order given); :func:`iter_crossing_figures` draws them one at a time.

    Parameters
    ----------
    result : CrossingResult
    windows : sequence of DeficitWindow
    deficit : pandas.DataFrame, optional
        The long D(%) table with an ``obstacle`` column (:meth:`CrossingResult.deficits`).
    span : (float, float), optional
        Detail span relative to each obstacle start [m].
    """
    return dict(iter_crossing_figures(result, windows, deficit, span=span,
                                      thresholds=thresholds))


def iter_crossing_figures(result, windows=(), deficit=None, *, span=None,
                          thresholds=(20.0, 60.0)):
    """The figures of :func:`crossing_figures` as ``(file name, Figure)`` pairs, each drawn
    when asked for (a road with many obstacles never holds all its figures at once)."""
    yield "overview.png", overview_plot(result, windows)[0]
    for k, w in enumerate(windows, 1):
        d = None if deficit is None else deficit[deficit["obstacle"] == w.label]
        yield f"obstacle_{k}.png", obstacle_detail_plot(result, w, d, span=span,
                                                        thresholds=thresholds)[0]


def crossing_plot(result, *, kind="detail", obstacle_start=None, windows=None, span=None,
                  thresholds=(20.0, 60.0)):
    """The figure of :meth:`CrossingResult.plot`.

    Parameters
    ----------
    kind : {"detail", "overview"}
        ``detail`` (default): force, tyre path and D(%) around the first obstacle (or
        ``obstacle_start``); ``overview``: the whole run.
    obstacle_start : float, optional
        ``x_b`` [m] of the obstacle to detail; default the profile's first obstacle.
    windows : sequence of DeficitWindow, optional
        The obstacles (default built by :func:`bumpsim.metrics.obstacle_windows`).
    span : (float, float), optional
        Detail span relative to the obstacle start [m].

    Returns
    -------
    (Figure, dict)
    """
    from ..metrics import obstacle_windows
    if kind not in ("detail", "overview"):
        raise ValueError(f"kind must be 'detail' or 'overview', got {kind!r}")
    if windows is None:
        starts = None if obstacle_start is None else [obstacle_start]
        windows = obstacle_windows(result.profile.obstacles, starts)
    if kind == "overview":
        return overview_plot(result, windows)
    if obstacle_start is not None:
        windows = [w for w in windows if w.obstacle_start == float(obstacle_start)] or windows
    if not windows:
        raise ValueError("no obstacle to detail: give obstacle_start [m] or kind='overview'")
    return obstacle_detail_plot(result, windows[0], span=span, thresholds=thresholds)
