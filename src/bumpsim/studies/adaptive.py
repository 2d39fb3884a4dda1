"""Running a fleet study: batches of sampled crossings until every reported share is known to
the target half-width (adaptive Monte Carlo), resumable like every study.

A fleet study has one *scenario* per (roughness, obstacle) pair. Each scenario runs batches
``b = 0, 1, ...`` of :func:`bumpsim.studies.traffic.batch_draws`; a batch is split into chunks
of about ``chunk_crossings`` crossings (files ``chunks/chunk-<scenario>-<batch>-<first>``). After
batch ``b`` of a scenario is complete, the shares of :func:`.traffic_aggregate.traffic_table`
(field 3 and lift-off, whole traffic and every class) are computed from batches ``0..b``; the
scenario stops when every 95 % half-width is at most ``target_halfwidth``, or when the cap
``monte_carlo.crossings`` is reached (said in words in ``summary.json`` and ``traffic.md``).

The decision after batch ``b`` is a function of the rows of batches ``0..b``, which are
functions of the study file alone, so a resumed run (same command, same folder) stops after the
same batch and ends with exactly the rows of an uninterrupted run, on any executor.

Memory. The estimators need of the rows only, per (scenario, batch, vehicle class, speed band),
the number of crossings, of those meeting each criterion and the sum of their speeds
(:class:`.traffic_aggregate.StratumCounts`). After a batch only its chunk files are read, in
batches of whole chunks, and reduced to these counts, which are kept from batch to batch; the
outputs stream the chunk files once more (``rows.csv`` part by part, the tables from the
counts). Neither the memory nor the reading per batch grows with the crossings run before.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ..errors import InputError
from ..io.files import atomic_path, write_json
from . import run as _run
from .crossing import crossing_rows
from .spec import Study
from .traffic import (MAX_SCENARIO_CROSSINGS, batch_draws, batch_plan, batch_size,
                      max_batches)
from .storage import Manifest
from .traffic_aggregate import (CRITERIA, StratumCounts, as_counts, band_table, strata_table,
                                traffic_markdown, traffic_table, write_csv_with_units)

__all__ = ["TrafficChunk", "plan_fleet_chunks", "run_fleet_study", "fleet_status",
           "write_fleet_outputs", "FLEET_ROW_KEYS", "scenarios"]

#: Identifying columns of a fleet-study row, before the metrics of :data:`crossing.ROW_METRICS`.
FLEET_ROW_KEYS = ["crossing", "batch", "vehicle", "speed_band", "speed_kmh", "roughness",
                  "obstacle", "sample", "seed", "axle"]


#: The allocations of :data:`.traffic.ALLOCATIONS` in words (``traffic.md``).
ALLOCATION_WORDS = {"proportional": "proportional allocation",
                    "neyman": "Neyman allocation after the first batch: crossings in "
                              "proportion to stratum weight x estimated standard deviation"}


def scenarios(study: Study) -> list:
    """The (roughness index, obstacle index) pairs of a fleet study, in study order."""
    return [(ir, io) for ir in range(len(study.roughness)) for io in range(len(study.obstacles))]


@dataclass(frozen=True)
class TrafficChunk:
    """Crossings ``k0 <= k < k1`` of batch ``batch`` of scenario ``scenario``; ``plan``: the
    strata of the batch (:func:`.traffic.batch_plan`), None for the proportional allocation
    (the id does not depend on it: the plan is a function of the batches before)."""

    scenario: int
    batch: int
    k0: int
    k1: int
    plan: tuple | None = None

    @property
    def id(self) -> str:
        return f"{self.scenario:03d}-{self.batch:04d}-{self.k0:06d}"

    def n_crossings(self, study: Study) -> int:
        return self.k1 - self.k0

    def run(self, study: Study) -> dict:
        """Run the chunk's crossings (pure function of the study and the chunk)."""
        return run_traffic_chunk(study, self)


def batch_chunks(study: Study, scenario: int, batch: int, plan=None) -> list:
    """The chunks of one batch of one scenario (fixed by the study; ``plan`` the batch's
    strata when the allocation depends on the batches before, :func:`next_plan`)."""
    bs = batch_size(study.fleet)
    step = max(1, study.chunk_crossings)
    return [TrafficChunk(scenario, batch, k0, min(k0 + step, bs), plan)
            for k0 in range(0, bs, step)]


