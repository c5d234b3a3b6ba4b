#!/usr/bin/env python3
"""The key blade's load over a window, split along its own turning frame.

For each run directory: the busiest blade over the window (the largest mean resultant
force, as `icemill post` picks its key blade), the means of its force in the blade's
turning frame (`bladeK_rot_Fx_N`: axial; `rot_Fy`: tangential, in the plane of rotation;
`rot_Fz`: radial, + outward), of its resultant F and its friction part, its mean contacts
(ice nodes, and face points with `contact.ice_face_points`), and from `energy.csv` the
window's external work, plastic work, friction and eroded energy (all blades).

    python3 validation/blade_frame.py START END DIR [DIR ...]
"""

import csv
import statistics
import sys


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def at(table, t):
    return min(table, key=lambda r: abs(float(r["time_s"]) - t))


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    lo, hi = float(sys.argv[1]), float(sys.argv[2])
    print(
        "| run | blade | F mean, std (N) | axial Fx | tangential Fy | radial Fz | friction | contacts "
        "| external, plastic, friction, eroded (J) |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for d in sys.argv[3:]:
        loads = rows(f"{d}/loads.csv")
        w = [r for r in loads if lo <= float(r["time_s"]) <= hi]
        if not w:
            sys.exit(f"{d}: no loads.csv rows in [{lo}, {hi}] s")
        blades = 0
        while f"blade{blades}_F_N" in w[0]:
            blades += 1
        b = max(range(blades), key=lambda k: sum(float(r[f"blade{k}_F_N"]) for r in w))

        def mean(col):
            return statistics.fmean(float(r[col]) for r in w)

        f = [float(r[f"blade{b}_F_N"]) for r in w]
        contacts = f"blade{b}_contact_nodes"
        c = f"{mean(contacts):.1f}" if contacts in w[0] else "-"
        energy = rows(f"{d}/energy.csv")
        a, e = at(energy, lo), at(energy, hi)

        def gain(col):
            return float(e[col]) - float(a[col])

        print(
            f"| {d} | {b} | {statistics.fmean(f):.2f}, {statistics.pstdev(f):.2f} "
            f"| {mean(f'blade{b}_rot_Fx_N'):.1f} | {mean(f'blade{b}_rot_Fy_N'):.1f} "
            f"| {mean(f'blade{b}_rot_Fz_N'):.1f} | {mean(f'blade{b}_friction_F_N'):.1f} | {c} "
            f"| {gain('external_work_J'):.3f}, {gain('plastic_J'):.3f}, "
            f"{gain('friction_J'):.3f}, {gain('eroded_J'):.4f} |"
        )


if __name__ == "__main__":
    main()
