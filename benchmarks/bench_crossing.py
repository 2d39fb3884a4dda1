"""Time of one crossing (SPEC 2-6): simulate() with its results against a bare compiled
Newmark loop, the generic Newmark kernel against the 0.1.0 half-car kernel, and against
scipy's solve_ivp.

The target of issue 12: one 200 m crossing with results (lift-offs, D(%) of the obstacle, the
forces) through ``bumpsim.simulate()`` in at most 2 times the bare compiled loop of
``benchmarks/_bare_newmark.py`` (the same equations, scheme, step and road, tyres always in
contact, nothing kept but the contact forces), both run in this process, interleaved; the
kernel alone (``integrate``, the grid and the static equilibrium given) is timed beside them
to show what the rest of simulate() costs.

The generic kernel (any MechanicalSystem) replaced the 4-DOF half-car kernel of 0.1.0, which is
kept verbatim in ``benchmarks/_baseline_newmark.py`` as the baseline: both run the same crossing
in this process, their results are checked equal, and the ratio new / old is printed (the
acceptance limit is 1.10).

The case of the core issue: the passenger car at 60 km/h over the paper's 200 m road
(very-good-principal roughness, seed 1, trapezoid at 100 m), dt = 1e-4 s (about 120 000 steps),
results included (contact forces, lift-off intervals, D(%)). The baseline is an independent
solve_ivp implementation of the same model (tests/reference_ivp.py: DOP853 with events for
lift-off and re-contact, integration boundaries at the road's kinks) at a tolerance whose force
error is of the same order as Newmark's at dt = 1e-4 s; both run in this process, and the
ratio is what to read (the absolute times depend on the machine).

Run: python benchmarks/bench_crossing.py [--repeat N] [--no-ivp] [--bare-only]
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import bumpsim  # noqa: E402
import _baseline_newmark  # noqa: E402
from _bare_newmark import bare_crossing  # noqa: E402
from bumpsim._checks import RegularGrid  # noqa: E402
from bumpsim.integrators.newmark import integrate  # noqa: E402
from bumpsim.simulate import CrossingResult, static_equilibrium  # noqa: E402
from bumpsim.road import default_road  # noqa: E402
from bumpsim.vehicles import SYMBOLS  # noqa: E402
from reference_ivp import reference_solution  # noqa: E402


def crossing(vehicle, road, speed):
    r = bumpsim.simulate(vehicle, road, speed)
    r.liftoffs
    r.deficit(100.0)
    r.forces
    return r


def kernel_only(vehicle, road, speed, dt=1e-4):
    """The Newmark kernel alone on the crossing's grid (what simulate() cannot avoid)."""
    sys_ = vehicle.system()
    x0 = road.start + sys_.wheelbase
    grid = RegularGrid((road.end - x0) / speed, dt)
    q0 = static_equilibrium(sys_, (road, road), x0)
    return integrate(sys_, [(road.x, road.z)] * 2, speed, grid, x0, q0, dt=dt)


def against_bare(vehicle, road, speed, repeat):
    """Minimum times [s] of simulate() with results, of the kernel alone and of the bare loop,
    interleaved so that the machine's load affects the three alike."""
    for f in (crossing, kernel_only):
        f(vehicle, road, speed)
    bare_crossing(vehicle, road, speed, 1e-4)
    times = {"simulate": [], "kernel": [], "bare": []}
    cpu = {k: [] for k in times}
    for _ in range(repeat):
        for key, f in (("bare", lambda: bare_crossing(vehicle, road, speed, 1e-4)),
                       ("kernel", lambda: kernel_only(vehicle, road, speed)),
                       ("simulate", lambda: crossing(vehicle, road, speed))):
            t0 = time.perf_counter()
            c0 = time.process_time()
            f()
            cpu[key].append(time.process_time() - c0)
            times[key].append(time.perf_counter() - t0)
    return ({k: min(v) for k, v in times.items()}, {k: np.median(v) for k, v in times.items()},
            {k: min(v) for k, v in cpu.items()})


