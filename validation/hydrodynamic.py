#!/usr/bin/env python3
"""The water's load on the model test's peaks: each committed model test (S4 and S3)
posted over its committed window twice in a scratch copy, as committed and with the
water's load added (`icemill post --hydrodynamic`: the B-series open-water thrust and
torque, a quarter on each blade at 0.7 R on its spindle axis; exact afterwards, since the
water's load moves no ice). Writes validation/hydrodynamic/passes.csv: every blade pass
that neither post's window cuts, its force peak's time and its peaks without and with
the water (F filtered at 200 Hz, F raw, M about the centre, M about the spindle point,
the spindle torque); then validation/hydrodynamic/means.csv: per size the passes, the
means without and with, their ratio, and the measured means' ratio to each
(173.9 N and 17.06 N m, ../assets/reference/model_test.md).

    python3 validation/hydrodynamic.py [ICEMILL]

tests/validation.rs recomputes both tables from the same files.
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

CASES = [("S4", "validation/model-test-s4"), ("S3", "validation/model-test-s3")]
LOADS = ["F_N", "F_raw_N", "M_Nm", "spindle_M_Nm", "spindle_torque_Nm"]
MEASURED = {"F_N": 173.9, "F_raw_N": 173.9, "M_Nm": 17.06, "spindle_M_Nm": 17.06}
FILES = ["scene.yaml", "loads.csv", "energy.csv", "run.json", "mesh.json"]


def passes(icemill, case, extra):
    with open(os.path.join(case, "post", "post.json")) as f:
        w = json.load(f)["window_s"]
    with tempfile.TemporaryDirectory() as d:
        for name in FILES:
            if os.path.exists(os.path.join(case, name)):
                shutil.copy(os.path.join(case, name), d)
        subprocess.run([icemill, "post", d, "--window", f"{w[0]!r},{w[1]!r}"] + extra,
                       check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(d, "post", "pass_peaks.csv")) as f:
            return {(r["blade"], r["pass"]): r for r in csv.DictReader(f) if r["cut"] == "false"}


def main():
    icemill = sys.argv[1] if len(sys.argv) > 1 else "icemill"
    rows, means = [], []
    for size, case in CASES:
        dry, wet = passes(icemill, case, []), passes(icemill, case, ["--hydrodynamic"])
        both = sorted(set(dry) & set(wet), key=lambda k: (int(k[0]), int(k[1])))
        for k in both:
            rows.append([size, k[0], k[1], dry[k]["F_N_time_s"]]
                        + [v for l in LOADS for v in (dry[k][l], wet[k][l])])
        row = [size, len(both)]
        for l in LOADS:
            a = sum(float(dry[k][l]) for k in both) / len(both)
            b = sum(float(wet[k][l]) for k in both) / len(both)
            row += [f"{a:.6e}", f"{b:.6e}", f"{b / a:.6f}"]
        row += [f"{sum(float(x[k][l]) for k in both) / len(both) / MEASURED[l]:.6f}"
                for l in MEASURED for x in (dry, wet)]
        means.append(row)
    out = "validation/hydrodynamic"
    with open(os.path.join(out, "passes.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["size", "blade", "pass", "F_N_time_s"]
                   + [f"{l}_{s}" for l in LOADS for s in ("dry", "wet")])
        w.writerows(rows)
    with open(os.path.join(out, "means.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["size", "passes"] + [f"{l}_{s}" for l in LOADS for s in ("dry", "wet", "ratio")]
                   + [f"{l}_{s}_over_measured" for l in MEASURED for s in ("dry", "wet")])
        w.writerows(means)
    for r in means:
        print(r)


if __name__ == "__main__":
    main()
