#!/usr/bin/env python3
"""Pair two runs' blade passes, pass for pass: the passes of the same blade whose force
peaks lie within a quarter of a blade pass of each other (1/(4 Z n) s), neither cut by its
window, from each run's
`post/pass_peaks.csv`. Writes FINE/against_COARSE.csv: per pair the blade, the pass's
start, and for each load both runs' peaks and their ratio fine / coarse; then a row
`mean` of the peaks' means over the pairs and their ratio. Two more arguments name the
runs in the columns instead of `fine` and `coarse` (runs of one mesh that differ by an
effect). `--after T` pairs only FINE's passes whose force peaks after T s (a run resumed
from a changed checkpoint at T, whose passes before it are the other run's to the bit).

    python3 validation/pass_pairs.py validation/model-test-s3 validation/model-test-s4
    python3 validation/pass_pairs.py validation/confinement/model-test-s4 validation/model-test-s4 confined spec
    python3 validation/pass_pairs.py --after 0.1 validation/damaged-ice/S4-healed-0.10 validation/model-test-s4 healed damaged

tests/validation.rs recomputes the table from the two pass_peaks.csv files.
"""
import csv
import os
import sys

LOADS = ["F_N", "F_raw_N", "M_Nm", "spindle_M_Nm", "spindle_torque_Nm"]


def passes(run):
    with open(os.path.join(run, "post", "pass_peaks.csv")) as f:
        return [r for r in csv.DictReader(f) if r["cut"] == "false"]


def pairs(fine, coarse, quarter):
    out = []
    for a in fine:
        for b in coarse:
            if a["blade"] == b["blade"] and abs(float(a["F_N_time_s"]) - float(b["F_N_time_s"])) < quarter:
                out.append((a, b))
    return out


def quarter_pass(run):
    """1/(4 Z n) s from the run's scene."""
    blades = rps = None
    with open(os.path.join(run, "scene.yaml")) as f:
        for line in f:
            k, _, v = line.partition(":")
            v = v.split("#")[0].strip()
            if k.strip() == "blades":
                blades = int(v)
            elif k.strip() == "rotation_rps":
                rps = float(v)
    return 0.25 / (blades * rps)


def main():
    args = sys.argv[1:]
    after = float("-inf")
    if args[:1] == ["--after"]:
        after, args = float(args[1]), args[2:]
    fine, coarse = args[0], args[1]
    names = args[2:4] if len(args) > 3 else ["fine", "coarse"]
    mine = [p for p in passes(fine) if float(p["F_N_time_s"]) > after]
    found = pairs(mine, passes(coarse), quarter_pass(coarse))
    if not found:
        sys.exit("no pass of the same blade peaks at the same time in both runs")
    name = os.path.join(fine, "against_" + os.path.basename(coarse.rstrip("/")) + ".csv")
    head = ["blade", "start_s"]
    for l in LOADS:
        head += [f"{l}_{names[0]}", f"{l}_{names[1]}", f"{l}_ratio"]
    rows = []
    for a, b in found:
        row = [a["blade"], a["start_s"]]
        for l in LOADS:
            x, y = float(a[l]), float(b[l])
            row += [f"{x:.6e}", f"{y:.6e}", f"{x / y:.6f}"]
        rows.append(row)
    mean = ["mean", str(len(found))]
    for l in LOADS:
        x = sum(float(a[l]) for a, _ in found) / len(found)
        y = sum(float(b[l]) for _, b in found) / len(found)
        mean += [f"{x:.6e}", f"{y:.6e}", f"{x / y:.6f}"]
    rows.append(mean)
    tmp = name + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(head)
        w.writerows(rows)
    os.replace(tmp, name)
    print(name)
    for r in rows:
        print(",".join(r[:2]), "F", r[4], "F raw", r[7], "M", r[10], "M spindle", r[13])


if __name__ == "__main__":
    main()
