"""``bumpsim simulate``: one crossing, results written into a folder (SPEC 8)."""
from __future__ import annotations

import argparse
import math
import sys

from ..errors import InputError
from .report import add_report_option, maybe_report

HELP = ("simulate one crossing and write timeseries.csv, deficit.csv, liftoffs.csv, "
        "summary.json and figures")


def positive_float(unit):
    """argparse type: a finite number > 0 (its unit named in the error)."""
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"must be finite and > 0 [{unit}], got {text!r}")
        return v
    return parse


def finite_float(unit):
    """argparse type: a finite number (its unit named in the error)."""
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be finite [{unit}], got {text!r}")
        return v
    return parse


def obstacle_start(text):
    """argparse type of ``--obstacle-start``: ``X[,LENGTH][:LABEL]`` ->
    ``(x [m], length [m] or None, label or None)``."""
    head, colon, label = text.partition(":")
    value, comma, length = head.partition(",")
    out = []
    for what, item in (("position", value), ("length", length if comma else None)):
        if item is None:
            out.append(None)
            continue
        try:
            v = float(item)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a {what} [m]: {item!r} (use X, X,LENGTH "
                                             f"or X,LENGTH:LABEL)") from None
        if not math.isfinite(v) or (what == "length" and v <= 0):
            raise argparse.ArgumentTypeError(f"the {what} must be finite"
                                             f"{' and > 0' if what == 'length' else ''} [m], "
                                             f"got {item!r}")
        out.append(v)
    if colon and not label.strip():
        raise argparse.ArgumentTypeError(f"empty label in {text!r}")
    return out[0], out[1], (label.strip() or None)


def register(sub):
    p = sub.add_parser(
        "simulate", help=HELP, description=(
            "Simulate one crossing of a road by a half car at constant speed and write "
            "DIR/timeseries.csv, DIR/summary.json and PNG plots. Speed in km/h; everything else "
            "in SI units (m, s, N). With no --profile the road is built from the road options "
            "(default: the paper's road, 200 m of very-good-principal roughness, seed 1, with the "
            "paper's trapezoid at x = 100 m)."))
    p.add_argument("--vehicle", required=True, metavar="NAME|FILE.toml",
                   help="preset (passenger-car, heavy-truck, passenger-car-full, "
                        "heavy-truck-full) or a TOML file (half car: Table 1 symbols; full "
                        "car: model = \"full-car\" and the SPEC-vehicles V1 keys)")
    p.add_argument("--speed", type=positive_float("km/h"), metavar="KMH",
                   help="constant forward speed [km/h], > 0 (or a speed profile, below)")
    sp = p.add_argument_group(
        "speed profile (instead of --speed, SPEC-vehicles V4)",
        "a speed-profile CSV x_m,speed_kmh of the front axle, or the driver model: approach "
        "speed, braking at --decel to reach --bump-speed at the first obstacle, that speed "
        "until the rear axle has left it, then --accel back to the approach speed")
    sp.add_argument("--speed-profile", metavar="FILE.csv",
                    help="front-axle speed v(x): CSV x_m,speed_kmh, piecewise linear in x")
    sp.add_argument("--approach-speed", type=positive_float("km/h"), metavar="KMH",
                    help="driver model: approach (and exit) speed [km/h]")
    sp.add_argument("--bump-speed", type=positive_float("km/h"), metavar="KMH",
                    help="driver model: speed over the obstacle [km/h]")
    sp.add_argument("--decel", type=positive_float("m/s^2"), metavar="M_S2",
                    help="driver model: braking deceleration [m/s^2], > 0")
    sp.add_argument("--accel", type=positive_float("m/s^2"), metavar="M_S2",
                    help="driver model: acceleration after the obstacle [m/s^2], > 0")
    p.add_argument("--lateral-offset", type=finite_float("m"), default=0.0, metavar="M",
                   help="lateral position of the vehicle's centre line [m], positive to the "
                        "left (default 0, the lane centre line): a full car's left wheels run "
                        "on y = M + T/2, its right wheels on y = M - T/2")
    p.add_argument("--profile", metavar="ROAD.csv|ROAD.erd|ROAD.crg",
                   help="road profile file (CSV x_m,z_m or x_m,z_left_m,z_right_m, ERD, or "
                        "OpenCRG along --v); piecewise linear between samples")
    p.add_argument("--channel", type=int, default=1, metavar="N",
                   help="ERD channel of --profile (default 1)")
    p.add_argument("--obstacle-start", type=obstacle_start, action="append", default=None,
                   metavar="X[,LENGTH][:LABEL]",
                   help="first section x_b of an obstacle [m] whose D(%%) is assessed, "
                        "optionally with its length [m] (it sets the D(%%) window of obstacles "
                        "longer than 1.20 m) and a label: 100, 100,3.7 or 100,3.7:north-hump; "
                        "repeat for several obstacles. Default: the obstacles of the generated "
                        "road; without any, D(%%) is not computed and the summary says why")
    p.add_argument("--dt", type=positive_float("s"), default=1e-4, metavar="S",
                   help="integration step [s] (default 1e-4)")
    p.add_argument("--output-dt", type=positive_float("s"), default=1e-3, metavar="S",
                   help="spacing of timeseries.csv [s] (default 1e-3); switch instants are added")
    from ..integrators import INTEGRATORS
    p.add_argument("--integrator", default="newmark", choices=sorted(INTEGRATORS),
                   help="time integrator (default newmark; exact: the matrix-exponential "
                        "solution of the piecewise-linear system, slower, for reference)")
    p.add_argument("--beta", type=positive_float("-"), default=0.25,
                   help="Newmark beta (default 1/4)")
    p.add_argument("--gamma", type=positive_float("-"), default=0.5,
                   help="Newmark gamma (default 1/2)")
    p.add_argument("--segment-length", type=positive_float("m"), default=0.40, metavar="M",
                   help="D(%%) segment length dL [m] (default 0.40)")
    p.add_argument("--covered-length", type=positive_float("m"), default=None, metavar="M",
                   help="road covered by the D(%%) segments after x_b [m], rounded up to whole "
                        "segments (default: the paper's 6.0, or the obstacle's length + 4.8 "
                        "for obstacles longer than 1.20 m)")
    p.add_argument("--window", type=float, nargs=2, default=None, metavar=("X0", "X1"),
                   help="span of each obstacle's detail figure, from X0 to X1 metres relative "
                        "to the obstacle start (default: 5 m before x_b to 5 m past the D(%%) "
                        "window)")
    p.add_argument("--thresholds", type=float, nargs=2, default=(20.0, 60.0), metavar=("T1", "T2"),
                   help="risk-field limits of D [%%] (default 20 60)")
    _add_contact_option(p)
    try:
        from .profile import add_road_options
    except ImportError:  # the road options come with the road library
        add_road_options = None
    if add_road_options is not None:
        add_road_options(p)
        from .profile import add_profile_reading_options
        add_profile_reading_options(p)
    p.add_argument("--find-obstacles", action="store_true",
                   help="find the speed bumps and humps of the road against its roughness and "
                        "assess each (added to any --obstacle-start)")
    from ._crg import add_crg_options
    add_crg_options(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--no-plots", action="store_true", help="do not draw the PNG figures")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress line on stderr (shown for runs longer than 2 s)")
    p.add_argument("--force", action="store_true",
                   help="run even when the resource guard's estimate exceeds its limits")
    add_report_option(p)
    p.set_defaults(func=run)
    return p


