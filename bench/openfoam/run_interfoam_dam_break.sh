#!/usr/bin/env bash
# Side-by-side: interFoam (Debian OpenFOAM 1912, one rank) against grainflow on the Martin & Moyce n² = 2 dam
# break, same geometry (0.6 × 0.3 m tank, column a = 0.05715 m × 2a), grid (210 × 105 × 1), fluid properties
# (water 998.2 kg/m³, 1e-3 Pa s; air 1.2 kg/m³, 1.8e-5 Pa s; σ = 0), end time (0.2 s) and Courant limits
# (maxCo = maxAlphaCo = 0.5). Numerics are the interFoam damBreak tutorial's (PIMPLE 1 outer / 3 correctors,
# MULES, vanLeer). Prints both wall times, their ratio and both fronts against Martin & Moyce; stores
# interFoam's time series in data/ so CI need not run OpenFOAM.
#
# usage: bench/openfoam/run_interfoam_dam_break.sh [path/to/grainflow-bench]   (from the repository root)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BENCH=${1:-$ROOT/build/release/bench/grainflow-bench}
NX=210 NY=105 TEND=0.2
. "$ROOT/bench/openfoam/dam_break_case.sh"
openfoam_environment
CASE=$(mktemp -d /tmp/grainflow-interfoam.XXXXXX)
make_dam_break_case "$CASE" "$NX" "$NY" "$TEND" 0.005
(cd "$CASE" && blockMesh > log.blockMesh 2>&1 && setFields > log.setFields 2>&1)
# Wall and CPU (user + sys) seconds: on a shared machine the CPU time is the fairer single-rank figure.
(cd "$CASE" && /usr/bin/time -f "%e %U %S" -o time.interFoam interFoam > log.interFoam 2>&1)
OF_WALL=$(awk '{print $1}' "$CASE"/time.interFoam)
OF_CPU=$(awk '{printf "%.2f", $2 + $3}' "$CASE"/time.interFoam)
OF_STEPS=$(grep -c '^Courant Number mean' "$CASE"/log.interFoam || true)
OF_CPU=$OF_CPU python3 - "$CASE" "$NX" "$NY" "$ROOT" "$OF_WALL" "$OF_STEPS" <<'EOPY'
import math, os, sys
case, nx, ny, root, wall, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6]
a, g, h = 0.05715, 9.81, 0.3 / ny
def field(path):
    txt = open(path).read()
    i = txt.index('internalField')
    body = txt[i:]
    if 'nonuniform' not in body.split('\n')[0]:
        return [float(body.split()[2].rstrip(';'))] * (nx * ny)
    n = int(body.split('\n')[1]); start = body.index('(') + 1
    return [float(v) for v in body[start:].split(')')[0].split()][:n]
rows = []
for d in sorted(os.listdir(case), key=lambda s: float(s) if s.replace('.', '').replace('e-', '').isdigit() else -1):
    try: t = float(d)
    except ValueError: continue
    p = os.path.join(case, d, 'alpha.water')
    if not os.path.exists(p): continue
    al = field(p)
    H = sum(al[k * nx] for k in range(ny)) * h / (2 * a)
    last = max([i for i in range(nx) if al[i] >= 0.5], default=-1)
    if last < 0: Z = 0.0
    elif last == nx - 1: Z = 0.6 / a
    else:
        a0, a1 = al[last], al[last + 1]; dx = 0.6 / nx
        Z = ((last + 0.5) * dx + (a0 - 0.5) / max(a0 - a1, 1e-12) * dx) / a
    rows.append((t, t * math.sqrt(g / a), H, t * math.sqrt(2 * g / a), Z))
out = os.path.join(root, 'bench/openfoam/data/interfoam_dam_break_210x105.csv')
with open(out, 'w') as f:
    f.write('# interFoam (OpenFOAM 1912, Debian), bench/openfoam/run_interfoam_dam_break.sh, one rank\n')
    f.write(f'# wall_s={wall} cpu_s={os.environ.get("OF_CPU", "?")} steps={steps}\n')
    f.write('t,tau,H,T,Z\n')
    for r in rows: f.write(','.join(f'{v:.6g}' for v in r) + '\n')
def interp(xs, ys, x):
    for i in range(1, len(xs)):
        if x <= xs[i]: return ys[i-1] + (x - xs[i-1]) / (xs[i] - xs[i-1]) * (ys[i] - ys[i-1])
    return ys[-1]
mm = [l.split(',') for l in open(os.path.join(root, 'tests/solver/fluid/data/martin_moyce_1952_n2_front.csv')) if l[0].isdigit()]
print('interFoam front vs Martin & Moyce: T, Z_exp, Z_interFoam, lead')
for T, Z in mm:
    T, Z = float(T), float(Z)
    if T > 3.0: break
    zs = interp([r[3] for r in rows], [r[4] for r in rows], T)
    print(f'  {T:.2f} {Z:.2f} {zs:.3f} {100 * (zs / Z - 1):+.1f}%')
EOPY
echo "interFoam: wall_s=$OF_WALL cpu_s=$OF_CPU steps=$OF_STEPS (case in $CASE)"
if [ -x "$BENCH" ]; then
  for T in 1 2; do
    # Passive OpenMP waiting: on a shared machine spinning threads at the ~10^3 barriers per step cost more
    # than they save (measured 2 s passive vs 130 s active for 32 steps at load 10 on 2 cores).
    ROW=$(OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive} /usr/bin/time -f "%U %S" -o /tmp/grainflow-bench.time "$BENCH" fluid --threads $T --case dam_break_210x105 --t-end $TEND | tail -1)
    GF_WALL=$(echo "$ROW" | cut -d, -f5)
    GF_CPU=$(awk '{printf "%.2f", $1 + $2}' /tmp/grainflow-bench.time)
    echo "grainflow ($T threads): $ROW (process cpu_s=$GF_CPU)"
    python3 -c "print(f'wall-time ratio interFoam(1 rank) / grainflow({$T} threads) = {$OF_WALL / $GF_WALL:.2f}')"
    if [ "$T" = 1 ]; then python3 -c "print(f'cpu-time ratio interFoam / grainflow (1 thread) = {$OF_CPU / $GF_CPU:.2f}')"; fi
  done
  echo "grainflow front/height vs Martin & Moyce: ctest -R DamBreakMartinMoyce -V (same grid and definitions)"
else
  echo "grainflow-bench not found at $BENCH: pass its path as the first argument" >&2
fi
