#!/usr/bin/env python3
"""Per-stage cost of a run over windows of simulated time, from its timing.csv.

    python3 validation/timing.py RUN_DIR [WINDOW_S]

For each window (default 0.05 s): wall seconds per simulated ms, then each stage's
microseconds per step (bulk, erosion, cohesive, propeller contact, ice-ice contact,
nodes, other), and last the stages' shares of the whole step over all windows after the
first.
"""
import csv
import sys

rows = list(csv.DictReader(open(sys.argv[1] + "/timing.csv")))
w = float(sys.argv[2]) if len(sys.argv) > 2 else 0.05
keys = ("bulk_s", "erosion_s", "cohesive_s", "contact_s", "ice_contact_s", "nodes_s", "other_s")
t0, later = 0.0, []
while True:
    sel = [r for r in rows if t0 < float(r["time_s"]) <= t0 + w]
    if not sel:
        break
    steps = sum(float(r["steps"]) for r in sel)
    wall = sum(float(r["wall_s"]) for r in sel)
    parts = " ".join(f"{k[:-2]}={1e6 * sum(float(r[k]) for r in sel) / steps:.0f}" for k in keys)
    print(f"{t0:.3f}-{t0 + w:.3f} s: {wall / (w * 1e3):6.2f} s/ms, {1e6 * wall / steps:.0f} us/step: {parts}")
    if t0 > 0.0:
        later += sel
    t0 += w
if later:
    total = sum(float(r["wall_s"]) for r in later)
    print("shares after the first window: " + ", ".join(
        f"{k[:-2]} {100 * sum(float(r[k]) for r in later) / total:.1f}%" for k in keys))
