#!/usr/bin/env python3
"""The dashboard's sweep plots with matplotlib, from a sweep on grainflowd:
runout (x_f - l0)/l0 against T per job, final runout against the aspect ratio a with Lube et al. 2005 and
Lajeunesse et al. 2005, the last surface profile h(x) per job, and phi_mean/phi0 against T.

    PYTHONPATH=client/python python3 client/python/examples/sweep_plots.py s000001-… --out sweep.png
    # or submit a new tiny sweep and wait for it first:
    PYTHONPATH=client/python python3 client/python/examples/sweep_plots.py --new D1 --ratios 0.5,1,2 \\
        --set numerics.end_T=2 --out sweep.png

Server and token as for the CLI: --server (default $GRAINFLOW_SERVER), $GRAINFLOW_TOKEN or --token-file."""
import argparse
import json
import sys

import numpy as np

import grainflow


def lube(a):
    """Lube et al. 2005 (quasi-2D): 1.2 a for a <= 1.8, 1.9 a^(2/3) for a >= 2.8, no law in between."""
    a = np.asarray(a, dtype=float)
    return np.where(a <= 1.8, 1.2 * a, np.where(a >= 2.8, 1.9 * a ** (2 / 3), np.nan))


def lajeunesse(a):
    """Lajeunesse et al. 2005 (quasi-2D channel): 1.8 a, and 2.3 a^(2/3) beyond a = 3."""
    a = np.asarray(a, dtype=float)
    return np.where(a <= 3, 1.8 * a, 2.3 * a ** (2 / 3))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", nargs="?", help="sweep id (s…)")
    ap.add_argument("--new", metavar="PRESET", help="submit a new sweep of this preset instead")
    ap.add_argument("--ratios", default="0.5,1,2", help="aspect ratios of --new")
    ap.add_argument("--resolution", default="tiny", help="resolution of --new")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help="override of --new")
    ap.add_argument("--server")
    ap.add_argument("--token-file")
    ap.add_argument("--out", default="sweep.png")
    args = ap.parse_args(argv)
    if not args.sweep and not args.new:
        ap.error("give a sweep id or --new PRESET")

    import matplotlib
    if not sys.stdout.isatty():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = grainflow.Client(args.server, token_file=args.token_file)
    sweep_id = args.sweep
    if args.new:
        overrides = {}
        for s in args.set:
            path, _, value = s.partition("=")
            overrides[path] = json.loads(value) if value[:1] in "-0123456789[{tf\"n" else value
        ratios = [float(r) for r in args.ratios.split(",")]
        sweep_id = c.sweep(args.new, ratios, resolution=args.resolution, set=overrides)["id"]
        print(f"sweep {sweep_id}", file=sys.stderr)
    state = c.wait(sweep_id, check=False)
    jobs = sorted((j for j in state["jobs"] if j["status"] == "succeeded"), key=lambda j: j["aspect_ratio"])
    if not jobs:
        sys.exit(f"{sweep_id}: no succeeded job to plot")

    fig, ((ax_r, ax_f), (ax_h, ax_phi)) = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    finals = []
    for i, job in enumerate(jobs):
        s = c.series(job["id"])
        color = f"C{i % 10}"
        ax_r.plot(s["T"], s["runout_over_l0"], color=color, label=f"a = {job['aspect_ratio']:.3g}")
        ax_phi.plot(s["T"], s["phi_mean_over_phi0"], color=color)
        finals.append((job["aspect_ratio"], s["runout_over_l0"][-1]))
        p = c.profiles(job["id"])
        ax_h.plot(p["x"], p["h"][-1], color=color, label=f"T = {p['T'][-1]:.2g}")
    ax_r.set(xlabel="T = t / sqrt(h0/g)", ylabel="(x_f - l0) / l0", title="Runout against time")
    ax_r.legend(fontsize=8)
    a = np.array([f[0] for f in finals])
    lo, hi = 0.0, max(3.5, 1.1 * a.max())
    grid = np.linspace(lo, hi, 200)
    ax_f.plot(grid, lube(grid), "--", color="#555", label="Lube et al. 2005")
    ax_f.plot(grid, lajeunesse(grid), ":", color="#999", label="Lajeunesse et al. 2005")
    ax_f.plot(a, [f[1] for f in finals], "o", color="C0", label=f"{sweep_id} (last row)")
    ax_f.set(xlabel="a = h0 / l0", ylabel="(x_f - l0) / l0", title="Final runout against the aspect ratio")
    ax_f.legend(fontsize=8)
    ax_h.set(xlabel="x [m]", ylabel="h [m]", title="Last surface profile")
    ax_h.legend(fontsize=8)
    ax_phi.set(xlabel="T", ylabel="phi_mean / phi0", title="Mean volume fraction")
    fig.suptitle(f"sweep {sweep_id}: {state['request'].get('preset', '')} "
                 f"{state['request'].get('resolution', '')}")
    fig.savefig(args.out, dpi=110)
    print(args.out)


if __name__ == "__main__":
    main()
