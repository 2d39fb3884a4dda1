"""Scaling of a study: the same study on 1 and N local workers and on a Dask LocalCluster of N
single-threaded worker processes; crossings per second, parallel efficiency, Dask against the
local pool, and a check that the rows of all runs are bit-identical.

    python benchmarks/bench_scaling.py [--crossings N] [--grid] [--workers N] [--no-dask]
                                       [--repeat K] [--overhead-realisations R]
                                       [--no-ceiling]

Default study: ``examples/studies/district_fleet.toml`` as a fixed sample of ``--crossings``
crossings in one batch (no target, so no batch barriers). ``--grid`` runs instead the grid
study of ``benchmarks/bench_study.py`` (car and truck, 30-100 km/h, both paper roughness
levels, 200 m roads) with ``--realisations``.

Rates, all over the execution phase of ``run_study`` in this process (chunks written to the
folder, fsync'd, as in a real run):

* **with start-up**: crossings over the whole execution phase, executor start-up included
  (the process pool: its forkserver, which imports bumpsim and loads the compiled kernels
  once, and the fork of every worker; Dask: the warm-up plugin, which imports bumpsim and
  loads the kernels on every worker). The Dask cluster itself (its processes) is started
  before the clock, as a real cluster is running before a study is sent to it; that time is
  printed too. In the first run both executors start cold; with ``--repeat`` the later runs
  find the forkserver and the Dask workers warm, as a second study in the same session
  would.
* **steady**: once every worker has delivered its first chunk: the crossings committed after
  the N-th chunk over the time from it to the last (``StudyRun.steady_crossings_per_second``).

The 1-worker run is in this process, already warm (the baseline warms it): its start-up is
nil. Efficiency is ``rate_N / (N rate_1)``; "Dask / pool" is the Dask rate over the local
pool's. Also printed: the executor start-up [s], the CPU time per crossing in the tasks and in
this process (the client, the commits and, for a LocalCluster, the scheduler), and the busy
fraction (task time over N x wall time). The load average is printed before every run; a load
above about the number of cores means other processes share them and the efficiency measures
that contention. ``--repeat K`` runs the three executors K times (interleaved) and prints the
best of each, which is the least disturbed by other processes.

Before the executors, two measurements that put the efficiency in context:

* **machine ceiling**: N independent processes running ``crossing_rows`` in a loop at once
  (no study, no executor, started together), the rate of each against one process alone:
  the best parallel efficiency the machine gives this work at the time (the cores' shared
  caches and memory bandwidth, and whatever else runs: with other jobs it drops towards
  1 / N); ``--no-ceiling`` skips it.
* **study overhead on one worker**: for the grid study of ``bench_metrics.py`` (car and truck,
  30-100 km/h, both paper roughness levels, 200 m roads; ``--overhead-realisations``
  realisations, default 12) with ``method = "exact"`` and with Newmark at dt = 1 ms, the study
  run by ``run_study(workers=1, finish=False)`` (road synthesis, rows, Parquet, fsync'd chunk
  files and manifest: the execution phase) against ``crossing_rows`` alone called in this
  process for the same crossings (roads made beforehand, untimed), interleaved, best of 7
  rounds; the ratio of the rates (goal >= 0.9), the same per CPU second (less sensitive to
  other processes; fsync waits not counted), and the ratio against ``crossing_rows`` plus the
  synthesis of the roads (once per road, as the study does), the work no study can avoid.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def fleet_study(crossings):
    from bumpsim.io.vehicles import read_toml
    from bumpsim.studies import study_from_dict
    path = ROOT / "examples" / "studies" / "district_fleet.toml"
    data = read_toml(path)
    # one batch of about ``crossings`` (the allocation's rounding may add a few); the cap
    # leaves room for one batch only
    data["monte_carlo"] = {"crossings": 2 * crossings - 1, "batch_crossings": crossings}
    return study_from_dict(data, base_dir=path.parent, default_name="district-fleet")


def grid_study(realisations):
    from bumpsim.studies import study_from_dict
    return study_from_dict({"name": "bench", "vehicles": ["passenger-car", "heavy-truck"],
                            "speeds_kmh": {"start": 30, "stop": 100, "step": 10},
                            "roughness": ["very-good-principal", "average-principal"],
                            "realisations": realisations, "seed": 1})


def overhead(realisations, rounds=7):
    """Study on one worker / crossing_rows alone, for the same crossings (module docstring)."""
    from bumpsim.studies import crossing_rows, study_from_dict, study_road
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_metrics import study_dict
    print(f"study overhead on one worker ({realisations} realisations, best of {rounds} "
          f"interleaved rounds):")
    for method, dt in (("exact", 1e-4), ("newmark", 1e-3)):
        study = study_from_dict(study_dict(realisations, method=method, dt=dt))
        roads = {(r, k): study_road(study, r, k, 0)[:2] for r in study.roughness
                 for k in range(study.n_realisations(r))}

        def calls():
            for (rough, k), (road, x_b) in roads.items():
                for v in study.vehicles:
                    for s in study.speeds_kmh:
                        crossing_rows(v, road, s / 3.6, dt=study.dt, obstacle_start=x_b,
                                      method=study.method, **study.deficit)

        def whole():
            from bumpsim.studies import run_study
            out = tempfile.mkdtemp(prefix="bumpsim-overhead-")
            try:
                c = time.process_time()
                run = run_study(study, out, workers=1, finish=False)
                return run.crossings_per_second, time.process_time() - c
            finally:
                shutil.rmtree(out, ignore_errors=True)

        def roads_only():
            for rough, k in roads:
                study_road(study, rough, k, 0)

        calls()                                               # warm-up (numba cache)
        wall = {"calls": 0.0, "study": 0.0, "roads": 0.0}
        cpu = {"calls": 0.0, "study": 0.0}
        for _ in range(rounds):
            t, c = time.perf_counter(), time.process_time()
            calls()
            wall["calls"] = max(wall["calls"], study.n_crossings / (time.perf_counter() - t))
            cpu["calls"] = max(cpu["calls"], study.n_crossings / (time.process_time() - c))
            t = time.perf_counter()
            roads_only()
            wall["roads"] = max(wall["roads"], study.n_crossings / (time.perf_counter() - t))
            rate, c = whole()
            wall["study"] = max(wall["study"], rate)
            cpu["study"] = max(cpu["study"], study.n_crossings / c)
        # crossing_rows and the road synthesis, the work a study cannot avoid [crossings/s]
        work = 1.0 / (1.0 / wall["calls"] + 1.0 / wall["roads"])
        print(f"  {method:8s}: crossing_rows alone {wall['calls']:7.1f} crossings/s, study on "
              f"1 worker {wall['study']:7.1f} crossings/s: ratio "
              f"{wall['study'] / wall['calls']:.3f} (goal >= 0.9); per CPU second "
              f"{cpu['study'] / cpu['calls']:.3f} (fsync waits not counted); against "
              f"crossing_rows and the roads' synthesis ({len(roads)} roads, one per "
              f"{study.n_crossings // len(roads)} crossings) {wall['study'] / work:.3f}; load "
              f"{os.getloadavg()[0]:.1f}")


def _ceiling_child(method, seconds):
    """One process of :func:`ceiling`: warm up, say ready, wait for the go, run crossing_rows
    over the same crossings for about ``seconds`` and print the rate."""
    from bumpsim.studies import crossing_rows, study_from_dict, study_road
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_metrics import study_dict
    study = study_from_dict(study_dict(2, method=method, dt=1e-3))
    roads = [study_road(study, r, k, 0)[:2] for r in study.roughness for k in range(2)]

    def calls():
        for road, x_b in roads:
            for v in study.vehicles:
                for s in study.speeds_kmh:
                    crossing_rows(v, road, s / 3.6, dt=study.dt, obstacle_start=x_b,
                                  method=study.method, **study.deficit)
        return len(roads) * len(study.vehicles) * len(study.speeds_kmh)

    t = time.perf_counter()
    calls()
    passes = max(1, round(seconds / (time.perf_counter() - t)))
    print("ready", flush=True)
    sys.stdin.readline()
    t, n = time.perf_counter(), 0
    for _ in range(passes):
        n += calls()
    print(n / (time.perf_counter() - t), flush=True)


def ceiling(n_procs, method="exact", seconds=4.0):
    """The machine's own parallel efficiency for this work: ``n_procs`` independent processes
    running crossing_rows at once (no study, no executor) against one alone -> (rate alone,
    mean rate of each of the n at once) [crossings/s]."""
    import subprocess

    def run(k):
        procs = [subprocess.Popen([sys.executable, __file__, "--ceiling-child", method,
                                   str(seconds)], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True) for _ in range(k)]
        for p in procs:
            assert p.stdout.readline().strip() == "ready"
        for p in procs:                       # all at once
            p.stdin.write("go\n")
            p.stdin.flush()
        rates = [float(p.communicate()[0].strip()) for p in procs]
        return sum(rates) / k

    alone = run(1)
    together = run(n_procs)
    return alone, together


def baseline_rate(study):
    """Crossings per second of the study's first chunk run in this process (after a warm-up)."""
    from bumpsim.studies import run_chunk
    from bumpsim.studies.run import plan_chunks
    chunk = plan_chunks(study)[0]
    run_chunk(study, chunk)                                       # warm-up (numba cache)
    t = time.perf_counter()
    res = run_chunk(study, chunk)
    k = res["rows"]["crossing"].nunique()
    return k / (time.perf_counter() - t)