def _add_contact_option(p):
    try:
        from ..enveloping import CONTACT_MODELS
    except ImportError:
        return
    p.add_argument("--contact", default="point", choices=sorted(CONTACT_MODELS),
                   help="tyre contact model (default point, the paper's)")


def build_road(args, two_track=None):
    """The profile of a command: ``--profile`` if given, else the road options.

    ``two_track=True`` makes a generated road with its own left and right roughness (a full
    car, SPEC-vehicles V2); default from the options (``--two-track`` ...).
    """
    if args.profile:
        from ..io import read_profile
        from ._crg import check_v
        from .profile import reading_options
        opts = reading_options(args)
        if str(args.profile).lower().endswith(".crg"):
            opts.update(v=check_v(args.v), crg_repair=args.crg_repair)
        return read_profile(args.profile, channel=args.channel, **opts)
    from .profile import road_from_args
    return road_from_args(args, two_track=two_track)


DRIVER_OPTIONS = {"approach_speed": "--approach-speed", "bump_speed": "--bump-speed",
                  "decel": "--decel", "accel": "--accel"}


def speed_from_args(args, vehicle, profile):
    """``(speed, label, slowest [m/s])``: the constant ``--speed`` [m/s], or the
    :class:`bumpsim.SpeedProfile` of ``--speed-profile`` or of the driver model.

    The driver model brakes for the first obstacle: that of the road options (its start and
    length on the lane centre line), or for a profile file the first ``--obstacle-start`` and
    ``--obstacle-length`` (default 1.20 m, SPEC-vehicles V4).
    """
    given = {k: getattr(args, k, None) for k in DRIVER_OPTIONS}
    n_driver = sum(v is not None for v in given.values())
    kinds = [args.speed is not None, bool(getattr(args, "speed_profile", None)), n_driver > 0]
    if sum(kinds) == 0:
        raise InputError("a speed is required: --speed KMH, --speed-profile FILE.csv, or the "
                         "driver model --approach-speed --bump-speed --decel --accel")
    if sum(kinds) > 1:
        raise InputError("give one speed: --speed, --speed-profile or the driver model "
                         "(--approach-speed --bump-speed --decel --accel), not several")
    if args.speed is not None:
        return args.speed / 3.6, f"--speed {args.speed:g} km/h", args.speed / 3.6
    from ..speedprofile import SpeedProfile
    if args.speed_profile:
        prof = SpeedProfile.from_csv(args.speed_profile)
    else:
        missing = [flag for k, flag in DRIVER_OPTIONS.items() if given[k] is None]
        if missing:
            raise InputError(f"the driver model needs --approach-speed, --bump-speed, --decel "
                             f"and --accel (missing {', '.join(missing)})")
        x_b, length = _braking_obstacle(args, profile)
        prof = SpeedProfile.driver(args.approach_speed, args.bump_speed, args.decel,
                                   args.accel, x_b, length,
                                   wheelbase=vehicle.system().wheelbase)
    return prof, prof.name, float(prof.v.min())


