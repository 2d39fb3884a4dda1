"""Fleet studies in bounded memory: the adaptive decisions from per-stratum count tables built
batch by batch, and the outputs streamed from the chunk files, against the in-memory
computation from all the rows at once (:func:`bumpsim.studies.read_rows` and the public table
functions); byte for byte, with row batches small enough that there are several, and after a
resume that recomputes a lost chunk.

Roads are short (40 m) and dt = 1e-3 s: what is checked is bookkeeping and the identity of
the results, not the physics (tests/test_adaptive.py, tests/test_studies.py)."""
from __future__ import annotations

import copy
import io
import json
import math
import shutil
from fractions import Fraction

import numpy as np
import pandas as pd
import pytest

from bumpsim.errors import InputError
from bumpsim.studies import read_rows, run_study, study_from_dict
from bumpsim.studies import run as run_mod
from bumpsim.studies.adaptive import fleet_status, next_plan, write_fleet_outputs
from bumpsim.studies.traffic import batch_size
from bumpsim.studies.traffic_aggregate import (StratumCounts, band_table, exact_mean, exact_sum,
                                               strata_table, traffic_markdown, traffic_table,
                                               write_csv_with_units)

FLEET = {
    "name": "stream-fleet",
    "roughness": ["very-good-principal"],
    "obstacles": ["it-50", "paper"],           # two scenarios, stopping at different batches
    "seed": 11,
    "dt": 1e-3,
    "chunk_crossings": 7,                      # several chunks per batch
    "road": {"length": 40.0, "obstacle_at": 15.0},
    "traffic": {"vehicles_per_day": 4000, "speed_bands": {"quantiles": [0.5, 0.85]}},
    "speed": {"distribution": "p85", "v85_kmh": 32.0, "std_kmh": 6.0},
    "fleet": [{"vehicle": "passenger-car", "share": 0.6},
              {"vehicle": "passenger-car-full", "share": 0.2},      # four rows a crossing
              {"vehicle": "heavy-truck", "share": 0.2}],
    "monte_carlo": {"crossings": 90, "batch_crossings": 24, "allocation": "neyman",
                    "target_halfwidth": 0.16},
}
#: Row batches of the test: smaller than a chunk of the full car (7 x 4 rows), so that every
#: batch of the outputs holds one or two chunks.
ROW_BATCH = 20
OUTPUTS = ("rows.csv", "traffic.csv", "bands.csv", "strata.csv", "traffic.md", "summary.json")


def _study():
    return study_from_dict(copy.deepcopy(FLEET))


@pytest.fixture(scope="module")
def streamed(tmp_path_factory):
    """The study run with small row batches, the sizes of the row batches read and the
    number of times each chunk file was read."""
    out = tmp_path_factory.mktemp("streamed")
    sizes, reads = [], {}
    row_batches, read_table = run_mod._row_batches, run_mod._read_table

    def counted_batches(files):
        for rows, whole in row_batches(files):
            sizes.append(len(rows))
            yield rows, whole

    def counted_read(path):
        reads[path.name] = reads.get(path.name, 0) + 1
        return read_table(path)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(run_mod, "ROW_BATCH", ROW_BATCH)
        mp.setattr(run_mod, "_row_batches", counted_batches)
        mp.setattr(run_mod, "_read_table", counted_read)
        res = run_study(_study(), out, workers=1, plots=False)
    assert res.complete
    return out, sizes, reads


def _finished_rows(out, status):
    """All rows of the chunk files, in memory, kept to the finished batches (the old way)."""
    rows = read_rows(out)
    keep = pd.Series(False, index=rows.index)
    for st in status:
        keep |= ((rows["roughness"] == st["roughness"]) & (rows["obstacle"] == st["obstacle"])
                 & (rows["batch"] < st["batches"]))
    return rows[keep].reset_index(drop=True)


def _reference(out, study, status, tmp_path):
    """The outputs computed from all the rows at once: name -> bytes (traffic.md: its tables,
    after the status lines)."""
    rows = _finished_rows(out, status)
    ref = {"rows.csv": rows.assign(speed_kmh=rows["speed_kmh"].map(lambda v: repr(float(v))))
           .to_csv(index=False, float_format="%.10g").encode()}
    traffic, bands = traffic_table(rows, study.fleet), band_table(rows, study.fleet)
    for name, table in (("traffic.csv", traffic), ("bands.csv", bands),
                        ("strata.csv", strata_table(rows, study.fleet))):
        write_csv_with_units(table, tmp_path / name)
        ref[name] = (tmp_path / name).read_bytes()
    ref["traffic.md"] = traffic_markdown(traffic, bands, study.fleet).encode()
    return rows, ref


