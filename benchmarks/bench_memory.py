"""Peak memory of long crossings through ``bumpsim simulate`` (SPEC 8 outputs, figures drawn).

The passenger car at 60 km/h, dt = 1e-4 s, over a rough road (very-good-principal roughness,
seed 1) of 5 km and of 20 km with the paper's trapezoid every 500 m: each run is a child
process, its peak resident memory read from ``resource.getrusage(RUSAGE_CHILDREN)`` by a
wrapper process of its own (so that one run's peak does not hide another's). The resource
guard's estimate of the same run is printed beside it (``bumpsim.guard.crossing_estimate``)
and the target (500 MB) is checked.

Run: python benchmarks/bench_memory.py [--lengths 5000 20000] [--no-plots]
"""
import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET = 500e6      # [bytes]


def obstacles(length):
    """``(count, spacing [m])``: a trapezoid every 500 m (one in the middle of short roads)."""
    if length < 1000:
        return 1, length / 2
    return int(length // 500) - 1, 500.0


def command(length, out, plots=True):
    count, spacing = obstacles(length)
    cmd = [sys.executable, "-m", "bumpsim", "simulate", "--vehicle", "passenger-car",
           "--speed", "60", "--dt", "1e-4", "--length", str(length), "--roughness",
           "very-good-principal", "--seed", "1", "--obstacle", "paper", "--at", str(spacing),
           "--count", str(count), "--spacing", str(spacing), "--out", str(out),
           "--no-progress"]
    return cmd + ([] if plots else ["--no-plots"])


def child(args):
    """Run one crossing as a child and print its peak RSS [bytes] and wall time [s]."""
    t0 = time.perf_counter()
    proc = subprocess.run(command(args.child, args.out, not args.no_plots),
                          capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode:
        print(proc.stderr, file=sys.stderr)
        return proc.returncode
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024   # kB on Linux
    print(json.dumps({"peak": peak, "wall": wall, "stderr": proc.stderr}))
    return 0


def estimate(length, plots):
    from bumpsim import guard, vehicle_preset
    from bumpsim.output.crossing import STREAM_STEPS
    v = vehicle_preset("passenger-car")
    steps = guard.crossing_steps(length - v.wheelbase, 60 / 3.6, 1e-4)
    n_ob = obstacles(length)[0]
    return guard.crossing_estimate(length - v.wheelbase, 60 / 3.6, 1e-4, 1e-3, plots=plots,
                                   samples=length / 0.05, segments=2 * 15 * n_ob,
                                   streamed=steps > STREAM_STEPS, windows=n_ob)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", type=float, nargs="+", default=[5000.0, 20000.0])
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--child", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        return child(args)
    ok = True
    for length in args.lengths:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "run"
            proc = subprocess.run([sys.executable, __file__, "--child", str(length), "--out",
                                   str(out)] + (["--no-plots"] if args.no_plots else []),
                                  capture_output=True, text=True)
            if proc.returncode:
                print(proc.stderr)
                return 1
            res = json.loads(proc.stdout.strip().splitlines()[-1])
            summary = json.loads((out / "summary.json").read_text())
            rows = sum(1 for _ in open(out / "timeseries.csv")) - 1
        est = estimate(length, not args.no_plots)
        peak = res["peak"]
        ok &= peak < TARGET
        print(f"{length / 1000:g} km, passenger car at 60 km/h, dt 1e-4 s "
              f"({'with' if not args.no_plots else 'no'} plots): peak RSS {peak / 1e6:.0f} MB "
              f"(target < {TARGET / 1e6:.0f} MB: {'ok' if peak < TARGET else 'EXCEEDED'}), "
              f"guard estimate {est.memory / 1e6:.0f} MB (ratio {est.memory / peak:.2f}), "
              f"{res['wall']:.1f} s wall; {rows} rows in timeseries.csv, "
              f"{sum(summary['n_liftoffs'].values())} lift-offs, "
              f"{len(summary['deficit']['obstacles'])} obstacles assessed")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
