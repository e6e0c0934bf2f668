#!/usr/bin/env bash
# Installs the dependencies, builds, checks the formatting and runs the full test suite:
#   release build: every test except the `slow` label (unit, verification, integration);
#   debug-asan build (AddressSanitizer + UBSan): the `unit` tests and the daemon's tests (suites Daemon*);
#   fuzz build (clang, libFuzzer + ASan/UBSan): each fuzz target for FUZZ_SECONDS (default 20) from its seed
#   corpus in tests/fuzz/corpus/.
# The `slow` validation runs: deploy/test.sh --slow  (or: ctest --preset slow after a release build).
# The daemon's tests under ThreadSanitizer (a third full build, kept out of the default run for CI's time):
#   deploy/test.sh --tsan
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
stage_start=$start
stage() {  # prints how long the previous stage took
  local now
  now=$(date +%s)
  echo "deploy/test.sh: $1 done in $((now - stage_start)) s"
  stage_start=$now
}

deploy/install-deps.sh
# ctest runs two tests at once on CI's two cores, and many tests run the engine on 2 OpenMP threads: spinning
# threads then lose their time slice at every barrier (a packing test measured 9 s passive, over 300 s
# spinning). Passive waiting changes no result (the engine is bitwise the same for any schedule).
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
deploy/build.sh release
cmake --build --preset release --target format-check
stage "release build"

if [ "${1:-}" = "--slow" ]; then
  ctest --preset slow
  exit 0
fi
if [ "${1:-}" = "--tsan" ]; then
  deploy/build.sh debug-tsan service-tests
  ctest --preset debug-tsan --parallel 2
  stage "debug-tsan build and tests"
  exit 0
fi

ctest --preset release --parallel 2
stage "release tests"
deploy/build.sh debug-asan unit-tests service-tests  # only what the debug-asan test preset runs
ctest --preset debug-asan --parallel 2
ctest --preset debug-asan-service --parallel 2
stage "debug-asan build and tests"
tests/fuzz/run_fuzzers.sh "${FUZZ_SECONDS:-20}"
stage "fuzzers"
echo "deploy/test.sh: all suites passed in $(($(date +%s) - start)) s"