def _status(out):
    return json.loads((out / "summary.json").read_text())["scenarios"]


def _assert_outputs_match(out, ref):
    for name in ("rows.csv", "traffic.csv", "bands.csv", "strata.csv"):
        assert (out / name).read_bytes() == ref[name], name
    md = (out / "traffic.md").read_bytes()
    assert md.endswith(ref["traffic.md"]) and len(md) > len(ref["traffic.md"])


def test_outputs_equal_the_in_memory_computation_byte_for_byte(streamed, tmp_path):
    out, sizes, _ = streamed
    study = _study()
    status = _status(out)
    assert [st["batches"] for st in status] == [3, 2]    # the scenarios stop apart
    rows, ref = _reference(out, study, status, tmp_path)
    _assert_outputs_match(out, ref)
    assert set(rows["vehicle"]) == {"passenger-car", "passenger-car-full", "heavy-truck"}
    # the outputs were read in several row batches, none much beyond ROW_BATCH (whole
    # chunks: at most one chunk, 7 crossings of 4 rows, past it)
    n_rows = json.loads((out / "summary.json").read_text())["n_rows"]
    assert n_rows == len(rows) and len(rows) > 3 * ROW_BATCH
    assert max(sizes) < ROW_BATCH + 7 * 4 and len(sizes) > 3


def test_decisions_equal_those_from_all_the_rows(streamed):
    """The stop batch and the Neyman plans of the run (from counts kept batch by batch) are
    those computed from all the rows of the finished batches at once."""
    out, _, _ = streamed
    study = _study()
    rows = read_rows(out)
    for s, st in enumerate(_status(out)):
        b = st["batches"]
        assert fleet_status(study, rows, s, b)["stop"]
        assert fleet_status(study, rows, s, b)["text"] == st["text"]
        assert all(not fleet_status(study, rows, s, a)["stop"] for a in range(1, b))
        sc = rows[rows["obstacle"] == st["obstacle"]]
        for a in range(1, b):
            # the plan of batch a from the rows of batches < a: the crossings batch a holds
            plan = next_plan(study, rows, s, a)
            got = sc[sc["batch"] == a].drop_duplicates("crossing")
            n = got.groupby(["vehicle", "speed_band"]).size()
            assert [int(n.get((study.fleet.classes[iv].name, ih), 0))
                    for iv, ih, *_ in plan] == [m for *_, m, _ in plan]
            assert sum(m for *_, m, _ in plan) == batch_size(study.fleet)


def test_each_chunk_file_is_read_once_while_the_study_runs(streamed):
    """After a batch only that batch's files are read: each file once during the run and
    once for the outputs (not once per later batch)."""
    out, _, reads = streamed
    files = {p.name for p in (out / "chunks").glob("chunk-*.parquet")}
    assert set(reads) == files and set(reads.values()) == {2}


def test_resume_after_a_lost_chunk_gives_the_same_outputs(streamed, tmp_path, monkeypatch):
    out, _, _ = streamed
    again = tmp_path / "again"
    shutil.copytree(out, again)
    lost = sorted((again / "chunks").glob("chunk-000-0001-*.parquet"))[1]
    lost.unlink()
    (again / "summary.json").unlink()
    monkeypatch.setattr(run_mod, "ROW_BATCH", ROW_BATCH)
    res = run_study(_study(), again, workers=1, plots=False)
    assert res.n_run == 1 and res.complete
    for name in OUTPUTS:
        assert (again / name).read_bytes() == (out / name).read_bytes(), name


