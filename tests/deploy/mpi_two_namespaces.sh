#!/bin/bash
# One run on two MPI hosts joined by a real network interface: two network namespaces, each with one end of
# a veth pair (10.77.0.1 and 10.77.0.2), stand in for two nodes. mpirun starts in the first; Open MPI's rsh
# launcher reaches the second through an agent that runs its daemon there with `ip netns exec` (the part
# ssh plays between real nodes); every MPI message goes over TCP on the veth pair (`--mca btl tcp,self`,
# `btl_tcp_if_include` the pair's subnet). The dry D1 at `tiny` runs on those two ranks and on two local
# ranks (shared memory); the two results must be bit for bit the same: the transport changes no number.
#
# Usage: mpi_two_namespaces.sh GRAINFLOW_CLI PACKING_CACHE WORK_DIR
# Exit 0 when they agree, 1 when not, 77 (ctest: skipped) without root or without network namespaces.
set -euo pipefail
cli="$1" cache="$2" work="$3"
[ "$(id -u)" = 0 ] || { echo "skipped: network namespaces need root"; exit 77; }
command -v ip > /dev/null || { echo "skipped: no ip command (Debian package iproute2)"; exit 77; }
a="gfa$$" b="gfb$$"
cleanup() { ip netns del "$a" 2> /dev/null || true; ip netns del "$b" 2> /dev/null || true; }
trap cleanup EXIT
if ! ip netns add "$a" 2> /dev/null; then echo "skipped: cannot create network namespaces here"; exit 77; fi
ip netns add "$b"
ip link add "$a" type veth peer name "$b"
ip link set "$a" netns "$a"
ip link set "$b" netns "$b"
ip -n "$a" addr add 10.77.0.1/24 dev "$a"
ip -n "$b" addr add 10.77.0.2/24 dev "$b"
for n in "$a" "$b"; do
  ip -n "$n" link set lo up
  ip -n "$n" link set "$n" up
done

rm -rf "$work"
mkdir -p "$work"
# The launch agent: "<agent> [options] <host> <command ...>", as Open MPI calls ssh.
cat > "$work/agent.sh" << EOF
#!/bin/sh
while [ "\${1#-}" != "\$1" ]; do shift; done
host="\$1"; shift
case "\$host" in
  10.77.0.1) ns=$a ;;
  10.77.0.2) ns=$b ;;
  *) echo "agent: unknown host \$host" >&2; exit 255 ;;
esac
echo "\$host \$ns" >> "$work/agent.log"
exec ip netns exec "\$ns" /bin/sh -c "\$*"
EOF
chmod +x "$work/agent.sh"

export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
hosts="10.77.0.1:1,10.77.0.2:1"
# shellcheck disable=SC2054  # "tcp,self" is one argument
over_veth=(ip netns exec "$a" mpirun --allow-run-as-root -np 2 --host "$hosts"
           --mca plm_rsh_agent "$work/agent.sh" --mca oob_tcp_if_include 10.77.0.0/24
           --mca btl tcp,self --mca btl_tcp_if_include 10.77.0.0/24 -x OMP_NUM_THREADS=1)
job=(run --preset D1 --resolution tiny --set numerics.end_T=0.5 --threads 1 --packing-cache "$cache")

# Where each rank runs: rank 1 must see only the second namespace's address (expanded by each rank's shell).
# shellcheck disable=SC2016
"${over_veth[@]}" /bin/sh -c 'echo "rank $OMPI_COMM_WORLD_RANK: $(ip -br -4 addr show | grep -v "^lo")"' \
  | sort > "$work/where.txt"
cat "$work/where.txt"
grep -q "^rank 0: $a@.*10.77.0.1/24" "$work/where.txt" || { echo "rank 0 is not in $a"; exit 1; }
grep -q "^rank 1: $b@.*10.77.0.2/24" "$work/where.txt" || { echo "rank 1 is not in $b"; exit 1; }
grep -q "10.77.0.2 $b" "$work/agent.log" || { echo "the agent did not start the second host"; exit 1; }

start=$(date +%s%N)
"${over_veth[@]}" "$cli" "${job[@]}" --out "$work/over_veth.h5" 2> "$work/over_veth.err" > "$work/over_veth.out" \
  || { cat "$work/over_veth.err" "$work/over_veth.out"; exit 1; }
veth_ms=$((($(date +%s%N) - start) / 1000000))
start=$(date +%s%N)
mpirun --allow-run-as-root -np 2 --oversubscribe -x OMP_NUM_THREADS=1 "$cli" "${job[@]}" \
  --out "$work/local.h5" 2> "$work/local.err" > "$work/local.out" || { cat "$work/local.err"; exit 1; }
local_ms=$((($(date +%s%N) - start) / 1000000))
grep "^ranks" "$work/over_veth.out"
echo "over the veth pair ${veth_ms} ms, on local ranks ${local_ms} ms (launch included)"

/usr/bin/python3 - "$work/over_veth.h5" "$work/local.h5" << 'EOF'
import sys

import h5py
import numpy as np

a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
assert a.attrs["ranks"] == 2 and b.attrs["ranks"] == 2, "both runs on 2 ranks"
differ, compared = [], 0


def walk(x, y, path):
    global compared
    for k in x.keys():
        if isinstance(x[k], h5py.Group):
            walk(x[k], y[k], path + "/" + k)
        else:
            compared += 1
            if not np.array_equal(x[k][()], y[k][()]):
                differ.append(path + "/" + k)


for group in ("series", "profiles", "snapshots"):
    walk(a[group], b[group], "/" + group)
print("%d datasets compared, %d differ%s" % (compared, len(differ), (": " + ", ".join(differ)) if differ else ""))
sys.exit(1 if differ or compared == 0 else 0)
EOF
