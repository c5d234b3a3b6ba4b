"""Where the propeller's work goes over a window, and the ice removed there, per run.

    python3 validation/window_ledger.py T0 T1 RUN_DIR [RUN_DIR ...]

From each run's energy.csv (the cumulative ledger) and mesh.json (the hex size): over
[T0, T1] the propeller's work, and its parts dissipated by crushing (plastic), friction
and fracture, and taken out with the eroded hexes (their kinetic and elastic energy);
the volume of the hexes eroded there against the volume the disc sweeps out of the ice
(the advance times the section of the sheet inside the tip circle: cutting depth h under
a circle of radius R); the plastic work per eroded volume against the area under the
run's softening curve (the energy one hex takes to erode, with the strains scaled as the
run scaled them); and from loads.csv the key blade's (the largest mean resultant over the
window, as `icemill post` picks it) mean friction force against its mean resultant force.
"""

import csv
import json
import math
import os
import re
import sys


def rows(path):
    with open(path) as f:
        r = csv.DictReader(f)
        return [{k: float(v) for k, v in row.items()} for row in r]


def at(data, t):
    # the last row at or before t (the ledger is cumulative)
    best = data[0]
    for row in data:
        if row["time_s"] <= t + 1e-12:
            best = row
        else:
            break
    return best


def segment_area(radius, depth):
    # the circular segment of depth `depth` of a circle of radius `radius`
    d = radius - depth
    return radius * radius * math.acos(d / radius) - d * math.sqrt(radius * radius - d * d)


def num(text, key, default=None):
    # a number field of a scene.yaml, by its key (None or the default when absent or null)
    m = re.search(r"^\s*%s:\s*([0-9.eE+-]+)\s*$" % key, text, re.M)
    return float(m.group(1)) if m else default


def law_area(text, mesh):
    # the area under the softening curve to erosion, with the run's strains (J/m3)
    sy = num(text, "yield_stress_kpa", 200.0) * 1e3
    r = num(text, "residual_yield_ratio", 0.05)
    ec = num(text, "crushed_strain", 0.35)
    ef = num(text, "failure_strain", 0.5)
    layer = num(text, "crushed_layer_mm")
    scale = 1.0
    if layer:
        h = mesh["ice"]["element_size_m"]
        scale = layer * 1e-3 / (h[0] * h[1] * h[2]) ** (1.0 / 3.0)
    ec, ef = ec * scale, ef * scale
    sr = r * sy
    return 0.5 * (sy + sr) * ec + sr * (ef - ec), scale


def main(args):
    if len(args) < 3:
        sys.exit(__doc__)
    t0, t1 = float(args[0]), float(args[1])
    print("| run | h [mm] | crush band scale | propeller work [J] | plastic | friction | fracture | eroded (energy out) | eroded volume [cm^3] | swept [cm^3] | eroded / swept | plastic per eroded volume [kJ/m^3] | curve's area [kJ/m^3] | key blade: friction / F, means [N] |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for run in args[2:]:
        e = rows(os.path.join(run, "energy.csv"))
        mesh = json.load(open(os.path.join(run, "mesh.json")))
        a, b = at(e, t0), at(e, t1)
        d = {k: b[k] - a[k] for k in b}
        hx, hy, hz = mesh["ice"]["element_size_m"]
        vol = hx * hy * hz
        eroded = -(d["live_hexes"]) * vol
        # the scene: advance speed, cutting depth, diameter
        scene = open(os.path.join(run, "scene.yaml")).read()
        v = num(scene, "advance_mps")
        depth = num(scene, "cutting_depth_mm") * 1e-3
        radius = 0.5 * num(scene, "diameter_mm") * 1e-3
        swept = v * (b["time_s"] - a["time_s"]) * segment_area(radius, depth)
        area, scale = law_area(scene, mesh)
        w = d["external_work_J"]
        loads = [r for r in rows(os.path.join(run, "loads.csv")) if t0 < r["time_s"] <= t1 + 1e-12]
        # the key blade: the one with the largest mean resultant over the window (post's rule)
        blades = sum(1 for k in loads[0] if k.startswith("blade") and k.endswith("_F_N") and "friction" not in k)
        key = max(range(blades), key=lambda b: sum(r["blade%d_F_N" % b] for r in loads))
        fric = sum(r["blade%d_friction_F_N" % key] for r in loads) / len(loads)
        force = sum(r["blade%d_F_N" % key] for r in loads) / len(loads)
        share = lambda k: "%.3f (%.0f%%)" % (d[k], 100 * d[k] / w)
        print(
            "| %s | %.2f | %.4f | %.3f | %s | %s | %s | %s | %.1f | %.1f | %.2f | %.1f | %.1f | %.2f / %.2f = %.0f%% |"
            % (
                os.path.basename(os.path.normpath(run)),
                1e3 * vol ** (1 / 3),
                scale,
                w,
                share("plastic_J"),
                share("friction_J"),
                share("fracture_J"),
                share("eroded_J"),
                1e6 * eroded,
                1e6 * swept,
                eroded / swept,
                1e-3 * d["plastic_J"] / eroded if eroded > 0 else float("nan"),
                1e-3 * area,
                fric,
                force,
                100 * fric / force,
            )
        )


if __name__ == "__main__":
    main(sys.argv[1:])