def _scenario_counts(study: Study, data, scenario: int, batches: int) -> StratumCounts:
    """The counts of batches ``0 .. batches - 1`` of a scenario, from rows or counts."""
    ir, io = scenarios(study)[scenario]
    return as_counts(data).select(study.roughness[ir], study.obstacles[io].label, batches)


def stratum_counts(study: Study, rows, scenario: int, batches: int) -> list:
    """Per stratum of the fleet (order of :meth:`.traffic.Fleet.strata`), over batches
    ``0 .. batches - 1`` of a scenario: ``n`` crossings and ``k``, the crossings meeting each
    criterion of :data:`.traffic_aggregate.CRITERIA`.

    ``rows``: the rows of the study, or their counts (:class:`.traffic_aggregate.StratumCounts`).
    """
    fleet = study.fleet
    t = _scenario_counts(study, rows, scenario, batches).table
    per = t.groupby(["vehicle", "speed_band"])[["n", *CRITERIA]].sum()
    out = []
    for iv, ih, _ in fleet.strata():
        key = (fleet.classes[iv].name, ih)
        line = per.loc[key] if key in per.index else None
        out.append({"n": int(line["n"]) if line is not None else 0,
                    "k": [int(line[c]) if line is not None else 0 for c in CRITERIA]})
    return out


def next_plan(study: Study, rows, scenario: int, batch: int):
    """The strata of batch ``batch`` of a scenario when the allocation depends on the batches
    before it (``monte_carlo.allocation = "neyman"``), from their rows or counts; None
    otherwise."""
    fleet = study.fleet
    if not fleet.mc.stratified or fleet.mc.allocation == "proportional":
        return None
    return batch_plan(fleet, batch, stratum_counts(study, rows, scenario, batch))


def plan_fleet_chunks(study: Study) -> list:
    """Every chunk a fleet study can run, up to the cap (the adaptive rule may stop earlier)."""
    return [c for b in range(max_batches(study.fleet)) for s in range(len(scenarios(study)))
            for c in batch_chunks(study, s, b)]


def crossing_number(study: Study, scenario: int, batch: int, k: int) -> int:
    """Row key of crossing ``k`` of batch ``batch`` of ``scenario`` (study order; independent of
    the cap, so that a study continued with a larger cap keeps its numbers)."""
    return scenario * MAX_SCENARIO_CROSSINGS + batch * batch_size(study.fleet) + k


def run_traffic_chunk(study: Study, chunk: TrafficChunk) -> dict:
    """Run the crossings of a fleet chunk -> the dict of :func:`bumpsim.studies.run_chunk`."""
    t0 = time.perf_counter()
    fleet = study.fleet
    ir, io = scenarios(study)[chunk.scenario]
    rough = study.roughness[ir]
    obstacle = study.obstacles[io].label
    draws = batch_draws(fleet, study.seed, chunk.batch, chunk.k0, chunk.k1, chunk.plan)
    records = []
    for k, d in enumerate(draws, start=chunk.k0):
        vehicle = fleet.classes[d.iv].vehicle
        road, x_b = _run.seeded_road(study, rough, d.road_seed, io,
                                     two_track=_run.two_track_vehicle(vehicle))
        rows, _ = crossing_rows(vehicle, road, d.speed_kmh / 3.6, dt=study.dt,
                                obstacle_start=x_b, contact=study.contact,
                                comfort=study.comfort, method=study.method, **study.deficit)
        n = crossing_number(study, chunk.scenario, chunk.batch, k)
        for row in rows:
            records.append({"crossing": n, "batch": chunk.batch, "vehicle": vehicle.name,
                            "speed_band": d.ih, "speed_kmh": d.speed_kmh, "roughness": rough,
                            "obstacle": obstacle, "sample": d.j, "seed": d.road_seed, **row})
    return {"id": chunk.id, "rows": pd.DataFrame.from_records(records), "timeseries": {},
            "seconds": time.perf_counter() - t0}


