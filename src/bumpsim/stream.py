"""A crossing integrated in chunks, in bounded memory (long roads).

:func:`stream_crossing` integrates one crossing with :class:`bumpsim.integrators.newmark.
NewmarkRun` chunk by chunk, hands each chunk's rows of the thinned time series to a ``sink``
(``bumpsim simulate`` writes them to ``timeseries.csv``) and keeps only what the results need:

* every switch row (lift-offs, re-contacts, stops) and the largest airborne gap of each
  lift-off;
* the full-resolution rows over the spans given (the D(%) windows and the detail figures of
  the obstacles): a few seconds each;
* per tyre the force extremes, the road-load sums and a min/max envelope of the force over
  :data:`bumpsim._traces.ENVELOPE_BINS` spans of the road (the whole-run figure);
* the ISO 2631-1 comfort sums of the body points (weighted from rest, the filter state carried
  from chunk to chunk) or, when the comfort is evaluated on an oversampled signal, the
  uniformly resampled body accelerations.

The result, a :class:`StreamedCrossing`, answers what a :class:`bumpsim.CrossingResult`
answers about the whole run (lift-offs, D(%) of the windows kept, the summary, the figures'
data) with the same numbers: the same rows enter the same formulas (the tables are equal);
sums accumulated chunk by chunk (road load, comfort) agree to round-off. Its memory is that of
one chunk (about 160 bytes per step of a half car) plus what is kept, whatever the road's
length.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from . import metrics
from ._traces import ENVELOPE_BINS
from .errors import InputError
from .integrators.newmark import COMPRESSION, EXTENSION, KernelOutput, NewmarkRun
from .simulate import CrossingResult, prepare_run

__all__ = ["stream_crossing", "StreamedCrossing", "CHUNK_STEPS", "ROW_FIELDS"]

CHUNK_STEPS = 65536
"""Integration steps per chunk [-] (about 10 MB of rows for a half car)."""

ROW_FIELDS = ("t", "q", "qdot", "qddot", "road", "slope", "force", "contact", "stop",
              "is_switch")
"""Per-row arrays of a :class:`~bumpsim.integrators.newmark.KernelOutput`."""

_ROAD_FIELDS = ("road", "slope")
"""Row fields a :class:`~bumpsim.integrators.newmark.KernelOutput` may compute when first read
(``road_of_rows``): a selection or a join of such outputs computes them for its own rows."""

_EVENTS = (("event_axle", "event_kind", "event_row"),
           ("element_index", "element_kind", "element_row"))


# ----------------------------------------------------------------------------- row algebra
def take_rows(raw, rows) -> KernelOutput:
    """The rows ``rows`` (ascending indices or a slice) of ``raw``, with the switches of those
    rows re-indexed."""
    idx = np.arange(raw.t.size)[rows]
    lazy = raw.road_pending
    out = {f: getattr(raw, f)[idx] for f in ROW_FIELDS if not (lazy and f in _ROAD_FIELDS)}
    if lazy:
        out["road_of_rows"] = raw.road_of_rows
    for item, kind, row in _EVENTS:
        r = getattr(raw, row)
        pos = np.searchsorted(idx, r)
        ok = (pos < idx.size) & (idx[np.minimum(pos, idx.size - 1)] == r)
        out[item] = getattr(raw, item)[ok]
        out[kind] = getattr(raw, kind)[ok]
        out[row] = pos[ok].astype(np.int64)
    return KernelOutput(**out)


def join_rows(parts) -> KernelOutput:
    """The rows of several outputs one after the other (switches re-indexed)."""
    parts = [p for p in parts if p is not None and p.t.size]
    if len(parts) == 1:
        return parts[0]
    lazy = all(p.road_pending and p.road_of_rows is parts[0].road_of_rows for p in parts)
    out = {f: np.concatenate([getattr(p, f) for p in parts]) for f in ROW_FIELDS
           if not (lazy and f in _ROAD_FIELDS)}
    if lazy:
        out["road_of_rows"] = parts[0].road_of_rows
    offsets = np.cumsum([0] + [p.t.size for p in parts[:-1]])
    for item, kind, row in _EVENTS:
        out[item] = np.concatenate([getattr(p, item) for p in parts])
        out[kind] = np.concatenate([getattr(p, kind) for p in parts])
        out[row] = np.concatenate([getattr(p, row) + o for p, o in zip(parts, offsets)])
    return KernelOutput(**out)


# ----------------------------------------------------------------------------- accumulators
class _Envelope:
    """The min/max envelope of one tyre's force (:func:`bumpsim._traces.envelope`) built chunk
    by chunk: the bin edges are known from the first and last positions of the run."""

    def __init__(self, x_first, x_last, bins):
        self.bins = bins
        self.inner = np.linspace(x_first, x_last, bins + 1)[1:-1]
        self.head_x, self.head_y = [], []        # the first 2 bins + 1 rows, for short runs
        self.n_head = 0
        self.lo = np.full(bins, np.inf)
        self.hi = np.full(bins, -np.inf)
        self.lo_row = np.full(bins, -1, dtype=np.int64)
        self.hi_row = np.full(bins, -1, dtype=np.int64)
        self.lo_x = np.zeros(bins)
        self.hi_x = np.zeros(bins)
        self.ends = []
        self.n = 0

    def add(self, x, y):
        if self.n_head <= 2 * self.bins:
            take = min(x.size, 2 * self.bins + 1 - self.n_head)
            self.head_x.append(x[:take].copy())
            self.head_y.append(y[:take].copy())
            self.n_head += take
        b = np.searchsorted(self.inner, x, side="right")
        cuts = np.concatenate(([0], np.flatnonzero(np.diff(b)) + 1, [x.size]))
        for s, e in zip(cuts[:-1], cuts[1:]):
            k = b[s]
            j = s + int(np.argmin(y[s:e]))
            if y[j] < self.lo[k]:
                self.lo[k], self.lo_row[k], self.lo_x[k] = y[j], self.n + j, x[j]
            j = s + int(np.argmax(y[s:e]))
            if y[j] > self.hi[k]:
                self.hi[k], self.hi_row[k], self.hi_x[k] = y[j], self.n + j, x[j]
        if self.n == 0:
            self.ends.append((0, x[0], y[0]))
        self.last = (self.n + x.size - 1, x[-1], y[-1])
        self.n += x.size

    def result(self):
        if self.n <= 2 * self.bins:
            return np.concatenate(self.head_x), np.concatenate(self.head_y)
        used = self.lo_row >= 0
        rows = np.concatenate((self.lo_row[used], self.hi_row[used], [0, self.last[0]]))
        xs = np.concatenate((self.lo_x[used], self.hi_x[used], [self.ends[0][1], self.last[1]]))
        ys = np.concatenate((self.lo[used], self.hi[used], [self.ends[0][2], self.last[2]]))
        rows, first = np.unique(rows, return_index=True)
        return xs[first], ys[first]


class _RoadLoad:
    """Trapezoid sums of one tyre's force (:func:`bumpsim.roadload.road_load_metrics`)."""

    def __init__(self, static_load):
        self.Fst = float(static_load)
        self.T = self.s1 = self.s2 = self.s4 = self.air = 0.0
        self.peak = -np.inf

    def add(self, t, F):
        """``t``, ``F``: consecutive rows, the first one already counted (the previous end)."""
        dt = np.diff(t)
        d = F - self.Fst                   # about the static load: no cancellation in var
        self.T += float(np.sum(dt))
        self.s1 += float(np.sum(0.5 * (d[1:] + d[:-1]) * dt))
        d2 = d * d
        self.s2 += float(np.sum(0.5 * (d2[1:] + d2[:-1]) * dt))
        r = F / self.Fst
        r4 = (r * r) ** 2
        self.s4 += float(np.sum(0.5 * (r4[1:] + r4[:-1]) * dt))
        off = F <= 0.0
        self.air += float(np.sum(dt[off[:-1] & off[1:]]))
        self.peak = max(self.peak, float(F.max()))

    def result(self) -> dict:
        m1 = self.s1 / self.T
        var = max(self.s2 / self.T - m1 * m1, 0.0)
        return {"dlc": math.sqrt(var) / self.Fst, "peak_dynamic_factor": self.peak / self.Fst,
                "airborne_fraction": self.air / self.T, "fourth_power_factor": self.s4 / self.T,
                "static_load_N": self.Fst, "mean_load_N": self.Fst + m1}


