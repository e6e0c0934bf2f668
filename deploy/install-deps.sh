#!/usr/bin/env bash
# Installs every Debian 12 package that grainflow's build, tests and service need.
# Idempotent: packages already present are left alone. Run as root (or with sudo).
set -euo pipefail

packages=(
  # toolchain
  build-essential g++ cmake ninja-build pkg-config git ca-certificates
  clang-format
  # the libFuzzer targets (tests/fuzz/run_fuzzers.sh): clang with its fuzzer and sanitizer runtimes
  clang libclang-rt-14-dev
  # libraries (design card: Boost.Asio/Beast, nlohmann-json, SQLite, HDF5, Eigen, OpenMP, CLI11)
  libboost-dev libboost-system-dev
  nlohmann-json3-dev
  libsqlite3-dev sqlite3
  libhdf5-dev hdf5-tools
  libeigen3-dev
  libcli11-dev
  libgomp1
  # MPI between ranks and hypre's distributed pressure solve (grainflow_parallel, its tests and bench):
  # Open MPI's mpirun and headers, hypre 2.26 (built against Open MPI)
  openmpi-bin libopenmpi-dev libhypre-dev
  # tests and benchmarks
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  # scripts (result inspection, validation plots) and the Python package client/python (grainflow) with its
  # tests: numpy, h5py, matplotlib, pytest; jsonschema + yaml check the daemon's answers against api/openapi.yaml
  python3 python3-numpy python3-h5py python3-matplotlib python3-pytest python3-jsonschema python3-yaml
  python3-venv python3-pip  # README: pip install ./client/python into a venv that sees Debian's numpy and h5py
  # ParaView's pvpython reads the XDMF sidecar of a result (tests/solver/io/paraview_xdmf_test.py) and renders
  # snapshots (bench/paraview/render_snapshot.py; Debian's ParaView draws through GLX, so on a headless
  # machine into Xvfb)
  paraview python3-paraview xvfb
  # service helpers used by the integration tests
  curl
  # the two-host MPI test: network namespaces joined by a veth pair (tests/deploy/mpi_two_namespaces.sh)
  iproute2
  # the Slurm executor's integration test: a single-node slurmctld + slurmd on localhost
  # (tests/deploy/slurm_localhost.sh); systemd-analyze for the unit-file test
  slurm-wlm munge systemd
  # dashboard: the browser test drives chromium headless
  chromium
  # the container image built and run without Docker or a registry (tests/deploy/container_test.sh, labels
  # container and slow): a debootstrap'ed Debian 12 base, buildah (vfs storage, chroot isolation) and podman
  buildah podman debootstrap
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# Node.js and npm (npm fetches uPlot and playwright-core per dashboard/package-lock.json): the machine's own
# when it has them (a NodeSource nodejs bundles npm and conflicts with Debian's npm package), else Debian's.
node_packages=(nodejs npm)
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  missing+=("${node_packages[@]}")
fi

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
