"""Renders one snapshot of a grainflow result with ParaView, as the paper's Figures 5 and 10 show a collapse:
the x-z plane, grains as spheres coloured by strip (two alternating colours), and for submerged runs the water
surface (the alpha_water = 0.5 contour of the CFD grid) over the tank's outline.

    pvpython bench/paraview/render_snapshot.py result.h5 [--snapshot K | --T 1.5] --out snapshot.png
        [--size 1200 500]

Reads <result>.xmf, the XDMF sidecar next to the HDF5 file. Without $DISPLAY it starts its own Xvfb (Debian's
paraview renders through GLX: package xvfb)."""
import argparse
import os
import shutil
import subprocess
import sys


def start_xvfb():
    """A private Xvfb on a free display; returns the process (DISPLAY is set)."""
    xvfb = shutil.which("Xvfb")
    if not xvfb:
        sys.exit("render_snapshot: no $DISPLAY and no Xvfb (apt-get install xvfb)")
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen([xvfb, "-displayfd", str(write_fd), "-screen", "0", "1920x1080x24", "-nolisten", "tcp"],
                            pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_fd)
    with os.fdopen(read_fd) as f:
        number = f.readline().strip()
    if not number:
        proc.kill()
        sys.exit("render_snapshot: Xvfb did not start")
    os.environ["DISPLAY"] = ":" + number
    return proc


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("result", help="result .h5 (its .xmf sidecar is read)")
    ap.add_argument("--snapshot", type=int, help="snapshot index (default: the last)")
    ap.add_argument("--T", type=float, help="the snapshot nearest to this T instead")
    ap.add_argument("--out", default="snapshot.png")
    ap.add_argument("--size", type=int, nargs=2, default=[1200, 500], metavar=("W", "H"))
    args = ap.parse_args()
    xmf = os.path.splitext(args.result)[0] + ".xmf"
    if not os.path.exists(xmf):
        sys.exit(f"render_snapshot: no XDMF sidecar {xmf}")

    import h5py
    with h5py.File(args.result, "r") as f:
        keys = sorted(f["snapshots"].keys(), key=int)
        ts = [float(f["snapshots"][k].attrs["t"]) for k in keys]
        Ts = [float(f["snapshots"][k].attrs["T"]) for k in keys]
        submerged = "alpha_water" in f["snapshots"][keys[0]]["fields"]
        strips = int(f["snapshots"][keys[0]]["particles/strip"][()].max()) + 1
    k = len(keys) - 1 if args.snapshot is None else args.snapshot
    if args.T is not None:
        k = min(range(len(Ts)), key=lambda i: abs(Ts[i] - args.T))
    if not 0 <= k < len(keys):
        sys.exit(f"render_snapshot: snapshot {k} out of range 0..{len(keys) - 1}")

    if os.environ.get("GRAINFLOW_RENDER_CHILD"):
        render(xmf, ts[k], Ts[k], submerged, strips, args.out, args.size)
        return
    # The rendering runs in a child pvpython: VTK aborts the process when its X connection fails, and on some
    # machines Xvfb resets a share of new connections ("bad X server connection"); that case is retried.
    xvfb = start_xvfb() if not os.environ.get("DISPLAY") else None
    try:
        env = dict(os.environ, GRAINFLOW_RENDER_CHILD="1")
        for attempt in range(1, 6):
            pvpython = shutil.which("pvpython") or sys.executable
            child = subprocess.run([pvpython] + sys.argv, env=env, capture_output=True, text=True)
            if child.returncode == 0:
                break
            if "bad X server connection" not in child.stdout + child.stderr:
                sys.exit(f"render_snapshot: pvpython failed ({child.returncode}):\n{child.stdout}{child.stderr}")
            print(f"render_snapshot: X connection refused (attempt {attempt}), retrying", file=sys.stderr)
        else:
            sys.exit("render_snapshot: the X server refused ParaView's connection 5 times")
    finally:
        if xvfb:
            xvfb.terminate()
            xvfb.wait()
    print(f"{args.out}: snapshot {k}, T = {Ts[k]:.3g}")


