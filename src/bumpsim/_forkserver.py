"""The forkserver of a study's local process pool, started on its own (standard library only,
so that the command line can start it before it imports numpy, pandas and numba itself).

The server preloads ``bumpsim.studies`` and :mod:`bumpsim.studies._forkserver_warm` (the
compiled kernels), about 1-1.4 s of one core; every pool worker is then a fork of it. Started
at the beginning of ``bumpsim study --workers N``, the preload runs while the command imports
bumpsim and checks the study, so that the workers are ready by the first chunk.
"""
from __future__ import annotations

import multiprocessing as mp
import signal

__all__ = ["PRELOAD", "start"]

#: Modules the forkserver imports before it forks any worker.
PRELOAD = ["bumpsim.studies", "bumpsim.studies._forkserver_warm"]


def start():
    """Start the forkserver (and the resource tracker) if not running; return the
    ``"forkserver"`` context. Idempotent.

    Both are started with SIGINT blocked in the calling thread (the mask is inherited across
    exec): a Ctrl-C during their start-up reaches this process only, whose study stops its
    pool itself."""
    from multiprocessing import forkserver, resource_tracker
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(PRELOAD)
    resource_tracker.ensure_running()   # masks SIGINT itself, unmasks it when done
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        forkserver.ensure_running()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
    return ctx
