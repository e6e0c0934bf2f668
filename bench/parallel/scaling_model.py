#!/usr/bin/env python3
"""The DEM's scaling model on R cores (docs/scaling.md, "The DEM on MPI ranks: a scaling model").

Per step and rank: compute (owned grains, and ghosts at the measured fraction of a grain's cost, at the
measured per-core rate, scaled by the imbalance),
the ghost update (latency per neighbour message + 15 doubles per ghost over the bandwidth, one allreduce,
and the pass over the rank's grains that computes the maxima the allreduce takes),
and the migrations (the measured cost per grain, every M steps); per run, the outputs (each series row
measures every rank's owned grains where they are and reduces the parts over the ranks; each snapshot
gathers every grain on rank 0 while the other ranks wait). The ghost count of a box comes from the
ghost layer's volume: ghost width G x the box's inner perimeter x the deposit height x phi / grain volume.
Inputs marked "measured" come from grainflow-bench-parallel-dem and the slow MPI test; the network's latency
and bandwidth are assumptions (an InfiniBand-class cluster). Prints the rows of the table in the docs.

Usage: python3 bench/parallel/scaling_model.py [--latency-us A] [--bandwidth-gbs B] [--migration-factor F]
                                              [--ghost-weight W] [--imbalance I]
"""
import argparse
import math

# Measured on this machine (commands in docs/scaling.md).
RATE_PER_CORE = 13.3e6      # particle-steps/s, 1 thread, reference case (grainflow-bench dem --threads 1)
# A migration's cost per grain held (owned + ghost), its re-cut included, in particle-steps of the same
# machine's 1-thread rate (a ratio, so that it goes with RATE_PER_CORE): the migration in place (each rank
# keeps what it still holds and receives only what it lacked) on 2 ranks, migration_s beside the rate of
# grainflow-bench dem --threads 1 run just before it: 4.4-6.1 on the reference slab (5 migrations of 22 188
# held grains) and 5.1-6.3 cut across its 4 mm (--grid 1x2, 97 % ghosts, 3 migrations of 42 810), 5.5 taken.
# The full migration (every grain sent to every rank that holds it) measured 2.5-3.7 times as much in the
# same rounds (--migration-factor 3.2). The re-cut sums binned work over the ranks, so this cost does not
# grow with the grains of other ranks.
MIGRATION_PARTICLE_STEPS_PER_GRAIN = 5.5
MIGRATION_S_PER_GRAIN = MIGRATION_PARTICLE_STEPS_PER_GRAIN / RATE_PER_CORE
# The pass over a rank's grains after every step that computes the maxima of the migration test (the squared
# displacement since the last migration, |v|^2, (|F|/m)^2), in particle-steps per grain held: on 1 rank x 1
# thread (grainflow-bench-parallel-dem -np 1, column exchange_s of the ranks row beside the engine row's
# time, three launches) 0.32-0.34 s in 3000 steps of 43 484 grains at 1.43-1.52e7 particle-steps/s, 0.037-0.040.
# The engine steps themselves take as long as Engine::run's (compute_s 0.99-1.02 of it) at 1 thread.
MOTION_PASS_PARTICLE_STEPS_PER_GRAIN = 0.038
STEPS_PER_MIGRATION = 120   # 711 migrations in 85140 steps through a collapse to T = 8 (slow MPI test)
# The work imbalance (max / mean over the boxes) of the cuts a run re-places at each migration, by rank grid:
# the step-weighted mean through the full-width walled D1 collapse at `coarse` resolution (40 262 grains,
# d = 2.4 mm, to rest at T = 6.6; 770 re-cuts), measured in one process for every grid at once
# (grainflow-bench-parallel-balance --preset D1 --resolution coarse --set tank.sides=walls
# --set tank.width=0.1 --grids 4x4s,8x8s,16x16s,4x4,8x8,16x16).
# A dry run cuts per slab (each x slab its own y planes): 1.0019, 1.0081, 1.0294 (worst 1.006, 1.019, 1.077).
# A run with water or air keeps the fluid grid's brick of boxes, which the grains share: 1.020, 1.046, 1.108
# (worst 1.026, 1.062, 1.141). Other grids: 1.10 assumed.
IMBALANCE_PER_SLAB = {(4, 4): 1.0019, (8, 8): 1.0081, (16, 16): 1.0294}
IMBALANCE_BRICK = {(4, 4): 1.020, (8, 8): 1.046, (16, 16): 1.108}
IMBALANCE_OTHER = 1.10
# A ghost's compute relative to an owned grain's, the pairs of two ghosts left out of the list: the reference
# slab cut across y into two 2 mm boxes (21 742 owned grains and 21 068 ghosts per rank) computes in 0.738 of
# the time with those pairs evaluated (mean of five pairs of runs, grainflow-bench-parallel-dem --grid 1x2
# --ghost-pairs out|in), so a ghost costs (0.738 (owned + ghosts) - owned) / ghosts = 0.47 of a grain (1.0
# with the pairs evaluated).
GHOST_WEIGHT = 0.47

