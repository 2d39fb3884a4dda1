"""Running a study: chunks, executors (local process pool, Dask distributed), resumable storage.

Layout of the output folder ``DIR``::

    DIR/.lock                    lock file: pid and host of the run writing the folder
    DIR/study.json               the normalised study and its hash (written before any chunk)
    DIR/manifest.jsonl           one line per committed chunk: rows, bytes, SHA-256 (+ series)
    DIR/chunks/chunk-<id>.parquet one file per finished chunk (rows of its crossings)
    DIR/timeseries/crossing-<n>.parquet  kept time series (keep_timeseries = first | all)
    DIR/rows.csv                 all rows, in study order (written when every chunk is done)
    DIR/aggregate.csv, DIR/aggregate.md   probabilities per vehicle, speed, roughness, obstacle
    DIR/p_field3_vs_speed.png, DIR/p_liftoff_vs_speed.png
    DIR/summary.json             counts and file list (written last)

A chunk is a block of realisations of one (roughness, obstacle) pair, with every vehicle and
speed: its roads are synthesised once and reused. Chunks are fixed by the study alone (not by
the executor or the worker count). The run holds the folder's lock from before its first write
to its end; files are fsync'd under a temporary name and renamed (:mod:`.storage`); a chunk is
finished when its manifest line matches its files. On resume every finished chunk is checked
and a bad one (truncated, corrupted, missing) is said in words and recomputed, also in a
folder that was complete. Killing the run loses at most the chunks in flight; SIGINT and
SIGTERM stop it cleanly with the finished chunks kept (docs/reliability.md).
"""
from __future__ import annotations

import json
import math
import os
import re
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .. import _forkserver
from ..errors import InputError
from .storage import (MANIFEST_NAME, FolderLock, Manifest, check_record, clean_temporaries,
                      durable_write, file_digest)
from .aggregate import aggregate_markdown
from .crossing import crossing_rows
from ._preload import load_kernels as _warm_worker
from .spec import FLAT_ROUGHNESS, Study

__all__ = ["Chunk", "plan_chunks", "count_chunks", "run_chunk", "run_study", "read_rows",
           "finished_chunks", "verify_chunks", "check_folder", "write_outputs",
           "connect_scheduler", "ROW_KEYS", "StudyRun", "StudyInterrupted", "Executor",
           "run_chunks", "study_session", "encode_table", "encode_result",
           "scheduler_client", "close_client"]

#: Identifying columns of a row, before the metrics of :data:`crossing.ROW_METRICS`.
ROW_KEYS = ["crossing", "vehicle", "speed_kmh", "roughness", "obstacle", "realisation", "seed",
            "axle"]
_CHUNK_RE = re.compile(r"^chunk-(\d+-\d+-\d+)\.parquet$")


@dataclass(frozen=True)
class Chunk:
    """Realisations ``r0 <= r < r1`` of roughness ``ir`` and obstacle ``io``, all vehicles and
    speeds."""

    ir: int
    io: int
    r0: int
    r1: int

    @property
    def id(self) -> str:
        return f"{self.ir:03d}-{self.io:03d}-{self.r0:06d}"

    def n_crossings(self, study: Study) -> int:
        return (self.r1 - self.r0) * len(study.vehicles) * len(study.speeds_kmh)


#: Study kinds run by other modules: ``Study.kind`` -> module with ``plan_chunks(study)`` and
#: ``run(study, out, **options)`` (``"fleet"``: :mod:`.adaptive`, registered on import).
STUDY_KINDS = {}


def plan_chunks(study: Study) -> list:
    """The chunks of a study, in study order (a function of the study only)."""
    if study.kind in STUDY_KINDS:
        return STUDY_KINDS[study.kind].plan_chunks(study)
    per_road = len(study.vehicles) * len(study.speeds_kmh)
    block = max(1, math.ceil(study.chunk_crossings / per_road))
    out = []
    for ir, rough in enumerate(study.roughness):
        n_r = study.n_realisations(rough)
        for io in range(len(study.obstacles)):
            for r0 in range(0, n_r, block):
                out.append(Chunk(ir, io, r0, min(r0 + block, n_r)))
    return out


def crossing_index(study: Study, iv, ispeed, ir, io, r) -> int:
    """Global crossing number, the row key: study order vehicle, speed, roughness, obstacle,
    realisation."""
    return ((((iv * len(study.speeds_kmh) + ispeed) * len(study.roughness) + ir)
             * len(study.obstacles) + io) * study.realisations + r)


def study_road(study: Study, roughness: str, realisation: int, obstacle_index: int, *,
               two_track=False):
    """Road of realisation ``realisation`` of ``roughness`` with obstacle design
    ``obstacle_index`` -> (Profile, x_b [m], seed).

    ``two_track=True`` gives the road of the vehicles with a left and a right wheel line (full
    cars): a :class:`bumpsim.road.TwoTrackProfile` whose two roughness tracks are independent
    (:func:`bumpsim.road.synthesize_two_track` with the same seed, as ``bumpsim profile
    --two-track``), so its left track is the one-track road of the single-line vehicles.
    """
    seed = study.road_seed(roughness, realisation)
    road, x_b = seeded_road(study, roughness, seed, obstacle_index, two_track=two_track)
    return road, x_b, seed


def seeded_road(study: Study, roughness: str, seed: int, obstacle_index: int, *,
                 two_track=False):
    """The road of :func:`study_road` from its seed -> (Profile or TwoTrackProfile, x_b [m])."""
    from ..road import add_obstacles, roughness_profile, synthesize_two_track
    from ..road.profile import TwoTrackProfile
    obstacles = study.obstacles[obstacle_index].build()
    x_b = min(o.start for o in obstacles)
    if two_track and roughness != FLAT_ROUGHNESS:
        return (synthesize_two_track(roughness, study.road_length, study.road_dx, seed,
                                     obstacles=obstacles, **study.synthesis), x_b)
    if roughness == FLAT_ROUGHNESS:
        road = roughness_profile(FLAT_ROUGHNESS, seed, study.road_length, study.road_dx)
    else:
        road = roughness_profile(roughness, seed, study.road_length, study.road_dx,
                                 **study.synthesis)
    if two_track:
        return TwoTrackProfile.from_roughness(road, None, obstacles), x_b
    if any(o.lateral for o in obstacles):
        # an obstacle of limited width or skewed: a single-line vehicle rides the lane centre
        # line and sees it where it covers that line (bumpsim.road.profile.line_profile)
        return TwoTrackProfile.from_roughness(road, None, obstacles).wheel_profile(
            0.0, "centre"), x_b
    return add_obstacles(road, obstacles), x_b


def two_track_vehicle(vehicle) -> bool:
    """Whether a vehicle runs on two wheel lines (it has its own ``tyre_roads``: a full car)."""
    return callable(getattr(vehicle, "tyre_roads", None))


