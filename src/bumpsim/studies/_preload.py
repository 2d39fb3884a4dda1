"""Start-up of study workers: the compiled kernels loaded once, before the first chunk.

The forkserver of the local process pool preloads :mod:`._forkserver_warm`, whose import calls
:func:`warm`: the server loads the kernels from the numba cache once and every worker forked
from it has them, so a worker's start-up is a fork. On Dask, :func:`register_dask_plugin`
registers a worker plugin that does the same on every worker of the cluster, also on one
started later (a worker restarted after it died).
"""
from __future__ import annotations

__all__ = ["warm", "load_kernels", "register_dask_plugin", "PLUGIN_NAME"]

#: Name of the Dask worker plugin (registering it again replaces it).
PLUGIN_NAME = "bumpsim-warm-up"


def load_kernels() -> None:
    """Load the compiled kernels (numba cache) in this process: one short crossing with each
    integrator."""
    from ..road import roughness_profile
    from ..road.obstacles import obstacle_preset
    from ..vehicles import vehicle_preset
    from .crossing import crossing_rows
    road = roughness_profile("none", 0, 12.0, 0.05).add(obstacle_preset("paper", 5.0))
    for method in ("newmark", "exact"):
        crossing_rows(vehicle_preset("passenger-car"), road, 10.0, dt=1e-3, obstacle_start=5.0,
                      covered_length=1.2, method=method)


def warm() -> bool:
    """:func:`load_kernels`; False if that failed (the first chunk then loads them, nothing
    else changes)."""
    try:
        load_kernels()
    except Exception:  # noqa: BLE001 - a preload must never stop the forkserver
        return False
    return True


def register_dask_plugin(client) -> None:
    """Register the warm-up plugin on a Dask cluster; returns when every current worker has
    loaded the kernels."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class WarmUp(WorkerPlugin):
        name = PLUGIN_NAME

        def setup(self, worker):
            from bumpsim.studies._preload import warm as _warm
            _warm()

    client.register_plugin(WarmUp(), name=PLUGIN_NAME)

