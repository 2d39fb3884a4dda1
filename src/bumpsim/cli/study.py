"""``bumpsim study``: run (or resume) a study file into a folder."""
from __future__ import annotations

import argparse
import signal
import sys

from ..errors import InputError
from .report import add_report_option, maybe_report

HELP = "run or resume a study (vehicles x speeds x roughness x obstacles x realisations)"


def _workers(text):
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if n < 1 or n > 4096:
        raise argparse.ArgumentTypeError(f"must be between 1 and 4096, got {n}")
    return n


def _positive_length(text):
    from .simulate import positive_float
    return positive_float("m")(text)


def register(sub):
    p = sub.add_parser(
        "study", help=HELP, description=(
            "Run every combination of a study file (TOML: vehicles, speeds in km/h, roughness "
            "levels, obstacles, realisations, seed; docs/studies.md) and write one row per "
            "crossing and axle (Parquet chunks, rows.csv), the probabilities of field 3 and of "
            "lift-off with 95 % Wilson intervals (aggregate.csv, aggregate.md) and their plots "
            "against speed. Results are committed chunk by chunk: the same command resumes an "
            "interrupted study (and recomputes a damaged chunk). A folder of a different study "
            "or in use by another run is refused. The work is estimated first and a study "
            "beyond 10 million crossings, 10 GB or half the machine's memory is refused unless "
            "--force (docs/reliability.md)."))
    p.add_argument("study", metavar="STUDY.toml", help="study file")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--workers", type=_workers, default=None, metavar="N",
                   help="local worker processes (default: all cores; 1 runs in-process)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on this Dask distributed scheduler instead of local processes")
    p.add_argument("--force", action="store_true",
                   help="run even when the estimate exceeds the resource guard's limits")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--no-plots", action="store_true", help="do not draw the PNG plots")
    p.add_argument("--covered-length", type=_positive_length, default=None, metavar="M",
                   help="road assessed by D(%%) after each obstacle start [m], rounded up to "
                        "whole segments; replaces [deficit] covered_length of the file "
                        "(default: the paper's 6.0, or the obstacle's length + 4.8 for "
                        "obstacles longer than 1.20 m)")
    add_report_option(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """The ``study`` command; a Ctrl-C before the run catches its signals (while the study
    is read and checked) stops it as one during the run would, nothing having been written."""
    try:
        return _run(args)
    except KeyboardInterrupt:
        print("bumpsim study: stopped by SIGINT before the first chunk; run the same command "
              "again to start it", file=sys.stderr)
        return 128 + int(signal.SIGINT)


def _run(args) -> int:
    import os

    if args.scheduler is None and (args.workers or os.cpu_count() or 1) > 1:
        # the local pool's forkserver preloads bumpsim (1-1.4 s of one core) while this
        # process imports it and checks the study
        from .. import _forkserver
        _forkserver.start()
    from .. import guard
    from .._checks import step_advice
    from ..studies import load_study, run_study
    from ..studies.run import StudyInterrupted, check_folder

    study = load_study(args.study, covered_length=args.covered_length)
    check_folder(args.out, study)
    if args.scheduler is not None and not args.scheduler.strip():
        raise InputError("--scheduler needs an address such as tcp://127.0.0.1:8786")
    workers = args.workers or os.cpu_count() or 1
    # a fleet study is estimated up to its cap of crossings (an adaptive one may stop sooner)
    est = guard.study_estimate(study, workers=1 if args.scheduler else workers,
                               plots=not args.no_plots)
    est.what = f"{args.study}: study {study.name}"
    guard.check(est, force=args.force)
    for vehicle in study.vehicles:
        if (advice := step_advice(vehicle, study.dt)) is not None:
            print(f"bumpsim study: warning: {advice} (key dt)", file=sys.stderr)
    if study.fleet is not None:
        from ..studies.adaptive import describe
        print(describe(study, args.out), file=sys.stderr)
    else:
        speeds = "speeds" if study.driver is None else (
            f"approach speeds, braking at {study.driver.decel_m_s2:g} m/s^2 to "
            f"{study.driver.bump_kmh:g} km/h at the obstacle,")
        print(f"bumpsim study {study.name}: {study.n_crossings} crossings "
              f"({len(study.vehicles)} vehicles x {len(study.speeds_kmh)} {speeds} x "
              f"{len(study.roughness)} roughness x {len(study.obstacles)} obstacles, up to "
              f"{study.realisations} realisations), dt = {study.dt:g} s -> {args.out}",
              file=sys.stderr)
    where = f"Dask {args.scheduler}" if args.scheduler else f"{workers} worker(s)"
    cap = " (up to the cap)" if study.fleet is not None else ""
    print(f"bumpsim study: {est.describe()}{cap} on {where}", file=sys.stderr)

    def say(message):
        print(f"bumpsim study: {message}", file=sys.stderr)

    if args.scheduler is not None:
        _quiet_dask_logs()

    try:
        res = run_study(study, args.out, workers=args.workers, scheduler=args.scheduler,
                        progress=not args.no_progress, plots=not args.no_plots, say=say)
    except StudyInterrupted as exc:
        print(f"bumpsim study: {exc}", file=sys.stderr)
        return 128 + int(exc.signum) if exc.signum in (signal.SIGINT, signal.SIGTERM) else 1
    rate = res.crossings_per_second
    print(f"bumpsim study: {res.n_run} chunk(s) run, {res.n_skipped} already finished, "
          f"{res.seconds:.1f} s" + (f" ({rate:.1f} crossings/s)" if rate else "")
          + f"; results in {res.out}", file=sys.stderr)
    maybe_report(args, res.out)
    return 0


def _quiet_dask_logs():
    """Dask's own log records (a lost connection logged with its traceback while the client
    retries) must not reach the terminal: the study says what happened in one line."""
    import logging
    try:
        import distributed  # noqa: F401 - creates its loggers
    except ImportError:     # pragma: no cover - a declared dependency
        return
    for name in list(logging.root.manager.loggerDict):
        if name == "distributed" or name.startswith("distributed."):
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)
