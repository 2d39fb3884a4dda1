"""Ctrl-C at any moment of a command's start-up: one line, status 130, no traceback, no child
left (issue 13 item 6, issue 9 item 9).

The instants are set by the child itself, not by a clock: it runs with ``-X importtime``,
which writes one stderr line as each module finishes importing, and the test sends SIGINT to
the whole process group (as a terminal does) when a chosen module is reported, or a given time
after the ``bumpsim`` package itself is. So each case interrupts the same phase of start-up
however loaded the machine is; a run that finished first is accepted (status 0).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

psutil = pytest.importorskip("psutil")

STUDY = """\
name = "ctrl-c"
vehicles = ["passenger-car"]
speeds_kmh = [30, 40]
roughness = ["average-principal"]
realisations = 2
seed = 3
chunk_crossings = 4
[road]
length = 40.0
obstacle_at = 15.0
"""

# (module whose import completes, extra delay [s]): from the package's first line to the pool.
# scipy's array-API layer imports numpy.ma through exec() of a string right after its
# _internal module: a plain KeyboardInterrupt there made CPython end the process by SIGINT
# (status -2) after the command had printed "interrupted" and returned 130.
INSTANTS = [("bumpsim", 0.0), ("bumpsim.cli", 0.0), ("numpy", 0.0),
            ("scipy._lib.array_api_compat._internal", 0.0), ("bumpsim.studies", 0.0),
            ("bumpsim", 0.15), ("bumpsim", 0.4), ("bumpsim", 0.8)]


class Child:
    """``python -X importtime -m bumpsim ARGS`` in its own process group; stderr drained by a
    thread (the import lines would fill the pipe)."""

    def __init__(self, args, cwd):
        self.proc = subprocess.Popen(
            [sys.executable, "-X", "importtime", "-m", "bumpsim", *args], cwd=cwd,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            start_new_session=True)
        self.lines = []
        self.seen = {}
        self.cond = threading.Condition()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        for line in self.proc.stderr:
            with self.cond:
                if line.startswith("import time:"):
                    name = line.rsplit("|", 1)[-1].strip()
                    self.seen.setdefault(name, time.monotonic())
                else:
                    self.lines.append(line.rstrip("\n"))
                self.cond.notify_all()
        with self.cond:
            self.seen.setdefault(None, time.monotonic())   # end of output
            self.cond.notify_all()

    def wait_import(self, module, timeout=60.0):
        """Block until ``module`` is imported or the child's output ends; True if imported."""
        with self.cond:
            self.cond.wait_for(lambda: module in self.seen or None in self.seen, timeout)
            return module in self.seen

    def interrupt(self):
        try:
            os.killpg(self.proc.pid, signal.SIGINT)
        except ProcessLookupError:      # finished already
            pass

    def finish(self, timeout=60.0):
        try:
            self.proc.wait(timeout=timeout)
        finally:
            if self.proc.poll() is None:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self.reader.join(timeout=10)
        self.proc.stderr.close()
        return self.proc.returncode, self.lines


def _descendants(pid):
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


@pytest.mark.parametrize("module, delay", INSTANTS,
                         ids=[f"{m.split('.')[-1]}+{d:g}s" for m, d in INSTANTS])