def crossing_speed(study: Study, obstacle_index: int, vehicle, speed_kmh: float):
    """The speed law of one crossing and the row columns it adds.

    Returns
    -------
    speed : float or SpeedProfile
        ``speed_kmh / 3.6`` [m/s] in a study of constant speeds; with ``[driver]`` the driver's
        :class:`bumpsim.SpeedProfile` for the approach speed ``speed_kmh`` [km/h] over the
        obstacle design ``obstacle_index`` (its whole extent, a series from its first start to
        its last end) and the vehicle's wheelbase.
    columns : dict
        ``{}``, or ``{"bump_speed_kmh": ...}``: the front axle's speed at the obstacle start
        [km/h] (the approach speed itself is the row's ``speed_kmh``).
    """
    if study.driver is None:
        return speed_kmh / 3.6, {}
    built = study.obstacles[obstacle_index].build()
    x_b = min(o.start for o in built)
    extent = max(o.end for o in built) - x_b
    profile = study.driver.profile(speed_kmh, x_b, extent, vehicle.wheelbase)
    # the profile reaches the bump speed at x_b exactly (SpeedProfile.driver's node)
    return profile, {"bump_speed_kmh": study.driver.bump_speed_kmh(speed_kmh)}


def run_chunk(study: Study, chunk: Chunk) -> dict:
    """Run every crossing of a chunk; pure function of its arguments (safe on any worker).

    Returns
    -------
    dict
        ``id``, ``rows`` (pandas.DataFrame, one row per crossing and axle), ``timeseries``
        (dict crossing number -> DataFrame), ``seconds`` (compute time [s]).
    """
    if hasattr(chunk, "run"):          # a chunk of another study kind runs itself
        return chunk.run(study)
    t0 = time.perf_counter()
    rough = study.roughness[chunk.ir]
    obstacle = study.obstacles[chunk.io].label
    columns = {}            # the rows as columns, in the order of their first row's keys
    series = {}
    kinds = sorted({two_track_vehicle(v) for v in study.vehicles})
    for r in range(chunk.r0, chunk.r1):
        roads = {two: study_road(study, rough, r, chunk.io, two_track=two)  # once per road
                 for two in kinds}
        for iv, vehicle in enumerate(study.vehicles):
            road, x_b, seed = roads[two_track_vehicle(vehicle)]
            for ispeed, v_kmh in enumerate(study.speeds_kmh):
                keep = study.keep_timeseries == "all" or (
                    study.keep_timeseries == "first" and r == 0)
                speed, extra = crossing_speed(study, chunk.io, vehicle, v_kmh)
                rows, ts = crossing_rows(
                    vehicle, road, speed, dt=study.dt, obstacle_start=x_b,
                    keep_timeseries=keep, output_dt=study.output_dt, contact=study.contact,
                    comfort=study.comfort, method=study.method, **study.deficit)
                n = crossing_index(study, iv, ispeed, chunk.ir, chunk.io, r)
                for row in rows:
                    record = {"crossing": n, "vehicle": vehicle.name, "speed_kmh": v_kmh,
                              **extra, "roughness": rough, "obstacle": obstacle,
                              "realisation": r, "seed": seed, **row}
                    if not columns:
                        columns = {k: [] for k in record}
                    for k, v in record.items():
                        columns[k].append(v)
                if ts is not None:
                    series[n] = ts
    rows = pd.DataFrame(columns)
    return {"id": chunk.id, "rows": rows, "timeseries": series,
            "seconds": time.perf_counter() - t0}


# ----------------------------------------------------------------------------- storage
def _chunk_dir(out):
    return Path(out) / "chunks"


def _chunk_file(chunk_id) -> str:
    return f"chunks/chunk-{chunk_id}.parquet"


def _series_file(n) -> str:
    return f"timeseries/crossing-{n:08d}.parquet"


def chunk_crossings(study: Study, chunk: Chunk) -> list:
    """Crossing numbers of a chunk, ascending."""
    return sorted(crossing_index(study, iv, ispeed, chunk.ir, chunk.io, r)
                  for r in range(chunk.r0, chunk.r1)
                  for iv in range(len(study.vehicles))
                  for ispeed in range(len(study.speeds_kmh)))


def chunk_series(study: Study, chunk: Chunk) -> list:
    """Crossing numbers whose time series the chunk keeps (``keep_timeseries``)."""
    if study.keep_timeseries == "none" or (study.keep_timeseries == "first" and chunk.r0 > 0):
        return []
    last = chunk.r1 if study.keep_timeseries == "all" else 1
    return sorted(crossing_index(study, iv, ispeed, chunk.ir, chunk.io, r)
                  for r in range(chunk.r0, last)
                  for iv in range(len(study.vehicles))
                  for ispeed in range(len(study.speeds_kmh)))


def finished_chunks(out) -> set:
    """Ids of the chunks recorded in the manifest whose files are present (no checksum read;
    :func:`verify_chunks` does the full check). A folder without a manifest (bumpsim 0.1):
    the chunk files present."""
    out = Path(out)
    manifest = Manifest(out).load()
    if manifest.path.exists():
        return {c for c, rec in manifest.entries.items() if (out / rec["file"]).is_file()}
    d = _chunk_dir(out)
    if not d.is_dir():
        return set()
    return {m.group(1) for p in d.iterdir() if (m := _CHUNK_RE.match(p.name))}


def _read_parquet(path):
    """A Parquet file as a DataFrame; an unreadable file raises InputError naming it."""
    return _read_table(path).to_pandas()