class _Comfort:
    """ISO 2631-1 comfort of body points (:func:`bumpsim.comfort.body_comfort`,
    :func:`~bumpsim.comfort.seat_comfort`) accumulated chunk by chunk.

    The body accelerations are resampled onto the uniform grid ``i / fs`` (``fs = 1 / dt``)
    and, when that rate needs no oversampling, weighted from rest with the filter state carried
    over: sums of ``a_w^2`` and ``a_w^4``, the peak and the running r.m.s. over ``tau`` (a tail
    of the last ``tau fs`` squares). Otherwise the resampled series is kept (it is then small)
    and evaluated at the end.
    """

    def __init__(self, points, fs, kind="Wk", tau=1.0, min_rate=4000.0):
        from .comfort import weighting_sos
        self.points = points            # name -> function of the accelerations (n, dof)
        self.fs = float(fs)
        self.kind = kind
        self.tau = tau
        self.min_rate = min_rate
        self.stream = int(math.ceil(min_rate / self.fs)) <= 1
        m = len(points)
        if self.stream:
            self.sos = weighting_sos(self.fs, kind)
            self.zi = np.zeros((self.sos.shape[0], 2, m))
            self.nw = max(1, int(round(tau * self.fs)))
            self.tail = np.zeros((self.nw, m))
            self.s2 = np.zeros(m)
            self.s4 = np.zeros(m)
            self.peak = np.zeros(m)
            self.ms_max = np.zeros(m)
        else:
            self.kept = []
        self.n = 0                      # uniform samples so far

    def add(self, t, acc, hi=None):
        """Resample the rows ``t``, ``acc`` (consecutive, ascending) onto the uniform instants
        from the next one up to ``hi`` (excluded; all that the rows cover when None)."""
        keep = np.concatenate((np.diff(t) > 0, [True]))
        t, acc = t[keep], acc[keep]
        vals = np.column_stack([f(acc) for f in self.points.values()])
        if hi is None:      # to the end: as bumpsim.comfort.resample_uniform
            k1 = int(math.floor(t[-1] * self.fs * (1 + 1e-12))) + 1
        else:               # the instants before hi
            k1 = int(math.ceil(hi * self.fs))
            while k1 > 0 and (k1 - 1) / self.fs >= hi:
                k1 -= 1
            while k1 / self.fs < hi:
                k1 += 1
        if k1 <= self.n:
            return
        tu = np.arange(self.n, k1) / self.fs
        self.n = k1
        uni = np.column_stack([np.interp(tu, t, vals[:, j]) for j in range(vals.shape[1])])
        if not self.stream:
            self.kept.append(uni)
            return
        from scipy import signal
        aw, self.zi = signal.sosfilt(self.sos, uni, axis=0, zi=self.zi)
        a2 = aw * aw
        self.s2 += a2.sum(axis=0)
        self.s4 += (a2 * a2).sum(axis=0)
        self.peak = np.maximum(self.peak, np.abs(aw).max(axis=0))
        both = np.concatenate((self.tail, a2))
        c = np.concatenate((np.zeros((1, both.shape[1])), np.cumsum(both, axis=0)))
        nw = self.nw
        ms = (c[nw + 1:] - c[1:-nw]) / nw if a2.shape[0] else np.zeros((0, a2.shape[1]))
        if ms.size:
            self.ms_max = np.maximum(self.ms_max, ms.max(axis=0))
        self.tail = both[-nw:]

    def result(self) -> dict:
        from .comfort import comfort_label, comfort_metrics
        names = list(self.points)
        if not self.stream:
            uni = np.concatenate(self.kept)
            return {name: comfort_metrics(uni[:, j], self.fs, self.kind, tau=self.tau,
                                          min_rate=self.min_rate)
                    for j, name in enumerate(names)}
        out = {}
        for j, name in enumerate(names):
            a_w = float(np.sqrt(self.s2[j] / self.n))
            dose = float((self.s4[j] / self.fs) ** 0.25)
            peak_rms = float(np.sqrt(max(self.ms_max[j], 0.0)))
            duration = self.n / self.fs
            d = {"a_w_m_s2": a_w, "vdv_m_s1_75": dose, "mtvv_m_s2": peak_rms,
                 "crest_factor": None, "comfort_label": comfort_label(a_w),
                 "duration_s": duration, "mtvv_ratio": None, "vdv_ratio": None}
            if a_w > 0:
                d.update(crest_factor=float(self.peak[j] / a_w), mtvv_ratio=peak_rms / a_w,
                         vdv_ratio=dose / (a_w * duration ** 0.25))
            else:
                d["ratios_undefined"] = ("a_w = 0 (no weighted vibration): crest factor, MTVV "
                                         "and VDV ratios are undefined")
            out[name] = d
        return out


