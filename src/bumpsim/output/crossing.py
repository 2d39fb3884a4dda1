"""One crossing's result folder (SPEC 8): ``timeseries.csv``, ``deficit.csv``,
``liftoffs.csv``, the figures and, last, ``summary.json``.

``summary.json`` is removed first and written last, so a folder whose summary exists is
complete; every other file is written under a temporary name and renamed.
"""
from __future__ import annotations

from pathlib import Path

from .. import metrics
from ..io.files import prepare_folder, write_csv, write_json
from .figures import save_figure

__all__ = ["write_crossing", "simulate_to", "crossing_windows", "crossing_tables",
           "deficit_summary", "NO_OBSTACLE_REASON", "STREAM_STEPS"]

STREAM_STEPS = 2_000_000
"""Crossings of more integration steps than this [-] are streamed by ``bumpsim simulate``
(:func:`simulate_to`): integrated in chunks, ``timeseries.csv`` written chunk by chunk (about
300 MB of full-resolution rows held at once otherwise)."""

NO_OBSTACLE_REASON = ("no obstacle position given and none in the profile: give "
                      "--obstacle-start X (repeatable) to assess D(%)")


def crossing_windows(vehicle, profile, starts=None, labels=None, *, covered_length=None,
                     segment_length=0.40, x_start=None, x_end=None, source="--obstacle-start",
                     lengths=None):
    """The D(%) windows of a crossing, checked against the road each tyre covers.

    Parameters
    ----------
    vehicle : Vehicle
    profile : Profile
    starts : sequence of float, optional
        Obstacle starts ``x_b`` [m]; default every obstacle of the profile.
    labels : sequence of str or None, optional
    covered_length : float, optional
        [m]; default the window rule (:func:`bumpsim.metrics.deficit_window`).
    segment_length : float
        [m].
    x_start, x_end : float, optional
        Leading-tyre position at the start and end of the run [m] (default as in
        :func:`bumpsim.simulate`).
    source : str
        Name of the option in messages.
    lengths : sequence of float or None, optional
        Obstacle lengths [m] of ``starts`` where the profile does not know them.

    Returns
    -------
    list of DeficitWindow

    Raises
    ------
    InputError
        For a window that a tyre does not cross completely (before anything runs).
    """
    windows = metrics.obstacle_windows(profile.obstacles, starts, labels,
                                       covered_length=covered_length,
                                       segment_length=segment_length, lengths=lengths)
    reach = metrics.tyre_reach(vehicle, profile.start, profile.end, x_start, x_end)
    for w in windows:
        metrics.check_deficit_window(w, reach, source=source)
    return windows


def crossing_tables(result, windows, *, thresholds=(20.0, 60.0)):
    """``(deficit, liftoffs)``: the long tables of ``deficit.csv`` and ``liftoffs.csv``
    (columns :data:`bumpsim.metrics.DEFICIT_TABLE_COLUMNS`, ``LIFTOFF_TABLE_COLUMNS``)."""
    deficit = result.deficits(windows, thresholds=thresholds)
    return deficit, metrics.liftoff_table(result.liftoffs, windows)


def deficit_summary(deficit, windows, tyres, *, segment_length=0.40,
                    thresholds=(20.0, 60.0)) -> dict:
    """The ``deficit`` entry of ``summary.json``.

    ``computed`` says whether D(%) was assessed, ``reason`` why not; ``obstacles`` lists each
    window (rule, span) with its worst segment per tyre; ``segments`` every segment (each with
    its ``obstacle``), as in SPEC 8. Never a NaN: an empty assessment is said in words.
    """
    out = {"computed": bool(windows), "segment_length_m": float(segment_length),
           "thresholds_percent": [float(t) for t in thresholds]}
    if not windows:
        out.update(reason=NO_OBSTACLE_REASON, obstacles=[], worst=[], segments=[])
        return out
    worst = metrics.worst_deficit(deficit, windows, tyres)
    out["obstacles"] = [dict(w.to_dict(), worst=[x for x in worst if x["obstacle"] == w.label])
                        for w in windows]
    out["worst"] = worst
    out["segments"] = [{"axle": r.axle, "obstacle": r.obstacle, "x_start_m": r.x_start_m,
                        "x_end_m": r.x_end_m, "D_percent": r.D_percent, "field": int(r.field)}
                       for r in deficit.itertuples()]
    return out