def describe(study: Study, out) -> str:
    """One line saying what a fleet study will run (for the command line)."""
    mc = study.fleet.mc
    until = (f", until every 95 % half-width <= {mc.target_halfwidth:g}"
             if mc.target_halfwidth is not None else "")
    return (f"bumpsim study {study.name}: fleet of {len(study.fleet.classes)} vehicle "
            f"class(es) x {len(study.roughness)} roughness x {len(study.obstacles)} "
            f"obstacle(s), batches of {batch_size(study.fleet)} crossings, at most "
            f"{study.n_crossings}{until}; dt = {study.dt:g} s -> {out}")


# ----------------------------------------------------------------------------- the stop rule
def _widest(table: pd.DataFrame):
    """(half-width, criterion, group) of the widest interval of a traffic table."""
    best = (-1.0, "", "")
    for c in CRITERIA:
        i = table[f"halfwidth_{c}"].idxmax()
        h = float(table.loc[i, f"halfwidth_{c}"])
        if h > best[0]:
            best = (h, c, str(table.loc[i, "group"]))
    return best


def fleet_status(study: Study, rows, scenario: int, batches_done: int) -> dict:
    """Whether a scenario stops after ``batches_done`` complete batches, and why, in words.

    ``rows``: the rows of the study, or their counts (:class:`.traffic_aggregate.StratumCounts`,
    what a running study keeps).

    Returns
    -------
    dict
        ``stop`` (bool), ``reason`` (``"target"``, ``"cap"``, ``"fixed"`` or ``""``),
        ``batches``, ``crossings``, ``widest_halfwidth`` [-] and its ``criterion`` and
        ``group``, and ``text``.
    """
    fleet = study.fleet
    ir, io = scenarios(study)[scenario]
    rough, obst = study.roughness[ir], study.obstacles[io].label
    n = batches_done * batch_size(fleet)
    table = traffic_table(_scenario_counts(study, rows, scenario, batches_done), fleet)
    h, crit, group = _widest(table)
    target = fleet.mc.target_halfwidth
    where = f"roughness {rough}, obstacle {obst}"
    capped = batches_done >= max_batches(fleet)
    out = {"roughness": rough, "obstacle": obst, "batches": batches_done, "crossings": n,
           "widest_halfwidth": h, "criterion": crit, "group": group, "stop": False,
           "reason": "", "target_halfwidth": target}
    if target is not None and h <= target:
        out.update(stop=True, reason="target",
                   text=f"{where}: target half-width {target:g} reached after "
                        f"{batches_done} batch(es), {n} crossings (widest: P({crit}) of "
                        f"{group}, half-width {h:.4g})")
    elif capped and target is not None:
        out.update(stop=True, reason="cap",
                   text=f"{where}: stopped at the cap of {n} crossings "
                        f"(monte_carlo.crossings) before reaching the target half-width "
                        f"{target:g}: the widest interval, P({crit}) of {group}, has "
                        f"half-width {h:.4g}; raise monte_carlo.crossings and run again into "
                        f"the same folder to continue")
    elif capped:
        out.update(stop=True, reason="fixed",
                   text=f"{where}: {n} crossings in {batches_done} batch(es) (no target "
                        f"half-width; widest interval P({crit}) of {group}, half-width "
                        f"{h:.4g})")
    elif target is None:
        out["text"] = (f"{where}: {batches_done} of {max_batches(fleet)} batch(es); "
                       f"continuing")
    else:
        out["text"] = (f"{where}: {batches_done} batch(es), widest half-width {h:.4g} "
                       f"> target {target:g}; continuing")
    return out


# ----------------------------------------------------------------------------- running
def _chunk_paths(out, chunks, manifest=None) -> list:
    """The files of ``chunks`` that exist, in the given order (the manifest's record of a
    chunk names its file; a chunk without one, its usual name)."""
    out = Path(out)
    entries = manifest.entries if manifest is not None else {}
    paths = [out / entries.get(c.id, {}).get("file", _run._chunk_file(c.id)) for c in chunks]
    return [p for p in paths if p.is_file()]


