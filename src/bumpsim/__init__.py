"""bumpsim: vertical dynamics of road vehicles crossing speed bumps on rough roads.

A 4-DOF half car (body bounce and pitch, two unsprung masses) with unilateral tyre contact,
integrated with Newmark's method over a road profile at constant speed; the contact-force
history, the lift-off intervals and the deficit of adherent weight D(%) per 40 cm of road.
SI units throughout: [m], [s], [kg], [N], [rad].

The names below are imported on first use (PEP 562), so that ``import bumpsim`` and
``bumpsim --help`` stay fast; ``from bumpsim import simulate`` works as usual.
"""
__version__ = "0.1.0"


def _ctrl_c_at_start_up():
    """When this import starts the command line (``python -m bumpsim`` or the ``bumpsim``
    script), a Ctrl-C before :func:`bumpsim.cli.main` installs its own handler ends the
    process at once with one line and status 130: nothing has been written or started yet.
    A library import leaves SIGINT alone."""
    import os
    import sys
    orig = list(getattr(sys, "orig_argv", []))
    as_module = sys.argv[:1] == ["-m"] and any(
        a == "-m" and b in ("bumpsim", "bumpsim.__main__") for a, b in zip(orig, orig[1:]))
    main = sys.modules.get("__main__")
    as_script = os.path.basename(str(getattr(main, "__file__", "") or "")) == "bumpsim" \
        and getattr(main, "__spec__", None) is None
    if not (as_module or as_script):
        return
    import signal

    def interrupted(signum, frame):
        os.write(2, b"bumpsim: interrupted\n")
        os._exit(130)

    try:
        signal.signal(signal.SIGINT, interrupted)
    except ValueError:       # pragma: no cover - not the main thread
        pass


_ctrl_c_at_start_up()     # first: the command line's earliest moment in bumpsim

from .errors import InputError  # noqa: E402

# public name -> module that defines it (imported on first access)
_LAZY = {
    "Vehicle": "vehicles", "vehicle_preset": "vehicles",
    "FullCar": "fullcar", "full_car": "fullcar", "full_car_preset": "fullcar",
    "Profile": "road", "TwoTrackProfile": "road",
    "CrossingResult": "simulate", "simulate": "simulate", "SpeedProfile": "speedprofile",
    "read_profile": "io", "read_vehicle": "io", "write_profile_csv": "io",
    "QuarterCar": "quartercar", "simulate_quarter_car": "quartercar",
    "CrgSurface": "io.crg", "read_crg": "io.crg", "write_crg": "io.crg",
    "FoundObstacle": "road.detect", "find_obstacles": "road.detect",
    "simulate_to": "output", "stream_crossing": "stream",
}

__all__ = ["__version__", "InputError", "Vehicle", "vehicle_preset", "FullCar", "full_car",
           "full_car_preset", "Profile", "TwoTrackProfile", "simulate", "CrossingResult",
           "read_profile", "read_vehicle", "write_profile_csv", "QuarterCar",
           "simulate_quarter_car", "SpeedProfile", "CrgSurface", "read_crg", "write_crg", "FoundObstacle",
           "find_obstacles", "simulate_to", "stream_crossing"]


def __getattr__(name):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'bumpsim' has no attribute {name!r}")
    import importlib
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value          # later accesses skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


class _Package(type(__import__("sys"))):
    """The bumpsim module: importing the submodule ``bumpsim.simulate`` must not replace the
    function ``bumpsim.simulate`` (the import system sets the package attribute of a submodule
    to the module; with the lazy names above nothing would set it back)."""

    def __setattr__(self, name, value):
        if _LAZY.get(name) == name and type(value).__name__ == "module" \
                and getattr(value, "__name__", "") == f"{__name__}.{name}":
            value = getattr(value, name)
        super().__setattr__(name, value)


__import__("sys").modules[__name__].__class__ = _Package
