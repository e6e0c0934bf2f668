#!/usr/bin/python3
"""Validation table and plots of collapse runs, from their HDF5 result files (api/result_format.md).

    /usr/bin/python3 bench/validation/plot_validation.py D1.h5 D2.h5 S1.h5 S2.h5 --out-dir docs/validation

Prints a Markdown table (one row per file) and writes PNGs: runout against T (paper Figs 7, 12), the final
surface profiles (Figs 6, 11), the mean solid fraction over phi0 against T (Fig. 13) and the local solid
fraction over phi0 at a few times (Fig. 14). Needs the Debian packages python3-h5py and python3-matplotlib.

The reference band for dry runs is the quasi-2-D law (L_inf - L0)/L0 = lambda a for a <~ 1.8, with
lambda = 1.2 (Lube et al. 2005, sand, rice, sugar) to 1.8 (Lajeunesse et al. 2005, glass beads).
"""
import argparse
import json
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LAMBDA_LUBE, LAMBDA_LAJEUNESSE = 1.2, 1.8


def load(path):
    with h5py.File(path, "r") as f:
        spec = json.loads(f.attrs["spec"])
        summary = json.loads(f.attrs["summary"]) if "summary" in f.attrs else {}
        series = {k: f["series"][k][:] for k in f["series"].keys()}
        profiles = {k: f["profiles"][k][:] for k in f["profiles"].keys()}
        snaps = []
        for k in sorted(f["snapshots"].keys(), key=int):
            g = f["snapshots"][k]
            fields = g["fields"]
            name = "solid_fraction_over_phi0" if "solid_fraction_over_phi0" in fields else None
            snaps.append((float(g.attrs["T"]), fields[name][:] if name else None))
        return {"path": path, "spec": spec, "summary": summary, "series": series, "profiles": profiles,
                "snapshots": snaps}


def case_name(r):
    sc = r["spec"]["scenario"]
    return "%s %s" % (sc.get("preset") or "custom", sc.get("resolution") or "")


def front_stop_T(r):
    """First T after which the front stays within one profile bin (2 d) of its final position."""
    s = r["series"]
    d = r["spec"]["grains"]["diameter"]
    x, T = s["front_x"], s["T"]
    far = np.abs(x - x[-1]) > 2.0 * d
    if not far.any():
        return 0.0
    last = np.nonzero(far)[0][-1]
    return float(T[min(last + 1, len(T) - 1)])


def time_to_fraction(r, fraction):
    """First T at which the runout (x_f - l0)/l0 reaches `fraction` of its final value: the runout time scale."""
    s = r["series"]
    ro = s["runout_over_l0"]
    reached = np.nonzero(ro >= fraction * ro[-1])[0]
    return float(s["T"][reached[0]]) if len(reached) else float("nan")


def metrics(r):
    sp, s, su = r["spec"], r["series"], r["summary"]
    l0, h0 = sp["column"]["l0"], sp["column"]["h0"]
    a = h0 / l0
    runout = float(s["runout_over_l0"][-1])
    m = {
        "case": case_name(r),
        "a": a,
        "grains": su.get("grains"),
        "phi0": su.get("phi0_achieved"),
        "packing_s": su.get("packing_wall_s"),
        "collapse_s": su.get("collapse_wall_s"),
        "T_end": float(s["T"][-1]),
        "T_rest": su.get("T_at_rest"),
        "T_front": front_stop_T(r),
        "T90": time_to_fraction(r, 0.9),
        "runout_l0": runout,
        "runout_h0": float(s["runout_over_h0"][-1]),
        "lam": runout / a,
        "H_over_h0": float(s["max_height"][-1]) / h0,
        "H_over_H0": float(s["max_height"][-1] / s["max_height"][0]),
        "phi_min": float(np.min(s["phi_mean_over_phi0"][1:])) if len(s["T"]) > 1 else float("nan"),
        "phi_end": float(s["phi_mean_over_phi0"][-1]),
        "submerged": sp["fluid"]["depth"] > 0.0,
    }
    if m["submerged"]:
        m["wave"] = float(np.max(s["water_surface_max"]) - sp["fluid"]["depth"])
        p = s["basal_excess_pore_pressure"]
        m["p_min"], m["p_max"] = float(np.min(p)), float(np.max(p))
    return m


