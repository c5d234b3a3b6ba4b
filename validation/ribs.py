#!/usr/bin/env python3
"""The ice the blades leave behind them: the ribs between the bands they cut.

    python3 validation/ribs.py RUN_DIR FRAME [RUN_DIR FRAME ...]

For each run directory (with its `frames/`, which the committed cases do not keep: run
the case again) and frame number: the hexes whose reference centroid (the frame's
points less their displacement) lies inside the tip circle (r < D/2 about the shaft) and
aft of the blades' hindmost point in the radii that cut the ice (r >= D/2 - h, from the
frame's propeller), against the hexes there in frame 0. Every blade has passed that ice
over all of its depth, so what is left there is what no blade removed: the ribs between
the bands the blades' sections reach (`src/post/reach.rs`), less the crushed fringe.
Needs meshio and numpy.
"""
import re
import sys

import meshio
import numpy as np


def num(text, key):
    m = re.search(r"^\s*%s:\s*([0-9.eE+-]+)\s*$" % key, text, re.M)
    return float(m.group(1))


def centroids(run, frame):
    m = meshio.read(f"{run}/frames/ice_{frame:05d}.vtu")
    ref = m.points - m.point_data["displacement"]
    return ref[m.cells_dict["hexahedron"]].mean(axis=1)


def main(args):
    if len(args) < 2 or len(args) % 2:
        sys.exit(__doc__)
    print("| run | frame | blades in the cut radii, x (m) | hexes behind them at t = 0 | left | share left |")
    print("|---|---:|---|---:|---:|---:|")
    for run, frame in zip(args[::2], map(int, args[1::2])):
        scene = open(f"{run}/scene.yaml").read()
        r_tip = 0.5e-3 * num(scene, "diameter_mm")
        r_in = r_tip - 1e-3 * num(scene, "cutting_depth_mm")
        prop = meshio.read(f"{run}/frames/propeller_{frame:05d}.vtu").points
        cut = np.hypot(prop[:, 1], prop[:, 2]) >= r_in
        fore, hind = prop[cut, 0].min(), prop[cut, 0].max()
        counts = []
        for f in (0, frame):
            c = centroids(run, f)
            counts.append(int(((np.hypot(c[:, 1], c[:, 2]) < r_tip) & (c[:, 0] > hind)).sum()))
        n0, n = counts
        print(f"| {run} | {frame} | {fore:.4f} to {hind:.4f} | {n0} | {n} | "
              + (f"{n / n0:.3f} |" if n0 else "– |"))


if __name__ == "__main__":
    main(sys.argv[1:])
