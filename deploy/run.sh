#!/usr/bin/env bash
# The main job: installs the dependencies, builds the release preset and runs grainflowd in the foreground
# on http://127.0.0.1:8080 with its state under var/grainflow (embedded defaults: SQLite, local disk).
# Extra arguments go to grainflowd, e.g. deploy/run.sh --port 9000 --workers 2
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/install-deps.sh
deploy/build.sh release
exec build/release/server/grainflowd --bind 127.0.0.1 --port 8080 --data-dir var/grainflow "$@"
