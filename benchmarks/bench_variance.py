"""Variance reduction, measured: how many crossings an adaptive fleet study needs to reach
``target_halfwidth`` with simple random sampling, stratified sampling with proportional
allocation and stratified sampling with Neyman allocation, over several seeds.

    python benchmarks/bench_variance.py [--seeds 3] [--first-seed 1] [--target 0.01]
                                        [--height 0.025] [--workers 1] [--batch 100]

The study: the passenger cars of ``examples/studies/district_fleet.toml`` (the measured speed
histogram of a 30 km/h district street, bands 0-50, 50-85, 85-95, 95-100 %) over a severe hump
(triangular, 0.60 m long, ``--height`` high) on a very good road of 40 m, dt = 1 ms; one class,
so the reported shares are P(field 3) and P(lift-off) of the traffic. Each scheme runs batches of
``--batch`` crossings until both 95 % half-widths are at most ``--target`` (cap 40 000). The
same seeds are used for every scheme. Printed per seed and scheme: the crossings run, the
estimates, the widest half-width; then per scheme the mean crossings and their ratio to simple
random sampling (the speed-up in crossings at equal precision).
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCHEMES = {
    "simple random": {"stratified": False},
    "proportional": {"stratified": True, "allocation": "proportional"},
    "neyman": {"stratified": True, "allocation": "neyman"},
}


def study(scheme, seed, target, height, batch):
    from bumpsim.studies import study_from_dict
    ex = ROOT / "examples" / "studies"
    return study_from_dict({
        "name": f"variance-{scheme.replace(' ', '-')}-{seed}",
        "roughness": ["very-good-principal"],
        "obstacles": [{"shape": "trapezoid", "length": 0.60, "top_length": 0.0,
                       "height": height, "label": "severe-hump"}],
        "seed": seed, "dt": 1e-3,
        "road": {"length": 40.0, "obstacle_at": 15.0},
        "traffic": {"speed_bands": {"quantiles": [0.5, 0.85, 0.95]}},
        "fleet": [{"vehicle": "passenger-car", "share": 1.0,
                   "speed": {"distribution": "histogram", "file": "district_speeds.csv"}}],
        "monte_carlo": {"target_halfwidth": target, "batch_crossings": batch,
                        "crossings": 40000, **SCHEMES[scheme]},
    }, base_dir=ex)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--first-seed", type=int, default=1)
    p.add_argument("--target", type=float, default=0.01)
    p.add_argument("--height", type=float, default=0.025, help="hump height [m]")
    p.add_argument("--batch", type=int, default=100, help="crossings per batch")
    p.add_argument("--workers", type=int, default=1)
    args = p.parse_args(argv)

    import pandas as pd
    from bumpsim.studies import run_study
    used = {s: [] for s in SCHEMES}
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        for scheme in SCHEMES:
            s = study(scheme, seed, args.target, args.height, args.batch)
            out = tempfile.mkdtemp(prefix="bumpsim-variance-")
            try:
                t0 = time.perf_counter()
                res = run_study(s, out, workers=args.workers, plots=False)
                t = pd.read_csv(Path(out) / "traffic.csv")
            finally:
                shutil.rmtree(out, ignore_errors=True)
            row = t[t["group"] == "all traffic"].iloc[0]
            hw = max(row["halfwidth_field3 [-]"], row["halfwidth_liftoff [-]"])
            used[scheme].append(res.n_crossings)
            print(f"seed {seed} {scheme:14s} {res.n_crossings:6d} crossings: P(field 3) "
                  f"{row['p_field3 [-]']:.4f}, P(lift-off) {row['p_liftoff [-]']:.4f}, widest "
                  f"half-width {hw:.4f} ({time.perf_counter() - t0:.0f} s)", flush=True)
    base = sum(used["simple random"]) / len(used["simple random"])
    print(f"target half-width {args.target:g}, {args.seeds} seeds, batches of {args.batch}:")
    for scheme, n in used.items():
        mean = sum(n) / len(n)
        print(f"  {scheme:14s} mean {mean:8.0f} crossings (min {min(n)}, max {max(n)}) = "
              f"{mean / base:.2f} x simple random")
    return 0


if __name__ == "__main__":
    sys.exit(main())
