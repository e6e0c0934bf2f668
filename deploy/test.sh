#!/usr/bin/env bash
# Installs the dependencies, builds, checks the formatting and runs the full test suite:
#   release build: every test except the `slow` label (unit, verification, integration);
#   debug-asan build (AddressSanitizer + UBSan): the `unit` tests.
# The `slow` validation runs: deploy/test.sh --slow  (or: ctest --preset slow after a release build).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)

deploy/install-deps.sh
deploy/build.sh release
cmake --build --preset release --target format-check

if [ "${1:-}" = "--slow" ]; then
  ctest --preset slow
  exit 0
fi

ctest --preset release --parallel 2
deploy/build.sh debug-asan unit-tests  # only what the unit label runs
ctest --preset debug-asan --parallel 2
echo "deploy/test.sh: all suites passed in $(( $(date +%s) - start )) s"