def _read_table(path):
    """A Parquet file as a pyarrow Table; an unreadable file raises InputError naming it."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    try:
        # a plain file read: pq.read_table goes through the dataset layer, 1.5 x slower on
        # the small chunk files
        with pq.ParquetFile(path) as f:
            return f.read()
    except (OSError, pa.ArrowException, ValueError) as exc:
        raise InputError(f"{path} is unreadable ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None


def _unrecorded_problem(out, study, chunk):
    """None if a chunk file with no manifest entry reads back with exactly its crossings
    (and its kept time series read back), else the problem in words."""
    out = Path(out)
    try:
        rows = _read_parquet(out / _chunk_file(chunk.id))
    except InputError as exc:
        return str(exc).replace(str(out) + os.sep, "")
    if not isinstance(chunk, Chunk):   # another study kind: readable and not empty
        return None if len(rows) else f"{_chunk_file(chunk.id)} holds no row"
    want = chunk_crossings(study, chunk)
    if "crossing" not in rows or sorted(rows["crossing"].unique().tolist()) != want:
        return f"{_chunk_file(chunk.id)} does not hold the crossings of its chunk"
    per = rows.groupby("crossing").size()
    tyres = {v.name: study.tyres_of(v) for v in study.vehicles}
    want_rows = rows.groupby("crossing")["vehicle"].first().map(tyres)
    if not per.equals(want_rows.reindex(per.index).astype(per.dtype)):
        return f"{_chunk_file(chunk.id)} holds an incomplete crossing"
    for n in chunk_series(study, chunk):
        try:
            _read_parquet(out / _series_file(n))
        except InputError:
            return f"its time series {_series_file(n)} is missing or unreadable"
    return None


def verify_chunks(out, study: Study, chunks, manifest: Manifest):
    """Check every finished chunk of a folder (under its lock).

    A chunk counts as finished when its manifest entry matches its file and its kept time
    series (size and SHA-256); a chunk file without an entry is read back and recorded if it
    holds exactly its crossings. A bad chunk's files are removed (it will be recomputed).

    Returns
    -------
    done : set of str
        Ids of the finished chunks.
    notes : list of str
        What was found wrong, in words.
    """
    out = Path(out)
    notes = list(manifest.problems)
    done = set()
    changed = bool(manifest.problems)
    planned = {c.id for c in chunks}
    for chunk in chunks:
        rec = manifest.entries.get(chunk.id)
        path = out / _chunk_file(chunk.id)
        problem = None
        if rec is not None:
            problem = check_record(out, rec)
            if problem is None and isinstance(chunk, Chunk):
                kept = {r["file"] for r in rec.get("timeseries", [])}
                want = {_series_file(n) for n in chunk_series(study, chunk)}
                if kept != want:
                    problem = "its kept time series are not those of the study"
            for ts in rec.get("timeseries", []) if problem is None else ():
                if (p := check_record(out, ts)) is not None:
                    problem = f"its time series {p}"
                    break
        elif path.exists():
            problem = _unrecorded_problem(out, study, chunk)
            if problem is None:
                size, digest = file_digest(path)
                series = []
                for n in (chunk_series(study, chunk) if isinstance(chunk, Chunk) else ()):
                    s_size, s_digest = file_digest(out / _series_file(n))
                    s_rows = _parquet_rows(out / _series_file(n))
                    series.append({"file": _series_file(n), "rows": s_rows, "bytes": s_size,
                                   "sha256": s_digest})
                manifest.entries[chunk.id] = {
                    "chunk": chunk.id, "file": _chunk_file(chunk.id),
                    "rows": _parquet_rows(path), "bytes": size, "sha256": digest,
                    "timeseries": series}
                changed = True
        else:
            continue
        if problem is None:
            done.add(chunk.id)
            continue
        if rec is not None and not path.exists() and problem.startswith(rec["file"]):
            notes.append(f"chunk {chunk.id}: its file {rec['file']} is missing; it is "
                         f"recomputed")
        else:
            notes.append(f"chunk {chunk.id}: {problem}; it is recomputed")
        path.unlink(missing_ok=True)
        manifest.entries.pop(chunk.id, None)
        changed = True
    for cid in sorted(set(manifest.entries) - planned):
        notes.append(f"manifest entry {cid} is not a chunk of this study; dropped")
        manifest.entries.pop(cid)
        changed = True
    if changed:
        manifest.rewrite()
    return done, notes


def _parquet_rows(path) -> int:
    import pyarrow.parquet as pq
    return int(pq.ParquetFile(path).metadata.num_rows)


def encode_table(df: pd.DataFrame) -> dict:
    """A table as the bytes of its Parquet file and their manifest record (``rows``,
    ``bytes``, ``sha256``): what a worker sends back, so that the process writing the folder
    only writes bytes (the file is the one :func:`.storage.durable_parquet` would write)."""
    import hashlib
    import pyarrow as pa
    import pyarrow.parquet as pq
    sink = pa.BufferOutputStream()
    pq.write_table(pa.Table.from_pandas(df, preserve_index=False), sink)
    data = sink.getvalue().to_pybytes()
    return {"data": data, "rows": int(len(df)), "bytes": len(data),
            "sha256": hashlib.sha256(data).hexdigest()}


def encode_result(result: dict) -> dict:
    """The result of :func:`run_chunk` with its rows and kept time series encoded
    (:func:`encode_table`); an encoded result is returned as it is."""
    if not isinstance(result["rows"], pd.DataFrame):
        return result
    return {**result, "rows": encode_table(result["rows"]),
            "timeseries": {n: encode_table(ts) for n, ts in result["timeseries"].items()}}


def _write_encoded(enc: dict, path) -> dict:
    with durable_write(path) as tmp:
        tmp.write_bytes(enc["data"])
    return {"rows": enc["rows"], "bytes": enc["bytes"], "sha256": enc["sha256"]}


def _commit(out, result, manifest: Manifest | None = None):
    """Write a finished chunk durably: its time series, then the chunk file, then its
    manifest line (each file fsync'd before it is renamed into place). ``result`` is that of
    :func:`run_chunk`, encoded or not (:func:`encode_result`). Call it under the folder's
    lock."""
    out = Path(out)
    if manifest is None:
        manifest = Manifest(out)
    result = encode_result(result)
    series = []
    for n, ts in sorted(result["timeseries"].items()):
        series.append({"file": _series_file(n), **_write_encoded(ts, out / _series_file(n))})
    rec = _write_encoded(result["rows"], out / _chunk_file(result["id"]))
    manifest.append({"chunk": result["id"], "file": _chunk_file(result["id"]), **rec,
                     "timeseries": series})


def _row_files(out) -> list:
    """The chunk files of a study folder in chunk order (the manifest's, else the files
    present); InputError if there is none."""
    out = Path(out)
    manifest = Manifest(out).load()
    if manifest.path.exists():
        files = [out / rec["file"] for _, rec in sorted(manifest.entries.items())
                 if (out / rec["file"]).is_file()]
    else:
        files = sorted(p for p in _chunk_dir(out).glob("chunk-*.parquet")
                       if _CHUNK_RE.match(p.name))
    if not files:
        raise InputError(f"no finished chunk in {out}")
    return files


def _in_order(df: pd.DataFrame) -> pd.DataFrame:
    # every crossing's rows are written together in the vehicle's tyre order: a stable sort
    # by crossing keeps it (front, rear; fl, fr, rl, rr)
    return df.sort_values("crossing", kind="stable").reset_index(drop=True)


def read_rows(out) -> pd.DataFrame:
    """All rows of the finished chunks of a study folder, in study order (crossing, axle).

    Raises
    ------
    InputError
        No finished chunk, or a chunk file that cannot be read (named).
    """
    return _in_order(pd.concat([_read_parquet(p) for p in _row_files(out)],
                               ignore_index=True))


def _holds_results(out) -> bool:
    """Whether a folder holds chunk files, a manifest or kept time series."""
    out = Path(out)
    if (out / MANIFEST_NAME).exists():
        return bool(Manifest(out).load().entries) or bool(finished_chunks(out))
    if finished_chunks(out):
        return True
    ts = out / "timeseries"
    return ts.is_dir() and any(p.suffix == ".parquet" for p in ts.iterdir())


def check_folder(out, study: Study) -> bool:
    """Refuse an output folder that is a file or holds another study's results; True if it
    holds this study. Reads only (safe before the lock is taken).

    A folder whose ``study.json`` names another study but which holds no result (a run
    stopped before its first chunk) is not refused: its ``study.json`` is replaced.

    Raises
    ------
    InputError
        The path is a file, or the folder holds results of another study or results without
        a ``study.json``.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"output path {out} exists and is not a folder")
    if not out.exists():
        return False
    meta_path = out / "study.json"
    if meta_path.exists():
        try:
            meta = json.loads(meta_path.read_text())
            old = meta["study_hash"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            if not _holds_results(out):
                return False
            raise InputError(f"{meta_path} is unreadable ({exc}); use a new --out folder") \
                from None
        if old == study.hash:
            return True
        if not _holds_results(out):
            return False
        raise InputError(f"{out} holds the results of a different study (hash "
                         f"{str(old)[:12]}, this study {study.hash[:12]}): the study file "
                         f"changed; use a new --out folder")
    if _holds_results(out):
        raise InputError(f"{out} holds chunk files but no study.json; use a new --out folder")
    return False


def _prepare(out, study: Study):
    """Under the lock: re-check the folder, remove leftovers of killed writes, write
    study.json if absent (or of a study that left no result)."""
    out = Path(out)
    known = check_folder(out, study)
    for d in (out, _chunk_dir(out), out / "timeseries"):
        d.mkdir(exist_ok=True)
        clean_temporaries(d)
    if not known:
        meta = {"study_hash": study.hash, "study": study.normalised(),
                "bumpsim_version": _version(), "n_crossings": study.n_crossings,
                "n_chunks": count_chunks(study),
                "units": "speeds in km/h; everything else SI"}
        with durable_write(out / "study.json") as tmp:
            tmp.write_text(json.dumps(meta, indent=1) + "\n")
    return out


def count_chunks(study: Study) -> int:
    """Number of chunks of a study, by arithmetic (no enumeration)."""
    if getattr(study, "kind", None) in STUDY_KINDS:
        return len(plan_chunks(study))
    per_road = len(study.vehicles) * len(study.speeds_kmh)
    block = max(1, math.ceil(study.chunk_crossings / per_road))
    return len(study.obstacles) * sum(-(-study.n_realisations(r) // block)
                                      for r in study.roughness)


def _version():
    from .. import __version__
    return __version__


#: The folder lock (:class:`.storage.FolderLock`), under its former name.
_Lock = FolderLock


# ----------------------------------------------------------------------------- signals
class _Stop(BaseException):
    """Raised in the main thread by the SIGINT/SIGTERM handler of a running study."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


class _Signals:
    """SIGINT and SIGTERM handlers for the duration of a run (main thread only).

    A signal raises :class:`_Stop` at once, except inside :meth:`deferred` (a chunk being
    committed, a worker being started): then it is raised at the end of that block, so that no
    file or manifest line is left half written and no worker half started.

    Python cannot raise out of some frames: a ctypes callback (llvmlite's object-cache notice,
    while numba compiles a kernel in this process), a finaliser. There the :class:`_Stop` is
    handed to :data:`sys.unraisablehook`; the one installed here drops it without the
    "Exception ignored" traceback, and the signal, already recorded in :attr:`received`, is
    raised at the end of the next :meth:`deferred` block (every chunk computed in this process
    is committed in one).
    """

    def __init__(self):
        self.received = None
        self.committing = False
        self.old = {}
        self.old_hook = None

    def _handler(self, signum, frame):
        self.received = signum
        if not self.committing:
            raise _Stop(signum)

    def _unraisable(self, unraisable):
        if not isinstance(unraisable.exc_value, _Stop):
            self.old_hook(unraisable)

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.old[sig] = signal.signal(sig, self._handler)
            self.old_hook, sys.unraisablehook = sys.unraisablehook, self._unraisable
        return self

    def __exit__(self, *exc):
        for sig, old in self.old.items():
            signal.signal(sig, old)
        if self.old_hook is not None:
            sys.unraisablehook = self.old_hook
        return False

    @contextmanager
    def deferred(self):
        """A block no signal interrupts: one received meanwhile is raised at its end."""
        outer = self.committing
        self.committing = True
        try:
            yield
        finally:
            self.committing = outer
        if self.received is not None and not outer:
            raise _Stop(self.received)


# ----------------------------------------------------------------------------- executors
def _die_with(main_pid):
    """Make this worker process exit when the study's main process ``main_pid`` dies.

    ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` (Linux) covers the death of the direct parent (the
    forkserver); a daemon thread polling the main process every 0.5 s covers the rest.
    """
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)     # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):               # not Linux: the thread does it
        pass

    def watch():
        while True:
            time.sleep(0.5)
            try:
                os.kill(main_pid, 0)
            except ProcessLookupError:
                os._exit(1)
            except PermissionError:     # the pid was reused by another user's process
                os._exit(1)

    threading.Thread(target=watch, name="bumpsim-parent-watch", daemon=True).start()


def _init_worker(main_pid):
    """Pool initialiser: signals are the main process's business (it stops the workers), the
    worker dies with the main process, and the compiled kernel is loaded once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _die_with(main_pid)
    _warm_worker()


def _windowed(pending, window, submit, completed, live=()):
    """Submit at most ``window`` tasks at a time; yield them as they complete.

    ``pending`` is a list of chunks; ``submit(pending)`` takes the chunks of one task off its
    front and returns the task's future (so the task size may change as results come in).
    ``live``: tasks already submitted.
    """
    live = set(live)
    while pending and len(live) < window:
        live.add(submit(pending))
    while live:
        fut = completed(live)
        live.discard(fut)
        yield fut
        if pending:
            live.add(submit(pending))


def run_chunks(study: Study, chunks, encode=True) -> list:
    """Run several chunks in one task; each result as :func:`run_chunk`'s, encoded
    (:func:`encode_result`) unless ``encode`` is False, with ``cpu_seconds`` (CPU time of the
    task's process for the chunk [s]) added."""
    out = []
    for chunk in chunks:
        c0 = time.process_time()
        res = run_chunk(study, chunk)
        if encode:
            res = encode_result(res)
        res["cpu_seconds"] = time.process_time() - c0
        out.append(res)
    return out


#: Target duration of one task [s]: chunks are grouped into tasks of about this length once the
#: first results tell how long a chunk takes, so that the per-task costs (a scheduler round
#: trip, the study sent along) stay small against the work.
TASK_SECONDS = 1.0


class Executor:
    """Runs chunks on this process, on a local process pool or on Dask, and is kept for every
    batch of a study (the pool is started once).

    The pool uses the forkserver with ``bumpsim.studies`` imported and the compiled kernels
    loaded in the server (:mod:`._forkserver_warm`), so a worker is one fork away from work; its
    workers ignore SIGINT/SIGTERM (the main process stops them) and die with the main
    process; while the pool starts, this process runs chunks itself. A Dask cluster gets a
    worker plugin that loads the kernels on every worker, also on one started later (a
    restarted worker). Either start-up is timed (:attr:`startup_seconds`).

    Tasks: at first one chunk each; once results come in, consecutive chunks are grouped so
    that a task lasts about :data:`TASK_SECONDS`, with at least 4 tasks per worker thread left
    for the balance at the end. At most 2 tasks per worker thread are in flight. Workers
    return rows as Parquet bytes (:func:`encode_result`), so that the process writing the
    folder only writes bytes.

    Parameters
    ----------
    workers : int
        Local processes; 1 runs in this process. Ignored with ``client``.
    client : distributed.Client, optional
    deferred : callable, optional
        Context manager in which no signal may interrupt (a worker being started).
    task_seconds : float
        Target task duration [s].
    """

    def __init__(self, workers=1, client=None, deferred=None, *, task_seconds=TASK_SECONDS):
        self.workers = workers
        self.client = client
        self.deferred = deferred or nullcontext
        self.task_seconds = task_seconds
        self.pool = None
        self.dask_ready = False
        self.startup_seconds = 0.0
        self.busy_seconds = 0.0
        self.cpu_seconds = 0.0
        self.n_tasks = 0
        self._chunk_seconds = None

    @property
    def parallelism(self) -> int:
        """Chunks run at once (worker threads)."""
        if self.client is not None:
            try:
                return max(1, sum(self.client.nthreads().values()))
            except Exception as exc:  # noqa: BLE001 - the scheduler lost
                raise _lost(self.client, exc) from None
        return self.workers

    # -- start-up
    def _start_pool(self, first_tasks):
        """Start the pool and its workers, then submit the tasks ``first_tasks()`` returns
        (a list of ``(function, *args)``); returns the futures of the workers' first task
        and of those tasks.

        Run by a thread of its own (:meth:`_map_pool`): a worker's start waits until the
        forkserver has imported bumpsim and loaded the kernels (1-2 s cold), and this thread
        waits for it while the main thread runs chunks. No Python signal handler runs here
        (only the main thread runs them), so the start-up cannot be interrupted half-way.
        """
        # the forkserver, if the command line has not started it already (SIGINT blocked
        # while it starts: a Ctrl-C reaches the main process only)
        ctx = _forkserver.start()
        self.pool = pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx,
                                               initializer=_init_worker,
                                               initargs=(os.getpid(),))
        # one task per worker starts them all (a fork each, from the warm server); the first
        # tasks wait in the pool's queue behind them
        ready = [pool.submit(os.getpid) for _ in range(self.workers)]
        return ready, [pool.submit(*task) for task in first_tasks()]

    def _start_dask(self):
        from ._preload import register_dask_plugin
        t0 = time.perf_counter()
        try:
            register_dask_plugin(self.client)
        except Exception as exc:  # noqa: BLE001 - a lost scheduler or a failing worker
            raise _lost(self.client, exc) from None
        self.dask_ready = True
        self.startup_seconds += time.perf_counter() - t0

    # -- tasks
    def _take(self, pending, threads):
        """The chunks of the next task, taken off the front of ``pending``."""
        size = 1
        if self._chunk_seconds:
            size = max(1, min(round(self.task_seconds / self._chunk_seconds),
                              len(pending) // (4 * threads)))
        group = pending[:size]
        del pending[:size]
        return group

    def _account(self, results):
        for res in results:
            self.busy_seconds += res.get("seconds", 0.0)
            self.cpu_seconds += res.get("cpu_seconds", 0.0)
        n = len(results)
        if n:
            mean = sum(r.get("seconds", 0.0) for r in results) / n
            prev = self._chunk_seconds
            self._chunk_seconds = mean if prev is None else 0.5 * (prev + mean)

    def _run_here(self, study, chunk, on_result, encode):
        results = run_chunks(study, [chunk], encode)
        self._account(results)
        on_result(results[0])

    def map(self, study, chunks, on_result, *, encode=True):
        """Run ``chunks`` and call ``on_result`` with each chunk's result (in completion
        order) in this process."""
        pending = list(chunks)
        if not pending:
            return
        if self.client is not None:
            self._map_dask(study, pending, on_result, encode)
        elif self.workers == 1 or (self.pool is None and len(pending) == 1):
            for chunk in pending:
                self._run_here(study, chunk, on_result, encode)
        else:
            self._map_pool(study, pending, on_result, encode)

    def _map_pool(self, study, pending, on_result, encode):
        from concurrent.futures import FIRST_COMPLETED, wait
        threads = self.workers

        def submit(rest):
            # a submission may start a worker: no signal may interrupt it half-way (a worker
            # left half-started would outlive the pool and report a broken pipe)
            with self.deferred():
                self.n_tasks += 1
                return self.pool.submit(run_chunks, study, self._take(rest, threads), encode)

        def completed(live):
            done, _ = wait(live, return_when=FIRST_COMPLETED)
            return next(iter(done))

        try:
            live = []
            if self.pool is None:
                live = self._map_while_starting(study, pending, on_result, encode)
            for fut in _windowed(pending, 2 * threads, submit, completed, live):
                results = fut.result()
                self._account(results)
                for res in results:
                    on_result(res)
        except BaseException:
            self.close(kill=True)
            raise

    def _map_while_starting(self, study, pending, on_result, encode):
        """Start the pool from a thread of its own (:meth:`_start_pool`) and run chunks in
        this process, from the back of ``pending``, until the workers are up; the thread
        queues the first tasks from the front. Returns the futures of those tasks."""
        from concurrent.futures import wait
        t0 = time.perf_counter()
        lock = threading.Lock()        # the thread takes from the front, this one the back
        threads = self.workers

        def first_tasks():
            tasks = []
            with lock:
                while pending and len(tasks) < 2 * threads:
                    tasks.append((run_chunks, study, self._take(pending, threads), encode))
            self.n_tasks += len(tasks)
            return tasks

        # leaving the block waits for the start-up thread, also on an exception here (a
        # signal, a failing chunk), so that the pool it started can be stopped
        with ThreadPoolExecutor(1, thread_name_prefix="bumpsim-pool-start") as starter:
            started = starter.submit(self._start_pool, first_tasks)

            def up():
                return (started.done() and (started.exception() is not None
                                            or all(f.done() for f in started.result()[0])))
            while not up():
                with lock:
                    chunk = pending.pop() if pending else None
                if chunk is None:
                    break
                self._run_here(study, chunk, on_result, encode)
        ready, tasks = started.result()     # raises the start-up's exception, if any
        wait(ready)
        self.startup_seconds += time.perf_counter() - t0
        return tasks

    def _map_dask(self, study, pending, on_result, encode):
        from distributed import wait as dask_wait
        if not self.dask_ready:
            self._start_dask()
        threads = self.parallelism
        futures = set()
        client = self.client

        def submit(rest):
            # the study travels with each task (a few kB): scattered data would be lost with
            # the worker holding it, and a killed worker must cost only its task
            fut = client.submit(run_chunks, study, self._take(rest, threads), encode,
                                pure=False)
            self.n_tasks += 1
            futures.add(fut)
            return fut

        def completed(live):
            try:
                with client.as_current():
                    dask_wait(list(live), return_when="FIRST_COMPLETED")
            except Exception as exc:  # noqa: BLE001 - the scheduler lost: futures cancelled
                raise _lost(client, exc) from None
            return next(f for f in live if f.done())

        try:
            for fut in _windowed(pending, 2 * threads, submit, completed):
                try:
                    results = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost scheduler or worker failure
                    raise _lost(client, exc) from None
                futures.discard(fut)
                fut.release()
                self._account(results)
                for res in results:
                    on_result(res)
        except BaseException:
            try:
                client.cancel(list(futures))
            except Exception:  # noqa: BLE001 - the scheduler may be gone
                pass
            raise

    def close(self, *, kill=False):
        """Stop the pool (``kill``: at once, the chunks in flight are lost, the rest is
        kept). A Dask client is left to its owner."""
        if self.pool is None:
            return
        pool, self.pool = self.pool, None
        if kill:
            procs = list(getattr(pool, "_processes", {}).values())
            for p in procs:
                try:
                    p.kill()
                except (OSError, AttributeError, ValueError):
                    pass
            for p in procs:
                try:
                    p.join(5)
                except (OSError, AttributeError, ValueError, AssertionError):
                    pass
        pool.shutdown(wait=True, cancel_futures=kill)


_ADDRESS_RE = re.compile(r"^(?:(tcp|tls)://)?(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.\-]+):(\d{1,5})$")


def connect_scheduler(address, timeout=5.0):
    """A ``distributed.Client`` of the scheduler at ``address`` (``tcp://HOST:PORT``).

    The address is checked, then the port is tried with a plain socket (``timeout`` [s]), so
    that a bad or unreachable address is one clear error within seconds.

    Raises
    ------
    InputError
        A malformed address, an unreachable scheduler, or a failed handshake.
    """
    import socket
    text = str(address).strip()
    m = _ADDRESS_RE.match(text)
    if not m or not 0 < int(m.group(3)) < 65536:
        raise InputError(f"--scheduler must be an address tcp://HOST:PORT (port 1-65535), "
                         f"got {address!r}")
    host, port = m.group(2).strip("[]"), int(m.group(3))
    try:
        with socket.create_connection((host, port), timeout=timeout):
            pass
    except OSError as exc:
        raise InputError(f"cannot reach the Dask scheduler {text} within {timeout:g} s: "
                         f"{exc.strerror or exc}") from None
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - a declared dependency
        raise InputError("--scheduler needs the 'distributed' package") from None
    url = text if m.group(1) else f"tcp://{text}"
    client = None
    try:
        client = Client(url, timeout=f"{timeout:g}s", set_as_default=False)
    except Exception as exc:     # noqa: BLE001 - any failure of the handshake is one line
        if client is not None:
            client.close()
        raise InputError(f"cannot connect to the Dask scheduler {text}: "
                         f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
                         ) from None
    return client


def _close_client(client):
    """Close a client made here, also when its scheduler is gone (no error, a short wait)."""
    try:
        client.close(timeout=5)
    except Exception:  # noqa: BLE001 - a lost scheduler: nothing more to close
        pass


def _lost(client, exc):
    text = str(exc).splitlines()[0] if str(exc) else ""
    address = getattr(getattr(client, "scheduler", None), "address", None) or "of the study"
    return InputError(f"the Dask scheduler {address} was "
                      f"lost or failed during the study ({type(exc).__name__}"
                      f"{': ' + text if text else ''}); the finished chunks are kept: run "
                      f"the same command again to resume")


@dataclass
class StudyRun:
    """What :func:`run_study` did.

    Attributes
    ----------
    out : Path
    n_crossings, n_chunks : int
        Of the whole study.
    n_run, n_skipped : int
        Chunks run now and chunks found finished.
    n_run_crossings : int
        Crossings run now.
    seconds : float
        Wall time of this run [s], outputs included.
    compute_seconds : float
        Wall time of the execution of the pending chunks [s] (executor start-up included).
    complete : bool
        Whether every chunk is finished (and the final tables written).
    notes : list of str
        Damage found in the folder and repaired (chunks recomputed), in words.
    startup_seconds : float
        Part of ``compute_seconds`` spent starting the executor [s] (the process pool and
        its kernels, or the warm-up of the Dask workers).
    busy_seconds, cpu_seconds : float
        Sum over the chunks run of their compute wall time and CPU time [s].
    parallelism : int
        Chunks run at once (worker threads).
    timeline : list of (float, int)
        Per committed chunk: seconds since the execution started, and its crossings.
    n_tasks : int
        Tasks submitted (a task runs one or several chunks).
    """

    out: Path
    n_crossings: int
    n_chunks: int
    n_run: int
    n_skipped: int
    n_run_crossings: int
    seconds: float
    compute_seconds: float
    complete: bool
    notes: list = field(default_factory=list)
    startup_seconds: float = 0.0
    busy_seconds: float = 0.0
    cpu_seconds: float = 0.0
    parallelism: int = 1
    timeline: list = field(default_factory=list)
    n_tasks: int = 0

    @property
    def crossings_per_second(self) -> float | None:
        """Throughput of this run over the chunks it ran [1/s], start-up included; None if
        none was run."""
        if self.compute_seconds <= 0 or self.n_run_crossings == 0:
            return None
        return self.n_run_crossings / self.compute_seconds

    @property
    def steady_crossings_per_second(self) -> float | None:
        """Throughput once every worker thread has delivered its first chunk [1/s]: the
        crossings committed after the ``parallelism``-th chunk over the time from it to the
        last; None with too few chunks."""
        k = self.parallelism
        if len(self.timeline) <= k:
            return None
        t_a = self.timeline[k - 1][0]
        span = self.timeline[-1][0] - t_a
        n = sum(c for _, c in self.timeline[k:])
        return n / span if span > 0 else None


class StudyInterrupted(Exception):
    """A study stopped by SIGINT or SIGTERM; the finished chunks are kept.

    Attributes
    ----------
    signum : int
        The signal.
    n_done, n_chunks : int
        Finished chunks and chunks of the study.
    """

    def __init__(self, message, signum, n_done, n_chunks):
        super().__init__(message)
        self.signum = signum
        self.n_done = n_done
        self.n_chunks = n_chunks


def _check_workers(workers) -> int:
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be an integer >= 1, got {workers!r}")
    return workers


def scheduler_client(scheduler):
    """``(client, owned)`` for a ``scheduler`` argument: None, an address (a client is made
    here, ``owned``: close it with :func:`close_client`) or a ``distributed.Client``."""
    if isinstance(scheduler, str):
        return connect_scheduler(scheduler), True
    return scheduler, False


def close_client(client, owned):
    """Close a client made by :func:`scheduler_client` (also when its scheduler is gone)."""
    if owned and client is not None:
        _close_client(client)


class _Committer:
    """Commits a study's results in a thread of its own, one at a time and in the order
    received, so that the fsync waits of one chunk overlap the computation of the next (on
    one worker, the chunks run in this process) or the wait for the next result.

    :meth:`submit` first waits for the previous commit (at most one result waits in memory)
    and raises its error, if any; :meth:`close` waits for the last one. Both wait inside
    ``deferred`` (no signal interrupts them; one received meanwhile is raised at their end, as
    for a commit in the main thread), so the commit in progress is always finished before the
    run ends and the folder's lock is released (a file is complete or absent, :func:`_commit`).
    """

    def __init__(self, commit, deferred=nullcontext):
        from concurrent.futures import ThreadPoolExecutor
        self.commit = commit
        self.deferred = deferred
        self.thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="bumpsim-commit")
        self.pending = None

    def _wait(self):
        fut, self.pending = self.pending, None
        if fut is not None:
            fut.result()

    def submit(self, result):
        with self.deferred():
            self._wait()
            self.pending = self.thread.submit(self.commit, result)

    def close(self):
        with self.deferred():
            try:
                self._wait()
            finally:
                self.thread.shutdown(wait=True)


class _Session:
    """One run of a study into its folder, under the lock: the finished chunks, the executor,
    the commits, the counters and the progress bar (:func:`study_session`)."""

    def __init__(self, study, out, manifest, done, notes, executor, signals, bar):
        self.study = study
        self.out = out
        self.manifest = manifest
        self.done = done
        self.notes = notes
        self.executor = executor
        self.signals = signals
        self.bar = bar
        self.n_run = self.n_skipped = self.n_crossings = 0
        self.timeline = []
        self.t_exec = time.perf_counter()
        self.t_last = self.t_exec

    def run(self, chunks):
        """Run the chunks not yet finished and commit each as it arrives."""
        pending = [c for c in chunks if c.id not in self.done]
        self.n_skipped += len(chunks) - len(pending)
        if self.bar is not None:
            self.bar.update(sum(c.n_crossings(self.study) for c in chunks
                                if c.id in self.done))
        if not pending:
            return
        # the folder is no longer complete: nothing may vouch for the old tables
        (self.out / "summary.json").unlink(missing_ok=True)
        sizes = {c.id: c.n_crossings(self.study) for c in pending}

        def commit(result):
            # in the commit thread: durable files, then the manifest line, then the counters
            _commit(self.out, result, self.manifest)
            self.done.add(result["id"])
            self.n_run += 1
            self.n_crossings += sizes[result["id"]]
            self.timeline.append((time.perf_counter() - self.t_exec, sizes[result["id"]]))
            if self.bar is not None:
                self.bar.update(sizes[result["id"]])

        committer = _Committer(commit, self.signals.deferred)
        try:
            self.executor.map(self.study, pending, committer.submit)
        finally:
            # every result received is committed before the run returns (and before the
            # folder's lock is released); no signal interrupts that wait
            committer.close()
            self.t_last = time.perf_counter()

    def deferred(self):
        return self.signals.deferred()

    def result(self, n_crossings, n_chunks, complete, t_start) -> StudyRun:
        ex = self.executor
        try:
            parallelism = ex.parallelism
        except InputError:
            parallelism = 1
        return StudyRun(self.out, n_crossings, n_chunks, self.n_run, self.n_skipped,
                        self.n_crossings, time.perf_counter() - t_start,
                        self.t_last - self.t_exec, complete, list(self.notes),
                        ex.startup_seconds, ex.busy_seconds, ex.cpu_seconds, parallelism,
                        list(self.timeline), ex.n_tasks)


@contextmanager
def study_session(study: Study, out, plan, *, workers=None, scheduler=None, progress=False,
                  say=None, n_chunks=None):
    """Run a study into ``out``: the frame every study kind shares (:func:`run_study`).

    Before anything is written the arguments and the folder are checked and the scheduler
    is reached; then signals are caught, the folder's lock is taken, the folder prepared
    (``study.json``), every finished chunk of ``plan`` verified (damage said through ``say``)
    and an :class:`Executor` made. Yields the :class:`_Session`; on the way out the executor
    and a client made here are closed. A dead pool worker becomes an :class:`InputError`, a
    SIGINT/SIGTERM a :class:`StudyInterrupted` (``n_chunks``: the number of chunks of the
    study, named in its message when given).
    """
    workers = _check_workers(workers)
    out = Path(out)
    check_folder(out, study)                      # reads only: nothing before the lock
    client, owned = scheduler_client(scheduler)
    signals = _Signals()
    session = None
    try:
        with signals, FolderLock(out):
            _prepare(out, study)
            manifest = Manifest(out).load()
            done, notes = verify_chunks(out, study, plan, manifest)
            for note in notes:
                if say is not None:
                    say(note)
            if notes:
                (out / "summary.json").unlink(missing_ok=True)
            bar = None
            if progress:
                from tqdm import tqdm
                bar = tqdm(total=study.n_crossings, unit="crossing", file=sys.stderr,
                           mininterval=0.5, smoothing=0.1, desc=f"study {study.name}")
            n_pending = len(plan) - len(done)
            executor = Executor(min(workers, max(1, n_pending)), client, signals.deferred)
            session = _Session(study, out, manifest, set(done), notes, executor, signals, bar)
            try:
                yield session
            except BrokenProcessPool:
                if signals.received is None:
                    raise InputError("a worker process of the study died (killed, or out of "
                                     "memory); the finished chunks are kept: run the same "
                                     "command again to resume") from None
                raise _Stop(signals.received) from None
            finally:
                executor.close()
                if bar is not None:
                    bar.close()
    except (_Stop, KeyboardInterrupt) as exc:
        signum = exc.signum if isinstance(exc, _Stop) else signal.SIGINT
        name = signal.Signals(signum).name
        n_done = len(session.done) if session is not None else 0
        total = f" of {n_chunks}" if n_chunks is not None else ""
        raise StudyInterrupted(
            f"stopped by {name}: {n_done}{total} chunks finished and kept in {out}; run the "
            f"same command again to resume", signum, n_done,
            n_chunks if n_chunks is not None else len(plan)) from None
    finally:
        close_client(client, owned)


def run_study(study: Study, out, *, workers=None, scheduler=None, progress=False,
              finish=True, plots=True, say=None) -> StudyRun:
    """Run (or resume) a study into the folder ``out``.

    Nothing is created before the folder is known to be usable and, with a scheduler address,
    the scheduler reachable. Then the folder's lock is taken, every finished chunk is checked
    (a bad one is said in words through ``say`` and recomputed), and the pending chunks run.

    Parameters
    ----------
    study : Study
        From :func:`bumpsim.studies.load_study`.
    out : str or Path
        Output folder (module docstring). Finished chunks found there are skipped; a folder of
        another study is refused.
    workers : int, optional
        Local worker processes (default: all cores); 1 runs in this process.
    scheduler : str or distributed.Client, optional
        Dask scheduler address (``tcp://HOST:PORT``) or a client; then ``workers`` is ignored.
    progress : bool
        Progress bar with ETA on stderr (tqdm).
    finish : bool
        Write rows.csv, the aggregate tables and the plots when every chunk is done.
    plots : bool
        Draw the probability plots.
    say : callable, optional
        Called with each message about the folder (damage found and repaired).

    Returns
    -------
    StudyRun

    Raises
    ------
    InputError
        Bad folder, busy folder (the owner's pid is named), unreachable or lost scheduler.
    StudyInterrupted
        SIGINT or SIGTERM; the finished chunks are kept and the message says how to resume.
    """
    if study.kind in STUDY_KINDS:
        return STUDY_KINDS[study.kind].run(study, out, workers=workers, scheduler=scheduler,
                                           progress=progress, finish=finish, plots=plots,
                                           say=say)
    t_start = time.perf_counter()
    chunks = plan_chunks(study)
    with study_session(study, out, chunks, workers=workers, scheduler=scheduler,
                       progress=progress, say=say, n_chunks=len(chunks)) as session:
        session.run(chunks)
        complete = len(session.done) == len(chunks)
        if complete and finish:
            with session.deferred():
                write_outputs(session.out, study, plots=plots)
    return session.result(study.n_crossings, len(chunks), complete, t_start)


#: Parts of rows.csv (one per vehicle and speed) written at once by :func:`write_outputs`;
#: a study with more (vehicle, speed) pairs reads its chunk files once more per this many.
ROW_PARTS_OPEN = 128


def _has_non_finite(df: pd.DataFrame) -> bool:
    for col in df.columns:
        s = df[col]
        if pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s):
            if not np.isfinite(s.to_numpy(dtype=float, na_value=np.nan)).all():
                return True
    return False


ROW_BATCH = 25_000
"""Rows read from the chunk files before they are written out together [-]: bounded memory
(about 2.5 kB per row at the peak: the outputs of the 10 016-crossing study, 20 032 rows in
one batch, add 51 MB to the process's peak, with 10 000-row batches 32 MB, chunk by chunk
13 MB; a 200 000-row batch would add about 500 MB), and per-call costs paid once per batch, not
once per chunk (CPU time of those outputs 0.54-0.57 s in one batch, written in one piece,
0.70 s in 10 000-row batches, 4.95 s chunk by chunk)."""


def _row_batches(files):
    """The rows of the chunk files in study order, in batches of about ROW_BATCH rows (whole
    chunks; the crossings of a (vehicle, speed) pair increase from batch to batch, as they do
    from chunk to chunk), each with whether it is all the rows."""
    import pyarrow as pa

    def frame(tables):
        # one conversion per batch (tables of the same study share their schema)
        try:
            table = pa.concat_tables(tables)
        except pa.ArrowInvalid:
            return pd.concat([t.to_pandas() for t in tables], ignore_index=True)
        return table.to_pandas()

    buf, n = [], 0
    for k, path in enumerate(files):
        buf.append(_read_table(path))
        n += buf[-1].num_rows
        if n >= ROW_BATCH and k + 1 < len(files):
            yield _in_order(frame(buf)), False
            buf, n = [], 0
    if buf:
        yield _in_order(frame(buf)), len(buf) == len(files)


def _stream_rows(out, study: Study, files):
    """Read the chunk files once, in batches of whole chunks (:func:`_row_batches`): the
    aggregate's running sums, the row and crossing counts, and rows.csv's text in parts, one
    temporary file per (vehicle, speed) pair, in crossing order (the chunks of a pair's
    crossings come in chunk order).

    Returns ``(sums, n_rows, n_crossings, header, parts)``, or None when a chunk holds a
    non-finite number (the caller then says which, from the whole table). ``parts``: the
    part files in study order, to be concatenated after ``header`` and removed.
    """
    from ..escaping import csv_safe_frame
    from .aggregate import AggregateSums
    out = Path(out)
    n_pairs = len(study.vehicles) * len(study.speeds_kmh)
    # crossing // stride = vehicle * n_speeds + speed (crossing_index)
    stride = len(study.roughness) * len(study.obstacles) * study.realisations
    sums = AggregateSums()
    n_rows = n_crossings = 0
    header = None
    parts = [out / f".rows-part-{g:06d}.{os.getpid()}.tmp" for g in range(n_pairs)]
    try:
        for lo in range(0, n_pairs, ROW_PARTS_OPEN):
            hi = min(lo + ROW_PARTS_OPEN, n_pairs)
            handles = {g: open(parts[g], "w", newline="") for g in range(lo, hi)}
            try:
                for rows, whole in _row_batches(files):
                    if lo == 0:
                        if _has_non_finite(rows):
                            return None
                        n_rows += len(rows)
                        n_crossings += rows["crossing"].nunique()
                        sums.add(rows)
                        if header is None:
                            header = csv_safe_frame(rows.iloc[:0]).to_csv(index=False)
                    if whole and hi == n_pairs and lo == 0:
                        # all the rows in one pass: in crossing order they are in study
                        # order already, so they go to the first part in one piece
                        csv_safe_frame(rows).to_csv(handles[0], index=False, header=False,
                                                    float_format="%.10g")
                        continue
                    pair = rows["crossing"].to_numpy() // stride
                    keep = (pair >= lo) & (pair < hi)
                    if not keep.any():
                        continue
                    safe = csv_safe_frame(rows[keep])
                    for g, part in safe.groupby(pair[keep], sort=True):
                        part.to_csv(handles[int(g)], index=False, header=False,
                                    float_format="%.10g")
            finally:
                for f in handles.values():
                    f.close()
    except BaseException:
        _remove(parts)
        raise
    return sums, n_rows, n_crossings, header, parts


def _remove(paths):
    for p in paths:
        try:
            p.unlink()
        except FileNotFoundError:
            pass


def write_outputs(out, study: Study, *, plots=True) -> dict:
    """rows.csv, aggregate.csv/.md, the plots and summary.json from the chunk files.

    Every table is checked before it is written: a non-finite number is refused naming its
    column. Text cells are escaped (:mod:`bumpsim.escaping`): no CSV cell starts a spreadsheet
    formula, no Markdown cell breaks its table. Each file is written durably;
    ``summary.json`` last.

    The chunk files are read one at a time (:func:`_stream_rows`): rows.csv is assembled from
    parts on disk and the aggregate from running sums, so the memory used does not grow with
    the number of crossings.
    """
    import shutil

    from .._checks import finite_table
    from ..escaping import csv_safe_frame
    out = Path(out)
    n_expected = study.n_rows

    def check_counts(n_rows, n_crossings):
        if n_rows != n_expected or n_crossings != study.n_crossings:
            raise InputError(f"{out}: the chunk files hold {n_rows} rows, expected "
                             f"{n_expected}; use a new --out folder")

    streamed = _stream_rows(out, study, _row_files(out))
    if streamed is None:
        # a non-finite number in some chunk: the whole table names its column and row
        rows = read_rows(out)
        check_counts(len(rows), rows["crossing"].nunique())
        finite_table(rows, f"{out}/rows.csv")
        raise InputError(f"{out}/rows.csv: a non-finite value; nothing was written")
    sums, n_rows, n_crossings, header, parts = streamed
    try:
        check_counts(n_rows, n_crossings)
        table = sums.table()
        finite_table(table, f"{out}/aggregate.csv")
        with durable_write(out / "rows.csv") as tmp:
            with open(tmp, "w", newline="") as f:
                f.write(header)
                for part in parts:
                    with open(part, newline="") as src:
                        shutil.copyfileobj(src, f, 1 << 20)
    finally:
        _remove(parts)
    with durable_write(out / "aggregate.csv") as tmp:
        csv_safe_frame(table).to_csv(tmp, index=False, float_format="%.6g")
    from ..escaping import markdown_cell
    with durable_write(out / "aggregate.md") as tmp:
        tmp.write_text(f"# Study {markdown_cell(study.name)}: adherence risk per vehicle, "
                       f"speed, roughness and "
                       f"obstacle\n\n{study.n_crossings} crossings; P(field 3): some 40 cm "
                       f"segment with D > {study.deficit['thresholds'][1]:g} %; P(lift-off): "
                       f"a tyre left the road; on any axle (any wheel of a full car). Wilson 95 % "
                       f"intervals.\n\n"
                       + aggregate_markdown(table))
    files = ["rows.csv", "aggregate.csv", "aggregate.md"]
    if plots:
        from ..output.study import write_study_figures
        files += write_study_figures(table, out)
    summary = {"study_hash": study.hash, "n_crossings": study.n_crossings,
               "n_rows": n_rows, "complete": True, "files": files}
    with durable_write(out / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    return summary


def rows_equal(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    """Whether two row tables are identical (same rows, same values, bit for bit)."""
    if list(a.columns) != list(b.columns) or len(a) != len(b):
        return False
    return all(np.array_equal(a[c].to_numpy(), b[c].to_numpy(),
                              equal_nan=a[c].dtype.kind == "f") for c in a.columns)