def render(xmf, t, T, submerged, strips, out, size):
    from paraview import simple as pv
    reader = pv.XDMFReader(FileNames=[xmf])
    times = list(reader.TimestepValues)
    time = min(times, key=lambda x: abs(x - t)) if times else t
    view = pv.CreateView("RenderView")
    view.ViewSize = list(size)
    view.ViewTime = time
    view.Background = [1, 1, 1]
    view.OrientationAxesVisibility = 0
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass

    grains = pv.ExtractBlock(Input=reader, Selectors=["/Root/grains"])
    spheres = pv.Glyph(Input=grains, GlyphType="Sphere")
    spheres.ScaleArray = ["POINTS", "radius"]
    spheres.ScaleFactor = 2.0  # the sphere source has diameter 1
    spheres.GlyphMode = "All Points"
    spheres.OrientationArray = ["POINTS", "No orientation array"]
    spheres.GlyphType.ThetaResolution = 12
    spheres.GlyphType.PhiResolution = 8
    shown = pv.Show(spheres, view)
    pv.ColorBy(shown, ("POINTS", "strip"))
    lut = pv.GetColorTransferFunction("strip")
    lut.InterpretValuesAsCategories = 1
    # alternating strips as in the paper: dark and light
    lut.Annotations = sum(([str(s), f"strip {s}"] for s in range(strips)), [])
    lut.IndexedColors = sum(([0.15, 0.2, 0.45] if s % 2 == 0 else [0.95, 0.75, 0.3] for s in range(strips)), [])
    shown.SetScalarBarVisibility(view, False)

    fields = pv.ExtractBlock(Input=reader, Selectors=["/Root/fields"])
    outline = pv.Show(pv.Outline(Input=fields), view)
    outline.AmbientColor = outline.DiffuseColor = [0.3, 0.3, 0.3]
    if submerged:
        # the water: its cells (alpha_water >= 0.5) in translucent blue, and the alpha_water = 0.5 surface as a
        # line (seen edge-on, a one-cell-wide slab's surface is drawn by its edges along x)
        water_cells = pv.Threshold(Input=fields, Scalars=["CELLS", "alpha_water"], LowerThreshold=0.5,
                                   UpperThreshold=1.0)
        body = pv.Show(water_cells, view)
        pv.ColorBy(body, None)
        body.AmbientColor = body.DiffuseColor = [0.55, 0.75, 0.95]
        body.Opacity = 0.35
        points = pv.CellDatatoPointData(Input=fields)
        surface = pv.Contour(Input=points, ContourBy=["POINTS", "alpha_water"], Isosurfaces=[0.5])
        line = pv.Show(surface, view)
        line.SetRepresentationType("Wireframe")
        pv.ColorBy(line, None)
        line.AmbientColor = line.DiffuseColor = [0.05, 0.3, 0.8]
        line.LineWidth = 3.0

    text = pv.Text(Text=f"T = {T:.2f}  (t = {t:.3f} s)")
    label = pv.Show(text, view)
    label.WindowLocation = "Upper Right Corner"
    label.FontSize = 14
    label.Color = [0, 0, 0]

    # the x-z plane, seen from -y, the tank filling the picture
    view.CameraParallelProjection = 1
    view.CameraPosition = [0, -1, 0]
    view.CameraFocalPoint = [0, 0, 0]
    view.CameraViewUp = [0, 0, 1]
    pv.Render(view)  # the first render resets the camera: frame the tank after it
    fields.UpdatePipeline(time)
    b = fields.GetDataInformation().GetBounds()
    width, height = b[1] - b[0], b[5] - b[4]
    view.CameraFocalPoint = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
    view.CameraPosition = [(b[0] + b[1]) / 2, b[2] - 1.0, (b[4] + b[5]) / 2]
    view.CameraParallelScale = 0.53 * max(height, width * size[1] / size[0])
    pv.Render(view)
    pv.SaveScreenshot(out, view, ImageResolution=list(size), TransparentBackground=0)


if __name__ == "__main__":
    main()
