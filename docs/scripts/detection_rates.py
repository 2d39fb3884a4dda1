"""Detection rates of ``bumpsim.find_obstacles`` on synthetic roads (the tables in docs/road.md).

For each ISO 8608 class A..D (geometric mean) and each preset, one bump at 60 m on 120 m of
roughness (dx = 5 cm), over ``--seeds`` seeds: the share of roads on which it is found (a
detection starting within 1 m), found with its start and end within 0.1 m, with its height
within 5 mm, and with the right preset; the largest height error seen and the mean reported
standard error; and the false detections per km on roads without bumps. Also prints the
smallest standard error of the height the roughness allows under the white-slope model
(sqrt(N / integral b'^2), N = 2 pi^2 Gd(n0) n0^2) for comparison.

``--measured`` counts the detections on the measured roads of ``validation_data`` (every
0.1 m line of the Belgian-block OpenCRG track, the two Sorel profiles) with the default
method and with ``spectrum="white"`` (the white-slope method of bumpsim 0.1).

    python docs/scripts/detection_rates.py --seeds 20 --km 5
    python docs/scripts/detection_rates.py --spectrum white --seeds 20 --km 5
    python docs/scripts/detection_rates.py --measured
"""
import argparse
import math
from pathlib import Path

import numpy as np

import bumpsim
from bumpsim.road import ISO_CLASSES, add_obstacles, obstacle_preset, roughness_profile
from bumpsim.road.detect import find_obstacles
from bumpsim.road.psd import ISO_N0

PRESETS = ["it-50", "it-40", "it-30", "watts", "us-hump", "us-table", "sinusoidal"]
SAME = {"it-30": {"it-30", "paper"}, "sinusoidal": {None}}
VALIDATION = Path("/work/shared/validation_data")


def height_standard_error(ob, gd):
    x = np.linspace(ob.start - 0.01, ob.end + 0.01, 200001)
    b = ob.height_at(x) / ob.height
    return math.sqrt(2 * math.pi ** 2 * gd * ISO_N0 ** 2 / np.sum(np.diff(b) ** 2 / np.diff(x)))


def synthetic(args):
    print(f"spectrum = {args.spectrum}")
    print("| class | preset | white sigma_h [mm] | found | start and end <= 0.1 m | "
          "height <= 5 mm | right preset | largest height error [mm] | "
          "mean reported sigma [mm] |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for cls in "ABCD":
        for name in PRESETS:
            ob = obstacle_preset(name, 60.0)
            n = found = pos = hgt = pre = 0
            worst, sigmas = 0.0, []
            for seed in range(100, 100 + args.seeds):
                road = add_obstacles(roughness_profile(cls, seed=seed, length=120.0), [ob])
                hits = [f for f in find_obstacles(road, spectrum=args.spectrum)
                        if abs(f.start - ob.start) < 1.0]
                n += 1
                if not hits:
                    continue
                f = hits[0]
                found += 1
                pos += abs(f.start - ob.start) <= 0.1 and abs(f.end - ob.end) <= 0.1
                hgt += abs(f.height - ob.height) <= 0.005
                pre += f.preset in SAME.get(name, {name})
                worst = max(worst, abs(f.height - ob.height))
                sigmas.append(f.roughness)
            sig = 1e3 * height_standard_error(ob, ISO_CLASSES[cls])
            mean_sigma = f"{1e3 * np.mean(sigmas):.3f}" if sigmas else "-"
            print(f"| {cls} | {name} | {sig:.1f} | {found / n:.0%} | {pos / n:.0%} | "
                  f"{hgt / n:.0%} | {pre / n:.0%} | {1e3 * worst:.2f} | {mean_sigma} |",
                  flush=True)
    print()
    print("| class | km | false detections | per km |")
    print("|---|---:|---:|---:|")
    for cls in "ABCD":
        false = sum(len(find_obstacles(roughness_profile(cls, seed=500 + k, length=1000.0),
                                       spectrum=args.spectrum))
                    for k in range(args.km))
        print(f"| {cls} | {args.km} | {false} | {false / args.km:.2f} |", flush=True)


def measured(args):
    roads = []
    crg = VALIDATION / "opencrg" / "belgian_block.crg"
    if crg.is_file():
        surface = bumpsim.read_crg(crg, repair_line_endings=True)
        vs = np.round(np.arange(-1.7, 1.7001, 0.1), 3)
        roads.append((f"Belgian block, {vs.size} lines v = -1.7..1.7 m",
                      [surface.profile(float(v)) for v in vs]))
    for name in ("sorel_profile_1.txt", "sorel_profile_2.txt"):
        path = VALIDATION / "iri" / name
        if path.is_file():
            xz = np.loadtxt(path)
            roads.append((f"Sorel {name}", [bumpsim.Profile(xz[:, 0], xz[:, 1])]))
    print("| road | detections, default | detections, white |")
    print("|---|---:|---:|")
    for label, profiles in roads:
        counts = [sum(len(find_obstacles(p, spectrum=s)) for p in profiles)
                  for s in ("estimated", "white")]
        print(f"| {label} | {counts[0]} | {counts[1]} |", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--km", type=int, default=5, help="km of each class for false positives")
    ap.add_argument("--spectrum", default="estimated", choices=["estimated", "white"])
    ap.add_argument("--measured", action="store_true",
                    help="count detections on the measured roads of validation_data")
    args = ap.parse_args()
    if args.measured:
        measured(args)
    else:
        synthetic(args)


if __name__ == "__main__":
    main()
