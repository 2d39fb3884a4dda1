"""Throughput of the metrics-only exact path (``method = "exact"`` in a study) against the bare
compiled Newmark loop and today's Newmark study path, measured in the same process.

The study is the 10 016-crossing study of docs/studies.md (passenger car and heavy truck,
30-100 km/h in steps of 10, the paper's two road qualities, 313 realisations of 200 m roads
with the paper's trapezoid at 100 m).

    python benchmarks/bench_metrics.py [--realisations N] [--workers N] [--rounds N]
                                       [--memory]

1. single crossings in this process, over one realisation of every combination (32 crossings),
   interleaved round by round so that the machine's load affects all alike:
   ``exact rows`` (crossing_rows(..., method="exact")), the bare compiled Newmark loop at
   dt = 1e-4 s (benchmarks/_bare_newmark.py: tyres always in contact, no output but the
   forces), and today's Newmark study path at dt = 1e-4 s (the accuracy-matched alternative:
   Newmark at 1 ms is off by about 1 % of the static load in the peak forces);
2. where the time of one exact crossing goes (road synthesis, pieces, compiled loop, rows);
3. the whole study on ``--workers`` processes with method = "exact" (rate and wall time);
4. with ``--memory``: peak resident memory of a study run at two sizes (fresh processes).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def study_dict(realisations, method="exact", dt=1e-4):
    return {"name": "bench", "vehicles": ["passenger-car", "heavy-truck"],
            "speeds_kmh": {"start": 30, "stop": 100, "step": 10},
            "roughness": ["very-good-principal", "average-principal"],
            "realisations": realisations, "seed": 1, "dt": dt, "method": method}


def _single(args):
    import numpy as np

    import bumpsim
    from bumpsim.studies import crossing_rows, study_from_dict, study_road
    sys.path.insert(0, str(HERE))
    from _bare_newmark import bare_crossing

    study = study_from_dict(study_dict(1))
    roads = {r: study_road(study, r, 0, 0) for r in study.roughness}
    combos = [(v, s, r) for v in study.vehicles for s in study.speeds_kmh
              for r in study.roughness]

    def exact_rows():
        for v, s, r in combos:
            crossing_rows(v, roads[r][0], s / 3.6, dt=1e-4, obstacle_start=roads[r][1],
                          method="exact")

    def bare():
        for v, s, r in combos:
            bare_crossing(v, roads[r][0], s / 3.6, 1e-4)

    def newmark_rows():
        for v, s, r in combos:
            crossing_rows(v, roads[r][0], s / 3.6, dt=1e-4, obstacle_start=roads[r][1])

    runs = {"exact rows": exact_rows, "bare Newmark loop, dt = 1e-4 s": bare,
            "Newmark study rows, dt = 1e-4 s": newmark_rows}
    for f in runs.values():             # warm-up: compilation, propagator caches
        f()
    best = {k: np.inf for k in runs}
    for _ in range(args.rounds):
        for k, f in runs.items():
            t = time.perf_counter()
            f()
            best[k] = min(best[k], time.perf_counter() - t)
    rate = {k: len(combos) / v for k, v in best.items()}
    print(f"single crossings in this process ({len(combos)} crossings of 200 m, best of "
          f"{args.rounds} interleaved rounds, load {os.getloadavg()[0]:.1f}):")
    for k, v in rate.items():
        print(f"  {k:34s} {v:8.1f} crossings/s")
    ex = rate["exact rows"]
    print(f"  exact rows / bare Newmark loop:       {ex / rate['bare Newmark loop, dt = 1e-4 s']:6.2f} x"
          f"   (target >= 1.5)")
    print(f"  exact rows / Newmark rows (1e-4 s):   {ex / rate['Newmark study rows, dt = 1e-4 s']:6.2f} x"
          f"   (target >= 20, as a study rate)")
    return rate


def _breakdown():
    import importlib

    import numpy as np

    from bumpsim.simulate import static_equilibrium
    from bumpsim.studies import crossing_rows, study_from_dict, study_road
    exact = importlib.import_module("bumpsim.integrators.exact")
    study = study_from_dict(study_dict(1))
    v = study.vehicles[0]
    n = 50
    t = time.perf_counter()
    for k in range(n):
        road, x_b, _ = study_road(study, "average-principal", k, 0)
    t_road = (time.perf_counter() - t) / n
    s = v.system()
    x0 = road.start + s.wheelbase
    V = 60 / 3.6
    roads = [(road.x, road.z)] * 2
    q0 = static_equilibrium(s, (road, road), x0)
    model = exact.ExactModel.of(s)
    e = x_b + 0.4 * np.arange(16)

    def best(f, k=n):
        f()
        b = np.inf
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(k):
                f()
            b = min(b, (time.perf_counter() - t0) / k)
        return b

    t_rp = best(lambda: exact._RoadPieces(model, roads, x0, road.end, e), 10)
    rp = exact._road_pieces(model, roads, x0, road.end, e)
    pieces = rp.at_speed(model, V)
    t_speed = best(lambda: rp.at_speed(model, V))
    t_march = best(lambda: model.march(pieces, q0, n_segments=15))
    t_rows = best(lambda: crossing_rows(v, road, V, dt=1e-4, obstacle_start=x_b,
                                        method="exact"))
    counts = model.last_counts
    print(f"one exact crossing (car, 60 km/h, {pieces[0].size} pieces; polynomials: "
          f"{int(counts[0])} partial pieces, {int(counts[1])} event searches, {int(counts[2])} "
          f"extremes or D(%) crossings resolved):")
    print(f"  road synthesis (once per road, shared by 16 crossings) {1e3 * t_road:6.2f} ms")
    print(f"  road pieces in distance (once per road and vehicle)    {1e3 * t_rp:6.2f} ms")
    print(f"  crossing_rows(method='exact')                         {1e3 * t_rows:6.2f} ms")
    print(f"    of which the pieces at this speed                   {1e3 * t_speed:6.2f} ms")
    print(f"    of which compiled loop                              {1e3 * t_march:6.2f} ms "
          f"({1e9 * t_march / pieces[0].size:.0f} ns per piece)")
    rest = t_rows - t_speed - t_march
    print(f"    of which the rest (checks, row dictionaries)        "
          + (f"{1e3 * rest:6.2f} ms" if rest > 0 else "below the timing noise (loaded machine)"))


def _study(realisations, workers):
    from bumpsim.studies import run_study, study_from_dict
    study = study_from_dict(study_dict(realisations))
    out = tempfile.mkdtemp(prefix="bumpsim-bench-")
    t = time.perf_counter()
    run = run_study(study, out, plots=False, workers=workers)
    wall = time.perf_counter() - t
    return study.n_crossings, run.crossings_per_second, wall


def _memory_child(realisations, workers):
    """One study run in this fresh process; prints the peak resident memory [MB] of this
    process and of the study's worker processes as JSON.

    The workers are forked by the pool's forkserver, so they are this process's grandchildren
    and the forkserver, which outlives the study, is the one that waits for them:
    ``getrusage(RUSAGE_CHILDREN)`` here does not see them (it is printed beside, as a check).
    Their memory is sampled instead (psutil, every 20 ms, every descendant process), and so is
    this process's: its ``getrusage(RUSAGE_SELF)`` peak (in the JSON) starts from the size of
    the process that started it (Linux keeps the high-water mark across the exec), which is
    this benchmark's own when ``--memory`` runs it.
    """
    import resource
    import threading

    import psutil
    me = psutil.Process()
    peaks, depth, stop = {}, {}, threading.Event()

    def sample():
        while True:
            try:
                peaks[me.pid] = max(peaks.get(me.pid, 0), me.memory_info().rss)
                for child in me.children(recursive=True):
                    try:
                        rss = child.memory_info().rss
                        if child.pid not in depth:
                            depth[child.pid] = 1 if child.ppid() == me.pid else 2
                    except psutil.Error:        # ended meanwhile
                        continue
                    peaks[child.pid] = max(peaks.get(child.pid, 0), rss)
            except psutil.Error:
                pass
            if stop.wait(0.02):
                return

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    n, rate, wall = _study(realisations, workers)
    stop.set()
    sampler.join()
    workers_b = [peaks[p] for p, d in depth.items() if d == 2]   # forked by the forkserver
    helpers_b = [peaks[p] for p, d in depth.items() if d == 1]   # forkserver, resource tracker
    kids_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    print(json.dumps({"n": n, "rate": rate, "self_mb": peaks.get(me.pid, 0) / 2**20,
                      "self_rusage_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
                      / 1024,
                      "workers_mb": max(workers_b, default=0) / 2**20,
                      "n_workers": len(workers_b),
                      "helpers_mb": max(helpers_b, default=0) / 2**20,
                      "children_rusage_mb": kids_kb / 1024}))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--realisations", type=int, default=313)
    p.add_argument("--workers", type=int, default=os.cpu_count())
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--memory", action="store_true")
    p.add_argument("--memory-child", nargs=2, type=int, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    if args.memory_child:
        _memory_child(*args.memory_child)
        return
    rate = _single(args)
    _breakdown()
    n, study_rate, wall = _study(args.realisations, args.workers)
    print(f"study, method = exact, {args.workers} workers: {n} crossings in {wall:.1f} s "
          f"(execution {n / study_rate:.1f} s) = {study_rate:.0f} crossings/s "
          f"(targets: <= 10 s, >= 1000 crossings/s); load {os.getloadavg()[0]:.1f}")
    bare_rate = rate["bare Newmark loop, dt = 1e-4 s"]
    nm_rate = rate["Newmark study rows, dt = 1e-4 s"]
    print(f"  study rate / (workers x bare Newmark loop): "
          f"{study_rate / (args.workers * bare_rate):.2f} x  (target >= 1.5)")
    print(f"  study rate / (workers x Newmark rows at 1e-4 s): "
          f"{study_rate / (args.workers * nm_rate):.1f} x  (target >= 20)")
    if args.memory:
        for r in (max(args.realisations // 8, 4), max(args.realisations // 2, 16)):
            out = subprocess.run([sys.executable, __file__, "--memory-child", str(r),
                                  str(args.workers)], capture_output=True, text=True,
                                 check=True).stdout.strip().splitlines()[-1]
            m = json.loads(out)
            print(f"  peak RSS, {m['n']:6d} crossings: main {m['self_mb']:.0f} MB, largest "
                  f"of its {m['n_workers']} workers {m['workers_mb']:.0f} MB, forkserver "
                  f"{m['helpers_mb']:.0f} MB (sampled every 20 ms; getrusage(RUSAGE_CHILDREN) "
                  f"gives {m['children_rusage_mb']:.0f} MB: it misses the workers)")


if __name__ == "__main__":
    main()
