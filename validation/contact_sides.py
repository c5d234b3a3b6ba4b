#!/usr/bin/env python3
"""Where the blade meets the ice: the key blade's contact by side over the first steady
pass at 0.5 and 0.8 m/s (d/40, S4 and S3, validation/contact-sides/). For each case: the mean over
its window (post.json's, the key blade's) of the ice nodes in contact with the blade's
back, face and edges and of the force's resultant on each, their shares, the contact
area they stand for (nodes times the hex's face, h^2), and the blade's mean F.
Writes validation/contact-sides/sides.csv.

    python3 validation/contact_sides.py

tests/validation.rs recomputes the table from the same files.
"""
import csv
import json
import os

ROOT = "validation/contact-sides"
CASES = [("d/40", "advance_mps=0.5"), ("d/40", "advance_mps=0.8"),
         ("S4", "S4/advance_mps=0.5"), ("S4", "S4/advance_mps=0.8"),
         ("S3", "S3/advance_mps=0.5"), ("S3", "S3/advance_mps=0.8")]
SIDES = ["back", "face", "edge"]


def key_blade(d):
    """A case's hex size, key blade, window, its loads.csv rows in the window, and the mean
    over them of one of the key blade's columns (named without `bladeK_`)."""
    with open(os.path.join(d, "post", "post.json")) as f:
        post = json.load(f)
    with open(os.path.join(d, "mesh.json")) as f:
        h = json.load(f)["ice"]["element_size_m"]
    key, (a, b) = post["key_blade"], post["window_s"]
    with open(os.path.join(d, "loads.csv")) as f:
        rs = [r for r in csv.DictReader(f) if a <= float(r["time_s"]) <= b]
    return h, key, a, b, rs, lambda c: sum(float(r[f"blade{key}_{c}"]) for r in rs) / len(rs)


def main():
    rows = []
    for size, case in CASES:
        d = os.path.join(ROOT, case)
        if not os.path.exists(d):
            continue
        h, key, a, b, rs, mean = key_blade(d)
        nodes = [mean(f"{s}_contact_nodes") for s in SIDES]
        force = [mean(f"{s}_F_N") for s in SIDES]
        area = h[0] * h[1]
        rows.append([size, case, key, a, b, len(rs), f"{mean('contact_nodes'):.6e}", f"{mean('F_N'):.6e}"]
                    + [f"{x:.6e}" for x in nodes] + [f"{x / sum(nodes):.6f}" for x in nodes]
                    + [f"{x * area * 1e6:.6e}" for x in nodes]
                    + [f"{x:.6e}" for x in force] + [f"{x / sum(force):.6f}" for x in force])
    with open(os.path.join(ROOT, "sides.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["size", "case", "key_blade", "window_start_s", "window_end_s", "rows", "contact_nodes_mean", "F_N_mean"]
                   + [f"{s}_contact_nodes_mean" for s in SIDES] + [f"{s}_nodes_share" for s in SIDES]
                   + [f"{s}_area_mm2" for s in SIDES]
                   + [f"{s}_F_N_mean" for s in SIDES] + [f"{s}_F_share" for s in SIDES])
        w.writerows(rows)
    for r in rows:
        print(r)
    patches()


# The key blade's whole contact patch (its nodes in contact times h^2, every side) and
# mean F over the first steady pass, S3 against S4: the advance's cases here and the
# rotation's 3 rps (S3 in rotation-s3/, whose run predates the sides' columns; S4 run
# here with them). Writes validation/contact-sides/patch.csv.
PATCHES = [("0.5 m/s", "S3", "validation/contact-sides/S3/advance_mps=0.5"),
           ("0.5 m/s", "S4", "validation/contact-sides/S4/advance_mps=0.5"),
           ("0.8 m/s", "S3", "validation/contact-sides/S3/advance_mps=0.8"),
           ("0.8 m/s", "S4", "validation/contact-sides/S4/advance_mps=0.8"),
           ("3 rps", "S3", "validation/rotation-s3/rotation_rps=3"),
           ("3 rps", "S4", "validation/contact-sides/S4/rotation_rps=3")]


def patches():
    rows = []
    for case, size, d in PATCHES:
        if not os.path.exists(d):
            continue
        h, key, a, b, rs, mean = key_blade(d)
        nodes = mean("contact_nodes")
        rows.append([case, size, d, key, a, b, len(rs), f"{mean('F_N'):.6e}", f"{nodes:.6e}",
                     f"{nodes * h[0] * h[1] * 1e6:.6e}"])
    with open(os.path.join(ROOT, "patch.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "size", "dir", "key_blade", "window_start_s", "window_end_s", "rows",
                    "F_N_mean", "contact_nodes_mean", "area_mm2"])
        w.writerows(rows)
    for r in rows:
        print(r)


if __name__ == "__main__":
    main()