# The paper-resolution D1 column, full width (docs/scaling.md "Grain counts and memory").
D = 0.8e-3                  # grain diameter (m)
G = 1.08e-3                 # ghost width 2 r_max + skin (m)
PHI = 0.61
L0, H0 = 0.0975, 0.049      # column length and height (m)
STEPS_D1 = 3.55e5           # D1 to T = 10 at dt = 2 us
S1_OVER_D1 = 65.0 / 25.0    # S1 to rest / D1 to rest at paper resolution on 2 cores (docs/validation.md)
# Outputs: a series row every T = 0.05 (the presets' output.series_interval_T), so 201 rows to T = 10, and a
# snapshot every T = 0.5 (output.snapshot_interval_T), 21.
SERIES_ROWS_D1 = 201
SNAPSHOTS_D1 = 21
# A series row: each rank measures its owned grains (collapse::measure_grains: surface profile, collapse
# measures, deposit fronts, bulk speed), 0.1148 s for the 500 066 owned grains of a rank at 1M grains on 2
# ranks (grainflow-bench-parallel-dem --case 1M, column measure_s, the reductions included), so 0.23 us per
# owned grain; the slowest rank has the imbalance's share. Then the reductions: 40 allreduces a row (two per
# measure, 30 for the bisection steps of the volume quantiles), each ceil(log2 R) latencies, and the
# profile's exact sums (187 bins x 125 slices of 32 bytes at full width) twice over the bandwidth.
MEASURE_S_PER_OWNED_GRAIN = 0.23e-6
REDUCTIONS_PER_ROW = 40
PROFILE_SUM_BYTES = 187 * 125 * 32
# A snapshot: the gather of all grains on rank 0 (0.103-0.109 s at 1M grains on 2 ranks, its buffers faulted
# in; column gather_grains_s), taken as it is at every rank count: rank 0 reads every record whatever the rank
# count. Its HDF5 write is not counted.
GATHER_S_PER_GRAIN = 0.105e-6


def outputs_s(grains, ranks, imbalance, latency, bandwidth):
    """Seconds of a D1 run to T = 10 in its series rows and snapshots."""
    hops = math.ceil(math.log2(max(ranks, 2)))
    row = (MEASURE_S_PER_OWNED_GRAIN * imbalance * grains / ranks + REDUCTIONS_PER_ROW * hops * latency
           + 2.0 * PROFILE_SUM_BYTES / bandwidth)
    return SERIES_ROWS_D1 * row + SNAPSHOTS_D1 * GATHER_S_PER_GRAIN * grains


def grain_volume():
    return math.pi / 6.0 * D ** 3


def rank_grid(ranks, length, width):
    """DistributedDem's rule: the factorisation with the least cut area over the grains' extent (the
    column), counted in ghost widths."""
    nx, ny = int(length / G), int(width / G)
    best = None
    for px in range(ranks, 0, -1):
        if ranks % px:
            continue
        py = ranks // px
        if px > nx or py > ny:
            continue
        cut = (px - 1) * ny + (py - 1) * nx
        if best is None or cut < best[0]:
            best = (cut, px, py)
    return best[1], best[2]