def _braking_obstacle(args, profile):
    """Start and length [m] of the obstacle the driver model brakes for."""
    if args.profile:
        if not args.obstacle_start:
            raise InputError("the driver model with --profile needs --obstacle-start X (and "
                             "optionally --obstacle-length, default 1.20 m)")
        length = 1.20
        for grp in getattr(args, "obstacle_groups", None) or []:
            if "length" in grp:
                length = float(grp["length"])
                break
        if not (math.isfinite(length) and length > 0):
            raise InputError(f"--obstacle-length must be finite and > 0 [m], got {length!r}")
        return args.obstacle_start[0][0], length
    starts = list(getattr(profile, "obstacle_starts", []) or [])
    if not starts:
        raise InputError("the driver model needs an obstacle to brake for (the road has none)")
    return starts[0], list(profile.obstacle_lengths)[0]


def _two_sided(vehicle) -> bool:
    """Whether the vehicle has wheels on the left and the right (a full car)."""
    system = getattr(vehicle, "system", None)
    if not callable(system):
        return False
    return any(t.side != "centre" for t in system().tyres)


def run(args) -> int:
    from ..io import load_vehicle
    from ..io.files import prepare_folder
    from ..output import crossing_windows
    from ..simulate import check_inputs
    from ..vehicle_modes import vehicle_warnings

    vehicle = load_vehicle(args.vehicle)
    profile = build_road(args, two_track=True if _two_sided(vehicle) else None)
    speed, speed_label, slowest = speed_from_args(args, vehicle, profile)
    t1, t2 = args.thresholds
    if not (math.isfinite(t1) and math.isfinite(t2) and 0 <= t1 <= t2 <= 100):
        raise InputError(f"--thresholds must satisfy 0 <= T1 <= T2 <= 100 [%], got {t1} {t2}")
    if args.window is not None:
        x0, x1 = args.window
        if not (math.isfinite(x0) and math.isfinite(x1) and x1 > x0):
            raise InputError(f"--window X0 X1 must be finite with X1 > X0 [m], got {x0:g} "
                             f"{x1:g}")
    contact = getattr(args, "contact", "point")
    check_inputs(vehicle, profile, speed, args.dt, args.output_dt, args.beta, args.gamma)
    if _two_sided(vehicle):   # every wheel's road is checked before anything is written
        vehicle.tyre_roads(profile, contact=contact, lateral_offset=args.lateral_offset)
    given = args.obstacle_start or []
    if getattr(args, "find_obstacles", False):
        from ._crg import found_starts
        given = list(given) + found_starts(profile)
    windows = crossing_windows(
        vehicle, profile, [g[0] for g in given] if given else None,
        [g[2] for g in given] if given else None, covered_length=args.covered_length,
        segment_length=args.segment_length, lengths=[g[1] for g in given] if given else None)
    warnings = vehicle_warnings(vehicle)
    from .. import guard
    from .._checks import step_advice
    covered = max((w.covered_length for w in windows), default=args.covered_length or 6.0)
    n_seg = min(covered, profile.length) / args.segment_length
    from ..output.crossing import STREAM_STEPS
    steps = guard.crossing_steps(profile.length - vehicle.wheelbase, slowest, args.dt)
    streamed = args.integrator == "newmark" and steps > STREAM_STEPS
    est = guard.crossing_estimate(
        profile.length - vehicle.wheelbase, slowest, args.dt, args.output_dt,
        plots=not args.no_plots, samples=len(profile) * getattr(profile, "tracks", 1),
        segments=2 * n_seg * max(len(windows), 1), streamed=streamed, windows=len(windows),
        why=[f"{speed_label} over {profile.length:g} m with --dt {args.dt:g} s "
             f"and --output-dt {args.output_dt:g} s"]
        + ([f"--covered-length / --segment-length = {n_seg:.3g} D(%) segments per axle"]
           if n_seg > 1e5 else []))
    guard.check(est, force=args.force)
    if (advice := step_advice(vehicle, args.dt)) is not None:
        warnings = [*warnings, f"{advice} (--dt)"]
    prepare_folder(args.out)
    for w in warnings:
        print(f"bumpsim: warning: {w}", file=sys.stderr)
    if not windows:
        print("bumpsim: D(%) not computed: no --obstacle-start given and no obstacle in the "
              "profile (give --obstacle-start X, repeatable)", file=sys.stderr)
    print(f"bumpsim: {vehicle.name} at {speed_label} over {profile.length:g} m "
          f"(dt = {args.dt:g} s) ...", file=sys.stderr)
    if est.seconds > guard.SHOW_ESTIMATE_SECONDS:
        print(f"bumpsim: {est.describe()}", file=sys.stderr)
    run_options = dict(dt=args.dt, output_dt=args.output_dt, beta=args.beta, gamma=args.gamma,
                       contact=contact, lateral_offset=args.lateral_offset)
    with _Progress(not args.no_progress) as progress:
        if streamed:    # a long crossing: integrated and written chunk by chunk
            from ..output import simulate_to
            progress.stage("integrating the crossing in chunks, writing timeseries.csv")
            summary = simulate_to(
                args.out, vehicle, profile, speed, windows=windows, plots=not args.no_plots,
                span=args.window, summary_extra={"profile": args.profile or "generated"},
                warnings=warnings, progress=progress.fraction,
                deficit_options={"segment_length": args.segment_length, "thresholds": (t1, t2)},
                **run_options)
        else:
            summary = _in_memory(args, vehicle, profile, speed, windows, warnings, progress,
                                 run_options, t1, t2)
    lo = summary["n_liftoffs"]
    print(f"bumpsim: {sum(lo.values())} lift-off(s) "
          f"({', '.join(f'{k} {v}' for k, v in lo.items())})", file=sys.stderr)
    for w in summary["deficit"]["worst"]:
        print(f"bumpsim: {w['obstacle']}, {w['axle']} axle: max D = {w['max_D_percent']:.1f} % "
              f"(field {w['field']}, segment {w['x_start_m']:g}..{w['x_end_m']:g} m; "
              f"{w['n_field3']} of {w['n_segments']} segments in field 3)", file=sys.stderr)
    print(f"bumpsim: results in {args.out}", file=sys.stderr)
    maybe_report(args, args.out)
    return 0


