"""Neyman allocation of adaptive fleet studies: the allocation rule against its closed form,
the weighted estimator unbiased under the data-dependent allocation (synthetic indicator with
known stratum means), and a Neyman study resumed after lost chunks ending with the rows of an
uninterrupted run."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from bumpsim.errors import InputError
from bumpsim.studies import read_rows, run_study, study_from_dict
from bumpsim.studies.adaptive import stratum_counts
from bumpsim.studies.run import rows_equal
from bumpsim.studies.traffic import batch_plan, batch_size, neyman_counts
from bumpsim.studies.traffic_aggregate import crossing_flags, stratified_share, traffic_table
from test_adaptive import fleet


def test_neyman_counts_closed_form():
    # W S = 0.05, 0.15, 0: the third stratum gets the floor, the other 98 go 1 : 3
    # (24.5, 73.5; the tie of the remainders goes to the first)
    assert neyman_counts([0.5, 0.3, 0.2], [0.1, 0.5, 0.0], 100, 2) == [25, 73, 2]
    # equal W S: equal shares; every W S zero: shares follow W
    assert neyman_counts([0.25] * 4, [0.3] * 4, 40, 2) == [10, 10, 10, 10]
    assert neyman_counts([0.6, 0.4], [0.0, 0.0], 50, 2) == [30, 20]
    # the floor holds where the Neyman share is below it, the rest is shared again
    n = neyman_counts([0.9, 0.05, 0.05], [0.5, 0.01, 0.01], 60, 5)
    assert n == [50, 5, 5] and sum(n) == 60
    with pytest.raises(ValueError):
        neyman_counts([0.5, 0.5], [0.5, 0.5], 3, 2)


def _neyman_fleet():
    return study_from_dict(fleet(allocation="neyman", crossings=66, target_halfwidth=None)).fleet


def test_weighted_estimator_is_unbiased_under_the_neyman_allocation():
    """Synthetic indicator: stratum h is met with the known probability p_h; four batches,
    the second to fourth allocated by the Neyman rule from the counts of the batches before
    (as a study does). The mean of the stratified estimate (per batch, as the study's tables
    compute it) over many replications is the true share within 4 standard errors; the
    pooled per-stratum share, whose batch sizes depend on earlier outcomes, is measurably
    biased, and the unweighted share k / n far more."""
    fl = _neyman_fleet()
    strata = fl.strata()
    W = np.array([w for _, _, w in strata])
    W = W / W.sum()
    p_true = np.linspace(0.02, 0.6, len(strata))       # known stratum means
    share = float(W @ p_true)
    rng = np.random.default_rng(7)
    reps, est, pooled, naive, sizes = 4000, [], [], [], set()
    for _ in range(reps):
        counts = None
        ks, ns = [], []
        for b in range(4):
            plan = batch_plan(fl, b, counts)
            n_b = np.array([n for *_, n, _ in plan])
            sizes.add(tuple(n_b))
            ks.append(rng.binomial(n_b, p_true))
            ns.append(n_b)
            n_tot, k_tot = np.sum(ns, axis=0), np.sum(ks, axis=0)
            counts = [{"n": int(n), "k": [int(k), int(k)]} for n, k in zip(n_tot, k_tot)]
        est.append(stratified_share(np.array(ks).T, np.array(ns).T, W)["p"])
        pooled.append(stratified_share(k_tot, n_tot, W)["p"])
        naive.append(k_tot.sum() / n_tot.sum())
    est, pooled, naive = np.array(est), np.array(pooled), np.array(naive)
    se = est.std(ddof=1) / np.sqrt(reps)
    assert len(sizes) > 2                              # the allocation did adapt
    assert abs(est.mean() - share) < 4 * se            # unbiased within 4 standard errors
    assert abs(pooled.mean() - share) > 4 * se         # the pooled form is not, here
    assert abs(naive.mean() - share) > 10 * se         # nor, far more, the unweighted share
    # per batch and pooled agree when the allocation does not change (proportional)
    k2, n2 = np.array([[3, 5], [1, 0]]), np.array([[10, 10], [4, 4]])
    a = stratified_share(k2, n2, [0.7, 0.3])
    b = stratified_share(k2.sum(axis=1), n2.sum(axis=1), [0.7, 0.3])
    assert a["p"] == pytest.approx(b["p"], rel=1e-14) and \
        a["var"] == pytest.approx(b["var"], rel=1e-14)   # rounding only


def test_neyman_study_allocates_by_std_and_resumes_to_the_same_rows(tmp_path):
    s = study_from_dict(fleet(allocation="neyman", crossings=66, target_halfwidth=None))
    ref_dir = tmp_path / "ref"
    res = run_study(s, ref_dir, workers=1, plots=False)
    assert res.complete
    ref = read_rows(ref_dir)
    bs = batch_size(s.fleet)
    assert sorted(set(ref["batch"])) == [0, 1, 2] and len(ref) == 2 * 3 * bs
    # batch 0 proportional, batches 1 and 2 by the Neyman rule from the batches before
    per_batch = []
    for b in range(3):
        plan = batch_plan(s.fleet, b, stratum_counts(s, ref, 0, b) if b else None)
        got = stratum_counts(s, ref[ref["batch"] == b], 0, b + 1)
        assert [c["n"] for c in got] == [n for *_, n, _ in plan]
        per_batch.append([n for *_, n, _ in plan])
    assert per_batch[1] != per_batch[0]               # the allocation moved
    assert [sum(n) for n in per_batch] == [bs] * 3
    # the shares are the weighted estimate of the strata, per batch
    W = [w for _, _, w in s.fleet.strata()]
    flags = crossing_flags(ref)
    k = [[int(flags[(flags["vehicle"] == s.fleet.classes[iv].name) & (flags["speed_band"] == ih)
                    & (flags["batch"] == b)]["field3"].sum()) for b in range(3)]
         for iv, ih, _ in s.fleet.strata()]
    p = stratified_share(np.array(k), np.array(per_batch).T, W)["p"]
    table = traffic_table(ref, s.fleet).set_index("group")
    assert table.loc["all traffic", "p_field3"] == pytest.approx(p, rel=1e-12)  # same sums
    # lose every other chunk, resume: the same rows; on 2 workers too
    out = tmp_path / "out"
    shutil.copytree(ref_dir, out)
    files = sorted((out / "chunks").glob("chunk-*.parquet"))
    for f in files[1::2]:
        f.unlink()
    (out / "summary.json").unlink()
    again = run_study(s, out, workers=1, plots=False)
    assert again.n_run == len(files[1::2]) and again.complete
    assert rows_equal(read_rows(out), ref)
    run_study(s, tmp_path / "pool", workers=2, plots=False)
    assert rows_equal(read_rows(tmp_path / "pool"), ref)


@pytest.mark.parametrize("mc, fragment", [
    ({"allocation": "optimal"}, "monte_carlo.allocation: must be one of"),
    ({"allocation": "neyman", "stratified": False}, "needs stratified sampling")],
    ids=["unknown", "plain-sampling"])
def test_bad_allocation_names_the_key(mc, fragment):
    with pytest.raises(InputError, match=fragment):
        study_from_dict(fleet(**mc))
