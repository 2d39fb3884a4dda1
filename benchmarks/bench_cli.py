"""Command-line start-up and the figures of issue 9, as ratios to baselines measured in the
same run: ``python -c pass`` (the interpreter's own start-up) and ``python -c "import numpy"``
(the floor of any command that computes).

* ``bumpsim --help`` (must not import numpy, pandas, numba, matplotlib; target < 0.3 s);
* ``bumpsim analyze`` of a 1 km profile at 5 cm, from a fresh process (target < 1 s), and the
  heavy packages it imports (none but numpy: its Welch PSD uses numpy's FFT, its IRI numpy's
  matrix products, so scipy.signal, scipy.linalg and numba stay unloaded);
* ``bumpsim vehicle heavy-truck``;
* the in-process analysis of that profile (without start-up).

Wall-clock times are the best of ``--repeat`` runs (default 5); on a busy machine they vary, the
ratios less. Run: ``python benchmarks/bench_cli.py``
"""
import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def wall(cmd, repeat):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    py = sys.executable
    with tempfile.TemporaryDirectory() as tmp:
        road = Path(tmp) / "road"
        subprocess.run([py, "-m", "bumpsim", "profile", "--length", "1000", "--dx", "0.05",
                        "--obstacle", "none", "--out", str(road)], check=True,
                       capture_output=True)
        base = wall([py, "-c", "pass"], args.repeat)
        print(f"{'baseline: python -c pass':40s} {base:7.3f} s")
        numpy_t = wall([py, "-c", "import numpy"], args.repeat)
        label = 'baseline: python -c "import numpy"'
        print(f"{label:40s} {numpy_t:7.3f} s = "
              f"{numpy_t / base:5.1f} x baseline")
        rows = [("bumpsim --help", [py, "-m", "bumpsim", "--help"], 0.3),
                ("bumpsim vehicle heavy-truck", [py, "-m", "bumpsim", "vehicle", "heavy-truck"],
                 None),
                ("bumpsim analyze (1 km at 5 cm)", [py, "-m", "bumpsim", "analyze", str(road)],
                 1.0)]
        for label, cmd, target in rows:
            t = wall(cmd, args.repeat)
            goal = f"  (target < {target:g} s: {'met' if t < target else 'NOT met'})" \
                if target else ""
            print(f"{label:40s} {t:7.3f} s = {t / base:5.1f} x baseline{goal}")
        code = ("import sys; from bumpsim.cli import main; main(['--help']); "
                "print(sorted({m.split('.')[0] for m in sys.modules} & "
                "{'numpy', 'pandas', 'numba', 'matplotlib', 'scipy'}))")
        loaded = subprocess.run([py, "-c", code], capture_output=True, text=True).stdout
        print(f"heavy modules imported by bumpsim --help: {loaded.strip().splitlines()[-1]}")
        code = ("import sys, contextlib, io; from bumpsim.cli import main\n"
                "with contextlib.redirect_stdout(io.StringIO()):\n"
                f"    main(['analyze', {str(road)!r}])\n"
                "print(sorted({m.split('.')[0] for m in sys.modules} & "
                "{'numpy', 'pandas', 'numba', 'matplotlib', 'scipy', 'pyarrow'}))")
        loaded = subprocess.run([py, "-c", code], capture_output=True, text=True).stdout
        print(f"heavy modules imported by bumpsim analyze: {loaded.strip().splitlines()[-1]}")

        import bumpsim
        from bumpsim.road.analysis import analyze_profile
        prof = bumpsim.read_profile(road)
        analyze_profile(prof)                              # numba cache, first call
        best = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            analyze_profile(prof)
            best = min(best, time.perf_counter() - t0)
        print(f"{'analyze_profile in-process (20 001 samples)':40s} {best:7.3f} s = "
              f"{best / base:5.1f} x baseline")


if __name__ == "__main__":
    main()