def test_missing_rows_and_non_finite_values_are_refused(streamed, tmp_path):
    out, _, _ = streamed
    study = _study()
    status = _status(out)
    bad = tmp_path / "bad"
    shutil.copytree(out, bad)
    before = (bad / "rows.csv").read_bytes()
    # a chunk file gone after the run: the counts do not match, nothing is written
    next(iter(sorted((bad / "chunks").glob("chunk-001-0000-*.parquet")))).unlink()
    n = sum(st["crossings"] for st in status)
    with pytest.raises(InputError, match=f"expected {n} crossings; use a new --out folder"):
        write_fleet_outputs(bad, study, status, plots=False)
    assert (bad / "rows.csv").read_bytes() == before
    assert not list(bad.glob(".*.tmp"))
    # a non-finite metric: refused naming the column and its row of rows.csv
    nan = tmp_path / "nan"
    shutil.copytree(out, nan)
    chunk = sorted((nan / "chunks").glob("chunk-000-0001-*.parquet"))[1]
    table = pd.read_parquet(chunk)
    table.loc[3, "max_D_percent"] = np.nan
    table.to_parquet(chunk, index=False)
    rows = _finished_rows(out, status)
    key = (table.loc[3, "crossing"], table.loc[3, "axle"])
    row = int(np.flatnonzero((rows["crossing"] == key[0]) & (rows["axle"] == key[1]))[0]) + 1
    with pytest.raises(InputError, match=f"column max_D_percent holds a non-finite value "
                                         rf"\(nan\) in row {row}; nothing was written"):
        write_fleet_outputs(nan, study, status, plots=False)
    assert (nan / "rows.csv").read_bytes() == before


# ----------------------------------------------------------------------------- count tables
def test_counts_of_parts_are_the_counts_of_the_whole(streamed):
    out, _, _ = streamed
    rows = read_rows(out)
    whole = StratumCounts.from_rows(rows).table
    # three parts, crossings interleaved (every crossing's rows in one part)
    parts = StratumCounts.concat([StratumCounts.from_rows(rows[rows["crossing"] % 3 == r])
                                  for r in range(3)])
    keys = ["roughness", "obstacle", "batch", "vehicle", "speed_band"]
    a = whole.sort_values(keys).reset_index(drop=True)
    b = parts.table.sort_values(keys).reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b)
    assert int(a["n"].sum()) == rows["crossing"].nunique()
    # the same tables from the rows and from their counts
    fleet = _study().fleet
    pd.testing.assert_frame_equal(band_table(rows, fleet), band_table(parts, fleet))


@pytest.mark.parametrize("values", [
    [0.1, 0.2, 0.3],
    [1e16, 1.0, -1e16, 3.5],
    [5e-324, 1.7976931348623157e308, -1.7976931348623157e308],
    list(np.random.default_rng(5).uniform(5.0, 150.0, 1000)),
], ids=["decimals", "cancellation", "extremes", "speeds"])
def test_exact_sum_is_exact_and_order_free(values):
    n = len(values)
    truth = sum(map(Fraction, values), Fraction(0)) / n
    got = exact_mean(exact_sum(values), n)
    assert got == float(truth)                                  # correctly rounded
    assert got == exact_mean(exact_sum(values[::-1]), n)         # order does not matter
    half = n // 2
    assert exact_sum(values[:half]) + exact_sum(values[half:]) == exact_sum(values)
    assert got == pytest.approx(math.fsum(values) / n, rel=1e-15, abs=0)  # fsum: one rounding
    assert math.isnan(exact_mean(0, 0))


def test_header_and_cells_of_rows_csv(streamed):
    """rows.csv reads back to the rows of the chunk files (speeds exactly)."""
    out, _, _ = streamed
    rows = _finished_rows(out, _status(out))
    back = pd.read_csv(io.BytesIO((out / "rows.csv").read_bytes()))
    assert list(back.columns) == list(rows.columns) and len(back) == len(rows)
    np.testing.assert_array_equal(back["speed_kmh"].to_numpy(), rows["speed_kmh"].to_numpy())
    np.testing.assert_array_equal(back["crossing"].to_numpy(), rows["crossing"].to_numpy())


def test_labels_are_escaped_in_the_traffic_tables(tmp_path):
    """An obstacle label that would start a spreadsheet formula or break a Markdown table is
    escaped in traffic.csv and traffic.md (the rows' own cells: docs/reliability.md, 7)."""
    from test_traffic_aggregate import FLEET as SMALL, synthetic_rows
    fleet = study_from_dict(SMALL).fleet
    rows = synthetic_rows(fleet, {("passenger-car", 0): (0, 6), ("passenger-car", 1): (2, 4),
                                  ("heavy-truck", 0): (1, 3), ("heavy-truck", 1): (2, 3)})
    rows["obstacle"] = "=HYPERLINK(1)|x"
    traffic, bands = traffic_table(rows, fleet), band_table(rows, fleet)
    write_csv_with_units(traffic, tmp_path / "t.csv")
    back = pd.read_csv(tmp_path / "t.csv")
    assert set(back["obstacle"]) == {"'=HYPERLINK(1)|x"}
    md = traffic_markdown(traffic, bands, fleet)
    assert "obstacle =HYPERLINK(1)\\|x" in md and "HYPERLINK(1)|x" not in md
