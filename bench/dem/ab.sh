#!/bin/bash
# Interleaved A/B of grainflow-bench builds on this (noisy) machine: the binaries run alternately, round after
# round, so that a slow minute hits all of them; prints each binary's best and all its rates.
# usage: bench/dem/ab.sh THREADS STEPS ROUNDS BIN1 BIN2 ...   (set GRAINFLOW_BENCH_CACHE to reuse a packing)
set -euo pipefail
if [ $# -lt 4 ]; then
  echo "usage: $0 THREADS STEPS ROUNDS BIN1 [BIN2 ...]" >&2
  exit 2
fi
T=$1 S=$2 R=$3
shift 3
for _ in $(seq "$R"); do
  for b in "$@"; do
    echo "$b $("$b" dem --threads "$T" --steps "$S" | tail -1 | cut -d, -f5)"
  done
done | awk '{ if ($2 > best[$1]) best[$1] = $2; all[$1] = all[$1] " " $2 }
            END { for (b in best) print b, "best", best[b], "all", all[b] }'
