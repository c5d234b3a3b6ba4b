"""What a blade pass crushes that the passes before had already damaged, from two ice frames.

    python3 validation/damaged_ice.py RUN_DIR T0 T1 [EPS_C EPS_F RESIDUAL]

Reads the run's ice frames (`ice.pvd`) nearest to T0 (the pass's start) and T1 (its
end). The hexes alive at T0 and gone at T1 are the ones the pass eroded; those alive at
both whose plastic strain grew are the ones it crushed and left. For each set it prints
the share already yielded at T0 (eps_p > 0, > 0.01, >= eps_c), the mean strength left
(SPEC §4's linear softening: sigma_Y at 0 to the residual ratio at eps_c), and the share
of the crushing work to erosion that the damage had already done:
sum (W(0) - W(eps_0)) / sum W(0), with W(e) the area under the law from e to eps_f per
unit volume. A pass that erodes only intact hexes gives 0; one that erodes hexes already
at the residual gives nearly 1.

The law's strains and residual ratio default to SPEC's (0.35, 0.5, 0.05); the strength
is given as a share of sigma_Y. Needs meshio and
numpy (`pip install meshio numpy`).
"""

import os
import sys
import xml.etree.ElementTree as ET

import meshio
import numpy as np


def frames(run):
    root = ET.parse(os.path.join(run, "ice.pvd")).getroot()
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def read(run, t):
    time, path = min(frames(run), key=lambda f: abs(f[0] - t))
    m = meshio.read(os.path.join(run, path))
    ids = m.cell_data["element_id"][0]
    eps = m.cell_data["plastic_strain"][0]
    return time, dict(zip(ids.tolist(), eps.tolist()))


def law(eps_c, eps_f, r):
    def strength(e):
        return np.where(e < eps_c, 1.0 - (1.0 - r) * e / eps_c, r)

    def work(e):
        # The area under Y(e')/sigma_Y from e to eps_f.
        e = np.minimum(e, eps_f)
        soft = np.where(
            e < eps_c,
            (eps_c - e) * (strength(e) + r) / 2.0,
            0.0,
        )
        return soft + r * (eps_f - np.maximum(e, eps_c))

    return strength, work


def main():
    args = sys.argv[1:]
    if len(args) not in (3, 6):
        sys.exit(__doc__)
    run, t0, t1 = args[0], float(args[1]), float(args[2])
    eps_c, eps_f, r = (float(a) for a in args[3:]) if len(args) == 6 else (0.35, 0.5, 0.05)
    strength, work = law(eps_c, eps_f, r)
    (ta, a), (tb, b) = read(run, t0), read(run, t1)
    eroded = np.array([a[i] for i in a if i not in b])
    crushed = np.array([a[i] for i in a if i in b and b[i] > a[i]])
    print("run %s: frames at %.6f s and %.6f s; %d hexes alive at the first" % (run, ta, tb, len(a)))
    print("| hexes | count | yielded at T0 | eps_p > 0.01 | eps_p >= eps_c | strength left | work done before |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, e in (("eroded by the pass", eroded), ("crushed, left", crushed)):
        if len(e) == 0:
            print("| %s | 0 | | | | | |" % name)
            continue
        done = (work(0.0) - work(e)).sum() / (work(0.0) * len(e))
        print(
            "| %s | %d | %.3f | %.3f | %.3f | %.3f | %.3f |"
            % (
                name,
                len(e),
                (e > 0).mean(),
                (e > 0.01).mean(),
                (e >= eps_c).mean(),
                strength(e).mean(),
                done,
            )
        )


if __name__ == "__main__":
    main()