def read_counts(paths) -> StratumCounts:
    """The counts (:class:`.traffic_aggregate.StratumCounts`) of the rows of chunk files,
    read in batches of whole chunks (:func:`bumpsim.studies.run._row_batches`): the memory
    used is bounded by ``run.ROW_BATCH`` rows, not by the number of files."""
    if not paths:
        return StratumCounts.empty()
    return StratumCounts.concat([StratumCounts.from_rows(rows)
                                 for rows, _ in _run._row_batches(paths)])


def run_fleet_study(study: Study, out, *, workers=None, scheduler=None, progress=False,
                    finish=True, plots=True, say=None):
    """Run (or resume) a fleet study into ``out``: the fleet counterpart of
    :func:`bumpsim.studies.run_study` (same parameters, lock, manifest checks, signals and
    errors, :func:`bumpsim.studies.run.study_session`; the same :class:`StudyRun`).

    ``n_crossings`` of the returned run is the number of crossings of the finished batches
    (the adaptive rule decides it); :func:`run_study` calls this for a study with
    ``[[fleet]]``.

    After each batch only the chunk files of that batch are read, and reduced to the counts
    the stop rule and the allocation need (:func:`read_counts`); these are kept from batch to
    batch (their size depends on the strata and batches, not on the crossings). A resumed run
    rebuilds them the same way, batch by batch, from the finished chunk files.
    """
    t_start = time.perf_counter()
    fleet = study.fleet
    n_scen = len(scenarios(study))
    plan = plan_fleet_chunks(study)
    status = [None] * n_scen
    plans = [None] * n_scen        # strata of each scenario's next batch (Neyman allocation)
    counts = [StratumCounts.empty() for _ in range(n_scen)]
    with _run.study_session(study, out, plan, workers=workers, scheduler=scheduler,
                            progress=progress, say=say) as session:
        for b in range(max_batches(fleet)):
            active = [s for s in range(n_scen) if status[s] is None or not status[s]["stop"]]
            if not active:
                break
            batch = {s: batch_chunks(study, s, b, plans[s]) for s in active}
            session.run([c for s in active for c in batch[s]])
            for s in active:
                paths = _chunk_paths(session.out, batch[s], session.manifest)
                if len(paths) != len(batch[s]):
                    raise InputError(f"{session.out}: a chunk file of batch {b} is gone while "
                                     f"the study runs; run the same command again to resume")
                counts[s] += read_counts(paths)
                status[s] = fleet_status(study, counts[s], s, b + 1)
                plans[s] = next_plan(study, counts[s], s, b + 1)
        complete = all(st is not None and st["stop"] for st in status)
        if complete and finish:
            with session.deferred():
                write_fleet_outputs(session.out, study, status, plots=plots)
    n_total = sum(st["crossings"] for st in status if st is not None)
    n_chunks = sum(st["batches"] * len(batch_chunks(study, 0, 0))
                   for st in status if st is not None)
    return session.result(n_total, n_chunks, complete, t_start)


def _stream_fleet_rows(out, study: Study, paths, f):
    """Write the rows of the chunk files ``paths`` (study order) as CSV text to ``f``, read in
    batches of whole chunks; return ``(counts, n_rows, n_crossings, n_tyre_rows)``, the last
    the rows the crossings' vehicles should have (one per tyre).

    Raises InputError at the first non-finite number (naming the column and row)."""
    from .._checks import finite_table
    from ..escaping import csv_safe_frame
    tyres = {c.vehicle.name: study.tyres_of(c.vehicle) for c in study.fleet.classes}
    parts = []
    n_rows = n_crossings = n_tyre_rows = 0
    for rows, _ in _run._row_batches(paths):
        if _run._has_non_finite(rows):
            finite_table(rows, f"{out}/rows.csv", first_row=n_rows + 1)
        per = rows.groupby("crossing", sort=False)["vehicle"].first().map(tyres)
        n_tyre_rows += int(per.sum())
        n_crossings += len(per)
        parts.append(StratumCounts.from_rows(rows))
        # sampled speeds with every digit (shortest round-trip form): a crossing is rebuilt
        # from its row exactly; the metrics with 10 significant digits
        csv_safe_frame(rows.assign(speed_kmh=rows["speed_kmh"].map(lambda v: repr(float(v))))
                       ).to_csv(f, index=False, header=n_rows == 0, float_format="%.10g")
        n_rows += len(rows)
    return StratumCounts.concat(parts), n_rows, n_crossings, n_tyre_rows


