#!/usr/bin/env bash
# Side-by-side: grainflow-bench dem vs LIGGGHTS 3.8 (Debian package) on the DEM reference case, from the
# same settled packing, same walls, contact law, dt and skin, same number of steps, on 1 and 2 cores.
# Usage: bench/liggghts/compare.sh [path/to/grainflow-bench] [steps]
# Prints both throughputs (particle-steps/s), memory per particle, and the ratio ours / LIGGGHTS-best. Where
# the MPI build's grainflow-bench-parallel-dem sits beside the bench (bench/parallel/), it also runs ours on
# 2 MPI ranks x 1 thread, the rank layout of LIGGGHTS's 2-rank rows, and prints that ratio.
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
BENCH="${1:-build/release/bench/grainflow-bench}"
STEPS="${2:-2000}"

if ! command -v liggghts >/dev/null 2>&1; then
  echo "installing liggghts (Debian package)..." >&2
  if [ "$(id -u)" = 0 ]; then apt-get install -y liggghts >&2; else sudo apt-get install -y liggghts >&2; fi
fi
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT

# Ours (the bench also writes the very packing it times as a LIGGGHTS data file).
"$BENCH" dem --case reference --threads 1 --steps "$STEPS" --export-liggghts "$WORK/packing.data" > "$WORK/ours1.csv"
"$BENCH" dem --case reference --threads 2 --steps "$STEPS" > "$WORK/ours2.csv"

MPIRUN=(mpirun --oversubscribe)
[ "$(id -u)" = 0 ] && MPIRUN+=(--allow-run-as-root)
MPI_BENCH="$(dirname "$BENCH")/parallel/grainflow-bench-parallel-dem"
if [ -x "$MPI_BENCH" ]; then
  OMP_NUM_THREADS=1 "${MPIRUN[@]}" -np 2 "$MPI_BENCH" --threads 1 --steps "$STEPS" \
      --cache "${GRAINFLOW_BENCH_CACHE:-$(dirname "$BENCH")}" > "$WORK/ours_ranks.csv"
fi
# LIGGGHTS splits its box into equal slabs. Split in x ("2 1 1", its default for this box) the second rank
# owns x > 0.15 m and the column (x < 0.0975 m) holds no grain there: 2 ranks then run at about 1 rank's
# speed. Split in y (the slab's periodic width, "1 2 1") each rank holds half the grains. Both 2-rank layouts
# are run and the best is LIGGGHTS's best.
for run in "1:1 1 1" "2:2 1 1" "2:1 2 1"; do
  np="${run%%:*}"; layout="${run#*:}"; tag="$np.${layout// /}"
  sed -e "s#@DATA@#$WORK/packing.data#" -e "s#@STEPS@#$STEPS#" -e "s#@PROCS@#$layout#" \
      "$HERE/in.reference.template" > "$WORK/in.$tag"
  # each rank's peak RSS (kB) is appended to rss.$tag by /usr/bin/time
  (cd "$WORK" && OMP_NUM_THREADS=1 "${MPIRUN[@]}" -np "$np" /usr/bin/time -a -o "rss.$tag" -f "%M" \
      liggghts -in "in.$tag" -log "log.$tag" > "out.$tag" 2>&1) || {
    echo "LIGGGHTS failed on $np ranks ($layout):" >&2; tail -20 "$WORK/out.$tag" >&2; exit 1; }
done

python3 - "$WORK" "$STEPS" <<'PY'
import csv, re, sys
work, steps = sys.argv[1], int(sys.argv[2])
rows = []
for t in (1, 2):
    with open(f"{work}/ours{t}.csv") as f:
        r = list(csv.DictReader(f))[0]
    rows.append(("grainflow", t, int(r["particles"]), float(r["particle_steps_per_s"]),
                 float(r["peak_rss_bytes_per_particle"])))
import os
if os.path.exists(f"{work}/ours_ranks.csv"):
    with open(f"{work}/ours_ranks.csv") as f:
        r = [x for x in csv.DictReader(f) if x["runner"] == "ranks"][0]
    rows.append(("grainflow(2 ranks)", 2, int(r["grains"]), float(r["rate"]), float("nan")))
for np, layout in ((1, "111"), (2, "211"), (2, "121")):
    tag = f"{np}.{layout}"
    log = open(f"{work}/log.{tag}").read()
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", log)
    t, p, s, n = loops[-1]
    rss_kb = sum(int(x) for x in open(f"{work}/rss.{tag}").read().split())  # all ranks
    rows.append((f"liggghts({' x '.join(layout)})", np, int(n), int(n) * int(s) / float(t), rss_kb * 1024.0 / int(n)))
print("code,cores,particles,particle_steps_per_s,bytes_per_particle")
for r in rows:
    print(f"{r[0]},{r[1]},{r[2]},{r[3]:.6g},{r[4]:.1f}")
ours = max(r[3] for r in rows if r[0] == "grainflow")
theirs = max(r[3] for r in rows if r[0].startswith("liggghts"))
print(f"ratio (grainflow best / LIGGGHTS best) = {ours / theirs:.2f}  (goal >= 3)")
ranks = [r[3] for r in rows if r[0] == "grainflow(2 ranks)"]
if ranks:
    theirs2 = max(r[3] for r in rows if r[0].startswith("liggghts") and r[1] == 2)
    print(f"ratio on 2 MPI ranks (grainflow 2 x 1 / LIGGGHTS best 2-rank layout) = {ranks[0] / theirs2:.2f}")
ours_mem = min(r[4] for r in rows if r[0] == "grainflow")
theirs_mem = min(r[4] for r in rows if r[0].startswith("liggghts"))
print(f"memory per particle (grainflow best / LIGGGHTS best) = {ours_mem / theirs_mem:.2f}  (goal <= 0.5)")
print("memory = peak RSS of the whole process (grainflow) / summed over MPI ranks (LIGGGHTS), divided by N")
PY