def crossing_old(vehicle, road, speed, dt=1e-4):
    """The same crossing with the 0.1.0 kernel (same grid, start and result code)."""
    L = vehicle.wheelbase
    x0 = road.start + L
    t_end = (road.end - x0) / speed
    t_grid = bumpsim._checks.time_grid(t_end, dt)
    q0 = static_equilibrium(vehicle.system(), (road, road), x0)
    raw = _baseline_newmark.integrate(vehicle, [(road.x, road.z)] * 2, speed, t_grid, x0, q0,
                                      dt=dt)
    r = CrossingResult(vehicle, road, speed, dt, 1e-3, 0.25, 0.5, x0, t_end, raw)
    r.liftoffs
    r.deficit(100.0)
    return r


def best_of(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = f()
        times.append(time.perf_counter() - t0)
    return r, times


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--ivp-rtol", type=float, default=1e-7)
    ap.add_argument("--no-ivp", action="store_true",
                    help="skip the solve_ivp comparison (about two minutes)")
    ap.add_argument("--bare-only", action="store_true",
                    help="only simulate() against the bare compiled loop")
    args = ap.parse_args(argv)
    vehicle = bumpsim.vehicle_preset("passenger-car")
    road = default_road()
    V = 60 / 3.6
    best, median, cpu = against_bare(vehicle, road, V, args.repeat)
    print(f"bare compiled Newmark loop: min {best['bare'] * 1e3:.2f} ms; kernel alone "
          f"{best['kernel'] * 1e3:.2f} ms; simulate() with liftoffs, deficit(100), forces "
          f"{best['simulate'] * 1e3:.2f} ms")
    print(f"ratio simulate() / bare loop (min): {best['simulate'] / best['bare']:.2f}  "
          f"(median {median['simulate'] / median['bare']:.2f}; target <= 2); kernel alone / "
          f"bare loop: {best['kernel'] / best['bare']:.2f}")
    print(f"in CPU time of this process (less sensitive to a loaded machine): simulate() / "
          f"bare loop {cpu['simulate'] / cpu['bare']:.2f}, kernel alone / bare loop "
          f"{cpu['kernel'] / cpu['bare']:.2f}")
    if args.bare_only:
        return 0
    r = crossing(vehicle, road, V)          # compiles (or loads the cached kernel)
    r_old = crossing_old(vehicle, road, V)
    # interleave the two so that machine load affects both alike
    times, times_old = [], []
    for _ in range(args.repeat):
        r, t = best_of(lambda: crossing(vehicle, road, V), 1)
        r_old, t_old = best_of(lambda: crossing_old(vehicle, road, V), 1)
        times += t
        times_old += t_old
    t_nm = min(times)
    t_old = min(times_old)
    same = (r.t.shape == r_old.t.shape
            and np.abs(r.forces - r_old.forces).max() <= 1e-9 * max(vehicle.static_loads))
    print(f"0.1.0 half-car kernel: min {t_old * 1e3:.2f} ms, median "
          f"{np.median(times_old) * 1e3:.2f} ms per crossing, results included")
    print(f"generic kernel:        min {t_nm * 1e3:.2f} ms, median "
          f"{np.median(times) * 1e3:.2f} ms")
    print(f"ratio generic / 0.1.0 (min): {t_nm / t_old:.3f}  (median: "
          f"{np.median(times) / np.median(times_old):.3f}); same results: {same}")
    n_steps = int(np.count_nonzero(~r.is_switch)) - 1
    print(f"bumpsim Newmark, dt = 1e-4 s: {n_steps} steps, {len(r.liftoffs)} lift-offs")
    print(f"  per crossing, results included: min {t_nm * 1e3:.2f} ms, "
          f"median {np.median(times) * 1e3:.2f} ms ({t_nm / n_steps * 1e9:.0f} ns per step)")
    if args.no_ivp:
        return 0
    t0 = time.perf_counter()
    ref = reference_solution({k: getattr(vehicle, k) for k in SYMBOLS}, road.x, road.z, V,
                             rtol=args.ivp_rtol, atol=1e-10)
    t_ivp = time.perf_counter() - t0
    grid = np.arange(0.0, r.t_end, 1e-3)
    diff = np.abs(ref["forces"](grid) - r.sample(grid)["force"]).max(axis=0)
    diff /= np.array(vehicle.static_loads)
    print(f"scipy solve_ivp (DOP853, rtol {args.ivp_rtol:g}, events): {t_ivp:.2f} s")
    print(f"  force difference between the two: front {100 * diff[0]:.4f} %, rear "
          f"{100 * diff[1]:.4f} % of the static load")
    print(f"ratio solve_ivp / bumpsim: {t_ivp / t_nm:.0f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