def table(rows):
    out = ["| case | a | grains | φ0 | wall: packing + collapse | T end (at rest) | front final from T | T90 |"
           " (L∞−L0)/L0 | (L∞−L0)/h0 | λ = ΔL/(L0 a) | H∞/h0 (H∞/H(0)) | φ̄/φ0 min, end | wave, basal p' |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in rows:
        rest = "%.2f" % m["T_rest"] if m["T_rest"] is not None else "not at rest"
        wet = ("%.1f mm, %.0f … %.0f Pa" % (1e3 * m["wave"], m["p_min"], m["p_max"])) if m["submerged"] else "—"
        out.append("| %s | %.2f | %s | %.4f | %.0f s + %.0f s | %.2f (%s) | %.1f | %.1f | %.3f | %.3f | %.2f | %.3f (%.3f) |"
                   " %.3f, %.3f | %s |" % (m["case"], m["a"], m["grains"], m["phi0"] or float("nan"),
                                          m["packing_s"] or 0.0, m["collapse_s"] or 0.0, m["T_end"], rest,
                                          m["T_front"], m["T90"], m["runout_l0"], m["runout_h0"], m["lam"],
                                          m["H_over_h0"], m["H_over_H0"], m["phi_min"], m["phi_end"], wet))
    return "\n".join(out)


def plot_runout(results, out):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for r in results:
        s = r["series"]
        style = "--" if r["spec"]["fluid"]["depth"] > 0 else "-"
        axes[0].plot(s["T"], s["runout_over_l0"], style, label=case_name(r))
        axes[1].plot(s["T"], s["runout_over_h0"], style, label=case_name(r))
    for r in results:  # the lambda band of the dry laws at each case's a
        if r["spec"]["fluid"]["depth"] > 0:
            continue
        a = r["spec"]["column"]["h0"] / r["spec"]["column"]["l0"]
        axes[0].axhspan(LAMBDA_LUBE * a, LAMBDA_LAJEUNESSE * a, alpha=0.12, color="grey")
    axes[0].set_ylabel("(L − L0)/L0")
    axes[1].set_ylabel("(L − L0)/h0")
    for ax in axes:
        ax.set_xlabel("T = t / sqrt(h0/g)")
        ax.grid(alpha=0.3)
        ax.legend()
    axes[0].set_title("runout (grey: λ a, λ = 1.2 … 1.8, dry laws)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "runout_vs_T.png"), dpi=110)
    plt.close(fig)


def plot_profiles(results, out):
    fig, ax = plt.subplots(figsize=(11, 4))
    for r in results:
        p = r["profiles"]
        style = "--" if r["spec"]["fluid"]["depth"] > 0 else "-"
        line, = ax.plot(p["x"], p["h"][-1], style, label="%s, T = %.1f" % (case_name(r), p["T"][-1]))
        l0, h0 = r["spec"]["column"]["l0"], r["spec"]["column"]["h0"]
        ax.plot([0, l0, l0], [h0, h0, 0], ":", color=line.get_color(), lw=1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("h (m)")
    ax.set_title("final surface profiles (dotted: initial columns)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, "final_profiles.png"), dpi=110)
    plt.close(fig)


def plot_phi_mean(results, out):
    fig, ax = plt.subplots(figsize=(6, 4))
    for r in results:
        s = r["series"]
        style = "--" if r["spec"]["fluid"]["depth"] > 0 else "-"
        ax.plot(s["T"], s["phi_mean_over_phi0"], style, label=case_name(r))
    ax.set_xlabel("T")
    ax.set_ylabel("φ̄ / φ0")
    ax.set_title("mean solid fraction under the surface")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, "phi_mean_vs_T.png"), dpi=110)
    plt.close(fig)


def plot_local_phi(results, out):
    rows = [r for r in results if any(f is not None for _, f in r["snapshots"])]
    if not rows:
        return
    times = [0.0, 1.0, 2.0, 4.0]
    fig, axes = plt.subplots(len(rows), len(times), figsize=(3.3 * len(times), 2.2 * len(rows) + 0.8),
                             squeeze=False, layout="constrained")
    for i, r in enumerate(rows):
        sp = r["spec"]
        L, H = sp["tank"]["length"], sp["tank"]["height"]
        for j, want in enumerate(times):
            ax = axes[i][j]
            T, field = min(r["snapshots"], key=lambda s: abs(s[0] - want))
            if field is None:
                ax.axis("off")
                continue
            xz = field.mean(axis=1)  # [nz][ny][nx] -> the slab average [nz][nx]
            im = ax.imshow(xz, origin="lower", extent=[0, L, 0, H], vmin=0.0, vmax=1.2, cmap="viridis",
                           aspect="auto")
            ax.set_xlim(0, min(L, 3.5 * sp["column"]["l0"] + 0.05))
            ax.set_ylim(0, 1.3 * max(sp["column"]["h0"], sp["fluid"]["depth"]))
            ax.set_title("%s T = %.1f" % (case_name(r), T), fontsize=8)
            ax.tick_params(labelsize=6)
    fig.colorbar(im, ax=axes, shrink=0.8, label="φ / φ0 (slab average)")
    fig.savefig(os.path.join(out, "local_phi.png"), dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", help="HDF5 result files of collapse runs")
    ap.add_argument("--out-dir", default=".", help="where the PNGs go")
    args = ap.parse_args()
    results = [load(p) for p in args.results]
    os.makedirs(args.out_dir, exist_ok=True)
    print(table([metrics(r) for r in results]))
    plot_runout(results, args.out_dir)
    plot_profiles(results, args.out_dir)
    plot_phi_mean(results, args.out_dir)
    plot_local_phi(results, args.out_dir)


if __name__ == "__main__":
    main()
