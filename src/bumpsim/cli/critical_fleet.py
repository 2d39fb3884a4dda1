"""``bumpsim critical-speed --fleet STUDY.toml``: the posted speed limit at which the traffic's
share of field-3 (or lift-off) crossings stays under a target."""
from __future__ import annotations

import json
import sys

from .simulate import positive_float


_MODEL_WORDS = {"shift": "shifted by the limit's change from",
                "scale": "scaled by the limit's ratio to"}


def _workers(text):
    from .study import _workers as w
    return w(text)


def add_fleet_options(p):
    """The fleet options of ``critical-speed``."""
    g = p.add_argument_group(
        "fleet (a study file with [[fleet]]; docs/studies.md)",
        "The highest posted limit at which the share of the traffic meeting the criterion stays "
        "at or under --target. The study's speed distributions hold at --posted-limit; under "
        "another limit L they shift by L - posted (--speed-model shift: v85 = L + margin, "
        "spread fixed) or scale by L / posted. The same sampled crossings are run at every "
        "limit; a limit is acceptable when the upper end of the share's 95 % interval is at "
        "most the target (--decision upper) or the estimate is (--decision estimate). "
        "--min-speed, --max-speed, --tolerance and --scan-step bound the limits searched.")
    g.add_argument("--fleet", default=None, metavar="STUDY.toml",
                   help="fleet study file (one roughness level, one obstacle)")
    g.add_argument("--target", type=positive_float("-"), default=0.01, metavar="P",
                   help="largest acceptable share of crossings, 0 < P < 1 (default 0.01)")
    g.add_argument("--posted-limit", type=positive_float("km/h"), default=None, metavar="KMH",
                   help="limit under which the study's speeds hold [km/h] (default: "
                        "traffic.speed_limit_kmh of the study)")
    g.add_argument("--speed-model", default="shift", choices=["shift", "scale"],
                   help="how the speeds follow the limit (default shift)")
    g.add_argument("--decision", default="upper", choices=["upper", "estimate"],
                   help="compare the interval's upper end (default) or the estimate")
    g.add_argument("--workers", type=_workers, default=1, metavar="N",
                   help="local worker processes (default 1)")
    g.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on this Dask scheduler")


def check_search(est, force):
    """Refuse a speed search beyond the resource guard's limits (unless ``force``); say its
    estimate on stderr when it may take more than a few seconds."""
    from .. import guard
    guard.check(est, force=force)
    if est.seconds > guard.SHOW_ESTIMATE_SECONDS:
        print(f"bumpsim critical-speed: {est.describe()} (at most)", file=sys.stderr)


def run_fleet(args) -> int:
    from .. import guard
    from ..studies import load_study
    from ..studies.critical_fleet import fleet_speed_limit

    study = load_study(args.fleet)
    crit = args.criterion or "field3"

    def on_start(slowest):
        est = guard.search_estimate(
            slowest, min_kmh=args.min_speed, max_kmh=args.max_speed,
            scan_step_kmh=args.scan_step, tolerance_kmh=args.tolerance,
            workers=1 if args.scheduler else args.workers)
        est.what = f"{args.fleet}: critical-speed --fleet"
        check_search(est, args.force)

    def on_evaluation(e):
        if not args.no_progress:
            print(f"bumpsim critical-speed: limit {e['limit_kmh']:g} km/h: {100 * e['p']:.2f} % "
                  f"[{100 * e['p_low']:.2f}, {100 * e['p_high']:.2f}] of the crossings: "
                  f"{'acceptable' if e['ok'] else 'not acceptable'}", file=sys.stderr,
                  flush=True)

    res = fleet_speed_limit(study, target=args.target, criterion=crit,
                            posted_kmh=args.posted_limit, model=args.speed_model,
                            decision=args.decision, min_limit_kmh=args.min_speed,
                            max_limit_kmh=args.max_speed, tolerance_kmh=args.tolerance,
                            scan_step_kmh=args.scan_step, workers=args.workers,
                            scheduler=args.scheduler, on_start=on_start,
                            on_evaluation=on_evaluation)
    if args.json:
        print(json.dumps(res.to_dict(), indent=1))
        return 0
    what = (f"share of {crit} crossings "
            f"{'(upper 95 % bound)' if res.decision == 'upper' else '(estimate)'} <= "
            f"{res.target:g}, speeds {_MODEL_WORDS[res.model]} the {res.posted_kmh:g} km/h "
            f"limit; "
            f"{res.crossings_per_limit} crossings per limit, {res.n_crossings} in all")
    lo, hi = res.bracket_kmh
    at = {e["limit_kmh"]: e for e in res.evaluations}
    if res.limit_kmh is None:
        e = at[hi]
        print(f"no acceptable limit down to {hi:g} km/h: {what} (there: {100 * e['p']:.2f} % "
              f"[{100 * e['p_low']:.2f}, {100 * e['p_high']:.2f}])")
    elif hi is None:
        print(f"acceptable up to the maximum {lo:g} km/h searched: {what}")
    else:
        e = at[lo]
        v85 = ", ".join(f"{k} {v:.1f}" for k, v in e["v85_kmh"].items())
        print(f"critical speed limit {lo:.1f} km/h, bracket [{lo:.1f}, {hi:.1f}] km/h: {what}. "
              f"At {lo:.1f} km/h: {100 * e['p']:.2f} % [{100 * e['p_low']:.2f}, "
              f"{100 * e['p_high']:.2f}] of the crossings, v85 {v85} km/h")
    sys.stdout.flush()
    return 0
