#!/usr/bin/env bash
# Builds the libFuzzer targets (configure preset "fuzz", build/fuzz) and runs each one for a bounded time
# under ASan/UBSan, starting from a copy of its seed corpus in tests/fuzz/corpus/<target>/ (the checked-in
# corpus is never written to).
#   tests/fuzz/run_fuzzers.sh [seconds-per-target]        (default 60)
# Environment: FUZZ_TARGETS="spec router http" (the targets to run, in order), FUZZ_OUT (the run directory,
# default build/fuzz/runs/<date-time>): per target its log, the grown corpus and any crash, leak, timeout or
# out-of-memory input (artifacts/); FUZZ_ARGS, further libFuzzer options (e.g. "-fork=1 -ignore_crashes=1"
# to go on fuzzing past a known crash and collect the distinct ones).
# Prints one row per target (executions, libFuzzer's final cov: and ft:, crash inputs) and exits 1 when any
# target crashed, leaked, hung (an input running over 10 s) or went over 2048 MB; the inputs stay in the run
# directory (reproduce with build/fuzz/tests/fuzz/fuzz_<target> <input>).
set -euo pipefail
cd "$(dirname "$0")/../.."

seconds="${1:-60}"
targets="${FUZZ_TARGETS:-spec router http}"
out="${FUZZ_OUT:-build/fuzz/runs/$(date +%Y%m%d-%H%M%S)}"

cmake --preset fuzz >/dev/null
cmake --build --preset fuzz --target fuzzers

declare -A dictionary=([spec]=tests/fuzz/spec.dict [router]=tests/fuzz/http.dict [http]=tests/fuzz/http.dict)
rows=()
failed=0
for target in $targets; do
  work="$out/$target"
  rm -rf "$work"
  mkdir -p "$work/corpus" "$work/artifacts"
  cp tests/fuzz/corpus/"$target"/* "$work/corpus/"
  options=(-max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1
           -artifact_prefix="$work/artifacts/")
  if [ -n "${dictionary[$target]:-}" ]; then options+=(-dict="${dictionary[$target]}"); fi
  # shellcheck disable=SC2206  # FUZZ_ARGS is a list of options, split on blanks
  options+=(${FUZZ_ARGS:-})
  echo "run_fuzzers: fuzz_$target for ${seconds} s (log: $work/fuzz.log)"
  status=0
  ASAN_OPTIONS="detect_leaks=1:${ASAN_OPTIONS:-}" UBSAN_OPTIONS="print_stacktrace=1:${UBSAN_OPTIONS:-}" \
    build/fuzz/tests/fuzz/fuzz_"$target" "${options[@]}" "$work/corpus" >"$work/fuzz.log" 2>&1 || status=$?
  # libFuzzer's last status line ("#N DONE cov: C ft: F corp: ...") and its final stats.
  last="$(grep -E '^#[0-9]+' "$work/fuzz.log" | tail -n 1 || true)"
  cov="$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<<"$last")"
  ft="$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<<"$last")"
  corp="$(sed -nE 's/.* corp: ([0-9]+\/[0-9a-zA-Z]+).*/\1/p' <<<"$last")"
  execs="$(sed -nE 's/^stat::number_of_executed_units: ([0-9]+)/\1/p' "$work/fuzz.log" | tail -n 1)"
  if [ -z "$execs" ]; then execs="$(sed -nE 's/^#([0-9]+).*/\1/p' <<<"$last")"; fi
  crashes="$(find "$work/artifacts" -type f | wc -l)"
  if [ "$status" -ne 0 ] || [ "$crashes" -ne 0 ]; then
    failed=1
    grep -E '^(==[0-9]+==ERROR|SUMMARY|fuzz_[a-z]+: )' "$work/fuzz.log" | head -n 5 || true
    find "$work/artifacts" -type f -printf 'run_fuzzers: kept %p\n' | head -n 10
  fi
  rows+=("$(printf '%-12s %8s %12s %7s %7s %12s %8s %6s' "fuzz_$target" "$seconds" "${execs:-?}" "${cov:-?}" \
    "${ft:-?}" "${corp:-?}" "$crashes" "$status")")
done

printf '%-12s %8s %12s %7s %7s %12s %8s %6s\n' target seconds executions cov ft corpus crashes exit
printf '%s\n' "${rows[@]}"
if [ "$failed" -ne 0 ]; then
  echo "run_fuzzers: FAILED (inputs under $out/*/artifacts)"
  exit 1
fi
echo "run_fuzzers: no crashes, leaks or timeouts ($out)"
