#!/usr/bin/env python3
"""Where the ice eroded between two frames lies, by radius about the shaft.

    python3 validation/eroded_by_radius.py RUN_DIR FRAME_A FRAME_B [RUN_DIR ...]

For each run directory (with its `frames/`, which the committed cases do not keep: run
the case again): the hexes present in ice frame FRAME_A and gone in FRAME_B (matched by
their reference centroids, the frame's points less their displacement), counted outside
the tip circle (r >= D/2), inside the cut radii (D/2 - h <= r < D/2) and inside them
(r < D/2 - h). The eroded volume that `post.json` -> `removal` sets against the swept
volume and the blades' reach is the sum. Needs meshio and numpy.
"""
import re
import sys

import meshio
import numpy as np


def num(text, key):
    return float(re.search(r"^\s*%s:\s*([0-9.eE+-]+)\s*$" % key, text, re.M).group(1))


def centroids(run, frame):
    m = meshio.read(f"{run}/frames/ice_{frame:05d}.vtu")
    ref = m.points - m.point_data["displacement"]
    return ref[m.cells_dict["hexahedron"]].mean(axis=1)


def keys(c):
    return set(map(tuple, np.round(c * 1e6).astype(np.int64)))


def main(args):
    if len(args) < 3 or len(args) % 3:
        sys.exit(__doc__)
    print("| run | frames | eroded hexes | outside the tip circle | in the cut radii | inside them |")
    print("|---|---|---:|---:|---:|---:|")
    for i in range(0, len(args), 3):
        run, a, b = args[i], int(args[i + 1]), int(args[i + 2])
        scene = open(f"{run}/scene.yaml").read()
        r_tip = 0.5e-3 * num(scene, "diameter_mm")
        r_in = r_tip - 1e-3 * num(scene, "cutting_depth_mm")
        gone = np.array(sorted(keys(centroids(run, a)) - keys(centroids(run, b))), dtype=float)
        r = np.hypot(gone[:, 1], gone[:, 2]) * 1e-6 if len(gone) else np.zeros(0)
        n = len(r)
        out, inner = int((r >= r_tip).sum()), int((r < r_in).sum())
        share = (lambda k: f"{k} ({k / n:.1%})") if n else str
        print(f"| {run} | {a} to {b} | {n} | {share(out)} | {share(n - out - inner)} | {share(inner)} |")


if __name__ == "__main__":
    main(sys.argv[1:])
