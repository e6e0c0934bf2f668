#!/usr/bin/python3
"""Loose against dense columns: a table and plots from their HDF5 result files (api/result_format.md).

    /usr/bin/python3 bench/validation/loose_dense.py s1_loose.h5 s1_dense.h5 [d1_loose.h5 ...] \
        --out-dir docs/validation/loose_dense

Prints a Markdown table, one row per file, and writes runout_vs_T.png, basal_pressure_vs_T.png and
phi_mean_vs_T.png. The columns are those of docs/validation.md, "Loose and dense submerged columns":

- runout: (x_f - l0)/l0 of the threshold front at T = 2 and T = 4, and of the connected deposit at the end;
- T90: the first T at which the deposit runout reaches 90 % of its final value;
- p' (T0, T1]: the mean basal excess pore pressure under the column over the series rows with T0 < T <= T1,
  its standard deviation over those rows (the noise of one row) and the standard error of the mean (the
  rows are taken as independent: they are 0.05 T apart, longer than the pressure's row-to-row correlation);
- phi_mean/phi0: its maximum over T <= 1 (a loose column contracts) and its minimum (a dense one dilates);
- mobilised: the mean over 0 < T <= 2 of moving_fraction (grains faster than 0.01 sqrt(g d)).

Needs the Debian packages python3-h5py and python3-matplotlib.
"""
import argparse
import json
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

WINDOWS = [(0.0, 1.0), (1.0, 2.0), (2.0, 4.0)]


def load(path):
    with h5py.File(path, "r") as f:
        spec = json.loads(f.attrs["spec"])
        summary = json.loads(f.attrs["summary"]) if "summary" in f.attrs else {}
        series = {k: f["series"][k][:] for k in f["series"].keys()}
    return {"path": path, "spec": spec, "summary": summary, "series": series}


def name(r):
    sc = r["spec"]["scenario"]
    fluid = r["spec"].get("fluid", {})
    eta = fluid.get("water_viscosity", 1e-3)
    label = "%s %s" % ((sc.get("preset") or "custom").replace("_", "-"), sc.get("resolution") or "")
    if fluid.get("depth", 0.0) <= 0.0:
        return label + ", dry"
    return label + (", η = %g mPa s" % (eta * 1e3) if abs(eta - 1e-3) > 1e-12 else ", water")


def at(T, y, t):
    """y at the first series row with T >= t (NaN past the end; 0.01 T of slack, as in window)."""
    k = np.nonzero(T >= t - 0.01)[0]
    return float(y[k[0]]) if len(k) else float("nan")


def window(T, y, t0, t1):
    """Mean, standard deviation and standard error of the mean of y over the rows with t0 < T <= t1.

    A row lands on a whole DEM step, up to 1e-4 T past its nominal time, so the bounds take 0.01 T of slack
    (rows are 0.05-0.1 T apart): the row written for T = 1 counts in (0, 1]."""
    v = y[(T > t0 + 0.01) & (T <= t1 + 0.01)]
    if len(v) == 0:
        return float("nan"), float("nan"), float("nan")
    sd = float(np.std(v, ddof=1)) if len(v) > 1 else float("nan")
    return float(np.mean(v)), sd, sd / np.sqrt(len(v))


def metrics(r):
    s, sm = r["series"], r["summary"]
    T = s["T"]
    deposit = s.get("runout_deposit_over_l0", s["runout_over_l0"])
    final = float(deposit[-1])
    k90 = np.nonzero(deposit >= 0.9 * final)[0]
    m = {
        "case": name(r),
        "grains": sm.get("grains", 0),
        "phi0": sm.get("phi0_achieved", float("nan")),
        "run2": at(T, s["runout_over_l0"], 2.0),
        "run4": at(T, s["runout_over_l0"], 4.0),
        "final": final,
        "T_end": float(T[-1]),
        "T_stop": sm.get("T_stop"),
        "T90": float(T[k90[0]]) if len(k90) else float("nan"),
        "phi_max1": float(np.max(s["phi_mean_over_phi0"][T <= 1.0 + 0.01])),
        "phi_min": float(np.min(s["phi_mean_over_phi0"])),
        "mobilised": window(T, s["moving_fraction"], 0.0, 2.0)[0] if "moving_fraction" in s else float("nan"),
        "p": [window(T, s["basal_excess_pore_pressure"], a, b) if "basal_excess_pore_pressure" in s
              else (float("nan"),) * 3 for a, b in WINDOWS],
    }
    return m


def table(rows):
    head = ("| case | grains | φ0 reached | runout (L−L0)/L0 at T = 2, 4 | deposit runout at the end (T end) | "
            "T90 | " + " | ".join("p′ (%g, %g] (Pa)" % w for w in WINDOWS) +
            " | φ̄/φ0 max (T ≤ 1), min | mobilised |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for m in rows:
        end = "%.2f, T_stop %.2f" % (m["T_end"], m["T_stop"]) if m["T_stop"] is not None else "%.2f, not at rest" % m["T_end"]
        ps = " | ".join("%+.1f ± %.1f (± %.1f)" % p if np.isfinite(p[0]) else "–" for p in m["p"])
        lines.append("| %s | %d | %.4f | %.3f, %.3f | %.3f (%s) | %.2f | %s | %.3f, %.3f | %.2f |" % (
            m["case"], m["grains"], m["phi0"], m["run2"], m["run4"], m["final"], end, m["T90"], ps,
            m["phi_max1"], m["phi_min"], m["mobilised"]))
    return "\n".join(lines)


def plot(results, key, ylabel, out, smooth=1):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for r in results:
        s = r["series"]
        if key not in s:
            continue
        T, y = s["T"], s[key]
        if smooth > 1:  # a centred running mean over `smooth` rows, for the noisy pressure
            y = np.convolve(y, np.ones(smooth) / smooth, mode="valid")
            T = T[smooth // 2: smooth // 2 + len(y)]
        ax.plot(T, y, label=name(r))
    ax.set_xlabel("T = t / sqrt(h0/g)")
    ax.set_ylabel(ylabel)
    if key.startswith("basal"):
        ax.axhline(0.0, color="0.6", lw=0.8)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--out-dir", default=None)
    a = ap.parse_args()
    results = [load(p) for p in a.files]
    print(table([metrics(r) for r in results]))
    if a.out_dir:
        os.makedirs(a.out_dir, exist_ok=True)
        plot(results, "runout_deposit_over_l0", "(x_f − l0)/l0, connected deposit",
             os.path.join(a.out_dir, "runout_vs_T.png"))
        plot(results, "basal_excess_pore_pressure", "basal p′ under the column (Pa), 5-row mean",
             os.path.join(a.out_dir, "basal_pressure_vs_T.png"), smooth=5)
        plot(results, "phi_mean", "mean solid fraction φ̄", os.path.join(a.out_dir, "phi_mean_vs_T.png"))


if __name__ == "__main__":
    main()
