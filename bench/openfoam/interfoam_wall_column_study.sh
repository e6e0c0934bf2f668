#!/usr/bin/env bash
# Diagnostic (the Martin & Moyce H criterion): interFoam's residual height per grid column next to the left wall,
# for a chosen left-wall velocity condition and momentum convection scheme. Same case as
# run_interfoam_dam_break.sh (geometry, fluids, maxCo = maxAlphaCo = 0.5, damBreak tutorial numerics), fields
# written every 2.5 ms up to t = 0.155 s (tau = 2.03). Prints, for columns 0..3 (column 0 touches the wall),
# H_col = sum_k alpha_1 dz / (2a) against Martin & Moyce at tau = 1.28 ... 2.0.
#
# What it showed (docs/fluid.md): with the stored settings (noSlip, linearUpwind grad(U)) interFoam's wall
# column alone is held up (its w ~ 1/5 of the next column's), so its H is ~2.5 % above its own column 1; with
# a slip left wall or upwind convection the bump is gone and interFoam misses 3 % at tau = 1.66-1.84 too.
#
# usage: bench/openfoam/interfoam_wall_column_study.sh [NX] [leftWall U type: noSlip|slip] [div(rhoPhi,U)]
#   e.g. bench/openfoam/interfoam_wall_column_study.sh 210 noSlip "Gauss upwind"
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
NX=${1:-210} LEFT=${2:-noSlip} CONV=${3:-Gauss linearUpwind grad(U)}
NY=$((NX / 2))
. "$ROOT/bench/openfoam/dam_break_case.sh"
openfoam_environment
# Kept after the run (its path is printed) so that the fields can be inspected.
CASE=$(mktemp -d /tmp/grainflow-interfoam-wall.XXXXXX)
make_dam_break_case "$CASE" "$NX" "$NY" 0.155 0.0025
sed -i -e "s/^\( *div(rhoPhi,U) *\).*/\1$CONV;/" "$CASE"/system/fvSchemes
python3 - "$CASE/0/U" "$LEFT" <<'EOPY'
import re, sys
path, kind = sys.argv[1], sys.argv[2]
s = open(path).read()
open(path, 'w').write(re.sub(r'leftWall\s*\{[^}]*\}', 'leftWall { type %s; }' % kind, s))
EOPY
(cd "$CASE" && blockMesh > log.blockMesh 2>&1 && setFields > log.setFields 2>&1 && interFoam > log.interFoam 2>&1)
python3 - "$CASE" "$NX" "$NY" "$ROOT" "$LEFT" "$CONV" <<'EOPY'
import math, os, sys
case, nx, ny, root, left, conv = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6]
a, g, h = 0.05715, 9.81, 0.3 / ny
def field(path):
    txt = open(path).read()
    body = txt[txt.index('internalField'):]
    if 'nonuniform' not in body.split('\n')[0]:
        return [float(body.split()[2].rstrip(';'))] * (nx * ny)
    n = int(body.split('\n')[1]); start = body.index('(') + 1
    return [float(v) for v in body[start:].split(')')[0].split()][:n]
series = []  # (tau, [H of columns 0..3])
for d in os.listdir(case):
    try: t = float(d)
    except ValueError: continue
    p = os.path.join(case, d, 'alpha.water')
    if not os.path.exists(p): continue
    al = field(p)
    series.append((t * math.sqrt(g / a), [sum(al[k * nx + i] for k in range(ny)) * h / (2 * a) for i in range(4)]))
series.sort()
def interp(x, i):
    for j in range(1, len(series)):
        if x <= series[j][0]:
            (x0, y0), (x1, y1) = (series[j - 1][0], series[j - 1][1][i]), (series[j][0], series[j][1][i])
            return y0 + (x - x0) / (x1 - x0) * (y1 - y0)
    return series[-1][1][i]
mm = [l.split(',') for l in open(os.path.join(root, 'tests/solver/fluid/data/martin_moyce_1952_n2_height.csv')) if l[0].isdigit()]
mm = [(float(t), float(v)) for t, v in mm if 1.2 < float(t) <= 2.0]
print(f'interFoam {nx}x{ny}, leftWall U {left}, div(rhoPhi,U) {conv}: H error vs Martin & Moyce')
print('  column ' + ' '.join(f'tau={t:.2f}' for t, _ in mm))
for i in range(4):
    print(f'  {i}      ' + ' '.join(f'{100 * (interp(t, i) / v - 1):+8.1f}%' for t, v in mm))
print(f'(case in {case})')
EOPY
