#!/usr/bin/python3
"""Front positions of the peer check, measured the same way on both codes' grain dumps.

    bench/liggghts/peer_fronts.py OURS_DIR LIGGGHTS_DIR [--h0 0.049] [--l0 0.0975] [--dt 2e-6]

Each DIR holds dump.<step>.txt files (LIGGGHTS `dump custom ... id x y z radius` layout). The front is the
furthest x where the deposit is at least one grain diameter thick: along x, bins of two mean diameters; in
each bin the equivalent thickness is the grains' volume over (bin width x slab width x phi0); the front is the
right edge of the furthest bin at least d thick (robust to isolated grains). Prints a CSV row per dump time
and the relative difference of the runouts (x_f - l0), which the peer check wants within 5 % at T = 1 and 2.

Without rolling resistance, grains keep rolling out of the deposit until they reach the end wall, where they
pile up: from then on the furthest bin at least d thick is the one at the wall. So two more measures:
the bulk front, the right edge of the last bin of the unbroken run of bins at least d thick that starts at the
back wall x = 0 (the deposit itself), its runout difference, the share of the grains beyond it (rolled out),
and the share of the grains that moved more than d/2 since the previous dump (the bulk is at rest when the
bulk front stays put and this share is small).
"""
import argparse
import glob
import math
import os
import re


def read_dump(path):
    with open(path) as f:
        lines = f.read().split("\n")
    start = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
    cols = lines[start - 1].split()[2:]
    ii, ix, iy, iz, ir = (cols.index(c) for c in ("id", "x", "y", "z", "radius"))
    grains, pos = [], {}
    for l in lines[start:]:
        v = l.split()
        if len(v) == len(cols):
            grains.append((float(v[ix]), float(v[iz]), float(v[ir])))
            pos[int(v[ii])] = (float(v[ix]), float(v[iy]), float(v[iz]))
    return grains, pos


def front(grains, width, phi0, length):
    d = 2.0 * sum(g[2] for g in grains) / len(grains)
    bin_w = 2.0 * d
    nbins = int(math.ceil(length / bin_w))
    vol = [0.0] * nbins
    for x, _, r in grains:
        k = min(nbins - 1, max(0, int(x / bin_w)))
        vol[k] += 4.0 / 3.0 * math.pi * r ** 3
    thick = [vol[k] / (bin_w * width * phi0) >= d for k in range(nbins)]
    last = max((k for k in range(nbins) if thick[k]), default=-1)
    bulk = 0
    while bulk < nbins and thick[bulk]:
        bulk += 1
    bulk_x = bulk * bin_w
    outside = sum(1 for x, _, _ in grains if x > bulk_x) / len(grains)
    return (last + 1) * bin_w, max(x + r for x, _, r in grains), bulk_x, outside


def moved_share(pos, prev, d, width):
    """Share of the grains displaced by more than d/2 between two dumps (minimum image in y)."""
    if prev is None:
        return float("nan")
    n = 0
    for i, (x, y, z) in pos.items():
        px, py, pz = prev[i]
        dy = y - py
        dy -= width * round(dy / width)
        n += (x - px) ** 2 + dy ** 2 + (z - pz) ** 2 > (0.5 * d) ** 2
    return n / len(pos)


def dumps(directory):
    out = {}
    for p in glob.glob(os.path.join(directory, "dump.*.txt")):
        m = re.search(r"dump\.(\d+)\.txt$", p)
        if m:
            out[int(m.group(1))] = p
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ours")
    ap.add_argument("liggghts")
    ap.add_argument("--h0", type=float, default=0.049)
    ap.add_argument("--l0", type=float, default=0.0975)
    ap.add_argument("--dt", type=float, default=2e-6)
    ap.add_argument("--width", type=float, default=0.004)
    ap.add_argument("--phi0", type=float, default=0.61)
    ap.add_argument("--length", type=float, default=0.3)
    a = ap.parse_args()
    ours, theirs = dumps(a.ours), dumps(a.liggghts)
    print("step,T,front_grainflow_m,front_liggghts_m,runout_grainflow_over_l0,runout_liggghts_over_l0,"
          "runout_difference,furthest_grain_grainflow_m,furthest_grain_liggghts_m,"
          "bulk_front_grainflow_m,bulk_front_liggghts_m,bulk_runout_difference,"
          "rolled_out_grainflow,rolled_out_liggghts,moved_grainflow,moved_liggghts")
    prev_o = prev_l = None
    for step in sorted(set(ours) & set(theirs)):
        go_, po = read_dump(ours[step])
        gl_, pl = read_dump(theirs[step])
        d = 2.0 * sum(g[2] for g in go_) / len(go_)
        fo, go, bo, oo = front(go_, a.width, a.phi0, a.length)
        fl, gl, bl, ol = front(gl_, a.width, a.phi0, a.length)
        T = step * a.dt / math.sqrt(a.h0 / 9.81)
        ro, rl = (fo - a.l0) / a.l0, (fl - a.l0) / a.l0
        diff = (ro / rl - 1.0) if rl > 0 else float("nan")
        bdiff = ((bo - a.l0) / (bl - a.l0) - 1.0) if bl > a.l0 else float("nan")
        mo, ml = moved_share(po, prev_o, d, a.width), moved_share(pl, prev_l, d, a.width)
        prev_o, prev_l = po, pl
        print(f"{step},{T:.3f},{fo:.5f},{fl:.5f},{ro:.4f},{rl:.4f},{diff:+.4f},{go:.5f},{gl:.5f},"
              f"{bo:.5f},{bl:.5f},{bdiff:+.4f},{oo:.4f},{ol:.4f},{mo:.4f},{ml:.4f}")

if __name__ == "__main__":
    main()