# ----------------------------------------------------------------------------- the run
def stream_crossing(vehicle, profile, speed, *, sink=None, spans=(), windows=(), detail=None,
                    dt=1e-4, output_dt=1e-3,
                    beta=0.25, gamma=0.5, x_start=None, x_end=None, contact="point",
                    tyre=None, lateral_offset=0.0, comfort=True, envelope_bins=ENVELOPE_BINS,
                    chunk_steps=CHUNK_STEPS, progress=None) -> "StreamedCrossing":
    """Integrate one crossing in chunks (Newmark, as :func:`bumpsim.simulate`) in bounded
    memory.

    Parameters
    ----------
    vehicle, profile, speed, dt, output_dt, beta, gamma, x_start, x_end, contact, tyre, \
lateral_offset
        As :func:`bumpsim.simulate` (speeds [m/s], steps [s], positions [m]).
    sink : callable, optional
        Called with each chunk's rows of the thinned time series (a DataFrame with the columns
        of :attr:`bumpsim.CrossingResult.timeseries`, the same values), in time order.
    spans : sequence of (float, float)
        Time spans [s] whose full-resolution rows are kept.
    windows : sequence of DeficitWindow
        D(%) windows whose rows are kept (for :meth:`StreamedCrossing.deficit`).
    detail : callable, optional
        ``detail(window) -> (x0, x1)``: the road span [m] of each window's detail figure,
        whose rows are kept too (:meth:`StreamedCrossing.tyre_trace`).
    comfort : bool
        Accumulate the ISO 2631-1 comfort of the body.
    envelope_bins : int
        Bins of the force envelope of the whole-run figure.
    chunk_steps : int
        Integration steps per chunk.
    progress : callable, optional
        Called with the fraction done [-] after each chunk.

    Returns
    -------
    StreamedCrossing
    """
    run = prepare_run(vehicle, profile, speed, dt=dt, output_dt=output_dt, beta=beta,
                      gamma=gamma, x_start=x_start, x_end=x_end, contact=contact, tyre=tyre,
                      lateral_offset=lateral_offset)
    chunk_steps = int(chunk_steps)
    if chunk_steps < 1:
        raise InputError(f"chunk_steps must be >= 1, got {chunk_steps}")
    res = StreamedCrossing(vehicle, run)
    spans = [(float(a), float(b)) for a, b in spans] + span_of_windows(res, windows, detail)
    res._run(sink, spans, comfort, int(envelope_bins),
             chunk_steps, progress)
    return res


