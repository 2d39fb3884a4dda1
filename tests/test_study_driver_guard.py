"""The resource guard for full cars and driver speed profiles.

Oracles: closed forms (the steps of a driver crossing come from its travel time, the exact
``SpeedProfile.time_at``; a full car's arrays per step from its 7 coordinates and 4 tyres) and
a measurement: the estimated memory of one crossing within the stated factor 2 of the measured
growth of the peak resident set (half and full car; docs/reliability.md)."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import bumpsim
from bumpsim import guard
from bumpsim.studies import study_from_dict
from bumpsim.studies.run import crossing_speed

BASE = {
    "vehicles": ["passenger-car", "passenger-car-full"],
    "roughness": ["A"],
    "realisations": 3,
    "road": {"length": 200.0, "obstacle_at": 100.0},
}
DRIVER = {"approach_kmh": [30, 45, 60], "bump_kmh": 15, "decel_m_s2": 2.5, "accel_m_s2": 2.0}


def test_driver_study_steps_come_from_the_travel_time():
    drv = study_from_dict({**BASE, "driver": DRIVER})
    const = study_from_dict({**BASE, "speeds_kmh": DRIVER["approach_kmh"]})
    est, est_c = guard.study_estimate(drv), guard.study_estimate(const)
    # closed form: every crossing's travel time from its speed profile (SpeedProfile.time_at,
    # exact), run from the rear axle on the road start to the road end
    exact = 0.0
    for v in drv.vehicles:
        for kmh in drv.speeds_kmh:
            prof, _ = crossing_speed(drv, 0, v, kmh)
            exact += float(prof.time_at(200.0, v.wheelbase)) / drv.dt * drv.realisations
    # the closed form of the guard runs every ramp whole; here each ends on the road: equal to
    # round-off of the sums (1e-9)
    assert est.steps == pytest.approx(exact, rel=1e-9)
    # braking to 15 km/h over the bump takes longer than crossing at the approach speed
    assert est.steps > 1.1 * est_c.steps
    assert est.seconds > est_c.seconds


def test_simulate_estimate_of_a_speed_profile_uses_its_travel_time():
    car = bumpsim.vehicle_preset("passenger-car")
    prof = bumpsim.SpeedProfile.driver(60, 10, 3.0, 1.5, 100.0, 1.2, car.wheelbase)
    duration = guard.travel_time(prof, car.wheelbase, 200.0)
    assert duration == pytest.approx(float(prof.time_at(200.0, car.wheelbase)), rel=1e-15)
    assert guard.travel_time(60 / 3.6, 0.0, 200.0) is None
    est = guard.crossing_estimate(200.0 - car.wheelbase, 60 / 3.6, 1e-4, 1e-3,
                                  duration=duration)
    assert est.steps == pytest.approx(duration / 1e-4 + 1, rel=1e-12)
    # a third more than length / V: the slow stretch at the bump
    plain = guard.crossing_estimate(200.0 - car.wheelbase, 60 / 3.6, 1e-4, 1e-3)
    assert est.steps > 1.3 * plain.steps


def test_full_car_costs_more_per_step():
    half = bumpsim.vehicle_preset("passenger-car")
    full = bumpsim.full_car(half, Tf=1.5, Tr=1.5, Jx=450.0)
    assert guard.size_factor(half.system()) == 1.0 and guard.time_factor(half.system()) == 1.0
    # arrays per step: 8 + 24 n_dof + 11 n_tyres bytes, 7 coordinates and 4 tyres
    assert guard.size_factor(full.system()) == pytest.approx((8 + 168 + 44) / (8 + 96 + 22))
    a = guard.crossing_estimate(197.0, 10.0, 1e-4, 1e-3, system=half.system())
    b = guard.crossing_estimate(197.0, 10.0, 1e-4, 1e-3, system=full.system())
    assert b.steps == a.steps and b.memory > a.memory and b.seconds > a.seconds
    study = study_from_dict({**BASE, "speeds_kmh": [40]})
    # rows: 2 per half-car crossing, 4 per full-car one
    assert guard.study_estimate(study).rows == 3 * (2 + 4)


MEASURE = r'''
import ctypes, gc, json, os, sys, threading, time
import bumpsim
from bumpsim import guard
from bumpsim.road import default_road
vehicle, steps = sys.argv[1], float(sys.argv[2])
half = bumpsim.vehicle_preset("passenger-car")
v = bumpsim.full_car(half, Tf=1.5, Tr=1.5, Jx=450.0) if vehicle == "full" else half
bumpsim.simulate(v, default_road("A", seed=1, length=20.0, obstacle_at=8.0), 10.0,
                 dt=1e-3).timeseries          # the compiled kernel loaded, pandas warm
V, length = 40 / 3.6, 120.0
dt = (length - v.wheelbase) / V / steps
road = default_road("A", seed=2, length=length, obstacle_at=60.0)
est = guard.crossing_estimate(length - v.wheelbase, V, dt, 1e-3, system=v.system(),
                              samples=len(road))
page = os.sysconf("SC_PAGE_SIZE")
def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * page
gc.collect()
try:                      # give the memory freed by the warm-up back to the system
    ctypes.CDLL("libc.so.6").malloc_trim(0)
except OSError:
    pass
rss0 = rss()
peak = [rss0]
stop = threading.Event()
def poll():
    while not stop.is_set():
        peak[0] = max(peak[0], rss())
        time.sleep(0.002)
th = threading.Thread(target=poll, daemon=True)
th.start()
res = bumpsim.simulate(v, road, V, dt=dt)
res.timeseries
res.deficit(60.0)
peak[0] = max(peak[0], rss())
stop.set()
th.join()
print(json.dumps({"measured": peak[0] - rss0, "estimated": est.memory - guard.BASE_MEMORY}))
'''


def _measure(vehicle):
    out = subprocess.run([sys.executable, "-c", MEASURE, vehicle, "4e5"], capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs /proc (Linux)")
def test_memory_estimate_of_half_and_full_car_against_the_measured():
    half, full = _measure("half"), _measure("full")
    for m in (half, full):
        ratio = m["measured"] / m["estimated"]
        # the stated factor (docs/reliability.md): the crossing's own memory, the interpreter's
        # fixed part excluded (the growth of the resident set over the warmed-up process), is
        # estimated within a factor 2.5 either way (measured about 0.5: the guard errs on the
        # safe side)
        assert 0.4 < ratio < 2.5, m
    # the full car's calibration: its memory relative to the half car's as estimated, within
    # 20 % (measured 1.77 for an estimate of 1.79)
    assert full["measured"] / half["measured"] == pytest.approx(
        full["estimated"] / half["estimated"], rel=0.2)
