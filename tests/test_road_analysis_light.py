"""The profile analysis without scipy.signal, scipy.linalg or numba on its path: the numpy Welch
PSD against scipy.signal.welch, the numpy matrix exponential against scipy.linalg.expm and a
closed form, the plain-Python IRI loop against the compiled one, and the modules that
``bumpsim analyze`` imports."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from bumpsim.road import Profile, synthesize
from bumpsim.road import analysis as an


def _walk(m, seed, trend=0.01):
    """A random-walk profile with a grade: large low-frequency content, as measured roads."""
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.standard_normal(m)) * 1e-3 + trend * np.arange(m)


@pytest.mark.parametrize("m, nperseg, spacing", [
    (20001, 2048, 0.05), (1000, 1000, 0.1), (999, 101, 0.25), (37, 8, 0.3), (5000, 333, 0.01),
    (4097, 4096, 0.05)],
    ids=["1km-5cm", "one-segment", "odd-nperseg", "short", "odd-1cm", "one-segment-plus-one"])
def test_welch_equals_scipy_signal_welch(m, nperseg, spacing):
    z = _walk(m, seed=m)
    n, g = an.welch_periodograms(z, spacing, nperseg)
    n_ref, g_ref = scipy.signal.welch(z, fs=1.0 / spacing, window="hann", nperseg=nperseg,
                                      detrend="linear", scaling="density")
    np.testing.assert_array_equal(n, n_ref)
    # round-off: the linear detrend of a 10 mm/sample grade leaves errors of eps times the
    # trend in either implementation, about 1e-12 of the largest density
    np.testing.assert_allclose(g, g_ref, rtol=1e-9, atol=1e-11 * g_ref.max())


def test_welch_psd_of_a_synthesised_road_equals_scipy():
    p = synthesize("C", 300.0, 0.05, 3)
    n, g = an.welch_psd(p)
    n_ref, g_ref = scipy.signal.welch(np.asarray(p.z), fs=20.0, window="hann", nperseg=2048,
                                      detrend="linear", scaling="density")
    np.testing.assert_array_equal(n, n_ref)
    np.testing.assert_allclose(g, g_ref, rtol=1e-9, atol=1e-12 * g_ref.max())  # round-off


def test_welch_of_a_pure_line_is_zero():
    """Physical property: the linear detrend removes a grade entirely."""
    _, g = an.welch_periodograms(0.03 * np.arange(512) + 1.0, 0.1, 128)
    assert np.max(g) < 1e-25        # round-off of a 1.5 m rise [m^3]


def test_welch_rejects_a_segment_longer_than_the_samples():
    with pytest.raises(an.InputError, match="nperseg"):
        an.welch_periodograms(np.zeros(10), 0.1, 11)


@pytest.mark.parametrize("dx", [1e-4, 0.01, 0.05, 0.25, 0.3048, 1.0],
                         ids=["0.1mm", "1cm", "5cm", "25cm", "1ft", "1m"])
def test_expm_equals_scipy_linalg_expm(dx):
    st, pr = an.golden_car_matrices(dx)
    A, B = an.golden_car_system()
    aug = np.zeros((5, 5))
    aug[:4, :4], aug[:4, 4] = A, B
    ref = scipy.linalg.expm(aug * dx / an.IRI_SPEED)
    # round-off of the 2^s squarings (s <= 7 here) in either method
    np.testing.assert_allclose(st, ref[:4, :4], rtol=1e-12, atol=1e-13 * np.abs(ref).max())
    np.testing.assert_allclose(pr, ref[:4, 4], rtol=1e-12, atol=1e-13 * np.abs(ref).max())


def test_expm_closed_forms():
    """exp of a rotation generator is a rotation, of a diagonal matrix the exponentials."""
    t = np.array([0.0, 0.3, 2.0, 40.0])
    gen = np.zeros((t.size, 2, 2))
    gen[:, 0, 1], gen[:, 1, 0] = t, -t
    rot = an._expm(gen)
    np.testing.assert_allclose(rot[:, 0, 0], np.cos(t), atol=1e-13)   # round-off, s <= 7
    np.testing.assert_allclose(rot[:, 0, 1], np.sin(t), atol=1e-13)
    d = an._expm(np.array([np.diag([-3.0, 0.5, 7.0])]))[0]
    np.testing.assert_allclose(np.diag(d), np.exp([-3.0, 0.5, 7.0]), rtol=1e-14)
    np.testing.assert_array_equal(d - np.diag(np.diag(d)), 0.0)


@pytest.mark.parametrize("kinds", [1, 7], ids=["regular", "irregular"])
def test_python_loop_equals_compiled_loop(kinds):
    rng = np.random.default_rng(kinds)
    st, pr = an.golden_car_matrices(rng.uniform(0.01, 0.3, kinds))
    idx = rng.integers(0, kinds, 5000).astype(np.int64)
    u = rng.standard_normal(idx.size) * 1e-3
    z0 = np.array([1e-3, 0.0, 1e-3, 0.0])
    plain = an._run(st, pr, idx, u, z0, compiled=False)
    fast = an._run(st, pr, idx, u, z0, compiled=True)
    np.testing.assert_array_equal(plain, fast)       # the same operations in the same order
    assert np.all(np.isfinite(plain)) and plain.max() > 0


def test_window_sequential_python_equals_compiled():
    x = np.cumsum(np.random.default_rng(2).uniform(0.02, 0.2, 400))
    y = _walk(x.size, 5)
    np.testing.assert_array_equal(an._window_sequential_loop(x, y, 0.25),
                                  an._jit(an._window_sequential_loop)(x, y, 0.25))


def test_analyze_imports_neither_scipy_nor_numba(tmp_path):
    """`bumpsim analyze` of a CSV profile loads numpy only (the start-up is most of its time):
    its result equals the in-process analysis."""
    p = synthesize("B", 200.0, 0.05, 1)
    path = tmp_path / "road.csv"
    np.savetxt(path, np.column_stack([p.x, p.z]), delimiter=",", header="x_m,z_m",
               comments="")
    code = ("import contextlib, io, json, sys\n"
            "from bumpsim.cli import main\n"
            "buf = io.StringIO()\n"
            "with contextlib.redirect_stdout(buf):\n"
            f"    rc = main(['analyze', {str(path)!r}, '--json'])\n"
            "heavy = {'scipy', 'numba', 'pandas', 'matplotlib', 'pyarrow', 'dask', 'bokeh'}\n"
            "print(json.dumps({'rc': rc, 'out': json.loads(buf.getvalue()),\n"
            "                  'heavy': sorted({m.split('.')[0] for m in sys.modules} & heavy)}))\n")
    res = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True,
                                    text=True, check=True).stdout)
    assert res["rc"] == 0
    assert res["heavy"] == []
    from bumpsim.io import read_profile
    ref = an.analyze_profile(read_profile(path))
    assert math.isclose(res["out"]["iri_m_per_km"], ref["iri_m_per_km"], rel_tol=1e-12)
    assert math.isclose(res["out"]["gd_n0_m3"], ref["gd_n0_m3"], rel_tol=1e-12)
    assert res["out"]["iso_class"] == ref["iso_class"] == "B"