def write_fleet_outputs(out, study: Study, status, *, plots=True) -> dict:
    """rows.csv, traffic.csv, bands.csv, strata.csv, traffic.md, the band plots and
    summary.json.

    The chunk files of the finished batches (``status[s]["batches"]`` of scenario ``s``) are
    read once, in study order and in batches of whole chunks (``run.ROW_BATCH`` rows):
    ``rows.csv`` is written part by part and the tables are computed from the crossings'
    counts (:class:`.traffic_aggregate.StratumCounts`), so the memory used does not grow
    with the number of crossings. Nothing is written if the files do not hold exactly the
    crossings of the finished batches (one row per tyre) or hold a non-finite number.
    """
    out = Path(out)
    chunks = [c for s, st in enumerate(status) for b in range(st["batches"])
              for c in batch_chunks(study, s, b)]
    paths = _chunk_paths(out, chunks, Manifest(out).load())
    if not paths:
        raise InputError(f"no finished chunk in {out}")
    n_crossings = sum(st["crossings"] for st in status)
    with atomic_path(out / "rows.csv") as tmp:
        with open(tmp, "w", newline="") as f:
            counts, n_rows, n_seen, n_tyre_rows = _stream_fleet_rows(out, study, paths, f)
        if n_seen != n_crossings or n_rows != n_tyre_rows:
            raise InputError(f"{out}: the chunk files hold {n_rows} rows of {n_seen} "
                             f"crossings of the finished batches, expected {n_crossings} "
                             f"crossings; use a new --out folder")
    fleet = study.fleet
    traffic = traffic_table(counts, fleet)
    bands = band_table(counts, fleet)
    with atomic_path(out / "traffic.csv") as tmp:
        write_csv_with_units(traffic, tmp)
    with atomic_path(out / "bands.csv") as tmp:
        write_csv_with_units(bands, tmp)
    with atomic_path(out / "strata.csv") as tmp:
        write_csv_with_units(strata_table(counts, fleet), tmp)
    design = "plain random sampling"
    if fleet.mc.stratified:
        design = (f"stratified over vehicle class and speed band "
                  f"({ALLOCATION_WORDS[fleet.mc.allocation]})")
    volume = (f"; {fleet.vehicles_per_day:g} vehicles per day"
              if fleet.vehicles_per_day is not None else "")
    head = (f"# Study {study.name}: traffic-level adherence risk\n\n"
            f"Share of crossings with some 40 cm segment at D > "
            f"{study.deficit['thresholds'][1]:g} % (field 3) and with a lift-off, either "
            f"axle; 95 % intervals. Sampling {design}{volume}.\n\n"
            + "\n".join(f"* {st['text']}" for st in status))
    with atomic_path(out / "traffic.md") as tmp:
        tmp.write_text(traffic_markdown(traffic, bands, fleet, head))
    files = ["rows.csv", "traffic.csv", "bands.csv", "strata.csv", "traffic.md"]
    if plots:
        from ..output.traffic import write_band_figures
        files += write_band_figures(bands, out)
    summary = {"study_hash": study.hash, "n_crossings": int(n_crossings),
               "n_rows": n_rows, "complete": True, "files": files,
               "scenarios": [{k: st[k] for k in ("roughness", "obstacle", "batches",
                                                 "crossings", "reason", "widest_halfwidth",
                                                 "criterion", "group", "text",
                                                 "target_halfwidth")} for st in status]}
    write_json(out / "summary.json", summary)
    return summary


class _FleetKind:
    """The entry of :data:`bumpsim.studies.run.STUDY_KINDS` for fleet studies."""

    plan_chunks = staticmethod(plan_fleet_chunks)
    run = staticmethod(run_fleet_study)


_run.STUDY_KINDS["fleet"] = _FleetKind
