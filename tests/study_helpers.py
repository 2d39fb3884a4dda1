"""Set-ups shared by the study tests that run the ``bumpsim study`` command in a child process
(signals, killed schedulers and workers, SIGKILL and resume)."""
from __future__ import annotations

import subprocess
import sys

#: A small grid study (car, 4 speeds, 40 m roads, chunks of one road): ``name``,
#: ``realisations`` and ``seed`` filled in by :func:`grid_toml`.
_GRID = """\
name = "{name}"
vehicles = ["passenger-car"]
speeds_kmh = [30, 40, 50, 60]
roughness = ["average-principal"]
realisations = {realisations}
seed = {seed}
chunk_crossings = 4
[road]
length = 40.0
obstacle_at = 15.0
"""


def grid_toml(name, realisations, seed) -> str:
    """The TOML text of the small grid study."""
    return _GRID.format(name=name, realisations=realisations, seed=seed)


def study_command(toml, out, *options) -> list:
    """``python -m bumpsim study TOML --out OUT --no-progress --no-plots OPTIONS...``."""
    return [sys.executable, "-m", "bumpsim", "study", str(toml), "--out", str(out),
            "--no-progress", "--no-plots", *map(str, options)]


def start_study(toml, out, *options, stderr=subprocess.PIPE):
    """The study command started in its own session (a process group to signal or kill),
    stdout discarded, stderr as text."""
    return subprocess.Popen(study_command(toml, out, *options), stdout=subprocess.DEVNULL,
                            stderr=stderr, text=True, start_new_session=True)