def model(grains, width, ranks, latency, bandwidth, grid=None, migration_factor=1.0, ghost_weight=GHOST_WEIGHT,
          imbalance_override=None, per_slab=True):
    """Seconds per step on `ranks` single-thread ranks, and the pieces, for the column l0 x h0 x width."""
    px, py = grid if grid else rank_grid(ranks, L0, width)
    # Boxes over the column (the cuts follow the grains): inner faces only; a box has up to 2 along x and
    # 2 along y, the edge boxes fewer (the mean count is 2 (p - 1) / p per direction).
    bx, by = L0 / px, width / py
    faces_x = 2.0 * (px - 1) / px if px > 1 else 0.0
    faces_y = 2.0 * (py - 1) / py if py > 1 else 0.0
    ghost_volume = G * H0 * (faces_x * by + faces_y * bx) + (faces_x * faces_y) * G * G * H0
    ghosts = ghost_volume * PHI / grain_volume()
    owned = grains / ranks
    imbalances = IMBALANCE_PER_SLAB if per_slab else IMBALANCE_BRICK
    imbalance = imbalance_override or imbalances.get((px, py), IMBALANCE_OTHER)
    compute = (owned + ghost_weight * ghosts) / RATE_PER_CORE * imbalance
    motion = MOTION_PASS_PARTICLE_STEPS_PER_GRAIN * (owned + ghosts) / RATE_PER_CORE
    neighbours = (3 if px > 1 else 1) * (3 if py > 1 else 1) - 1
    exchange = neighbours * latency + 15 * 8 * ghosts / bandwidth + math.ceil(math.log2(max(ranks, 2))) * latency
    migration = migration_factor * MIGRATION_S_PER_GRAIN * (owned + ghosts) / STEPS_PER_MIGRATION
    exchange += motion
    step = compute + exchange + migration
    ideal = grains / (ranks * RATE_PER_CORE)
    return dict(px=px, py=py, imbalance=imbalance, owned=owned, ghosts=ghosts, compute=compute,
                exchange=exchange, migration=migration, step=step, efficiency=ideal / step)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--latency-us", type=float, default=2.0)
    ap.add_argument("--bandwidth-gbs", type=float, default=10.0)
    ap.add_argument("--migration-factor", type=float, default=1.0,
                    help="scale the measured migration cost (3.2: the full migration's, measured)")
    ap.add_argument("--ghost-weight", type=float, default=GHOST_WEIGHT,
                    help="a ghost's compute relative to a grain's (1.0: the pairs of two ghosts evaluated)")
    ap.add_argument("--imbalance", type=float, default=None,
                    help="one imbalance for every grid and both runs instead of the measured ones")
    a = ap.parse_args()
    lat, bw = a.latency_us * 1e-6, a.bandwidth_gbs * 1e9
    slab = model(43484, 0.004, 2, lat, bw)
    print(f"check, reference slab on 2 ranks: {slab['ghosts']:.0f} ghosts per rank (measured 446)")
    print("cores,grid,imbalance,grains_per_rank,ghosts_per_rank,compute_ms,exchange_ms,migration_ms,step_ms,"
          "efficiency,outputs_min,D1_T10_min,S1_imbalance,S1_min")
    grains = 1.09e6
    for ranks in (16, 64, 256):
        m = model(grains, 0.1, ranks, lat, bw, None, a.migration_factor, a.ghost_weight, a.imbalance)
        # S1: its grains on the fluid's brick of boxes.
        wet = model(grains, 0.1, ranks, lat, bw, None, a.migration_factor, a.ghost_weight, a.imbalance, False)
        outputs = outputs_s(grains, ranks, m["imbalance"], lat, bw) / 60.0
        steps = m["step"] * STEPS_D1 / 60.0
        wet_steps = wet["step"] * STEPS_D1 / 60.0
        print(f"{ranks},{m['px']}x{m['py']},{m['imbalance']:.3f},{m['owned']:.0f},{m['ghosts']:.0f},{1e3 * m['compute']:.3f},"
              f"{1e3 * m['exchange']:.3f},{1e3 * m['migration']:.3f},{1e3 * m['step']:.3f},"
              f"{m['efficiency']:.2f},{outputs:.2f},{steps + outputs:.1f},{wet['imbalance']:.3f},"
              f"{S1_OVER_D1 * wet_steps + outputs:.1f}")


if __name__ == "__main__":
    main()
