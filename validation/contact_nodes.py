#!/usr/bin/env python3
"""How much of the key blade's load over the window is the number of ice nodes touching it.

    python3 validation/contact_nodes.py CASE_DIR [CASE_DIR ...]

For each case (a run directory with `post/post.json` and a `loads.csv` that has
`bladeK_contact_nodes`, runs since 2026-12-21): over the post's window, the key blade's
force F (each output interval's mean), its ice nodes in contact N, the force per node
F/N, and R^2, the share of F's variance that a straight line in N explains.

Node-to-surface contact pushes each ice node inside the blade back on its own. What it
adds to the load over the nodes' number is in the force per node, the 1 - R^2 left over;
removing all of that (the most any smoother contact could) would lower F's std to
sqrt(R^2) of itself. Needs numpy.
"""
import csv
import json
import sys

import numpy as np


def main(cases):
    print("case | nodes mean, std | F mean, std (N) | F/N mean (N), cv | R^2 | std at most removed")
    for case in cases:
        post = json.load(open(f"{case}/post/post.json"))
        key, (a, b) = post["key_blade"], post["window_s"]
        rows = list(csv.DictReader(open(f"{case}/loads.csv")))
        if f"blade{key}_contact_nodes" not in rows[0]:
            print(f"{case}: no blade{key}_contact_nodes in loads.csv (ran before the count)")
            continue
        t = np.array([float(r["time_s"]) for r in rows])
        inside = (t >= a) & (t <= b)
        f = np.array([float(r[f"blade{key}_F_N"]) for r in rows])[inside]
        n = np.array([float(r[f"blade{key}_contact_nodes"]) for r in rows])[inside]
        touching = n > 0.5
        q = f[touching] / n[touching]
        r2 = np.corrcoef(f, n)[0, 1] ** 2
        print(
            f"{case} | {n.mean():.1f}, {n.std():.1f} | {f.mean():.2f}, {f.std():.2f} | "
            f"{q.mean():.3f}, {q.std() / q.mean():.2f} | {r2:.2f} | {100 * (1 - np.sqrt(r2)):.0f}%"
        )


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
