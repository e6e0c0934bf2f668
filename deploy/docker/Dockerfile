# syntax=docker/dockerfile:1
# grainflowd container image: Debian 12, multi-stage.
#   build:    the build packages of deploy/install-deps.sh (no test or lint tools), a release build of
#             grainflowd, grainflow and the dashboard;
#   runtime:  debian:12-slim with the runtime libraries only, user `grainflow` (uid 10001), data in the
#             volume /var/lib/grainflow, HEALTHCHECK on /healthz.
# Inside a container the daemon must listen on 0.0.0.0 to be reachable through a published port, and
# grainflowd refuses a non-loopback bind without a token: mount a token file (>= 16 characters) at
# /run/secrets/grainflow_token (deploy/docker/compose.yaml does it with a secret).
# Build from the repository root:
#   docker build -f deploy/docker/Dockerfile -t grainflow:latest .
# The base images are build arguments (defaults debian:12 and debian:12-slim from a registry); without a
# registry, tests/deploy/container_test.sh makes a Debian 12 base with debootstrap and builds with buildah:
#   buildah bud --build-arg BUILD_BASE=localhost/grainflow-base:bookworm \
#               --build-arg RUNTIME_BASE=localhost/grainflow-base:bookworm -f deploy/docker/Dockerfile .
# tests/deploy/test_dockerfile.cpp lints it; tests/deploy/container_test.sh (CTest label container) builds and
# runs it.
ARG BUILD_BASE=debian:12
ARG RUNTIME_BASE=debian:12-slim

FROM ${BUILD_BASE} AS build
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends \
      build-essential g++ cmake ninja-build pkg-config ca-certificates \
      libboost-dev libboost-system-dev nlohmann-json3-dev libsqlite3-dev libhdf5-dev libeigen3-dev \
      libcli11-dev libgomp1 nodejs npm \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# GRAINFLOW_MPI=OFF: grainflowd and grainflow do not link MPI or hypre (only grainflow_parallel, its tests
# and its bench do), so the image needs neither.
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O3 -DNDEBUG" \
      -DBUILD_TESTING=OFF -DGRAINFLOW_MPI=OFF \
 && cmake --build /build --target grainflowd grainflow dashboard \
 && mkdir -p /build/dashboard

FROM ${RUNTIME_BASE} AS runtime
ARG DEBIAN_FRONTEND=noninteractive
# Runtime libraries of grainflowd/grainflow (ldd): HDF5, SQLite, OpenMP, OpenSSL (libcrypto); curl for
# the HEALTHCHECK.
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends libhdf5-103-1 libsqlite3-0 libgomp1 libssl3 curl ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --system --gid 10001 grainflow \
 && useradd --system --uid 10001 --gid grainflow --home-dir /var/lib/grainflow --shell /usr/sbin/nologin grainflow \
 && mkdir -p /var/lib/grainflow \
 && chown grainflow:grainflow /var/lib/grainflow
COPY --from=build /build/server/grainflowd /build/client/grainflow /opt/grainflow/bin/
COPY --from=build /build/dashboard /opt/grainflow/share/grainflow/dashboard
USER grainflow
WORKDIR /var/lib/grainflow
VOLUME ["/var/lib/grainflow"]
EXPOSE 8080
ENV PATH=/opt/grainflow/bin:$PATH
HEALTHCHECK --interval=30s --timeout=5s --start-period=10s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
# SIGTERM (docker stop): grainflowd stops accepting, puts running jobs back in the queue and exits 0.
STOPSIGNAL SIGTERM
ENTRYPOINT ["/opt/grainflow/bin/grainflowd", "--bind", "0.0.0.0", "--port", "8080", \
            "--data-dir", "/var/lib/grainflow", "--dashboard-dir", "/opt/grainflow/share/grainflow/dashboard", \
            "--token-file", "/run/secrets/grainflow_token"]
CMD []
