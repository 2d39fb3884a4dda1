"""Server-side cost of one explorer update (:func:`bumpsim.explorer.app.run_case`: road,
crossing, D(%) windows and tables, the comfort shown), as a ratio to a baseline measured in the
same run: ``bumpsim.simulate`` of the same crossing on the same road (the integration alone).

Half car and full car, on the road lengths the page offers (60, 100, 150 m; the obstacle at
25 m, dt = 1e-4 s). The target of an update is about 0.3 s from a change to the new view; the
page's own drawing (a few tens of milliseconds on the server, then the browser) comes on top of
these figures, which ``tests/test_explore_browser.py`` prints (run it with ``-s``).

Times are the best of ``--repeat`` runs (default 3). Run: ``python benchmarks/bench_explore.py``
"""
import argparse
import time


def best(func, repeat):
    out = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        func()
        out = min(out, time.perf_counter() - t0)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)

    import bumpsim
    from bumpsim.explorer.app import ROAD_LENGTHS, ExploreCase, is_full_car, run_case
    from bumpsim.io import load_vehicle

    cases = [("passenger-car", "it-50", 0.0), ("passenger-car-full", "cushion", 0.5)]
    print(f"{'vehicle':20s} {'road':>6s} {'simulate':>10s} {'update':>10s} {'ratio':>7s}")
    for vehicle, obstacle, offset in cases:
        for length in ROAD_LENGTHS:
            case = ExploreCase(vehicle=vehicle, obstacle=obstacle, speed_kmh=30.0,
                               road_length=length, lateral_offset=offset)
            run_case(case)                                   # compile, warm the caches
            car = load_vehicle(vehicle)
            full = is_full_car(car)
            road = case.profile(two_track=full)
            extra = {"lateral_offset": offset} if full else {}
            base = best(lambda: bumpsim.simulate(car, road, case.speed_kmh / 3.6, dt=case.dt,
                                                 **extra), args.repeat)
            upd = best(lambda: run_case(case), args.repeat)
            print(f"{vehicle:20s} {length:5.0f}m {base * 1e3:8.0f}ms {upd * 1e3:8.0f}ms "
                  f"{upd / base:6.2f}x  (target about 300 ms: "
                  f"{'met' if upd < 0.3 else 'NOT met'} on the server)")


if __name__ == "__main__":
    main()
