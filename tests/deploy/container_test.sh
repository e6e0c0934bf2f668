#!/usr/bin/env bash
# Builds deploy/docker/Dockerfile with buildah and runs the image with podman (Debian's, as root, vfs storage,
# chroot isolation for the build), with no image registry: the Debian 12 base image is made here with
# `debootstrap --variant=minbase bookworm` from the Debian archive and committed as localhost/grainflow-base.
# Then: /healthz, a token-less request refused, a tiny D1 job submitted with the token secret and waited for,
# result.h5 fetched and read with h5py, the daemon running as the unprivileged user (uid 10001), a clean stop
# (SIGTERM, exit 0), and the job and its result still there in a new container on the same volume.
#
#   tests/deploy/container_test.sh            (CTest: deploy.container, labels container and slow)
#
# Caches, safe to keep between runs: the debootstrap rootfs in $GRAINFLOW_CONTAINER_CACHE (default
# ~/.cache/grainflow/container), the base image and buildah's layer cache (--layers: the apt-get layers of both
# stages are reused; the source COPY and the compilation are redone whenever a file of the context changed).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cache=${GRAINFLOW_CONTAINER_CACHE:-$HOME/.cache/grainflow/container}
base=localhost/grainflow-base:bookworm
image=localhost/grainflow:test
mirror=${GRAINFLOW_DEBIAN_MIRROR:-http://deb.debian.org/debian}
export STORAGE_DRIVER=vfs BUILDAH_ISOLATION=chroot
python3=/usr/bin/python3  # Debian's, with h5py (not another python3 first on PATH)
[ -x "$python3" ] || python3=python3
start=$(date +%s)
stage_start=$start
stage() {
  local now
  now=$(date +%s)
  echo "container_test: $1 in $((now - stage_start)) s"
  stage_start=$now
}
fail() {
  echo "container_test: FAIL $*" >&2
  exit 1
}

[ "$(id -u)" -eq 0 ] || fail "needs root (buildah/podman with the vfs driver and chroot isolation)"
for tool in buildah podman debootstrap curl "$python3"; do
  command -v "$tool" >/dev/null || fail "$tool not found (deploy/install-deps.sh installs it)"
done

# 1. The base image: a minbase Debian 12 root file system, committed from scratch.
if ! buildah inspect --type image "$base" >/dev/null 2>&1; then
  if [ ! -x "$cache/rootfs/bin/bash" ]; then
    mkdir -p "$cache"
    rm -rf "$cache/rootfs.partial"
    debootstrap --variant=minbase bookworm "$cache/rootfs.partial" "$mirror"
    rm -rf "$cache/rootfs.partial/var/cache/apt/archives/"*.deb
    mv "$cache/rootfs.partial" "$cache/rootfs"
  fi
  ctr=$(buildah from scratch)
  mnt=$(buildah mount "$ctr")
  cp -a "$cache/rootfs/." "$mnt/"
  buildah config --env PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin --cmd /bin/bash "$ctr"
  # A machine behind a TLS-intercepting proxy trusts its CA locally (/usr/local/share/ca-certificates): the
  # base made here trusts it too, so that the build stage's `npm ci` reaches the registry through the proxy
  # (Node reads NODE_EXTRA_CA_CERTS; apt uses the archive over http).
  if compgen -G "/usr/local/share/ca-certificates/*.crt" >/dev/null; then
    cat /usr/local/share/ca-certificates/*.crt >"$mnt/etc/grainflow-host-local-ca.pem"
    buildah config --env NODE_EXTRA_CA_CERTS=/etc/grainflow-host-local-ca.pem "$ctr"
  fi
  buildah umount "$ctr" >/dev/null
  buildah commit --quiet "$ctr" "$base" >/dev/null
  buildah rm "$ctr" >/dev/null
  stage "base image $base made (debootstrap minbase bookworm)"
else
  stage "base image $base cached"
fi

# 2. The image, both stages on the local base.
buildah bud --layers --force-rm --isolation chroot --build-arg "BUILD_BASE=$base" --build-arg "RUNTIME_BASE=$base" \
  --ignorefile "$root/deploy/docker/Dockerfile.dockerignore" -f "$root/deploy/docker/Dockerfile" -t "$image" "$root"
stage "image $image built"

# 3. Run it: a token secret, the data volume, the port on 127.0.0.1 only.
#    podman: `podman run` with a named volume and -p 127.0.0.1:PORT:8080, the image's ENTRYPOINT as it is.
#    buildah: where podman cannot start containers, `buildah run
#    --isolation chroot` in a container of the image: the image's ENTRYPOINT, user (USER) and working
#    directory, on the host's network, so with --bind 127.0.0.1 and a free port in place of 0.0.0.0 and 8080;
#    the volume is a directory owned by uid 10001, as a new named volume is.
#    GRAINFLOW_CONTAINER_RUNNER=podman|buildah chooses; the default tries podman first. On the development
#    machines (firecracker VMs) podman's crun fails: `podman run` with "crun: setrlimit `RLIMIT_NOFILE`:
#    Operation not permitted" (raising the default ulimits is refused), and with lowered ulimits
#    (--ulimit nofile=4096:4096 --ulimit nproc=4096:4096) "crun: cgroups in hybrid mode not supported, drop
#    all controllers from cgroupv2" (cgroup v1 hierarchies with a cgroup2 mount holding hugetlb).
work=$(mktemp -d)
name=grainflow-test-$$
volume=grainflow-test-data-$$
ctr=""
daemon_pid=""
cleanup() {
  if [ -n "$daemon_pid" ]; then kill -KILL "$daemon_pid" 2>/dev/null || true; fi
  podman rm -f "$name" >/dev/null 2>&1 || true
  podman volume rm -f "$volume" >/dev/null 2>&1 || true
  if [ -n "$ctr" ]; then buildah rm "$ctr" >/dev/null 2>&1 || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
token=$("$python3" -c 'import secrets; print(secrets.token_hex(16))')
printf '%s\n' "$token" >"$work/token"
chmod 0644 "$work/token"  # read by uid 10001 in the container
port=$("$python3" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
url=http://127.0.0.1:$port
auth=(-H "Authorization: Bearer $token")

runner=${GRAINFLOW_CONTAINER_RUNNER:-}
if [ -z "$runner" ]; then
  if probe=$(podman run --rm "$image" --help 2>&1); then
    runner=podman
  else
    echo "container_test: podman run fails here, running the image with buildah instead:" >&2
    echo "  podman run --rm $image --help: $(echo "$probe" | tail -1)" >&2
    runner=buildah
  fi
fi
echo "container_test: runner $runner"
if [ "$runner" = podman ]; then
  podman volume create "$volume" >/dev/null
else
  mkdir -p "$work/volume"
  chown 10001:10001 "$work/volume"
  # the ENTRYPOINT of the image, with the loopback address and the free port
  # (Debian 12's buildah has no `json` template function: the whole inspect document, read here.)
  mapfile -t entry < <(buildah inspect --type image "$image" |
    "$python3" -c '
import json, sys
e = json.load(sys.stdin)["OCIv1"]["config"]["Entrypoint"]
e[e.index("--bind") + 1] = "127.0.0.1"
e[e.index("--port") + 1] = sys.argv[1]
print("\n".join(e))' "$port")
fi

start_container() {
  if [ "$runner" = podman ]; then
    podman run -d --name "$name" -p "127.0.0.1:$port:8080" -v "$volume:/var/lib/grainflow" \
      -v "$work/token:/run/secrets/grainflow_token:ro" "$image" >/dev/null
  else
    ctr=$(buildah from --name "$name" "$image")
    buildah run --isolation chroot -v "$work/volume:/var/lib/grainflow" \
      -v "$work/token:/run/secrets/grainflow_token:ro" "$ctr" -- "${entry[@]}" >"$work/daemon.log" 2>&1 &
    runner_pid=$!
  fi
}
in_container() {  # a command in the running container, as the image's user
  if [ "$runner" = podman ]; then podman exec "$name" "$@"; else buildah run --isolation chroot \
    -v "$work/volume:/var/lib/grainflow" "$ctr" -- "$@"; fi
}
daemon_uid() {  # the uid of the daemon process itself
  if [ "$runner" = podman ]; then
    podman exec "$name" awk '/^Uid:/ {print $2}' /proc/1/status
  else
    awk '/^Uid:/ {print $2}' "/proc/$daemon_pid/status"
  fi
}
stop_container() {  # SIGTERM as `docker stop` sends it; the exit status in $exit_code
  exit_code=""
  if [ "$runner" = podman ]; then
    podman stop -t 30 "$name" >/dev/null
    exit_code=$(podman inspect --format '{{.State.ExitCode}}' "$name")
    podman rm "$name" >/dev/null
  else
    kill -TERM "$daemon_pid"
    exit_code=0
    wait "$runner_pid" || exit_code=$?
    daemon_pid=""
    buildah rm "$ctr" >/dev/null
    ctr=""
  fi
}
wait_healthy() {
  for _ in $(seq 1 150); do
    if curl -fsS "$url/healthz" 2>/dev/null | grep -q '"ok"'; then
      if [ "$runner" = buildah ]; then
        daemon_pid=$(pgrep -n -f -- "^/opt/grainflow/bin/grainflowd .*--port $port ")
      fi
      return 0
    fi
    sleep 0.2
  done
  if [ "$runner" = podman ]; then podman logs "$name" >&2 || true; else cat "$work/daemon.log" >&2; fi
  fail "/healthz did not answer on $url"
}
# The daemon's /var/lib/grainflow is the volume. (`buildah run --isolation chroot -v` here sometimes starts the
# process without its bind mount: a daemon on the container's own empty directory. That is a fault of the
# fallback runner, not of the daemon; it is detected by comparing the directory the daemon sees with the volume,
# said, and the container started again.)
volume_seen() {
  [ "$runner" = podman ] && return 0
  [ "$(stat -L -c '%d:%i' "/proc/$daemon_pid/root/var/lib/grainflow" 2>/dev/null)" = \
    "$(stat -c '%d:%i' "$work/volume")" ]
}
start_daemon() {
  for attempt in 1 2 3 4 5; do
    start_container
    wait_healthy
    if volume_seen; then return 0; fi
    echo "container_test: buildah run started the daemon without the volume mounted (try $attempt); again" >&2
    stop_container
  done
  fail "buildah run never mounted the volume"
}
start_daemon
stage "container started ($runner), /healthz ok"

code=$(curl -s -o /dev/null -w '%{http_code}' "$url/api/v1/jobs")
[ "$code" = 401 ] || fail "a request without the token got $code, not 401"
uid=$(daemon_uid)
[ "$uid" = 10001 ] || fail "grainflowd runs as uid $uid, not 10001 (grainflow)"
uid=$(in_container id -u)
[ "$uid" = 10001 ] || fail "the image's user is uid $uid, not 10001 (grainflow)"
owner=$(in_container stat -c %u /var/lib/grainflow)
[ "$owner" = 10001 ] || fail "/var/lib/grainflow belongs to uid $owner"

answer=$(curl -fsS "${auth[@]}" -H 'Content-Type: application/json' -XPOST "$url/api/v1/jobs" \
  -d '{"preset": "D1", "resolution": "tiny", "set": {"numerics.end_T": 1.0}}')
id=$("$python3" -c 'import json, sys; print(json.loads(sys.argv[1])["id"])' "$answer")
status=queued
for _ in $(seq 1 600); do
  status=$(curl -fsS "${auth[@]}" "$url/api/v1/jobs/$id" | "$python3" -c 'import json, sys; print(json.load(sys.stdin)["status"])')
  case "$status" in succeeded | failed | cancelled) break ;; esac
  sleep 0.5
done
[ "$status" = succeeded ] || fail "job $id ended $status"
stage "tiny job $id succeeded in the container"

check_result() {
  rm -f "$work/result.h5"
  curl -fsS "${auth[@]}" -o "$work/result.h5" "$url/api/v1/jobs/$id/result.h5"
  "$python3" - "$work/result.h5" <<'EOF'
import sys
import h5py
with h5py.File(sys.argv[1], "r") as f:
    assert f.attrs["status"] in ("succeeded", b"succeeded"), f.attrs["status"]
    T = f["series/T"][()]
    assert len(T) >= 2 and abs(T[-1] - 1.0) < 0.11, T
    assert f["snapshots/0/particles/position"].shape[1] == 3
    print(f"result.h5: {len(T)} series rows to T = {T[-1]:.2f}, {len(f['snapshots'])} snapshots")
EOF
}
check_result

# 4. Stop (SIGTERM: exit 0), remove the container, start a new one on the same volume: the job is still there.
stop_container
[ "$exit_code" = 0 ] || fail "grainflowd exited $exit_code on SIGTERM"
start_daemon
status=$(curl -fsS "${auth[@]}" "$url/api/v1/jobs/$id" | "$python3" -c 'import json, sys; print(json.load(sys.stdin)["status"])')
[ "$status" = succeeded ] || fail "after the restart job $id is $status"
check_result
stage "new container on the same volume: job $id and its result kept"
echo "container_test: passed in $(($(date +%s) - start)) s"
