#!/usr/bin/env bash
# Rewrites the golden references in tests/solver/golden/data from a release build.
#
# The golden tests (test_dem_golden, test_coupling_golden) compare the final state of small runs bit for bit.
# They must stay green through refactoring, optimisation and new features that are off by default. Rewrite
# the references only for a deliberate change of the results, and say which in the commit message:
#   - a change of the physics (a contact or drag law term, an integrator step, a boundary condition);
#   - a change of the order of floating-point additions (a new summation order in the force loop, a
#     reduction, another neighbour-list order), which moves results by rounding only;
#   - a change of the cases themselves (test_dem_golden.cpp, test_coupling_golden.cpp);
#   - another compiler or libm that rounds differently (the references come from Debian 12's GCC 12 and
#     glibc, -ffp-contract=off).
# The script prints the tests' failures against the old references first, so the commit can quote how far
# the results moved.
#
# usage: tests/solver/golden/regenerate.sh REASON...   (after: cmake --build --preset release)
set -euo pipefail
cd "$(dirname "$0")/../../.."
if [ $# -eq 0 ]; then
  echo "usage: $0 REASON...   (why the golden results change; see the comment at the top)" >&2
  exit 2
fi
build=${GRAINFLOW_BUILD_DIR:-build/release}
tests=("$build/tests/solver/dem/test_dem_golden" "$build/tests/solver/coupling/test_coupling_golden")
for t in "${tests[@]}"; do
  [ -x "$t" ] || { echo "missing $t: build the release preset first" >&2; exit 1; }
done
echo "== against the current references"
for t in "${tests[@]}"; do "$t" --gtest_brief=1 || true; done
echo "== writing new references ($*)"
for t in "${tests[@]}"; do GRAINFLOW_GOLDEN_WRITE=1 "$t" --gtest_brief=1; done
echo "== checking the new references (1 and 2 threads)"
for t in "${tests[@]}"; do "$t" --gtest_brief=1; done
git status --short tests/solver/golden/data
