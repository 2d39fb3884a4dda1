"""Command-line pieces for OpenCRG surfaces and the obstacle detector (shared by commands)."""
from __future__ import annotations

import math
from pathlib import Path

from ..errors import InputError


def add_crg_options(parser, *, lateral=True) -> None:
    """``--v`` (lateral line of a ``.crg`` road) and ``--crg-repair``."""
    g = parser.add_argument_group("OpenCRG roads (.crg)")
    if lateral:
        g.add_argument("--v", type=float, default=0.0, metavar="M",
                       help="lateral position of the profile on an OpenCRG surface [m], "
                            "positive to the left of its reference line (default 0)")
    g.add_argument("--crg-repair", action="store_true",
                   help="put back the CR bytes a text-mode copy removed from binary OpenCRG "
                        "data (only when the data are short of what the header asks for)")


def check_v(v) -> float:
    """The ``--v`` value, finite [m]."""
    if not math.isfinite(v):
        raise InputError(f"--v must be finite [m], got {v}")
    return float(v)


def profile_from_crg(args) -> int:
    """``bumpsim profile --from-crg FILE``: the profile along ``--v`` (or two tracks) as CSV."""
    from ..io import write_profile_csv
    from ..io.crg import read_crg

    out = Path(args.out)
    if not out.parent.is_dir():
        raise InputError(f"output folder {str(out.parent)!r} does not exist")
    v = check_v(args.v)
    surface = read_crg(args.from_crg, repair_line_endings=args.crg_repair)
    head = (f"bumpsim profile --from-crg {args.from_crg}: OpenCRG {surface.format}, "
            f"{surface.shape[0]} x {surface.shape[1]} grid, u {surface.u[0]:g}..{surface.u[-1]:g} "
            f"m, v {surface.v[0]:g}..{surface.v[-1]:g} m (v positive to the left); x = u")
    if args.track_width is not None:
        if not (math.isfinite(args.track_width) and args.track_width > 0):
            raise InputError(f"--track-width must be > 0 [m], got {args.track_width}")
        road = surface.tracks(v, args.track_width)
        left = road.left
        write_profile_csv(out, road, comment=f"{head}\nwheel lines at v = {v:g} "
                                             f"+/- {args.track_width / 2:g} m")
        print(f"wrote {out} (two tracks at v = {v:g} +/- {args.track_width / 2:g} m, "
              f"{len(left)} samples, {left.start:g}..{left.end:g} m)")
        return 0
    prof = surface.profile(v)
    write_profile_csv(out, prof, comment=f"{head}\nprofile along v = {v:g} m")
    print(f"wrote {out} (v = {v:g} m, {len(prof)} samples, {prof.start:g}..{prof.end:g} m)")
    return 0


def obstacles_text(found) -> list:
    """Lines describing the found obstacles."""
    if not found:
        return ["obstacles      none found"]
    lines = [f"obstacles      {len(found)} found (start .. end [m], height +- standard error "
             f"[mm], shape, preset)"]
    for o in found:
        lines.append(f"  {o.start:10.2f} .. {o.end:10.2f} m  {1e3 * o.height:6.1f} "
                     f"+- {1e3 * o.roughness:.2g} mm  {o.shape:<10s} {o.preset or '-':<9s} "
                     f"SNR {o.score:5.1f}")
    return lines


def found_starts(profile) -> list:
    """``(start [m], length [m], label)`` of the obstacles found on ``profile`` (reported on
    stderr), in the form of ``--obstacle-start X,LENGTH:LABEL`` (the length sets the D(%)
    window of obstacles longer than 1.20 m)."""
    import sys

    from ..road.detect import find_obstacles

    road = profile if getattr(profile, "tracks", 1) == 1 else profile.wheel_profile(None,
                                                                                     "centre")
    found = find_obstacles(road)
    for line in obstacles_text(found):
        print(f"bumpsim: {line.strip()}", file=sys.stderr)
    return [(o.start, getattr(o, "length", None), f"{o.preset or o.shape} at {o.start:.2f} m")
            for o in found]