def test_ctrl_c_during_study_start_up(tmp_path, module, delay):
    (tmp_path / "s.toml").write_text(STUDY)
    child = Child(["study", "s.toml", "--out", "out", "--workers", "2", "--no-progress",
                   "--no-plots"], cwd=tmp_path)
    children = []
    try:
        if child.wait_import(module):
            time.sleep(delay)
            children = _descendants(child.proc.pid)
            child.interrupt()
        code, lines = child.finish()
    finally:
        if child.proc.poll() is None:
            os.killpg(child.proc.pid, signal.SIGKILL)
    text = "\n".join(lines)
    assert "Traceback" not in text and "KeyboardInterrupt" not in text, text
    if code == 0:                          # the study finished before the signal
        assert (tmp_path / "out" / "summary.json").exists()
    else:
        assert code == 130, text
        assert len(lines) >= 1 and ("interrupted" in lines[-1]
                                    or "stopped by SIGINT" in lines[-1]), text
        assert not (tmp_path / "out" / "summary.json").exists()
    _, alive = psutil.wait_procs(children, timeout=30)
    alive = [p for p in alive if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    for p in alive:
        p.kill()
    assert not alive, "a child outlived the interrupted study"


def test_ctrl_c_during_analyze_imports(tmp_path):
    """The same for a command without workers: interrupted once numpy is loaded."""
    import numpy as np
    np.savetxt(tmp_path / "road.csv", np.column_stack([np.arange(0, 50, 0.05),
                                                        np.zeros(1000)]),
               delimiter=",", header="x_m,z_m", comments="")
    child = Child(["analyze", "road.csv"], cwd=tmp_path)
    if child.wait_import("numpy"):
        child.interrupt()
    code, lines = child.finish()
    assert code in (0, 130), lines
    assert not any("Traceback" in s or "KeyboardInterrupt" in s for s in lines), lines
    if code == 130:
        assert lines == ["bumpsim: interrupted"] or lines[-1].endswith("interrupted"), lines


def test_main_restores_the_sigint_handler():
    """In-process use (tests, notebooks): main() leaves the caller's SIGINT handler as it was."""
    from bumpsim.cli import main
    before = signal.getsignal(signal.SIGINT)
    assert main(["--version"]) == 0
    assert signal.getsignal(signal.SIGINT) is before


def test_ctrl_c_inside_a_command_is_one_line(capsys, monkeypatch):
    """The handler main() installs raises a KeyboardInterrupt that every command's handlers
    see; the command ends with status 130 and one line."""
    from bumpsim.cli import main
    from bumpsim.cli import vehicle as cmd

    def interrupted(args):
        signal.raise_signal(signal.SIGINT)      # as the terminal would, mid-command
        raise AssertionError("not reached: the handler raises")

    monkeypatch.setattr(cmd, "run", interrupted)
    before = signal.getsignal(signal.SIGINT)
    assert main(["vehicle", "passenger-car"]) == 130
    assert capsys.readouterr().err == "bumpsim vehicle: interrupted\n"
    assert signal.getsignal(signal.SIGINT) is before


@pytest.mark.parametrize("code, installed", [
    ("import bumpsim", False),
    ("from bumpsim.cli import main; main(['--version'])", False)],
    ids=["library-import", "main-in-a-program"])
def test_a_library_import_leaves_sigint_alone(code, installed):
    """Only the command line's own start-up replaces Python's SIGINT handler."""
    probe = (f"{code}\nimport signal\n"
             "print(signal.getsignal(signal.SIGINT) is signal.default_int_handler)")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[-1] == str(not installed)


def test_the_command_line_start_up_handler_is_installed_first():
    """``python -m bumpsim``: by the time bumpsim.errors is imported (the package's first
    import) SIGINT no longer raises KeyboardInterrupt."""
    probe = ("import signal, sys\n"
             "sys.argv = ['-m']\n"
             "sys.orig_argv = [sys.executable, '-m', 'bumpsim', '--version']\n"
             "import bumpsim\n"
             "print(signal.getsignal(signal.SIGINT) is not signal.default_int_handler)")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[-1] == "True"


def test_a_signal_inside_a_ctypes_callback_stops_the_study_without_a_traceback(capfd):
    # The CI once interrupted a study while numba compiled a kernel in the main process: the
    # handler's _Stop was raised inside llvmlite's ctypes callback, which cannot propagate it,
    # and Python printed "Exception ignored ... Traceback" before the study stopped cleanly.
    import ctypes

    from bumpsim.studies.run import _Signals, _Stop

    def callback():
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10_000):      # the handler runs (and raises) at one of these bytecodes
            pass

    c_callback = ctypes.CFUNCTYPE(None)(callback)
    before = sys.unraisablehook
    signals = _Signals()
    with pytest.raises(_Stop) as stop:
        with signals:
            c_callback()             # returns: ctypes swallowed the _Stop
            assert signals.received == signal.SIGINT
            with signals.deferred():  # a chunk's commit: the signal is raised at its end
                pass
    assert stop.value.signum == signal.SIGINT
    assert sys.unraisablehook is before
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Exception ignored" not in err, err
