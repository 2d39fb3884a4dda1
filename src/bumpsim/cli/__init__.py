"""Command line: ``bumpsim <command> ...``, a thin layer over the public API.

Each command lives in its own module of this package, which provides ``register(subparsers)``
(adds its parser and sets ``func``) and a ``run(args) -> int``. ``main(argv=None) -> int`` is the
entry point; bad input of any kind ends with one line on stderr and exit status 2.
"""
from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading

from .. import __version__
from ..errors import InputError

# command modules, in the order they are listed by --help
COMMAND_MODULES = ["simulate", "vehicle", "profile", "analyze", "paper", "study", "critical_speed",
                   "design", "report", "explore"]

# the one-line help of each command, so that `bumpsim --help` lists the commands without
# importing them (and numpy, pandas, numba, matplotlib behind them); a test keeps these equal
# to the commands' own help. A module missing here is imported to build the list.
COMMAND_HELP = {
    "simulate": "simulate one crossing and write timeseries.csv, deficit.csv, liftoffs.csv, "
                "summary.json and figures",
    "vehicle": "show a vehicle: parameters with units, static loads, modes and damping "
               "warnings",
    "profile": "synthesise a road profile (roughness + obstacles) and write it as CSV",
    "analyze": "analyse a road profile: RMS, ISO 8608 class, IRI",
    "paper": "regenerate the paper's study: 12 cases x N road realisations, tables, figures, "
             "verdicts",
    "study": "run or resume a study (vehicles x speeds x roughness x obstacles x "
             "realisations)",
    "critical_speed": "lowest speed at which field 3 or lift-off occurs with probability >= P; "
                      "with --fleet, the posted limit keeping the traffic's share under a "
                      "target",
    "design": "speed-bump design trade-off: discomfort above the limit against risk at the "
              "limit",
}

EXIT_INPUT = 2
EXIT_FAILURE = 1            # the system (disk full, a file vanished) or a bug in bumpsim
#: Set (to any value) to let an unexpected exception end the command with its traceback.
TRACEBACK_VARIABLE = "BUMPSIM_TRACEBACK"
EXIT_INTERRUPTED = 130      # 128 + SIGINT, as a shell reports a command stopped by Ctrl-C


class Interrupted(KeyboardInterrupt):
    """Ctrl-C of a command (a :class:`KeyboardInterrupt`, so that every handler of those
    applies).

    :func:`main` raises this subclass from its own SIGINT handler rather than the interpreter's
    plain :class:`KeyboardInterrupt`: CPython remembers a plain one that leaves code run by
    ``exec`` of a string (as some libraries do while they are imported, e.g. scipy's
    array-API layer) and then ends the process by SIGINT at exit, whatever status the
    command returned; it remembers the exact class only.
    """


_COMMAND = ["bumpsim"]      # the prefix of the interrupted line: "bumpsim COMMAND"


def _importing(frame) -> bool:
    """Whether ``frame`` runs inside an import (a frame of :mod:`importlib` below it)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib."):
            return True
        frame = frame.f_back
    return False


def _interrupt(signum, frame):
    """SIGINT while a command runs: :class:`Interrupted`, or, inside an import, the end.

    An exception raised in the middle of an import does not reach :func:`main` reliably:
    extension modules turn it into an ``ImportError`` (numpy: "PyCapsule_Import could not
    import module"), optional imports swallow it. An import writes nothing and a running
    study handles SIGINT itself (:mod:`bumpsim.studies.run`), so then the process ends at once
    with the same line and status.
    """
    if _importing(frame):
        os.write(2, f"{_COMMAND[0]}: interrupted\n".encode())
        os._exit(EXIT_INTERRUPTED)
    raise Interrupted()


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line on stderr and exit status 2."""

    def error(self, message):
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message}\n")


def command_name(module: str) -> str:
    """The command of a module: ``critical_speed`` -> ``critical-speed``."""
    return module.replace("_", "-")


