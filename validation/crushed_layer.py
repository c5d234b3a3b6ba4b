"""The crushed layer on the milled face of a sheet, from one ice frame of a run.

    pvpython validation/crushed_layer.py RUN_DIR FRAME_INDEX [RUN_DIR FRAME_INDEX ...]

The propeller advances along -x into the sheet, and its blades crush the face ahead of
the disc. After the blades have passed, the hexes they crushed but did not erode stay
behind with their plastic strain, so the layer can be read off any frame once the
milling has begun. For each column of hexes along x (one (y, z) cell of the structured
mesh) inside the tip circle, the script walks from the propeller's side to the first
hex left (the milled face) and counts the hexes in a row from there whose equivalent
plastic strain is at least a threshold: eps_p > 0 (yielded: softening has begun; SPEC's
law softens from eps_p = 0) and eps_p >= eps_c = 0.35 (crushed to the residual stress).
It prints the layer's thickness over the columns the blades have reached (those with at
least one hex eroded or yielded), in hexes and in mm, with the mesh size h.

Needs VTK's Python (ParaView's `pvpython`: `apt-get install paraview python3-paraview`).
Positions are the reference ones (Points less displacement), so a distorted or moving
hex is binned where it was made.
"""

import os
import sys

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

THRESHOLDS = (0.001, 0.01, 0.1, 0.35)
DEPTH = 10


def read_frame(run, index):
    path = os.path.join(run, "frames", "ice_%05d.vtu" % index)
    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    grid = reader.GetOutput()
    points = vtk_to_numpy(grid.GetPoints().GetData())
    disp = vtk_to_numpy(grid.GetPointData().GetArray("displacement"))
    conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).reshape(-1, 8)
    eps = vtk_to_numpy(grid.GetCellData().GetArray("plastic_strain"))
    ref = points - disp
    centroids = ref[conn].mean(axis=1)
    moved = np.linalg.norm(disp[conn].mean(axis=1), axis=1)
    return path, centroids, eps, ref[conn], moved


def frame_time(run, index):
    with open(os.path.join(run, "ice.pvd")) as f:
        for line in f:
            if "ice_%05d.vtu" % index in line:
                return float(line.split('timestep="')[1].split('"')[0])
    return float("nan")


def layer(run, index):
    path, cen, eps, corners, moved = read_frame(run, index)
    # the structured grid: spacing from one hex's edges
    ext = corners.max(axis=1) - corners.min(axis=1)
    hx, hy, hz = np.median(ext, axis=0)
    lo = cen.min(axis=0)
    # bins over the whole block, with the bounds taken from the hexes left and the
    # spacing (the eroded hexes of the front are not in the frame: use the max side)
    hi = cen.max(axis=0)
    ix = np.rint((cen[:, 0] - lo[0]) / hx).astype(int)
    iy = np.rint((cen[:, 1] - lo[1]) / hy).astype(int)
    iz = np.rint((cen[:, 2] - lo[2]) / hz).astype(int)
    nx, ny, nz = ix.max() + 1, iy.max() + 1, iz.max() + 1
    grid_eps = np.full((nx, ny, nz), np.nan)  # nan: eroded (or never there)
    grid_eps[ix, iy, iz] = eps
    # a hex carried off with a chip (fracture) is gone from the face as much as an
    # eroded one: more than half a hex from where it was made
    detached = moved > 0.5 * min(hx, hy, hz)
    grid_eps[ix[detached], iy[detached], iz[detached]] = np.nan
    print("bounds x %.4f..%.4f y %.4f..%.4f z %.4f..%.4f; %d hexes, %d detached" % (lo[0], hi[0], lo[1], hi[1], lo[2], hi[2], len(eps), detached.sum()), file=sys.stderr)
    # the propeller's side is +x (the disc advances along -x): walk from ix = nx - 1 down
    profiles, eroded = [], []
    for j in range(ny):
        for k in range(nz):
            col = grid_eps[:, j, k]
            alive = np.nonzero(~np.isnan(col))[0]
            if alive.size == 0:
                continue
            first = alive.max()  # the first hex left, seen from the propeller
            gone = nx - 1 - first
            if gone == 0:
                continue  # a column the blades have not cut into
            seq = col[: first + 1][::-1]
            seq = np.nan_to_num(seq, nan=0.0)  # a hole behind the face: no strain
            prof = np.zeros(DEPTH)
            prof[: min(DEPTH, seq.size)] = seq[:DEPTH]
            profiles.append(prof)
            eroded.append(gone)
    profiles = np.array(profiles)
    eroded = np.array(eroded)

    def thickness(threshold):
        # hexes in a row from the face at or above the threshold
        above = profiles >= threshold
        run_len = np.argmin(np.hstack([above, np.zeros((len(above), 1), bool)]), axis=1)
        return run_len.mean()

    return {
        "run": run,
        "frame": path,
        "t": frame_time(run, index),
        "h_mm": 1e3 * hx,
        "columns": int(len(profiles)),
        "eroded_mean": float(eroded.mean()),
        "profile": profiles.mean(axis=0),
        "thickness": {t: thickness(t) for t in THRESHOLDS},
    }


def main(args):
    if len(args) < 2 or len(args) % 2:
        sys.exit(__doc__)
    rows = [layer(run, int(index)) for run, index in zip(args[::2], args[1::2])]
    name = lambda r: os.path.basename(os.path.normpath(r["run"]))
    print("Layer thickness from the milled face: hexes in a row with eps_p at or above each threshold, mean over the columns cut into\n")
    print("| run | t [s] | h [mm] | columns cut | eroded per column [hexes] | " + " | ".join("eps_p >= %g [hexes; mm]" % t for t in THRESHOLDS) + " |")
    print("|---|---:|---:|---:|---:|" + "---:|" * len(THRESHOLDS))
    for r in rows:
        h = r["h_mm"]
        cells = " | ".join("%.2f; %.1f" % (r["thickness"][t], r["thickness"][t] * h) for t in THRESHOLDS)
        print("| %s | %.3f | %.2f | %d | %.2f | %s |" % (name(r), r["t"], h, r["columns"], r["eroded_mean"], cells))
    print("\nMean eps_p of the k-th hex from the milled face (k = 1 is the face's hex), with its depth at the hex centre [mm]\n")
    print("| run | " + " | ".join("k = %d" % (k + 1) for k in range(DEPTH)) + " |")
    print("|---|" + "---:|" * DEPTH)
    for r in rows:
        h = r["h_mm"]
        print("| %s | %s |" % (name(r), " | ".join("%.3f (%.0f)" % (e, (k + 0.5) * h) for k, e in enumerate(r["profile"]))))


if __name__ == "__main__":
    main(sys.argv[1:])