def write_crossing(result, out, *, windows=None, obstacle_start=None, plots=True,
                   summary_extra=None, deficit_options=None, span=None, warnings=(),
                   timeseries_written=False) -> dict:
    """Write one crossing's result folder; return the summary written.

    Files: ``timeseries.csv`` (SPEC 8 columns), ``deficit.csv`` (one row per tyre, obstacle
    and segment), ``liftoffs.csv`` (one row per lift-off), with ``plots`` the figures
    ``overview.png`` (whole run) and ``obstacle_<k>.png`` (one per obstacle), and last
    ``summary.json``. An empty table keeps its header, with a ``#`` line saying why.

    Parameters
    ----------
    result : CrossingResult
    out : str or Path
        Folder, created if needed.
    windows : sequence of DeficitWindow, optional
        Obstacles to assess (:func:`crossing_windows`); default from ``obstacle_start`` or the
        profile's obstacles.
    obstacle_start : float, optional
        A single ``x_b`` [m] (when ``windows`` is not given).
    plots : bool
        Draw the PNG figures.
    summary_extra : dict, optional
        Extra entries merged into ``summary.json``.
    deficit_options : dict, optional
        ``segment_length`` [m], ``covered_length`` [m], ``thresholds`` [%].
    span : (float, float), optional
        Span of the detail figures relative to each obstacle start [m].
    warnings : sequence of str
        Warnings to record in the summary (``"warnings"``).
    timeseries_written : bool
        ``timeseries.csv`` is already in the folder (written chunk by chunk by
        :func:`simulate_to`).
    """
    opts = dict(deficit_options or {})
    thresholds = tuple(opts.get("thresholds", (20.0, 60.0)))
    seg = float(opts.get("segment_length", 0.40))
    if windows is None:
        starts = None if obstacle_start is None else [obstacle_start]
        windows = crossing_windows(result.vehicle, result.profile, starts,
                                   covered_length=opts.get("covered_length"),
                                   segment_length=seg, x_start=result.x_start)
    windows = list(windows)
    out = prepare_folder(out)
    done = out / "summary.json"
    if not timeseries_written:
        done.unlink(missing_ok=True)      # an old summary must not vouch for new files
    deficit, liftoffs = crossing_tables(result, windows, thresholds=thresholds)
    summary = result.summary(windows[0].obstacle_start if windows else None, comfort=True,
                             segment_length=seg, thresholds=thresholds,
                             **({"covered_length": windows[0].covered_length}
                                if windows else {}))
    summary["obstacle_start_m"] = windows[0].obstacle_start if windows else None
    summary["obstacle_starts_m"] = [w.obstacle_start for w in windows]
    summary["deficit"] = deficit_summary(deficit, windows, result.tyre_names,
                                         segment_length=seg, thresholds=thresholds)
    summary["n_liftoffs"] = {t: int((liftoffs["axle"] == t).sum()) for t in result.tyre_names}
    summary["warnings"] = list(warnings)
    if summary_extra:
        summary.update(summary_extra)
    # the final check: nothing non-finite is written (strict JSON, trustworthy tables)
    from .._checks import finite_mapping, finite_table
    from ..io.files import _jsonable
    finite_mapping(_jsonable(summary), f"{out}/summary.json")
    finite_table(deficit, f"{out}/deficit.csv")
    finite_table(liftoffs, f"{out}/liftoffs.csv")
    if not timeseries_written:
        finite_table(result.timeseries, f"{out}/timeseries.csv")
        write_csv(out / "timeseries.csv", result.timeseries)
    write_csv(out / "deficit.csv", deficit,
              comment=None if windows else f"D(%) not computed: {NO_OBSTACLE_REASON}")
    write_csv(out / "liftoffs.csv", liftoffs,
              comment=None if len(liftoffs) else "no lift-off: every tyre stayed on the road "
                                                 "for the whole run")
    files = ["timeseries.csv", "deficit.csv", "liftoffs.csv"]
    if plots:
        from ..plotting.crossing import iter_crossing_figures
        summary["plots"] = [save_figure(fig, out / name) for name, fig in iter_crossing_figures(
            result, windows, deficit, span=span, thresholds=thresholds)]
        summary["plot_obstacles"] = {f"obstacle_{k}.png": w.label
                                     for k, w in enumerate(windows, 1)}
        files += summary["plots"]
    summary["files"] = files + ["summary.json"]
    write_json(done, summary)
    return summary


