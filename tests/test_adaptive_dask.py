"""A Dask worker killed (SIGKILL) in the middle of a fleet study: the scheduler runs its chunks
again elsewhere and the study ends with exactly the rows of an uninterrupted run."""
from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from bumpsim.studies import finished_chunks, read_rows, run_study, study_from_dict
from bumpsim.studies.run import rows_equal

from test_adaptive import fleet

distributed = pytest.importorskip("distributed")


def test_killed_dask_worker_changes_no_row(tmp_path):
    # eight batches of 22 crossings, one after the other: the study runs on for about 1.8 s
    # after its first chunk lands (measured; with two batches, on a fast machine it once ended
    # within one poll of that chunk and no worker was killed)
    study = study_from_dict(fleet(crossings=176, target_halfwidth=None))
    run_study(study, tmp_path / "ref", workers=1, plots=False)
    ref = read_rows(tmp_path / "ref")
    out = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        errors = []

        def go():
            try:
                run_study(study, out, scheduler=client, plots=False)
            except BaseException as exc:  # reported below
                errors.append(exc)

        t = threading.Thread(target=go)
        t.start()
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and not finished_chunks(out) and t.is_alive():
            time.sleep(0.005)
        killed = bool(finished_chunks(out)) and t.is_alive()
        if killed:
            os.kill(pids[0], signal.SIGKILL)       # one worker process, mid-study
        t.join(300)
        assert not t.is_alive() and not errors, errors
    assert killed, "the study ended before a worker could be killed"
    assert rows_equal(read_rows(out), ref)
