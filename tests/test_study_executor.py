"""The study executor: chunks grouped into tasks change no row, rows travel as Parquet bytes
that are exactly the file written, and the run reports its start-up and steady rate."""
from __future__ import annotations

import io

import pandas as pd
import pyarrow.parquet as pq
import pytest

from bumpsim.studies import read_rows, run_study, study_from_dict
from bumpsim.studies.run import (Executor, StudyRun, encode_table, plan_chunks, rows_equal,
                                 run_chunk)
from bumpsim.studies.storage import durable_parquet

FAST = {"name": "fast-chunks", "vehicles": ["passenger-car"], "speeds_kmh": [30, 50],
        "roughness": ["very-good-principal"], "realisations": 24, "seed": 4,
        "chunk_crossings": 1, "road": {"length": 20.0, "obstacle_at": 8.0}}


def test_grouped_tasks_give_the_rows_of_single_chunks(tmp_path):
    study = study_from_dict(FAST)
    serial = run_study(study, tmp_path / "serial", workers=1, plots=False)
    assert serial.n_tasks == 0 and serial.startup_seconds == 0.0   # in this process
    pool = run_study(study, tmp_path / "pool", workers=2, plots=False)
    assert pool.complete and len(pool.timeline) == pool.n_run and pool.parallelism == 2
    assert pool.startup_seconds > 0 and pool.busy_seconds > 0 and pool.cpu_seconds > 0
    assert rows_equal(read_rows(tmp_path / "pool"), read_rows(tmp_path / "serial"))
    # a running pool: chunks of a few ms are grouped, fewer tasks than chunks, same rows
    chunks = plan_chunks(study)
    ex = Executor(2)
    got = {}
    try:
        ex.map(study, chunks[:4], lambda r: got.update({r["id"]: r}))     # starts the pool
        before = ex.n_tasks
        ex.map(study, chunks, lambda r: got.update({r["id"]: r}), encode=False)
    finally:
        ex.close()
    assert ex.n_tasks - before < len(chunks)
    ref = read_rows(tmp_path / "serial")
    rows = pd.concat([got[c.id]["rows"] for c in chunks], ignore_index=True)
    assert rows_equal(rows.sort_values(["crossing", "axle"]).reset_index(drop=True),
                      ref.sort_values(["crossing", "axle"]).reset_index(drop=True))


def test_encoded_rows_are_the_bytes_of_the_written_file(tmp_path):
    study = study_from_dict(FAST)
    rows = run_chunk(study, plan_chunks(study)[0])["rows"]
    enc = encode_table(rows)
    rec = durable_parquet(rows, tmp_path / "c.parquet")
    assert (tmp_path / "c.parquet").read_bytes() == enc["data"]
    assert {k: enc[k] for k in ("rows", "bytes", "sha256")} == rec
    back = pq.read_table(io.BytesIO(enc["data"])).to_pandas()
    pd.testing.assert_frame_equal(back, rows)


@pytest.mark.parametrize("timeline, k, expect", [
    ([(1.0, 10), (2.0, 10), (3.0, 10), (4.0, 10)], 2, 20 / 2.0),
    ([(1.0, 10), (2.0, 10)], 2, None)], ids=["after-the-k-th", "too-few"])
def test_steady_rate_counts_after_every_worker_delivered(timeline, k, expect):
    run = StudyRun("x", 40, 4, 4, 0, 40, 5.0, 4.0, True, parallelism=k, timeline=timeline)
    assert run.steady_crossings_per_second == expect
    assert run.crossings_per_second == 40 / 4.0