class StreamedCrossing(CrossingResult):
    """The result of :func:`stream_crossing`: a :class:`bumpsim.CrossingResult` without the
    full-resolution histories.

    Lift-offs, stop contacts, the force extremes, road load, comfort and the summary are those
    of the whole run; :meth:`deficit` and the figures' data (:meth:`tyre_trace`,
    :meth:`force_envelope`) are available over the spans kept. The arrays ``t``, ``q`` ...
    hold only the switch rows (and the first row); :attr:`timeseries` went to the sink.
    """

    def __init__(self, vehicle, run):
        self._setup = run
        self._n_rows = 0
        self._spans = []
        self._comfort = None
        # the first row and every switch row, for the switch tables
        empty = KernelOutput(**{f: np.zeros((0,) + s) for f, s in (
            ("t", ()), ("q", (run.system.n_dof,)), ("qdot", (run.system.n_dof,)),
            ("qddot", (run.system.n_dof,)), ("road", (len(run.system.tyres),)),
            ("slope", (len(run.system.tyres),)), ("force", (len(run.system.tyres),)))},
            contact=np.zeros((0, len(run.system.tyres)), dtype=np.int8),
            stop=np.zeros((0, len(run.system.elements)), dtype=np.int8),
            is_switch=np.zeros(0, dtype=bool), event_axle=np.zeros(0, dtype=np.int8),
            event_kind=np.zeros(0, dtype=np.int8), event_row=np.zeros(0, dtype=np.int64))
        super().__init__(vehicle, run.profile, run.speed, run.dt, run.output_dt, run.beta,
                         run.gamma, run.x_start, run.t_end, empty, **run.result_options())

    # ------------------------------------------------------------------ the integration
    def _run(self, sink, spans, comfort, bins, chunk_steps, progress):
        run = self._setup
        sys_ = run.system
        tyres = sys_.tyres
        nt = len(tyres)
        dt, t_end = run.dt, run.t_end
        n_full = int(math.floor(t_end / dt * (1 + 1e-12)))
        extra = t_end - n_full * dt > 1e-9 * dt     # a last, shorter step (time_grid)
        n_grid = n_full + 1 + (1 if extra else 0)
        t_last = t_end if extra else n_full * dt

        def grid(k0, k1):
            t = np.arange(k0, min(k1, n_full + 1)) * dt
            return np.append(t, t_end) if extra and k1 >= n_grid else t

        out_dt = run.output_dt
        n_out = int(math.floor(t_end / out_dt * (1 + 1e-12))) + 1
        on_nodes = _output_on_nodes(n_out, out_dt, grid, dt, n_grid)
        stops_kept = self.has_stops

        x_first = self.axle_position(np.array([0.0]))[0]
        x_last = self.axle_position(np.array([t_last]))[0]
        envs = [_Envelope(x_first[i], x_last[i], bins) for i in range(nt)]
        loads = [_RoadLoad(ty.static_load) for ty in tyres]
        fmin = np.full(nt, np.inf)
        fmax = np.full(nt, -np.inf)
        if comfort:
            self._comfort = _Comfort(self._comfort_points(), 1.0 / dt)
        kept = [[] for _ in spans]
        events = []                     # switch rows of each chunk
        open_lo = [[] for _ in range(nt)]     # per tyre: [event number, t0, max gap]
        n_ev = [0] * nt
        gaps = [dict() for _ in range(nt)]    # per tyre: liftoff event number -> max gap
        last_kind = [None] * nt

        runner = NewmarkRun(sys_, [(r.x, r.z) for r in run.roads], run.kin, run.x_start,
                            run.q0, dt=dt, beta=run.beta, gamma=run.gamma)
        carry = None                    # trailing rows of the previous chunk (its last time)
        prev_last = None                # last row of the previous chunk (t, forces)
        pending_ev = np.zeros(0)
        j_out = 0                       # next output grid index
        k = 0
        while True:
            k1 = min(k + chunk_steps, n_grid - 1)
            raw = runner.advance(grid(k, k1 + 1))
            final = k1 >= n_grid - 1
            hi = np.inf if final else float(raw.t[-1])
            part = join_rows([carry, raw])
            pres = self._part(part)
            # --- the thinned time series: output instants in [previous end, this end)
            ev = raw.event_t
            if stops_kept:
                s_t = raw.element_t[(raw.element_kind != EXTENSION)
                                    & (raw.element_kind != COMPRESSION)]
                ev = np.sort(np.concatenate([ev, s_t]))
            ev = np.concatenate([pending_ev, ev])
            pending_ev = ev[ev >= hi]
            ev = ev[ev < hi]
            j1 = n_out if final else min(n_out, int(math.ceil(hi / out_dt)) + 1)
            g = np.arange(j_out, j1) * out_dt
            g = g[(g < hi)]
            j_out += g.size
            times = np.insert(g, np.searchsorted(g, ev, side="right"), ev)
            if times.size:
                table = pres._thinned(times, on_nodes)
                if sink is not None:
                    sink(table)
            # --- per tyre: extremes, road load, envelope, lift-off gaps
            x = self.axle_position(raw.t)
            for i, ty in enumerate(tyres):
                F = raw.force[:, i]
                fmin[i] = min(fmin[i], float(F.min()))
                fmax[i] = max(fmax[i], float(F.max()))
                if prev_last is None:
                    loads[i].add(raw.t, F)
                else:
                    loads[i].add(np.concatenate(([prev_last[0]], raw.t)),
                                 np.concatenate(([prev_last[1][i]], F)))
                envs[i].add(x[:, i], F)
            self._liftoff_gaps(part, raw, open_lo, n_ev, gaps, last_kind)
            # --- comfort, spans, switch rows
            if self._comfort is not None:
                self._comfort.add(part.t, part.qddot, None if final else hi)
            for s, (a, b) in enumerate(spans):
                if raw.t[-1] >= a and raw.t[0] <= b:
                    i0 = np.searchsorted(raw.t, a, side="left")
                    i1 = np.searchsorted(raw.t, b, side="right")
                    kept[s].append(_lean(take_rows(raw, slice(i0, i1))))
            rows = np.flatnonzero(raw.is_switch)
            if carry is None:
                rows = np.concatenate(([0], rows))
            if rows.size:
                events.append(take_rows(raw, rows))
            # --- next chunk
            tb = raw.t[-1]
            tail = np.flatnonzero(raw.t == tb)
            carry = take_rows(raw, slice(int(tail[0]), raw.t.size))
            prev_last = (float(tb), raw.force[-1].copy())
            self._n_rows += raw.t.size
            del raw, part, pres
            if progress is not None:
                progress(min(k1 / max(n_grid - 1, 1), 1.0))
            if final:
                break
            k = k1
        # close the lift-offs still open at the end
        for i in range(nt):
            for num, _t0, gmax in open_lo[i]:
                gaps[i][num] = gmax
        self._gaps = gaps
        self._events = join_rows(events)
        self._raw = self._events
        self.t, self.q, self.qdot, self.qddot = (self._raw.t, self._raw.q, self._raw.qdot,
                                                 self._raw.qddot)
        self._extrema = {ty.name: {"min": float(fmin[i]), "max": float(fmax[i])}
                         for i, ty in enumerate(tyres)}
        self._road_load = {ty.name: loads[i].result() for i, ty in enumerate(tyres)}
        self._envelopes = [e.result() for e in envs]
        self._bins = bins
        self._spans = [(a, b, self._part(join_rows(parts))) for (a, b), parts in
                       zip(spans, kept) if parts]

    def _part(self, raw) -> CrossingResult:
        """A :class:`CrossingResult` over some rows of this run (same vehicle and kinematics)."""
        run = self._setup
        return CrossingResult(self.vehicle, run.profile, run.speed, run.dt, run.output_dt,
                              run.beta, run.gamma, run.x_start, run.t_end, raw,
                              **run.result_options())

    def _liftoff_gaps(self, part, raw, open_lo, n_ev, gaps, last_kind):
        """Largest airborne gap ``-delta`` [m] of every lift-off, over the rows of
        :func:`bumpsim.metrics.liftoff_intervals` (from the first row at or after the lift-off
        to the first at or after the re-contact), as the rows pass."""
        T = part.t
        for i, ty in enumerate(self.system.tyres):
            sel = raw.event_axle == i
            ev_t = raw.t[raw.event_row[sel]]
            ev_k = raw.event_kind[sel]
            if not open_lo[i] and not ev_t.size:
                continue
            g = -metrics.tyre_compression(ty.static_load, ty.stiffness, part.road[:, i],
                                          part.q[:, ty.dof])
            for te, kind in zip(ev_t, ev_k):
                num = n_ev[i]
                n_ev[i] += 1
                if kind == 0:
                    open_lo[i].append([num, float(te), 0.0])
                elif last_kind[i] == 0 and open_lo[i]:
                    lo = open_lo[i].pop()
                    a = int(np.searchsorted(T, lo[1]))
                    b = int(np.searchsorted(T, te))
                    seg = g[a:b + 1]
                    gaps[i][lo[0]] = max(lo[2], float(seg.max(initial=0.0)))
                last_kind[i] = int(kind)
            for lo in open_lo[i]:
                a = int(np.searchsorted(T, lo[1]))
                lo[2] = max(lo[2], float(g[a:].max(initial=0.0)))

    def _seat(self):
        """The seat position from the CG [m] (the vehicle's ``seat_x``, ``seat_y``; the CG)."""
        return (float(getattr(self.vehicle, "seat_x", None) or 0.0),
                float(getattr(self.vehicle, "seat_y", None) or 0.0))

    def _comfort_points(self) -> dict:
        """The body points of :meth:`comfort`, those of :func:`bumpsim.comfort.vehicle_comfort`
        (the CG, above every tyre, the seat): name -> acceleration from the coordinates'."""
        rows = {"cg": self.system.body_point(), **self.system.tyre_body_points(),
                "seat": self.system.body_point(*self._seat())}
        return {k: (lambda a, r=r: a @ r) for k, r in rows.items()}

    # ------------------------------------------------------------------ the results
    @property
    def n_rows(self) -> int:
        """Full-resolution rows integrated [-]."""
        return self._n_rows

    @property
    def timeseries(self):
        raise InputError("a streamed crossing hands its time series to the sink "
                         "(timeseries.csv); use bumpsim.simulate() for it in memory")

    @property
    def liftoffs(self) -> pd.DataFrame:
        cached = self.__dict__.get("_liftoffs")
        if cached is not None:
            return cached
        raw = self._events
        rows = []
        for i, ty in enumerate(self.system.tyres):
            sel = raw.event_axle == i
            ev_t = raw.t[raw.event_row[sel]]
            found = self._gaps[i]

            def gap(i0, i1, found=found):
                return np.array([found.get(int(i0), 0.0)])
            rows += metrics.liftoff_intervals(
                ty.name, ev_t, raw.event_kind[sel], ev_t, gap, self.t_end,
                lambda tt, off=ty.offset: float(self.front_position(tt)) - off, frame=False)
        self.__dict__["_liftoffs"] = out = pd.DataFrame(rows, columns=metrics.LIFTOFF_COLUMNS)
        return out

    def _force_extrema(self) -> dict:
        return self._extrema

    def road_load(self) -> dict:
        return {k: dict(v) for k, v in self._road_load.items()}

    def comfort(self, *, kind="Wk", fs=None) -> dict:
        """ISO 2631-1 comfort of the body (as :meth:`bumpsim.CrossingResult.comfort`, at the
        rate ``1 / dt``, Wk), accumulated during the run."""
        if self._comfort is None:
            raise InputError("the comfort was not accumulated (comfort=False)")
        if kind != "Wk" or fs is not None:
            raise InputError("a streamed crossing has the Wk comfort at the rate 1/dt only")
        out = self._comfort.result()
        x, y = self._seat()
        out["seat"].update(seat_x_m=x, seat_y_m=y)
        return out

    def _span_for(self, t0, t1):
        for a, b, part in self._spans:
            if a <= t0 and t1 <= b:
                return part
        raise InputError(f"the rows of {t0:g}..{t1:g} s were not kept by this streamed "
                         f"crossing (spans kept: "
                         f"{', '.join(f'{a:g}..{b:g} s' for a, b, _ in self._spans) or 'none'})")

    def deficit(self, obstacle_start=None, *, segment_length=0.40, covered_length=6.0,
                thresholds=(20.0, 60.0)) -> pd.DataFrame:
        if obstacle_start is None:
            obstacle_start = self.profile.obstacle_start
            if obstacle_start is None:
                raise InputError("the profile has no obstacle: give obstacle_start [m]")
        x_b = float(obstacle_start)
        off = self.offsets
        t = self.time_at_front_position(np.array([x_b + off.min(),
                                                  x_b + covered_length + off.max()]))
        return self._span_for(float(t[0]), float(t[1])).deficit(
            x_b, segment_length=segment_length, covered_length=covered_length,
            thresholds=thresholds)

    def tyre_trace(self, tyre, xlim=None) -> dict:
        if xlim is None:
            raise InputError("a streamed crossing keeps the rows of its spans only: give xlim")
        t = self.time_at_front_position(np.asarray(xlim, float) + self.offsets[tyre])
        return self._span_for(float(t[0]), float(t[1])).tyre_trace(tyre, xlim)

    def force_envelope(self, tyre, bins=None):
        if bins is not None and bins != self._bins:
            raise InputError(f"the envelope was accumulated over {self._bins} bins")
        return self._envelopes[tyre]

    def __repr__(self):
        return (f"<StreamedCrossing {self.vehicle.name} at {self.speed * 3.6:.1f} km/h, "
                f"{self._n_rows} instants, {len(self.liftoffs)} lift-off(s)>")