def simulate_to(out, vehicle, profile, speed, *, windows=None, plots=True, span=None,
                summary_extra=None, deficit_options=None, warnings=(), chunk_steps=None,
                progress=None, **run_options) -> dict:
    """Simulate one crossing in bounded memory and write its result folder; return the
    summary written.

    The crossing is integrated in chunks (:func:`bumpsim.stream.stream_crossing`, Newmark);
    ``timeseries.csv`` is written chunk by chunk; the tables, the summary and the figures are
    those :func:`write_crossing` writes for :func:`bumpsim.simulate`'s result (the same
    numbers; road-load and comfort sums to round-off). The memory is that of one chunk plus
    the rows of the D(%) windows and detail views, whatever the length of the road.

    Parameters
    ----------
    out : str or Path
        Folder, created if needed.
    vehicle, profile, speed
        As :func:`bumpsim.simulate` (speed [m/s] or a SpeedProfile).
    windows : sequence of DeficitWindow, optional
        Obstacles to assess; default the profile's obstacles (:func:`crossing_windows`).
    plots, span, summary_extra, deficit_options, warnings
        As :func:`write_crossing`.
    chunk_steps : int, optional
        Integration steps per chunk (default :data:`bumpsim.stream.CHUNK_STEPS`).
    progress : callable, optional
        Called with the fraction integrated [-] after each chunk.
    **run_options
        ``dt``, ``output_dt``, ``beta``, ``gamma``, ``x_start``, ``x_end``, ``contact``,
        ``tyre``, ``lateral_offset`` of :func:`bumpsim.simulate`.
    """
    from .._checks import finite_table
    from ..io.files import atomic_path
    from ..stream import CHUNK_STEPS, stream_crossing
    from ..simulate import vehicle_profile
    opts = dict(deficit_options or {})
    if windows is None:
        line = vehicle_profile(vehicle, profile, run_options.get("lateral_offset", 0.0))
        windows = crossing_windows(vehicle, line, None,
                                   covered_length=opts.get("covered_length"),
                                   segment_length=float(opts.get("segment_length", 0.40)),
                                   x_start=run_options.get("x_start"))
    windows = list(windows)
    detail = None
    if plots:
        from ..plotting.crossing import detail_span
        def detail(w):
            return detail_span(w, span)
    out = prepare_folder(out)
    (out / "summary.json").unlink(missing_ok=True)   # an old summary must not vouch for new files
    path = out / "timeseries.csv"
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        state = {"header": True}

        def sink(table):
            finite_table(table, str(path))
            table.to_csv(fh, index=False, header=state["header"], float_format="%.9g",
                         lineterminator="\n")
            state["header"] = False
        result = stream_crossing(vehicle, profile, speed, sink=sink, windows=windows,
                                 detail=detail, chunk_steps=chunk_steps or CHUNK_STEPS,
                                 progress=progress, **run_options)
    return write_crossing(result, out, windows=windows, plots=plots, span=span,
                          summary_extra=summary_extra, deficit_options=deficit_options,
                          warnings=warnings, timeseries_written=True)
