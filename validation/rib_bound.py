#!/usr/bin/env python3
"""What the ribs between the blades' bands could add to the load, at most
(validation/ribs/): from validation/advance-s3/advance.csv (each case's key blade over
its first steady pass at S3 and S4, 0.5 and 0.8 m/s, with its work split and eroded
share, recomputed from the runs by tests/validation.rs).

The ice a pass leaves of what it sweeps, 1 - e (e the eroded share), is the ribs the
blades' sections never pass through, less the crushed fringe. Crushed as the eroded ice
is, at the plastic work per eroded volume the same case measured, it would add
c W (1 - e) / e to the propeller's work W over the pass (c the crushing share), friction
left as it is. At one rotation speed the key blade's mean force follows W (the
check below: from 0.5 to 0.8 m/s the ratio of the forces over the ratio of the works),
so the same factor bounds what crushing the ribs could add to the mean force.

    python3 validation/rib_bound.py     # validation/ribs/ribs.csv

tests/validation.rs recomputes the table from advance.csv.
"""
import csv
import os

SOURCE = "validation/advance-s3/advance.csv"
OUT = "validation/ribs/ribs.csv"


def rows():
    with open(SOURCE) as f:
        cases = [c for c in csv.DictReader(f) if "/" not in c["advance_mps"]]
    out = []
    for c in cases:
        e, share, w = float(c["eroded_share"]), float(c["crushing_share"]), float(c["work_J"])
        f_mean = float(c["F_N_mean"])
        added = share * w * (1.0 - e) / e
        factor = (w + added) / w
        base = next(b for b in cases if b["size"] == c["size"] and float(b["advance_mps"]) == 0.5)
        follows = (f_mean / float(base["F_N_mean"])) / (w / float(base["work_J"]))
        out.append([c["size"], c["advance_mps"], c["key_blade"], f"{e:.6f}", f"{1.0 - e:.6f}",
                    f"{share:.6f}", f"{w:.6e}", f"{added:.6e}", f"{factor:.6f}",
                    f"{f_mean:.6e}", f"{f_mean * factor:.6e}", f"{follows:.6f}"])
    return out


def main():
    table = rows()
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    tmp = OUT + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["size", "advance_mps", "key_blade", "eroded_share", "left_share", "crushing_share",
                    "work_J", "ribs_crushing_J", "work_factor", "F_N_mean", "F_N_mean_ribs_crushed",
                    "F_over_work_against_0.5"])
        w.writerows(table)
    os.replace(tmp, OUT)
    for r in table:
        print(",".join(r))


if __name__ == "__main__":
    main()