def run_once(study, **kw):
    """One run into a temporary folder -> (StudyRun, rows, CPU seconds of this process)."""
    from bumpsim.studies import read_rows, run_study
    out = tempfile.mkdtemp(prefix="bumpsim-scaling-")
    try:
        c0 = time.process_time()
        run = run_study(study, out, plots=False, **kw)
        cpu_main = time.process_time() - c0
        rows = read_rows(out)
    finally:
        shutil.rmtree(out, ignore_errors=True)
    return run, rows, cpu_main


def describe(label, run, cpu_main, base, n):
    rate, steady = run.crossings_per_second, run.steady_crossings_per_second
    busy = run.busy_seconds / (n * run.compute_seconds)
    cpu_task = 1e3 * run.cpu_seconds / run.n_run_crossings
    print(f"  {label:30s} {rate:7.1f} crossings/s with start-up ({run.compute_seconds:5.1f} s, "
          f"start-up {run.startup_seconds:4.2f} s), steady {steady or float('nan'):7.1f}; "
          f"{run.n_tasks} tasks; CPU per crossing {cpu_task:5.2f} ms in tasks, {1e3 * cpu_main / run.n_run_crossings:5.2f} ms here; busy "
          f"{busy:4.2f}; load {os.getloadavg()[0]:.1f}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--crossings", type=int, default=3000, help="fleet study size")
    p.add_argument("--grid", action="store_true", help="the grid study of bench_study.py")
    p.add_argument("--realisations", type=int, default=10, help="grid study realisations")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--repeat", type=int, default=1, help="runs of each executor (best kept)")
    p.add_argument("--no-dask", action="store_true")
    p.add_argument("--dask-profile", action="store_true",
                   help="keep the Dask workers' statistical profiler on (the Dask default)")
    p.add_argument("--ceiling-child", nargs=2, help=argparse.SUPPRESS)
    p.add_argument("--no-ceiling", action="store_true",
                   help="skip the measurement of the machine's own parallel efficiency")
    p.add_argument("--overhead-realisations", type=int, default=12,
                   help="realisations of the study-overhead measurement (0: skip it)")
    args = p.parse_args(argv)
    if args.ceiling_child:
        _ceiling_child(args.ceiling_child[0], float(args.ceiling_child[1]))
        return 0
    if not args.no_ceiling:
        for method in ("exact", "newmark"):
            alone, each = ceiling(args.workers, method)
            print(f"machine ceiling, {method}: {args.workers} independent processes running "
                  f"crossing_rows at once, {each:7.1f} crossings/s each against {alone:7.1f} "
                  f"alone: {each / alone:.2f} (the best parallel efficiency this machine "
                  f"allows now); load {os.getloadavg()[0]:.1f}")
    if args.overhead_realisations > 0:
        overhead(args.overhead_realisations)

    from bumpsim.studies.run import rows_equal

    study = grid_study(args.realisations) if args.grid else fleet_study(args.crossings)
    n = args.workers
    print(f"study {study.name}: {study.n_crossings} crossings of {study.road_length:g} m, "
          f"dt = {study.dt:g} s; {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.1f}")
    base = baseline_rate(study)
    print(f"baseline, one chunk in this process: {base:7.1f} crossings/s")

    labels = {"serial": "1 worker (this process)", "pool": f"{n} local workers",
              "dask": f"Dask LocalCluster {n} x 1 thread"}
    best, ref, same = {}, None, True
    cluster = client = None
    if not args.no_dask:
        import dask
        import distributed
        t0 = time.perf_counter()
        # the workers' statistical profiler (a stack sample every 10 ms) costs a few % of a
        # worker's CPU with a compiled loop; docs/studies.md advises turning it off on study
        # workers (DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False); --dask-profile keeps it
        with dask.config.set({"distributed.worker.profile.enabled": args.dask_profile}):
            cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1,
                                               processes=True, dashboard_address=None)
        client = distributed.Client(cluster)
        print(f"Dask LocalCluster started in {time.perf_counter() - t0:.1f} s (not timed); "
              f"worker profiler {'on' if args.dask_profile else 'off'}")
    try:
        for k in range(args.repeat):
            print(f"run {k + 1} of {args.repeat}:")
            plan = [("serial", {"workers": 1}), ("pool", {"workers": n})]
            if client is not None:
                plan.append(("dask", {"scheduler": client}))
            for key, kw in plan:
                run, r, cpu_main = run_once(study, **kw)
                ref = r if ref is None else ref
                same = same and rows_equal(ref, r)
                describe(labels[key], run, cpu_main, base, 1 if key == "serial" else n)
                old = best.get(key)
                if old is None or run.crossings_per_second > old[0].crossings_per_second:
                    best[key] = (run, cpu_main)
    finally:
        if client is not None:
            client.close()
            cluster.close()

    def rate(key, steady=False):
        run = best[key][0]
        return run.steady_crossings_per_second if steady else run.crossings_per_second

    print(f"best of {args.repeat}:" if args.repeat > 1 else "summary:")
    for key in best:
        print(f"  {labels[key]:30s} {rate(key):7.1f} crossings/s with start-up = "
              f"{rate(key) / base:5.2f} x baseline; steady {rate(key, True) or float('nan'):7.1f}")
    for key in ("pool", "dask"):
        if key in best:
            e1 = rate(key) / (n * rate("serial"))
            e2 = (rate(key, True) or float("nan")) / (n * rate("serial", True))
            print(f"parallel efficiency, {labels[key]}: {e1:.2f} with start-up, "
                  f"{e2:.2f} steady")
    if "dask" in best:
        d1 = rate("dask") / rate("pool")
        d2 = (rate("dask", True) or float("nan")) / (rate("pool", True) or float("nan"))
        print(f"Dask / local pool: {d1:.2f} with start-up, {d2:.2f} steady")
    print(f"rows of all runs bit-identical: {same} ({len(ref)} rows)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