def _lean(raw) -> KernelOutput:
    """The rows of a kept span with what D(%) and the detail figures read (instants,
    coordinates, road, forces; switches): the rates, accelerations, slopes, contact and stop
    states are dropped (zero columns), halving the memory of the span."""
    n = raw.t.size
    for f in ("qdot", "qddot", "slope", "contact", "stop"):
        a = getattr(raw, f)
        setattr(raw, f, np.zeros((n, 0), dtype=a.dtype))
    return raw


def _output_on_nodes(n_out, out_dt, grid, dt, n_grid, block=1 << 20) -> bool:
    """Whether every output grid instant ``j out_dt`` lies on an integration grid instant
    (within 1e-12 s, as :attr:`bumpsim.CrossingResult.timeseries` decides), checked block by
    block."""
    for j0 in range(0, n_out, block):
        g = np.arange(j0, min(j0 + block, n_out)) * out_dt
        k0 = max(int(math.floor(g[0] / dt)) - 2, 0)
        k1 = min(int(math.ceil(g[-1] / dt)) + 3, n_grid)
        t = grid(k0, k1)
        idx = np.clip(np.searchsorted(t, g), 0, t.size - 1)
        if not np.all(np.abs(t[idx] - g) <= 1e-12):
            return False
    return True


def span_of_windows(result_like, windows, detail=None):
    """Time spans [s] to keep for D(%) ``windows`` and their detail views: per window, every
    tyre over ``[min(x_b, detail start), max(window end, detail end)]`` (positions [m];
    ``detail(window) -> (x0, x1)``), with two steps of margin."""
    off = result_like.offsets
    out = []
    for w in windows:
        lo, hi = w.obstacle_start, w.obstacle_start + w.covered_length
        if detail is not None:
            d0, d1 = detail(w)
            lo, hi = min(lo, d0), max(hi, d1)
        t = result_like.time_at_front_position(np.array([lo + off.min(), hi + off.max()]))
        m = 2.0 * result_like.dt
        out.append((float(t[0]) - m, float(t[1]) + m))
    return out