def build_parser(commands=None) -> argparse.ArgumentParser:
    """The parser of ``bumpsim``.

    Parameters
    ----------
    commands : iterable of str, optional
        Commands whose options are registered (their modules imported); the others are listed
        by ``--help`` only. Default: every command.
    """
    parser = _Parser(
        prog="bumpsim",
        description="Vertical dynamics of road vehicles crossing speed bumps on rough roads. "
                    "Speeds on the command line are in km/h; everything else is SI "
                    "(m, s, kg, N, rad). 'bumpsim COMMAND --help' describes each command.")
    parser.add_argument("--version", action="version", version=f"bumpsim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    wanted = None if commands is None else set(commands)
    for name in COMMAND_MODULES:
        full = wanted is None or command_name(name) in wanted
        if not full and name in COMMAND_HELP:
            sub.add_parser(command_name(name), help=COMMAND_HELP[name], add_help=False)
            continue
        try:
            mod = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:  # a command not built yet
            if exc.name == f"{__name__}.{name}":
                continue
            raise
        if full:
            mod.register(sub)
        else:
            sub.add_parser(command_name(name), help=getattr(mod, "HELP", None), add_help=False)
    return parser


def _command_of(argv):
    """The command named in ``argv`` (the first word that is not an option), or None."""
    for word in argv:
        if word == "--":
            return None
        if not word.startswith("-"):
            return word
    return None


def main(argv=None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit status.

    Ctrl-C at any moment (while the command's modules are imported, before or after a study's
    executor exists) ends with one line ``... interrupted`` on stderr and status 130; a
    running study says in that line what it kept (:mod:`bumpsim.studies.run`).
    """
    # the handler first, before the command's heavy imports; in the main thread only (signal
    # handlers live there), and the caller's put back on return (in-process use)
    in_main = threading.current_thread() is threading.main_thread()
    old = signal.getsignal(signal.SIGINT) if in_main else None
    try:
        if in_main:
            signal.signal(signal.SIGINT, _interrupt)
        return _main(argv)
    except KeyboardInterrupt:      # between the handlers below, or while reporting
        print(f"{_COMMAND[0]}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if in_main and signal.getsignal(signal.SIGINT) is _interrupt:
            signal.signal(signal.SIGINT, old)


def _main(argv):
    argv = sys.argv[1:] if argv is None else list(argv)
    command = _command_of(argv)
    _COMMAND[0] = f"bumpsim {command}" if command else "bumpsim"
    try:
        # only the named command's module is imported: `bumpsim --help` stays light
        parser = build_parser([command] if command else [])
        args = parser.parse_args(argv)
    except SystemExit as exc:      # --help, --version, or a usage error already reported
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    except KeyboardInterrupt:
        print("bumpsim: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_INPUT
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"bumpsim {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print(f"bumpsim {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except MemoryError:            # the last resort: the resource guard should have refused
        print(f"bumpsim {args.command}: error: out of memory; the run needs more memory than "
              f"this machine can give (docs/reliability.md: the resource guard)",
              file=sys.stderr)
        return EXIT_INPUT
    except OSError as exc:         # the system's refusal: no space left, a file removed
        if os.environ.get(TRACEBACK_VARIABLE):
            raise
        print(f"bumpsim {args.command}: error: {_one_line(exc)}; the files already written "
              f"are kept", file=sys.stderr)
        return EXIT_FAILURE
    except Exception as exc:  # noqa: BLE001 - the last resort: a bug, said in one line
        if os.environ.get(TRACEBACK_VARIABLE):
            raise
        print(f"bumpsim {args.command}: internal error: {type(exc).__name__}: {_one_line(exc)}"
              f"; the files already written are kept. This is a bug in bumpsim: please report "
              f"it with the command and its input files ({TRACEBACK_VARIABLE}=1 shows the "
              f"traceback)", file=sys.stderr)
        return EXIT_FAILURE


def _one_line(exc) -> str:
    """The message of ``exc`` on one line."""
    return " ".join(str(exc).split()) or type(exc).__name__
