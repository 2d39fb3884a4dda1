"""Peak memory of a fleet study's main process at two sizes: flat in the number of crossings.

A fleet study (passenger car 90 %, heavy truck 10 %, speeds p85 = 38 km/h, std 6 km/h, bands
at 50/85/95 %, batches of 501 crossings, no target: every batch up to the cap is run; 30 m
roads with the IT-50 hump, dt = 1e-3 s) runs on ``--workers 1``, so that this process does
all the work: the crossings, the adaptive decision after every batch and the outputs
(rows.csv, traffic/bands/strata tables, figures). Each size runs in a fresh child process;
its peak resident memory is its ``getrusage(RUSAGE_SELF)`` high-water mark (this script
imports nothing heavy, so the size it hands over at the exec is small) and, as a check and
to split the run from the outputs, psutil samples of its RSS every 20 ms.

A second fresh child then measures, on the folder just written, what the former fleet path
held at once: all the rows read into one DataFrame (it did so after every batch and again
for the outputs) with their per-crossing flags and rows.csv's text in one piece, against the
same steps on one chunk's rows.

    python benchmarks/bench_fleet_memory.py [--sizes 2000 8000] [--row-batch N]

``--row-batch`` sets ``bumpsim.studies.run.ROW_BATCH`` in the children (default: the
library's, 25 000 rows); the outputs read that many rows at once, so below it their memory
still grows with the study, above it no longer.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time


def study_dict(crossings):
    return {"name": "fleet-memory", "roughness": ["very-good-principal"],
            "obstacles": ["it-50"], "seed": 1, "dt": 1e-3, "chunk_crossings": 50,
            "road": {"length": 30.0, "obstacle_at": 10.0},
            "traffic": {"vehicles_per_day": 5000,
                        "speed_bands": {"quantiles": [0.5, 0.85, 0.95]}},
            "speed": {"distribution": "p85", "v85_kmh": 38.0, "std_kmh": 6.0},
            "fleet": [{"vehicle": "passenger-car", "share": 0.9},
                      {"vehicle": "heavy-truck", "share": 0.1}],
            # batches of 501 (8 strata, rounded): the cap a little above the size asked
            "monte_carlo": {"crossings": crossings + crossings // 100,
                            "batch_crossings": 500}}


def child(crossings, row_batch, out):
    """One fleet study into ``out`` in this fresh process; print its peak RSS as JSON."""
    import threading

    import psutil

    from bumpsim.studies import adaptive, run_study, study_from_dict
    from bumpsim.studies import run as run_mod
    if row_batch:
        run_mod.ROW_BATCH = row_batch
    me = psutil.Process()
    peak = {"run": 0, "outputs": 0}
    phase = ["run"]
    stop = threading.Event()

    def sample():
        while True:
            rss = me.memory_info().rss
            peak[phase[0]] = max(peak[phase[0]], rss)
            if stop.wait(0.02):
                return

    write = adaptive.write_fleet_outputs

    def outputs(*a, **k):           # mark where the outputs start
        phase[0] = "outputs"
        return write(*a, **k)

    adaptive.write_fleet_outputs = outputs
    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    t0 = time.perf_counter()
    res = run_study(study_from_dict(study_dict(crossings)), out, workers=1, plots=True)
    wall = time.perf_counter() - t0
    stop.set()
    sampler.join()
    print(json.dumps({"crossings": res.n_crossings, "wall_s": wall,
                      "self_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      "run_mb": peak["run"] / 2**20, "outputs_mb": peak["outputs"] / 2**20,
                      "row_batch": run_mod.ROW_BATCH}))


def former(out):
    """In this fresh process, what the former fleet path held at once on the folder ``out``:
    every row in one DataFrame (it read them after every batch and again for the outputs),
    their per-crossing flags and rows.csv's text in one piece; print the
    peak RSS and the same steps' peak with a single chunk's rows, as JSON."""
    from bumpsim.studies import run as run_mod
    from bumpsim.studies.traffic_aggregate import crossing_flags

    def steps(rows):
        per = crossing_flags(rows)
        text = rows.assign(speed_kmh=rows["speed_kmh"].map(lambda v: repr(float(v)))).to_csv(
            index=False, float_format="%.10g")
        return len(per) + len(text)

    files = run_mod._row_files(out)
    steps(run_mod._read_parquet(files[0]))
    one = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    rows = run_mod.read_rows(out)
    steps(rows)
    print(json.dumps({"rows": len(rows), "one_chunk_mb": one,
                      "all_rows_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))


def _json_of(cmd, env):
    out = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if out.returncode:
        sys.stderr.write(out.stderr)
        raise SystemExit(out.returncode)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs=2, default=[2000, 8000])
    p.add_argument("--row-batch", type=int, default=0)
    p.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    p.add_argument("--former", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        child(int(args.child[0]), args.row_batch, args.child[1])
        return 0
    if args.former:
        former(args.former)
        return 0
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    got = []
    for n in args.sizes:
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "study")
            m = _json_of([sys.executable, __file__, "--child", str(n), out, "--row-batch",
                          str(args.row_batch)], env)
            m.update(_json_of([sys.executable, __file__, "--former", out], env))
        got.append(m)
        print(f"{m['crossings']:6d} crossings ({m['rows']} rows, {m['wall_s']:.0f} s): peak RSS "
              f"{m['self_mb']:.0f} MB (getrusage; sampled: {m['run_mb']:.0f} MB while running, "
              f"{m['outputs_mb']:.0f} MB writing the outputs); the former path's steps on all "
              f"rows at once {m['all_rows_mb']:.0f} MB (one chunk: {m['one_chunk_mb']:.0f} MB)")
    a, b = got
    print(f"peak ratio {b['crossings']} / {a['crossings']} crossings: "
          f"{b['self_mb'] / a['self_mb']:.3f} (goal < 1.10; ROW_BATCH = {a['row_batch']} rows); "
          f"the former path's rows: +{b['all_rows_mb'] - b['one_chunk_mb']:.0f} MB against "
          f"+{a['all_rows_mb'] - a['one_chunk_mb']:.0f} MB over one chunk; "
          f"load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
