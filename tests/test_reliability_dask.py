"""A Dask scheduler killed in the middle of a study: one clear line, exit 2, the finished
chunks kept and the study resumable (issue 13, item 6)."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bumpsim.studies import finished_chunks, load_study, read_rows, run_study
from bumpsim.studies.run import rows_equal
from study_helpers import grid_toml, start_study

pytest.importorskip("distributed")

STUDY = grid_toml("dask-kill", realisations=12, seed=5)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _group_kill(proc):
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=30)


def test_killed_scheduler_is_one_line_exit_2_and_the_study_resumes(tmp_path):
    dask = Path(sys.executable).with_name("dask")
    if not dask.exists():
        pytest.skip("the dask command is not installed beside this python")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL,
             "start_new_session": True}
    scheduler = subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port",
                                  str(port), "--dashboard-address", ":0"], **quiet)
    worker = subprocess.Popen([str(dask), "worker", address, "--nthreads", "1", "--nworkers",
                               "1", "--no-dashboard"], **quiet)
    toml = tmp_path / "s.toml"
    toml.write_text(STUDY)
    out = tmp_path / "out"
    study = None
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:       # the scheduler is up
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.2)
        study = start_study(toml, out, "--scheduler", address)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not finished_chunks(out):
            time.sleep(0.05)
        assert finished_chunks(out), "no chunk finished on the cluster"
        _group_kill(scheduler)
        _, err = study.communicate(timeout=120)
    finally:
        for p in (study, worker, scheduler):
            if p is not None and p.poll() is None:
                _group_kill(p)
    assert study.returncode == 2, err
    lines = [e for e in err.strip().splitlines() if "error" in e]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "Dask scheduler" in lines[0] and "run the same command again" in lines[0]
    done = finished_chunks(out)
    res = run_study(load_study(toml), out, workers=1, plots=False)
    assert res.complete and res.n_skipped == len(done)
    ref = tmp_path / "ref"
    run_study(load_study(toml), ref, workers=1, plots=False)
    assert rows_equal(read_rows(out), read_rows(ref))