def _in_memory(args, vehicle, profile, speed, windows, warnings, progress, run_options, t1, t2):
    """The crossing held whole in memory (:func:`bumpsim.simulate`), then its folder."""
    from ..output import write_crossing
    from ..simulate import simulate
    progress.stage("integrating the crossing")
    result = simulate(vehicle, profile, speed, method=args.integrator, **run_options)
    progress.stage("writing tables" + ("" if args.no_plots else " and figures"))
    return write_crossing(
        result, args.out, windows=windows, plots=not args.no_plots, span=args.window,
        summary_extra={"profile": args.profile or "generated"}, warnings=warnings,
        deficit_options={"segment_length": args.segment_length, "thresholds": (t1, t2)})


class _Progress:
    """A progress line on stderr for runs longer than 2 s: the stage and the elapsed time
    (tqdm, refreshed twice a second from a helper thread; nothing is shown for short runs)."""

    STAGES = 2

    def __init__(self, enabled=True):
        self.enabled = enabled
        self.bar = None
        self._stage = 0

    def __enter__(self):
        if self.enabled:
            import threading

            from tqdm import tqdm
            self.bar = tqdm(total=self.STAGES, desc="bumpsim simulate", unit="stage",
                            delay=2.0, file=sys.stderr, dynamic_ncols=True, mininterval=0.5,
                            bar_format="{desc} [{elapsed}]")
            self._done = threading.Event()
            self._thread = threading.Thread(target=self._tick, daemon=True)
            self._thread.start()
        return self

    def _tick(self):
        while not self._done.wait(0.5):
            self.bar.update(0)

    def stage(self, text):
        if self.bar is not None:
            if self._stage:
                self.bar.update(1)
            self._stage += 1
            self._text = (f"bumpsim simulate: {text} (stage {self._stage}/{self.STAGES})")
            self.bar.set_description_str(f"bumpsim simulate: {text} (stage {self._stage}/"
                                         f"{self.STAGES})", refresh=False)

    def fraction(self, done):
        """Show the share of the crossing integrated so far [-] (streamed runs)."""
        if self.bar is not None:
            self.bar.set_description_str(f"{self._text}, {100 * done:.0f} % of the road",
                                         refresh=False)

    def __exit__(self, *exc):
        if self.bar is not None:
            self._done.set()
            self._thread.join()
            self.bar.update(self.STAGES - self.bar.n)
            self.bar.close()
        return False
