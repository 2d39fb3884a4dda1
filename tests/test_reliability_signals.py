"""Clean shutdown: SIGTERM and SIGINT stop a study with its finished chunks kept and a message
on how to resume; SIGKILL of the main process leaves no live child (issue 13, item 6).

The process table is read with psutil after each signal.
"""
from __future__ import annotations

import os
import signal
import time

import pytest

from bumpsim.studies import finished_chunks, read_rows, run_study, study_from_dict
from bumpsim.studies.run import rows_equal
from study_helpers import grid_toml, start_study

psutil = pytest.importorskip("psutil")

#: 640 crossings: the main process runs chunks itself while the pool starts (1-2 s cold), so
#: the study must last well beyond the start-up for a signal to land mid-run
STUDY = grid_toml("signals", realisations=160, seed=3)


def start(tmp_path, out):
    toml = tmp_path / "s.toml"
    toml.write_text(STUDY)
    return toml, start_study(toml, out, "--workers", 2)


def wait_for(cond, timeout=60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.02)
    return False


def descendants(pid):
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def assert_all_gone(procs, timeout=30.0):
    _, alive = psutil.wait_procs(procs, timeout=timeout)
    alive = [p for p in alive if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    for p in alive:       # do not leave them to the next test
        p.kill()
    assert not alive, f"processes left alive: {[p.cmdline() for p in alive]}"


def resume_and_compare(toml, out, tmp_path):
    from bumpsim.cli import main
    assert main(["study", str(toml), "--out", str(out), "--workers", "1", "--no-progress",
                 "--no-plots"]) == 0
    ref = tmp_path / "ref"
    from bumpsim.studies import load_study
    run_study(load_study(toml), ref, workers=1, plots=False)
    assert rows_equal(read_rows(out), read_rows(ref))


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)],
                         ids=["SIGTERM", "SIGINT"])
def test_signal_mid_run_keeps_finished_chunks_and_says_how_to_resume(tmp_path, sig, code):
    out = tmp_path / "out"
    toml, proc = start(tmp_path, out)
    try:
        assert wait_for(lambda: len(finished_chunks(out)) >= 1), "the study did not start"
        # resource tracker, forkserver and both workers: the pool runs (the main process runs
        # chunks itself while the pool starts)
        assert wait_for(lambda: len(descendants(proc.pid)) >= 4), "the pool did not start"
        children = descendants(proc.pid)
        if sig == signal.SIGINT:
            os.killpg(proc.pid, sig)        # Ctrl-C reaches the whole process group
        else:
            proc.send_signal(sig)           # a service manager stops the main process
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == code, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert f"stopped by {signal.Signals(sig).name}" in err
    assert "run the same command again to resume" in err
    assert_all_gone(children)
    assert not (out / "summary.json").exists()
    assert not list(out.rglob(".*.tmp"))
    resume_and_compare(toml, out, tmp_path)


@pytest.mark.parametrize("delay", [0.0, 0.3], ids=["at-header", "pool-start"])
def test_ctrl_c_during_start_up_is_clean(tmp_path, delay):
    out = tmp_path / "out"
    _, proc = start(tmp_path, out)
    try:
        # the header line is printed once the study is validated: the pool starts next
        first = proc.stderr.readline()
        assert "bumpsim study" in first
        time.sleep(delay)
        children = descendants(proc.pid)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert "stopped by SIGINT" in err
    assert_all_gone(children)


def test_sigkill_of_the_main_process_leaves_no_live_child(tmp_path):
    out = tmp_path / "out"
    _, proc = start(tmp_path, out)
    try:
        assert wait_for(lambda: len(finished_chunks(out)) >= 1)
        assert wait_for(lambda: len(descendants(proc.pid)) >= 4), "the pool did not start"
        children = descendants(proc.pid)
        proc.kill()                        # the main process only, not its group
        proc.wait(timeout=30)
        assert_all_gone(children, timeout=30)
        proc.stderr.close()
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    # the folder is consistent: whatever was committed verifies. A chunk file renamed into
    # place just before the kill, whose manifest line was not written yet, is verified and
    # adopted by the resume (commits go one at a time: at most one such chunk)
    done = finished_chunks(out)
    res = run_study(study_from_dict_from(out), out, workers=1, plots=False)
    assert res.complete
    assert len(done) <= res.n_skipped <= len(done) + 1


def study_from_dict_from(out):
    import json
    meta = json.loads((out / "study.json").read_text())
    s = meta["study"]
    return study_from_dict({
        "name": s["name"], "vehicles": ["passenger-car"], "speeds_kmh": s["speeds_kmh"],
        "roughness": s["roughness"], "realisations": s["realisations"], "seed": s["seed"],
        "chunk_crossings": s["chunk_crossings"],
        "road": {"length": s["road"]["length"], "obstacle_at": 15.0}})


def _in_session(sid):
    """The live processes of session ``sid`` (the command and everything it started)."""
    out = []
    for p in psutil.process_iter():
        try:
            if os.getsid(p.pid) == sid and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p)
        except (ProcessLookupError, PermissionError, psutil.Error):
            pass
    return out


def test_bad_study_with_workers_ends_with_one_line_and_leaves_no_forkserver(tmp_path):
    # the command starts the pool's forkserver before it reads the study (the preload runs
    # while it imports bumpsim); a study refused as bad input still ends with status 2, one
    # line, and no process of its session left behind
    toml = tmp_path / "bad.toml"
    toml.write_text(STUDY.replace("realisations = 160", "realisations = -3"))
    proc = start_study(toml, tmp_path / "out", "--workers", 2)
    try:
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 2, err
    assert len(err.strip().splitlines()) == 1 and "realisations" in err, err
    assert wait_for(lambda: not _in_session(proc.pid), timeout=30), \
        [p.cmdline() for p in _in_session(proc.pid)]
    assert not (tmp_path / "out").exists()
