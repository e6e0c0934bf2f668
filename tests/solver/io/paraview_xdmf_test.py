"""ParaView reads a tiny result through its XDMF sidecar (run with pvpython, Debian's python3-paraview).

    pvpython paraview_xdmf_test.py --grainflow build/release/client/grainflow --work DIR [--packing-cache DIR]
        [--render bench/paraview/render_snapshot.py]

Runs `grainflow run --preset D1 --resolution tiny` to T = 1.5 (2 snapshots), opens <result>.xmf with ParaView's
XDMF reader and checks against h5py: the time values, at each time the grain count, positions and strips, the
CFD grid (cell count, bounds = the tank) and the solid fraction on it (its range and every cell, x fastest).
With --render it also runs the snapshot render script and checks that it wrote a PNG of the requested size.
"""
import argparse
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np
from paraview import servermanager as sm
from paraview.simple import XDMFReader
from vtk.numpy_interface import dataset_adapter as dsa

failures = []


def check(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)


def blocks(data):
    out = {}
    for i in range(data.GetNumberOfBlocks()):
        out[data.GetMetaData(i).Get(data.NAME())] = data.GetBlock(i)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grainflow", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--packing-cache", default="")
    ap.add_argument("--render", default="")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    result = os.path.join(args.work, "d1-tiny.h5")
    for stale in (result, result[:-3] + ".xmf"):
        if os.path.exists(stale):
            os.remove(stale)
    cmd = [args.grainflow, "run", "--preset", "D1", "--resolution", "tiny", "--set", "numerics.end_T=1.5",
           "--threads", "1", "--out", result]
    cmd += ["--packing-cache", args.packing_cache] if args.packing_cache else ["--no-packing-cache"]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"grainflow run failed ({run.returncode}):\n{run.stdout}{run.stderr}")
    xmf = result[:-3] + ".xmf"
    check(os.path.exists(xmf), f"the run wrote its XDMF sidecar {os.path.basename(xmf)}")

    with h5py.File(result, "r") as f:
        keys = sorted(f["snapshots"].keys(), key=int)
        snaps = [f["snapshots"][k] for k in keys]
        times = np.array([s.attrs["t"] for s in snaps])
        expected = [{
            "position": s["particles/position"][()],
            "strip": s["particles/strip"][()],
            "solid_fraction": s["fields/solid_fraction"][()],
        } for s in snaps]
    check(len(times) >= 2, f"the result has {len(times)} snapshots (at least 2)")

    reader = XDMFReader(FileNames=[xmf])
    pv_times = np.array(reader.TimestepValues)
    check(len(pv_times) == len(times), f"ParaView sees {len(pv_times)} time steps, h5py {len(times)} snapshots")
    if len(pv_times) == len(times):
        # the sidecar writes times with 6 significant digits
        check(np.allclose(pv_times, times, rtol=1e-5, atol=1e-12),
              f"time values {list(pv_times)} match the snapshots' t {list(times)}")
    for k, (t, want) in enumerate(zip(times, expected)):
        reader.UpdatePipeline(float(pv_times[k]) if k < len(pv_times) else float(t))
        data = blocks(sm.Fetch(reader))
        check(set(data) == {"grains", "fields"}, f"snapshot {k}: blocks {sorted(data)} are grains and fields")
        if set(data) != {"grains", "fields"}:
            continue
        grains = dsa.WrapDataObject(data["grains"])
        n = len(want["strip"])
        check(data["grains"].GetNumberOfPoints() == n, f"snapshot {k}: {data['grains'].GetNumberOfPoints()} "
              f"grains in ParaView, {n} in the file")
        check(np.array_equal(np.asarray(grains.Points), want["position"]), f"snapshot {k}: grain positions equal")
        check(np.array_equal(np.asarray(grains.PointData["strip"]), want["strip"]),
              f"snapshot {k}: strips equal ({len(np.unique(want['strip']))} strips)")
        fields = data["fields"]
        nz, ny, nx = want["solid_fraction"].shape
        check(fields.GetNumberOfCells() == nx * ny * nz,
              f"snapshot {k}: {fields.GetNumberOfCells()} cells, the file's grid is {nz} x {ny} x {nx}")
        b = fields.GetBounds()
        lo, hi = want["position"].min(axis=0), want["position"].max(axis=0)
        check(b[0] <= lo[0] and hi[0] <= b[1] and b[4] <= lo[2] and hi[2] <= b[5] and b[1] > b[5],
              f"snapshot {k}: the grid's bounds {tuple(round(v, 4) for v in b)} hold the grains, x longer than z")
        phi = np.asarray(dsa.WrapDataObject(fields).CellData["solid_fraction"])
        want_phi = want["solid_fraction"]
        check(np.isclose(phi.min(), want_phi.min()) and np.isclose(phi.max(), want_phi.max()),
              f"snapshot {k}: solid_fraction range [{phi.min():.4f}, {phi.max():.4f}] in ParaView, "
              f"[{want_phi.min():.4f}, {want_phi.max():.4f}] with h5py")
        check(phi.shape == (want_phi.size,) and np.array_equal(phi, want_phi.ravel()),
              f"snapshot {k}: every solid_fraction cell equal (x fastest)")

    if args.render:
        png = os.path.join(args.work, "render.png")
        if os.path.exists(png):
            os.remove(png)
        r = subprocess.run([shutil.which("pvpython") or sys.executable, args.render, result, "--out", png, "--size", "800", "400"],
                           capture_output=True, text=True)
        check(r.returncode == 0, "the render script ran" + ("" if r.returncode == 0 else f":\n{r.stdout}{r.stderr}"))
        if os.path.exists(png):
            with open(png, "rb") as f:
                head = f.read(24)
            width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
            check(head[:8] == b"\x89PNG\r\n\x1a\n" and (width, height) == (800, 400),
                  f"the render script wrote an 800 x 400 PNG ({width} x {height}, {os.path.getsize(png)} bytes)")
        else:
            check(False, "the render script wrote its PNG")

    if failures:
        print(f"{len(failures)} failure(s)")
        sys.exit(1)


if __name__ == "__main__":
    main()
