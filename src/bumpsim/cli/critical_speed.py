"""``bumpsim critical-speed``: lowest speed at which a criterion reaches a probability."""
from __future__ import annotations

import json

from ..errors import InputError

from .simulate import positive_float

HELP = ("lowest speed at which field 3 or lift-off occurs with probability >= P; with --fleet, "
        "the posted limit keeping the traffic's share under a target")


def register(sub):
    p = sub.add_parser(
        "critical-speed", help=HELP, description=(
            "Find the lowest speed [km/h] at which the criterion (field3: some 40 cm segment "
            "after the bump with D > 60 %; liftoff: a tyre leaves the road) occurs on at least "
            "a fraction P of N road realisations, the same roads at every speed. An upward scan "
            "finds a bracket, bisection narrows it to --tolerance. Speeds in km/h, lengths in m."))
    p.add_argument("--vehicle", default=None, metavar="NAME|FILE.toml",
                   help="preset (passenger-car, heavy-truck) or a TOML file of Table 1 symbols "
                        "(required unless --fleet)")
    from ..road.obstacles import obstacle_names
    p.add_argument("--obstacle", default="paper", metavar="NAME",
                   help="obstacle preset or shape (default paper: 1.20 m / 0.40 m / 7 cm "
                        f"trapezoid): {', '.join(obstacle_names())}")
    p.add_argument("--obstacle-at", type=float, default=100.0, metavar="X",
                   help="start x_b of the obstacle [m] (default 100)")
    p.add_argument("--height", type=positive_float("m"), default=None, metavar="M",
                   help="obstacle height [m] (default: the preset's)")
    p.add_argument("--obstacle-length", type=positive_float("m"), default=None, metavar="M",
                   help="obstacle length along the road [m] (default: the preset's)")
    p.add_argument("--roughness", default="very-good-principal", metavar="LEVEL",
                   help="ISO 8608 class A..H, very-good-principal, average-principal or none "
                        "(default very-good-principal)")
    p.add_argument("--realisations", type=int, default=20, metavar="N",
                   help="road realisations (default 20; 1 for roughness none)")
    p.add_argument("--seed", type=int, default=1, metavar="S", help="study seed (default 1)")
    p.add_argument("--criterion", default=None, choices=["field3", "liftoff"],
                   help="field3: some 40 cm segment after the obstacle start with D > 60 %%; "
                        "liftoff: a tyre leaves the road (required unless --fleet, then "
                        "default field3)")
    p.add_argument("--axle", default="any", choices=["any", "front", "rear"],
                   help="axle that must meet the criterion (default any)")
    p.add_argument("--probability", type=positive_float("-"), default=0.05, metavar="P",
                   help="target probability, 0 < P <= 1 (default 0.05)")
    p.add_argument("--min-speed", type=positive_float("km/h"), default=10.0, metavar="KMH",
                   help="lowest speed searched [km/h] (default 10)")
    p.add_argument("--max-speed", type=positive_float("km/h"), default=120.0, metavar="KMH",
                   help="highest speed searched [km/h] (default 120)")
    p.add_argument("--tolerance", type=positive_float("km/h"), default=0.5, metavar="KMH",
                   help="width of the final bracket [km/h] (default 0.5)")
    p.add_argument("--scan-step", type=positive_float("km/h"), default=10.0, metavar="KMH",
                   help="step of the upward scan that finds the bracket [km/h] (default 10)")
    p.add_argument("--dt", type=positive_float("s"), default=1e-3, metavar="S",
                   help="integration step [s] (default 1e-3, as studies; newmark only)")
    p.add_argument("--method", default="newmark", choices=["newmark", "exact"],
                   help="integrator of the crossings, as a study's method: newmark at --dt "
                        "(default) or exact, the metrics-only exact path (--dt unused)")
    p.add_argument("--length", type=positive_float("m"), default=200.0, metavar="M",
                   help="road length [m] (default 200)")
    p.add_argument("--dx", type=positive_float("m"), default=0.05, metavar="M",
                   help="roughness sample spacing [m] (default 0.05)")
    p.add_argument("--segment-length", type=positive_float("m"), default=0.40, metavar="M",
                   help="D(%%) segment length dL [m] (default 0.40)")
    p.add_argument("--covered-length", type=positive_float("m"), default=None, metavar="M",
                   help="road assessed by D(%%) after the obstacle start [m], rounded up to "
                        "whole segments (default: the paper's 6.0, or the obstacle's length + "
                        "4.8 for obstacles longer than 1.20 m)")
    p.add_argument("--force", action="store_true",
                   help="run even when the resource guard's estimate exceeds its limits")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    p.add_argument("--no-progress", action="store_true",
                   help="no line on stderr per speed (or limit) evaluated")
    from .critical_fleet import add_fleet_options
    add_fleet_options(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    import sys

    from .. import guard
    from ..studies import critical_speed
    from .critical_fleet import check_search

    if args.fleet is not None:
        from .critical_fleet import run_fleet
        return run_fleet(args)
    for name in ("vehicle", "criterion"):
        if getattr(args, name) is None:
            raise InputError(f"--{name} is required (or --fleet STUDY.toml for a fleet)")

    def on_start(study):
        if study.method == "exact":     # pieces do not depend on the speed
            est = guard.search_estimate(study, min_kmh=args.min_speed,
                                        max_kmh=args.max_speed, scan_step_kmh=args.scan_step,
                                        tolerance_kmh=args.tolerance)
        else:
            est = guard.critical_speed_estimate(
                length=study.road_length, wheelbase=study.vehicles[0].wheelbase,
                min_speed_kmh=args.min_speed, max_speed_kmh=args.max_speed,
                scan_step_kmh=args.scan_step, tolerance_kmh=args.tolerance,
                realisations=study.n_realisations(study.roughness[0]), dt=study.dt,
                dx=args.dx, segment_length=args.segment_length,
                covered_length=guard._study_covered_length(study))
        check_search(est, args.force)

    def on_evaluation(e):
        if not args.no_progress:
            print(f"bumpsim critical-speed: {e['speed_kmh']:g} km/h: criterion met on "
                  f"{e['k']} of {e['n']} road(s): {'met' if e['met'] else 'not met'}",
                  file=sys.stderr, flush=True)

    options = {k: v for k, v in (("height", args.height), ("length", args.obstacle_length))
               if v is not None}
    res = critical_speed(
        args.vehicle, args.obstacle, criterion=args.criterion, probability=args.probability,
        roughness=args.roughness, realisations=args.realisations, seed=args.seed,
        min_speed_kmh=args.min_speed, max_speed_kmh=args.max_speed,
        tolerance_kmh=args.tolerance, scan_step_kmh=args.scan_step, axle=args.axle,
        dt=args.dt, road_length=args.length, dx=args.dx, obstacle_at=args.obstacle_at,
        obstacle_options=options, segment_length=args.segment_length,
        covered_length=args.covered_length, method=args.method, on_start=on_start,
        on_evaluation=on_evaluation)
    if args.json:
        print(json.dumps(res.to_dict(), indent=1))
        return 0
    lo, hi = res.bracket_kmh
    what = (f"P({args.criterion}, {args.axle} axle) >= {args.probability:g} over "
            f"{res.realisations} realisation(s) of {args.roughness}")
    if res.speed_kmh is None:
        print(f"not reached up to {args.max_speed:g} km/h: {what} (not met at "
              f"{lo:g} km/h); {res.n_crossings} crossings")
    elif lo is None:
        print(f"critical speed <= {hi:g} km/h (met already at the minimum speed): {what}; "
              f"{res.n_crossings} crossings")
    else:
        print(f"critical speed {hi:.2f} km/h, bracket [{lo:.2f}, {hi:.2f}] km/h: {what}; "
              f"{res.n_crossings} crossings")
    return 0
