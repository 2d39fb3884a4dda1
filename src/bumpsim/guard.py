"""Resource guard: estimate the work of a run from its inputs, print it, refuse a runaway.

Every command estimates, before it computes anything, the time steps, crossings, output rows,
peak memory [bytes], disk [bytes] and duration [s] of what it was asked to do, by arithmetic on
its inputs (a study of 1e18 crossings is estimated in microseconds, never enumerated). The
estimate is refused, unless ``force=True`` (``--force`` on the command line), when

* the peak memory would exceed :data:`MEMORY_FRACTION` of the machine's memory,
* a study would exceed :data:`MAX_CROSSINGS` crossings or :data:`MAX_DISK` bytes on disk.

Some limits hold even with ``force`` (:data:`HARD_MAX_CHUNKS` chunk files in one folder,
:data:`HARD_MAX_STEPS` steps in one crossing): no machine finishes such a run.

The coefficients are measured (``docs/reliability.md``, 2-core machine, bumpsim 0.1): a
crossing holds about 260 bytes per integration step at full resolution (time, states, forces,
events; plots add about 130; 320 before the kernel stopped writing the road, contact and switch
flags of every row, which are derived when read) over a fixed 200 MB (interpreter, numba,
numpy, pandas); a step takes about 3.5 us in ``simulate`` (2.6 us at the study step of 1 ms,
road synthesis included); the estimate is within 30 % of the measured peak for crossings of 0.1
to 6 million steps (below it for the smallest, where the fixed part dominates).

Other vehicles scale these half-car coefficients by the size of their arrays per step
(:func:`size_factor`: full car 1.75, measured 1.77) and the work of their kernel per step
(:func:`time_factor`: full car 1.93, measured 2.2); a crossing under a driver's speed profile
takes its steps from its travel time (:func:`travel_time`, the slow stretch at the bump
included), not from ``length / V`` (``benchmarks/bench_guard.py``).

A study with ``method = "exact"`` marches pieces, not steps: one between successive instants
at which some tyre passes a road sample (:func:`exact_pieces`: the tyres' distinct offsets
times the road travelled over ``road.dx``), at :data:`EXACT_PIECE_SECONDS` each for the half
car, scaled by :func:`exact_piece_factor` (full car 2.5), plus :data:`EXACT_CROSSING_SECONDS`
per crossing (set-up, rows, the road's synthesis shared by the crossings of a road), the pool's
start-up and :data:`STUDY_ROW_SECONDS` per output row; measured with
``benchmarks/bench_metrics.py`` (the 10 016-crossing study: 8.3-10.0 s on 2 workers,
estimated 9.3 s).

A crossing of more than :data:`bumpsim.output.crossing.STREAM_STEPS` steps is streamed by
``simulate`` (integrated and written in chunks): its memory does not grow with the road but
with what is kept, ``BASE_MEMORY + STREAM_MEMORY (+ STREAM_PLOT_MEMORY) + WINDOW_ROW_MEMORY x
rows of WINDOW_LENGTH per D(%) window + SAMPLE_MEMORY x road samples`` (measured by
``benchmarks/bench_memory.py``: 414 MB for 5 km and 450 MB for 20 km with plots, estimated
413 MB and 485 MB).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError

__all__ = ["Estimate", "machine_memory", "crossing_estimate", "study_estimate",
           "travel_time", "size_factor", "time_factor",
           "critical_speed_estimate", "profile_estimate", "check", "describe_bytes",
           "describe_seconds", "MEMORY_FRACTION", "MAX_CROSSINGS", "MAX_DISK",
           "ResourceError", "SHOW_ESTIMATE_SECONDS"]

#: Largest share of the machine's memory a run may plan to use [-].
MEMORY_FRACTION = 0.5
#: Largest study accepted without ``--force`` [crossings].
MAX_CROSSINGS = 10_000_000
#: Largest output of a study accepted without ``--force`` [bytes].
MAX_DISK = 10e9
#: Limits that ``--force`` does not lift: chunk files of one study, steps of one crossing.
HARD_MAX_CHUNKS = 10_000_000
HARD_MAX_STEPS = 1e11
#: ``simulate`` prints its estimate when it expects to take longer than this [s].
SHOW_ESTIMATE_SECONDS = 3.0

# measured coefficients (module docstring)
BASE_MEMORY = 200e6          # [bytes] interpreter, numba, numpy, pandas, the kernel
STEP_MEMORY = 260.0          # [bytes / step] full-resolution arrays of one crossing
PLOT_STEP_MEMORY = 130.0     # [bytes / step] more when the plots are drawn
OUTPUT_ROW_MEMORY = 250.0    # [bytes / row] the thinned time series, as a table and as text
OUTPUT_ROW_DISK = 160.0      # [bytes / row] timeseries.csv
PARQUET_ROW_DISK = 110.0     # [bytes / row] a time series kept by a study (13 columns)
STUDY_ROW_DISK = 420.0       # [bytes / row] a study row: Parquet chunk + rows.csv
SEGMENT_MEMORY = 400.0       # [bytes / segment] a D(%) segment (table row, masks)
SAMPLE_MEMORY = 120.0        # [bytes / sample] a road sample (synthesis spectra, profile)
STEP_SECONDS = 3.5e-6        # [s / step] simulate at full resolution
STUDY_STEP_SECONDS = 2.5e-7  # [s / step] a study crossing on the grid (Newmark, one worker)
STUDY_CROSSING_SECONDS = 2.5e-3  # [s / crossing] its road synthesis, D(%), rows
PLOT_STEP_SECONDS = 5.5e-6   # [s / step] more when the plots are drawn
START_SECONDS = 1.0          # [s] imports and kernel load
EXACT_PIECE_SECONDS = 1.5e-7  # [s / piece] the exact metrics-only path, half car, in a study
EXACT_CROSSING_SECONDS = 3e-4  # [s / crossing] its set-up, rows, share of the road synthesis
EXACT_PIECE_MEMORY = 200.0   # [bytes / piece] the piece arrays of one exact crossing
STUDY_ROW_SECONDS = 4e-5     # [s / row] rows.csv and the aggregate, after the crossings
STREAM_MEMORY = 130e6        # [bytes] a streamed crossing: one chunk, its table, scipy
STREAM_PLOT_MEMORY = 60e6    # [bytes] more when its figures are drawn (one at a time)
WINDOW_LENGTH = 25.0         # [m] road kept at full resolution per D(%) window and detail
WINDOW_ROW_MEMORY = 80.0     # [bytes / row] a kept row (instants, coordinates, road, forces)


class ResourceError(InputError):
    """A run refused by the guard (its estimate is in the message)."""


def machine_memory() -> int:
    """Physical memory of the machine [bytes] (psutil, else ``os.sysconf``, else 8 GB)."""
    try:
        import psutil
        return int(psutil.virtual_memory().total)
    except (ImportError, OSError):
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8 * 1024 ** 3


def describe_bytes(n) -> str:
    """``n`` bytes in words (kB, MB, GB, TB; powers of 1000)."""
    n = float(n)
    if not math.isfinite(n):
        return "unbounded"
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n:.0f} B"


def describe_seconds(s) -> str:
    """A duration [s] in words."""
    s = float(s)
    if not math.isfinite(s):
        return "unbounded"
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    if s < 48 * 3600:
        return f"{s / 3600:.1f} h"
    if s < 3.2e9:
        return f"{s / 86400:.3g} days"
    return f"{s / 3.156e7:.3g} years"


def _count(n) -> str:
    n = float(n)
    if not math.isfinite(n):
        return "unbounded"
    return f"{n:,.0f}" if n < 1e9 else f"{n:.3g}"


@dataclass
class Estimate:
    """The planned work of one command.

    Attributes
    ----------
    what : str
        What is estimated (``"simulate"``, ``"study NAME"``, ...).
    steps : float
        Integration steps, all crossings [-] (the largest crossing in ``steps_per_crossing``).
    crossings : float
        Crossings [-].
    rows : float
        Output rows [-] (time series rows, or study rows).
    memory : float
        Peak memory, all processes [bytes].
    disk : float
        Bytes written.
    seconds : float
        Expected wall time [s].
    steps_per_crossing : float
        Steps of the longest crossing [-].
    chunks : float
        Chunk files (studies) [-].
    step_word : str
        What ``steps`` counts, in the description: ``"steps"``, or ``"pieces"`` for a study on
        the exact metrics-only path.
    why : list of str
        The inputs behind the largest terms (named by key or option), for the refusal.
    """

    what: str
    steps: float
    crossings: float
    rows: float
    memory: float
    disk: float
    seconds: float
    steps_per_crossing: float = 0.0
    chunks: float = 0.0
    why: list = field(default_factory=list)
    step_word: str = "steps"

    def describe(self) -> str:
        """One line: the estimate in words."""
        parts = [f"{_count(self.crossings)} crossing(s)"]
        if self.chunks:
            parts.append(f"{_count(self.chunks)} chunk(s)")
        parts += [f"{_count(self.steps)} {self.step_word}", f"{_count(self.rows)} output rows",
                  f"memory ~{describe_bytes(self.memory)}", f"disk ~{describe_bytes(self.disk)}",
                  f"about {describe_seconds(self.seconds)}"]
        return "estimate: " + ", ".join(parts)


def _finite(x) -> float:
    x = float(x)
    return x if math.isfinite(x) else math.inf


def check(estimate: Estimate, *, force=False, memory=None) -> Estimate:
    """Refuse ``estimate`` when it exceeds a limit (module docstring) unless ``force``.

    Parameters
    ----------
    estimate : Estimate
    force : bool
        Lift the soft limits (memory share, crossings, disk).
    memory : int, optional
        Machine memory [bytes]; default :func:`machine_memory`.

    Raises
    ------
    ResourceError
        Naming the limit, the estimate and the inputs behind it.
    """
    memory = machine_memory() if memory is None else memory
    why = f" ({'; '.join(estimate.why)})" if estimate.why else ""
    hard = []
    if estimate.steps_per_crossing > HARD_MAX_STEPS:
        hard.append(f"{_count(estimate.steps_per_crossing)} steps in one crossing (at most "
                    f"{HARD_MAX_STEPS:.0e})")
    if estimate.chunks > HARD_MAX_CHUNKS:
        hard.append(f"{_count(estimate.chunks)} chunk files (at most {HARD_MAX_CHUNKS:.0e}; "
                    f"raise chunk_crossings)")
    soft = []
    if estimate.memory > MEMORY_FRACTION * memory:
        soft.append(f"memory ~{describe_bytes(estimate.memory)} exceeds "
                    f"{MEMORY_FRACTION:.0%} of this machine's {describe_bytes(memory)}")
    if estimate.crossings > MAX_CROSSINGS:
        soft.append(f"{_count(estimate.crossings)} crossings exceed {MAX_CROSSINGS:,}")
    if estimate.disk > MAX_DISK:
        soft.append(f"disk ~{describe_bytes(estimate.disk)} exceeds "
                    f"{describe_bytes(MAX_DISK)}")
    if hard:
        raise ResourceError(f"{estimate.what} refused (even with --force): "
                            f"{'; '.join(hard + soft)}{why}; {estimate.describe()}")
    if soft and not force:
        raise ResourceError(f"{estimate.what} refused: {'; '.join(soft)}{why}; "
                            f"{estimate.describe()}; use --force to run it anyway")
    return estimate


#: The half car the per-step coefficients were measured on: 4 coordinates, 2 tyres.
_REFERENCE_SIZE = (4, 2)


def _step_bytes(n_dof, n_tyres) -> float:
    """Bytes of the full-resolution arrays of one step: the instant, ``q, q', q''``
    (8 bytes each per coordinate), and per tyre its force and its contact and switch flags
    (derived when read; the road under the tyre is computed for the rows asked for)."""
    return 8.0 + 24.0 * n_dof + 11.0 * n_tyres


def size_factor(system=None) -> float:
    """Memory per step of a vehicle relative to the half car of the measured coefficients
    (:data:`STEP_MEMORY`): the ratio of their full-resolution array sizes (full car, 7
    coordinates and 4 tyres: 1.75; measured 1.6, ``benchmarks/bench_guard.py``)."""
    if system is None:
        return 1.0
    return _step_bytes(system.n_dof, len(system.tyres)) / _step_bytes(*_REFERENCE_SIZE)


def time_factor(system=None) -> float:
    """Time per step of a vehicle relative to the half car of :data:`STEP_SECONDS`: the
    kernel's work per step grows with the square of the coordinates (dense ``n x n`` solves
    and products) over a fixed part per step and tyre; full car: 1.9 (measured,
    ``benchmarks/bench_guard.py``)."""
    if system is None:
        return 1.0
    n, m = system.n_dof, len(system.tyres)
    n0, m0 = _REFERENCE_SIZE
    return (20.0 + n * n + 4.0 * m) / (20.0 + n0 * n0 + 4.0 * m0)


def timeseries_columns(system=None, speed_profile=False) -> float:
    """Columns of a thinned time series: time, the axle positions, per tyre its road, force
    and contact, the coordinates (+ speed and acceleration under a speed profile)."""
    n, m = (system.n_dof, len(system.tyres)) if system is not None else _REFERENCE_SIZE
    return 3.0 + 3.0 * m + n + (2.0 if speed_profile else 0.0)


def exact_pieces(system, road_length, road_dx) -> float:
    """Pieces of one crossing on the exact metrics-only path [-]: every tyre offset of
    ``system`` (tyres at the same offset share their instants) passes a road sample every
    ``road_dx`` [m] over the ``road_length - wheelbase`` [m] travelled."""
    offsets = {round(float(t.offset), 9) for t in system.tyres}
    return len(offsets) * max(float(road_length) - system.wheelbase, 0.0) / float(road_dx)


def exact_piece_factor(system=None) -> float:
    """Time per piece of the exact path relative to the half car (:data:`EXACT_PIECE_SECONDS`):
    a fixed part and the propagation and force rows, ``m (2 n + 5 n_t)`` products with
    ``m = 2 n + 2 n_t + 1``; the fixed part (141 products) is fitted to the half car and the
    full car, each measured in a study on one worker on the same machine (2.46)."""
    if system is None:
        return 1.0

    def work(n, nt):
        return 141.0 + (2 * n + 2 * nt + 1) * (2 * n + 5 * nt)
    return work(system.n_dof, len(system.tyres)) / work(*_REFERENCE_SIZE)


def travel_time(speed, x_start, x_end):
    """Travel time [s] of the front axle from ``x_start`` to ``x_end`` [m] under a speed
    profile (:meth:`bumpsim.SpeedProfile.time_at`), or None for a constant speed (a number:
    the estimate takes ``length / speed``)."""
    time_at = getattr(speed, "time_at", None)
    if time_at is None:
        return None
    return _finite(float(time_at(x_end, x_start)))


def crossing_steps(length, speed, dt) -> float:
    """Integration steps of a crossing of ``length`` [m] at ``speed`` [m/s] with step ``dt``
    [s] (+inf when it does not fit in a float)."""
    try:
        return _finite(length / speed / dt) + 1.0
    except (ZeroDivisionError, OverflowError):
        return math.inf


def crossing_estimate(length, speed, dt, output_dt, *, plots=False, segments=0.0,
                      samples=0.0, what="simulate", why=None, streamed=False,
                      windows=0, duration=None, system=None) -> Estimate:
    """Estimate of one crossing (``simulate``).

    Parameters
    ----------
    length : float
        Distance travelled by the front axle [m].
    speed : float
        Speed [m/s] (with ``duration``, only named in the estimate).
    dt, output_dt : float
        Integration step and time-series spacing [s].
    plots : bool
        Whether the plots are drawn.
    segments : float
        D(%) segments over all tyres [-].
    samples : float
        Road samples held (profile, synthesis) [-].
    streamed : bool
        The crossing is integrated and written in chunks (:func:`bumpsim.output.simulate_to`):
        a fixed chunk's worth of rows, plus the rows kept per D(%) window, instead of
        ``STEP_MEMORY`` per step and ``OUTPUT_ROW_MEMORY`` per output row.
    windows : int
        D(%) windows (obstacles) of a streamed crossing [-].
    duration : float, optional
        Travel time of the crossing [s]: under a driver's speed profile the steps come from it
        (``SpeedProfile.time_at``), not from ``length / speed``. Default ``length / speed``.
    system : bumpsim.system.MechanicalSystem, optional
        The vehicle as integrated: memory and time per step scale with its coordinates and
        tyres (:func:`size_factor`, :func:`time_factor`); default the half car.
    """
    if duration is None:
        steps = crossing_steps(length, speed, dt)
        rows = crossing_steps(length, speed, output_dt)
    else:
        steps = crossing_steps(duration, 1.0, dt)
        rows = crossing_steps(duration, 1.0, output_dt)
    size = size_factor(system)
    columns = timeseries_columns(system, duration is not None) / timeseries_columns()
    if streamed:
        kept = min(steps, crossing_steps(WINDOW_LENGTH, speed, dt))
        memory = (BASE_MEMORY + STREAM_MEMORY + (STREAM_PLOT_MEMORY if plots else 0.0)
                  + windows * WINDOW_ROW_MEMORY * size * kept
                  + SEGMENT_MEMORY * segments + SAMPLE_MEMORY * samples)
    else:
        per_step = STEP_MEMORY * size + (PLOT_STEP_MEMORY if plots else 0.0)
        memory = (BASE_MEMORY + per_step * steps + OUTPUT_ROW_MEMORY * columns * rows
                  + SEGMENT_MEMORY * segments + SAMPLE_MEMORY * samples)
    seconds = (START_SECONDS + (STEP_SECONDS * time_factor(system)
                                + (PLOT_STEP_SECONDS if plots else 0.0)) * steps
               + 2e-6 * columns * rows + 1e-5 * segments)
    return Estimate(what, steps, 1, rows, _finite(memory),
                    _finite(OUTPUT_ROW_DISK * columns * rows), _finite(seconds),
                    steps_per_crossing=steps, why=list(why or []))


def profile_estimate(length, dx, what="road", tracks=1) -> Estimate:
    """Estimate of building a road of ``length`` [m] sampled every ``dx`` [m] (``tracks``
    wheel tracks)."""
    try:
        samples = tracks * (_finite(length / dx) + 1)
    except (ZeroDivisionError, OverflowError):
        samples = math.inf
    return Estimate(what, 0, 0, samples, _finite(BASE_MEMORY + SAMPLE_MEMORY * samples),
                    _finite(40.0 * samples), _finite(START_SECONDS + 2e-7 * samples),
                    why=[f"{_count(samples)} road samples"])


def _study_covered_length(study) -> float:
    """The longest D(%) window of a study [m]: ``[deficit] covered_length``, or the window rule
    of :func:`bumpsim.metrics.deficit_window` per obstacle when it is not given."""
    from .metrics import obstacle_windows
    covered = study.deficit.get("covered_length")
    if covered is not None:
        return float(covered)
    seg = study.deficit["segment_length"]
    out = 0.0
    for ob in study.obstacles:
        built = ob.build()
        first = min(o.start for o in built)
        (w,) = obstacle_windows(built, [first], segment_length=seg)
        out = max(out, w.covered_length)
    return out


def study_estimate(study, *, workers=1, plots=True, what=None) -> Estimate:
    """Estimate of a whole study from its normalised spec (no chunk is enumerated).

    Parameters
    ----------
    study : bumpsim.studies.Study
    workers : int
        Processes running crossings at once (the duration divides by it, the memory grows).
    """
    from .studies.run import count_chunks
    n = float(study.n_crossings)
    L = study.road_length
    driver = getattr(study, "driver", None)
    # per vehicle and obstacle: the travel time of every speed [s] (under a driver model from
    # its speed profile, SpeedProfile.driver: the slow stretch at the bump counts)
    work = 0.0              # sum of steps x time factor over all crossings
    steps_total = 0.0
    steps_one = 0.0         # the longest crossing's steps, and its memory per step
    mem_one = 0.0
    # the exact metrics-only path (crossing_rows): pieces, not steps; the crossings that keep
    # their time series (or give comfort) run simulate on the grid and count as steps
    exact = study.method == "exact" and not study.comfort
    n_series = {"none": 0.0, "first": n / max(study.realisations, 1),
                "all": n}[study.keep_timeseries]
    exact_share = (1.0 - n_series / n) if exact and n else 0.0
    pieces_total = 0.0
    exact_seconds = 0.0
    classes = speed_weights(study)
    for v, speeds, weights in classes:
        system = v.system()
        if exact_share:
            per = exact_pieces(system, L, study.road_dx)
            count = float(np.sum(weights)) * len(study.obstacles) * exact_share
            pieces_total += per * count
            exact_seconds += count * (EXACT_CROSSING_SECONDS + EXACT_PIECE_SECONDS
                                      * exact_piece_factor(system) * per)
            mem_one = max(mem_one, EXACT_PIECE_MEMORY * per)
            if exact_share == 1.0:
                steps_one = max(steps_one, per)
                continue
        travel = max(L - v.wheelbase, 0.0)
        for ob in study.obstacles:
            if driver is None:
                times = travel * 3.6 / speeds
            else:
                built = ob.build()
                extent = max(o.end for o in built) - min(o.start for o in built) + v.wheelbase
                times = np.atleast_1d(driver.travel_time(speeds, travel, extent))
            steps_v = _finite(float(np.sum(weights * times)) / study.dt) * (1.0 - exact_share)
            steps_total += steps_v
            work += steps_v * time_factor(system)
            longest = crossing_steps(float(np.max(times)), 1.0, study.dt)
            steps_one = max(steps_one, longest)
            mem_one = max(mem_one, STEP_MEMORY * size_factor(system) * longest)
    t_longest = steps_one * study.dt
    rows_one = crossing_steps(t_longest, 1.0, study.output_dt)
    n_tyres = max(study.tyres_of(v) for v in study.vehicles)
    segments = n_tyres * _study_covered_length(study) / study.deficit["segment_length"]
    samples = L / study.road_dx * (2 if any(callable(getattr(v, "tyre_roads", None))
                                            for v in study.vehicles) else 1)
    columns = max(timeseries_columns(v.system(), driver is not None)
                  for v in study.vehicles) / timeseries_columns()
    per_worker = (BASE_MEMORY + mem_one + SEGMENT_MEMORY * segments
                  + SAMPLE_MEMORY * samples
                  + (OUTPUT_ROW_MEMORY * columns * rows_one
                     if study.keep_timeseries != "none" else 0))
    rows = float(study.n_rows) if study.fleet is None else n * sum(
        c.share * study.tyres_of(c.vehicle) for c in study.fleet.classes)
    memory = BASE_MEMORY + min(workers, max(1, count_chunks(study))) * per_worker \
        + 600.0 * rows   # the main process reads every row for the final tables
    disk = STUDY_ROW_DISK * rows + PARQUET_ROW_DISK * columns * n_series * rows_one
    seconds = START_SECONDS + (STUDY_CROSSING_SECONDS * n * (1.0 - exact_share)
                               + STUDY_STEP_SECONDS * work
                               + exact_seconds) / max(workers, 1)
    if exact_share:
        seconds += STUDY_ROW_SECONDS * rows
    steps_total = _finite(steps_total + pieces_total)
    why = []
    if steps_one > 1e6:
        key = ("driver.approach_kmh and bump_kmh" if driver is not None else
               "the fleet's speed laws" if study.fleet is not None else "speeds_kmh")
        slowest = min(float(np.min(speeds)) for _, speeds, _ in classes)
        why.append(f"{_count(steps_one)} steps per crossing: road.length {L:g} m at "
                   f"{slowest:g} km/h ({key}) with dt {study.dt:g} s")
    if segments > 1e5:
        why.append(f"{_count(segments)} D(%) segments: deficit.covered_length / "
                   f"deficit.segment_length")
    if samples > 1e7:
        why.append(f"{_count(samples)} road samples: road.length / road.dx")
    if n > MAX_CROSSINGS:
        why.append(f"roughness x obstacles x monte_carlo.crossings = {_count(n)}"
                   if study.fleet is not None else
                   f"vehicles x speeds_kmh x obstacles x roughness x realisations = "
                   f"{_count(n)}")
    if n_series * rows_one > 1e7:
        why.append(f"keep_timeseries = {study.keep_timeseries!r} keeps "
                   f"{_count(n_series * rows_one)} rows (output_dt {study.output_dt:g} s)")
    return Estimate(what or f"study {study.name}", steps_total, n, rows, _finite(memory),
                    _finite(disk), _finite(seconds), steps_per_crossing=steps_one,
                    chunks=float(count_chunks(study)), why=why,
                    step_word="pieces" if exact_share == 1.0 else "steps")


#: Quantiles of a fleet class's speed law at which its crossings are estimated [-].
FLEET_SPEED_QUANTILES = (np.arange(32) + 0.5) / 32


def speed_weights(study) -> list:
    """``(vehicle, speeds [km/h], crossings at each speed per obstacle)`` of every vehicle.

    A grid study: its speeds, each on every road realisation of every roughness level. A
    fleet study: each class at the 32 quantile midpoints of its speed law, sharing the class's
    part (its share of the vehicles) of the cap of crossings equally; the slow quantiles, whose
    crossings take longest, are in.
    """
    if study.fleet is None:
        n_roads = float(sum(study.n_realisations(r) for r in study.roughness))
        speeds = np.asarray(study.speeds_kmh, dtype=float)
        return [(v, speeds, np.full(speeds.size, n_roads)) for v in study.vehicles]
    per_obstacle = study.n_crossings / max(len(study.obstacles), 1)
    k = FLEET_SPEED_QUANTILES.size
    return [(c.vehicle, np.asarray(c.speed.ppf(FLEET_SPEED_QUANTILES), dtype=float),
             np.full(k, per_obstacle * c.share / k)) for c in study.fleet.classes]


def _search_points(min_kmh, max_kmh, scan_step_kmh, tolerance_kmh):
    """``(scan points, bisection steps)`` of :func:`bumpsim.studies.critical.scan_bisect` at
    most, over ``[min_kmh, max_kmh]`` [km/h]."""
    span = max(max_kmh - min_kmh, 0.0)
    n_scan = _finite(math.ceil(span / scan_step_kmh) + 1) if scan_step_kmh > 0 else math.inf
    n_bisect = max(0.0, math.ceil(math.log2(max(scan_step_kmh / tolerance_kmh, 1.0))))
    return n_scan, n_bisect


def search_estimate(study, *, min_kmh, max_kmh, scan_step_kmh, tolerance_kmh, workers=1,
                    what="critical-speed") -> Estimate:
    """Upper bound of the work of a speed search (:func:`bumpsim.studies.critical_speed`,
    ``critical-speed --fleet``): ``study`` as it runs at the lowest speed or limit searched
    (the slowest, so the longest crossings), run at every scan point and bisection step."""
    n_scan, n_bisect = _search_points(min_kmh, max_kmh, scan_step_kmh, tolerance_kmh)
    n_points = n_scan + n_bisect
    one = study_estimate(study, workers=workers, plots=False)
    why = list(one.why)
    if n_scan > 1e4:
        why.append(f"{_count(n_scan)} scan points: --min-speed to --max-speed by --scan-step")
    return Estimate(what, _finite(one.steps * n_points), _finite(one.crossings * n_points), 0,
                    one.memory, 0.0,
                    _finite(START_SECONDS + (one.seconds - START_SECONDS) * n_points),
                    steps_per_crossing=one.steps_per_crossing, chunks=one.chunks, why=why,
                    step_word=one.step_word)


def critical_speed_estimate(*, length, wheelbase, min_speed_kmh, max_speed_kmh, scan_step_kmh,
                            tolerance_kmh, realisations, dt, dx, segment_length=0.40,
                            covered_length=6.0) -> Estimate:
    """Upper bound of the work of :func:`bumpsim.studies.critical_speed`: every scan speed
    and every bisection step on every realisation."""
    n_scan, n_bisect = _search_points(min_speed_kmh, max_speed_kmh, scan_step_kmh,
                                      tolerance_kmh)
    n = _finite((n_scan + n_bisect) * realisations)
    travel = max(length - wheelbase, 0.0)
    steps_one = crossing_steps(travel, min_speed_kmh / 3.6, dt)
    # the scan goes upwards: the slow speeds dominate; bound by harmonic sum over the scan grid
    inv = sum(3.6 / (min_speed_kmh + k * scan_step_kmh)
              for k in range(int(min(n_scan, 1000)))) if math.isfinite(n_scan) else math.inf
    steps = _finite(realisations * travel / dt * (inv + n_bisect * 3.6 / min_speed_kmh))
    segments = 2 * covered_length / segment_length
    samples = length / dx
    memory = BASE_MEMORY + STEP_MEMORY * steps_one + SEGMENT_MEMORY * segments \
        + SAMPLE_MEMORY * samples * min(realisations, 1000)   # the roads are kept
    seconds = START_SECONDS + STUDY_STEP_SECONDS * steps + STUDY_CROSSING_SECONDS * n
    why = []
    if steps_one > 1e6:
        why.append(f"{_count(steps_one)} steps per crossing: --length {length:g} m at "
                   f"--min-speed {min_speed_kmh:g} km/h with --dt {dt:g} s")
    if n_scan > 1e4:
        why.append(f"{_count(n_scan)} scan speeds: --min-speed to --max-speed by --scan-step")
    if samples > 1e7:
        why.append(f"{_count(samples)} road samples: --length / --dx")
    return Estimate("critical-speed", steps, n, 0, _finite(memory), 0.0, _finite(seconds),
                    steps_per_crossing=steps_one, why=why)
