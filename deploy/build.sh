#!/usr/bin/env bash
# Configures and builds one CMake preset (default: release), all targets or the ones named.
# Usage: deploy/build.sh [release|debug-asan] [target ...]
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
cmake --preset "$preset" >/dev/null
shift || true
if [ "$#" -gt 0 ]; then
  cmake --build --preset "$preset" --parallel "$(nproc)" --target "$@"
else
  cmake --build --preset "$preset" --parallel "$(nproc)"
fi
