#!/usr/bin/env bash
# Peer check: the D1 reference collapse (rolling resistance off) run by grainflow and by LIGGGHTS 3.8
# from the same packing; front positions at T = 1, 2 measured on both codes' dumps by peer_fronts.py.
# Usage: bench/liggghts/peer_check.sh [path/to/grainflow-bench] [dumps] [out-dir]
# Needs the cached reference packing (GRAINFLOW_BENCH_CACHE, see docs/dem.md). Per T = 1 on this 2-core
# machine: about 2.5 min for grainflow (2 threads) and 5.5 min for LIGGGHTS (2 ranks).
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
BENCH="$(realpath "${1:-build/release/bench/grainflow-bench}")"
DUMPS="${2:-2}"
OUT="$(realpath -m "${3:-peer-check}")"
EVERY=35337  # T = 1: sqrt(0.049 / 9.81) / 2e-6
if ! command -v liggghts >/dev/null 2>&1; then
  echo "installing liggghts (Debian package)..." >&2
  if [ "$(id -u)" = 0 ]; then apt-get install -y liggghts >&2; else sudo apt-get install -y liggghts >&2; fi
fi
mkdir -p "$OUT/grainflow" "$OUT/liggghts"
LAST="dump.$((EVERY * DUMPS)).txt"
# The packing as a LIGGGHTS data file (the bench writes exactly what it loads); 1 timed step only.
"$BENCH" dem --case reference --threads 1 --steps 1 --export-liggghts "$OUT/packing.data" > /dev/null
# 2 ranks split in y (the periodic slab width): an x split leaves the second rank without grains until the
# front passes x = 0.15 m (compare.sh). A restart file at the end lets a later run go on from there.
sed -e "s#@DATA@#$OUT/packing.data#" -e "s#@EVERY@#$EVERY#g" -e "s#@DUMPS@#$DUMPS#" -e "s#@PROCS@#1 2 1#" \
    -e "s#@STEPS@#$((EVERY * DUMPS))#" "$HERE/in.peer.template" > "$OUT/liggghts/in.peer"
# One code at a time, each on both cores; a code whose last dump exists is not run again.
if [ ! -f "$OUT/grainflow/$LAST" ]; then
  ( /usr/bin/time -f "grainflow wall %e s" "$BENCH" dem-peer --every "$EVERY" --dumps "$DUMPS" --threads 2 \
      --out "$OUT/grainflow" ) 2> "$OUT/grainflow/time.txt"
fi
if [ ! -f "$OUT/liggghts/$LAST" ]; then
  MPIRUN=(mpirun --oversubscribe)
  [ "$(id -u)" = 0 ] && MPIRUN+=(--allow-run-as-root)
  ( cd "$OUT/liggghts" && OMP_NUM_THREADS=1 /usr/bin/time -f "liggghts wall %e s" "${MPIRUN[@]}" -np 2 \
      liggghts -in in.peer -log log.peer > out.peer 2> time.txt )
fi
cat "$OUT/grainflow/time.txt" "$OUT/liggghts/time.txt" | grep wall || true
/usr/bin/python3 "$HERE/peer_fronts.py" "$OUT/grainflow" "$OUT/liggghts" | tee "$OUT/fronts.csv"
