"""Calibration of the resource guard (bumpsim.guard) for the half car, the full car and driver
speed profiles: measured peak memory and wall time of one crossing against the estimate.

Each case runs in a fresh interpreter: imports and a tiny crossing first (the compiled kernel
loaded), then the crossing; the crossing's memory is the growth of the peak resident set size
(``resource.getrusage``) over the warmed-up process, its time the wall time of ``simulate`` plus
the thinned time series. Printed: measured / estimated, for memory and time (the ratios the
guard promises to keep within a factor 2 in docs/reliability.md).

    python benchmarks/bench_guard.py [--steps 1e6]
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys

CASE = r'''
import json, resource, sys, time
import bumpsim
from bumpsim import guard
from bumpsim.road import default_road
from bumpsim.speedprofile import SpeedProfile
vehicle, law, steps = sys.argv[1], sys.argv[2], float(sys.argv[3])
v = bumpsim.full_car(bumpsim.vehicle_preset("passenger-car"), Tf=1.5, Tr=1.5, Jx=450.0) \
    if vehicle == "full" else bumpsim.vehicle_preset("passenger-car")
warm = default_road("A", seed=1, length=20.0, obstacle_at=8.0)
bumpsim.simulate(v, warm, 10.0, dt=1e-3).timeseries
V = 40 / 3.6
length = 200.0
dt = (length - v.wheelbase) / V / steps
road = default_road("A", seed=2, length=length, obstacle_at=100.0)
speed = V if law == "constant" else SpeedProfile.driver(40, 15, 3.0, 1.5, 100.0, 1.2,
                                                         v.wheelbase)
duration = speed.time_at(length, v.wheelbase) if law != "constant" else (length - v.wheelbase) / V
est = guard.crossing_estimate(length - v.wheelbase, V, dt, 1e-3, duration=duration,
                              system=v.system(), samples=len(road))
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
t0 = time.perf_counter()
res = bumpsim.simulate(v, road, speed, dt=dt)
res.timeseries
seconds = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps({"steps": res.t.size, "est_steps": est.steps, "memory": peak - rss0,
                  "est_memory": est.memory - guard.BASE_MEMORY, "seconds": seconds,
                  "est_seconds": est.seconds - guard.START_SECONDS}))
'''


def measure(vehicle, law, steps):
    out = subprocess.run([sys.executable, "-c", CASE, vehicle, law, str(steps)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=float, default=1e6)
    args = p.parse_args()
    print(f"{'case':<24}{'steps':>10}{'est/steps':>10}{'memory MB':>11}{'ratio':>7}"
          f"{'time s':>8}{'ratio':>7}")
    for vehicle in ("half", "full"):
        for law in ("constant", "driver"):
            m = measure(vehicle, law, args.steps)
            print(f"{vehicle + ' car, ' + law:<24}{m['steps']:>10.3g}"
                  f"{m['est_steps'] / m['steps']:>10.3f}{m['memory'] / 1e6:>11.0f}"
                  f"{m['memory'] / m['est_memory']:>7.2f}{m['seconds']:>8.2f}"
                  f"{m['seconds'] / m['est_seconds']:>7.2f}")


if __name__ == "__main__":
    main()
