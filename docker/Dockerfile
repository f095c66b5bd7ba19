# The probebaked image: probebaked serve on PoCL's CPU device, non-root, caches on volumes.
#
#   docker build -f docker/Dockerfile -t probebake .      # from the repository's root, any machine
#   docker/build.sh                                        # here: base image, apt sources, context
#
# Needs BuildKit (DOCKER_BUILDKIT=1, the default from Docker 23): RUN --mount is the stable
# Dockerfile syntax 1.2 that Docker 20.10's built-in frontend already has, so there is no
# "# syntax=" line (that would pull a frontend image from a registry).
#
# apt sources: each RUN that uses apt mounts three optional build secrets over the image's own
# sources: "apt-sources" (deb822 stanzas, at /etc/apt/sources.list.d/debian.sources), "apt-list"
# (one-line entries, at /etc/apt/sources.list) and "apt-conf" (apt.conf settings such as a proxy).
# docker/build.sh passes the machine's files; without them (a normal machine) the base image's
# own sources (deb.debian.org) are used. Secrets are mounted for one RUN only and are never
# part of a layer; apt's lists and downloaded packages live on tmpfs mounts for the same reason
# (their file names carry the mirror's host name) and to keep them out of the image.
#
# Both stages start from the same base, debian:bookworm: the public image, or on a machine that
# cannot reach a registry the minbase debootstrap that docker/build.sh imports under this tag.

ARG BASE_IMAGE=debian:bookworm

############################################################################################
# Build stage: the build packages, a Release configure of the whole tree, and only the two
# binaries built. Its last step writes the runtime package list from the binaries themselves.
FROM ${BASE_IMAGE} AS build
ARG DEBIAN_FRONTEND=noninteractive
# scripts/packages.txt minus docker/build-excluded.txt (tools, tests, test and benchmark baselines,
# the fuzzing toolchain, Blender, node: nothing the two binaries are built from).
COPY scripts/packages.txt docker/build-excluded.txt /tmp/packages/
RUN --mount=type=secret,id=apt-sources,target=/etc/apt/sources.list.d/debian.sources \
    --mount=type=secret,id=apt-list,target=/etc/apt/sources.list \
    --mount=type=secret,id=apt-conf,target=/etc/apt/apt.conf.d/99build-host \
    --mount=type=tmpfs,target=/var/lib/apt/lists \
    --mount=type=tmpfs,target=/var/cache/apt \
    set -eu; \
    strip_list() { sed -e 's/#.*//' -e 's/[[:space:]]*$//' -e '/^[[:space:]]*$/d' "$1" | sort -u; }; \
    strip_list /tmp/packages/build-excluded.txt > /tmp/packages/excluded; \
    strip_list /tmp/packages/packages.txt | grep -vxF -f /tmp/packages/excluded > /tmp/packages/build; \
    echo "build packages: $(tr '\n' ' ' < /tmp/packages/build)"; \
    apt-get update; \
    apt-get install -y --no-install-recommends $(cat /tmp/packages/build); \
    rm -rf /tmp/packages

# Only what the configure step reads: the tree below (no tests, benchmarks, build folders, docs or
# scripts), so a change there reuses the compiled layer.
WORKDIR /src
COPY CMakeLists.txt ./
COPY cmake cmake
COPY proto proto
COPY kernels kernels
COPY server server
COPY client client
COPY examples/presets examples/presets
# The build writes no time or host into the binaries (the version is the project's, the kernels'
# digests are of their text); the fixed source path /src keeps __FILE__ the same on every machine.
RUN set -eu; \
    cmake -S /src -B /build -DCMAKE_BUILD_TYPE=Release -DPROBEBAKE_BUILD_TESTS=OFF; \
    cmake --build /build -j "$(nproc)" --target probebaked probebake; \
    mkdir -p /out/bin; \
    cp /build/server/probebaked /build/client/cli/probebake /out/bin/; \
    strip --strip-unneeded /out/bin/probebaked /out/bin/probebake

# The runtime packages: the package of every shared library ldd resolves for the two binaries,
# with the version they were linked against (name=version), so the list follows the binaries
# and cannot drift. A library no package owns fails the build. The list is alone in its folder:
# the runtime stage mounts only it, so its apt layer stays cached while only the code changes.
RUN set -eu; \
    for bin in /out/bin/probebaked /out/bin/probebake; do \
      if ldd "$bin" | grep -q 'not found'; then ldd "$bin"; exit 1; fi; \
      ldd "$bin" | awk '/=> \//{print $3} /^[[:space:]]*\/[^ ]+ \(/{print $1}'; \
    done | sort -u > /out/libs; \
    while read -r lib; do \
      owner=; \
      for p in "$lib" "$(readlink -f "$lib")" "/usr$lib" "${lib#/usr}"; do \
        owner=$(dpkg -S "$p" 2>/dev/null | head -n1 | cut -d: -f1) && [ -n "$owner" ] && break; \
      done; \
      [ -n "$owner" ] || { echo "no package owns $lib" >&2; exit 1; }; \
      echo "$owner"; \
    done < /out/libs | sort -u > /out/lib-packages; \
    mkdir -p /out/packages; \
    while read -r pkg; do dpkg-query -W -f='${Package}=${Version}\n' "$pkg"; done \
      < /out/lib-packages > /out/packages/runtime; \
    echo "runtime packages:"; cat /out/packages/runtime

# The binaries' mtime: the last commit's time (docker/build.sh passes it). Declared only here, so
# a new commit that changes no source reuses the compiled layers above.
ARG SOURCE_DATE_EPOCH=0
RUN touch -d "@${SOURCE_DATE_EPOCH}" /out/bin/probebaked /out/bin/probebake

############################################################################################
# Runtime stage: the library packages of the list above, PoCL's ICD (libpocl2 brings clang-15
# and the linker PoCL compiles and links kernels with at run time), the binaries, a non-root
# user (uid 10001, written into passwd and group directly: useradd would stamp today's date into
# shadow) and the cache on a volume.
FROM ${BASE_IMAGE} AS runtime
ARG DEBIAN_FRONTEND=noninteractive
RUN --mount=type=secret,id=apt-sources,target=/etc/apt/sources.list.d/debian.sources \
    --mount=type=secret,id=apt-list,target=/etc/apt/sources.list \
    --mount=type=secret,id=apt-conf,target=/etc/apt/apt.conf.d/99build-host \
    --mount=type=tmpfs,target=/var/lib/apt/lists \
    --mount=type=tmpfs,target=/var/cache/apt \
    --mount=type=bind,from=build,source=/out/packages,target=/tmp/packages \
    set -eu; \
    apt-get update; \
    apt-get install -y --no-install-recommends $(cat /tmp/packages/runtime) pocl-opencl-icd; \
    rm -rf /var/log/apt /var/log/dpkg.log /var/log/alternatives.log /var/cache/debconf/*-old \
           /var/cache/ldconfig/aux-cache /var/lib/dpkg/*-old; \
    echo 'probebake:x:10001:10001:probebaked:/var/lib/probebake:/usr/sbin/nologin' >> /etc/passwd; \
    echo 'probebake:x:10001:' >> /etc/group; \
    mkdir -p /var/lib/probebake /var/cache/probebake /etc/probebake; \
    chown 10001:10001 /var/lib/probebake /var/cache/probebake; \
    chmod 0750 /var/lib/probebake /var/cache/probebake

COPY --from=build /out/bin/probebaked /out/bin/probebake /usr/local/bin/
COPY docker/probebaked.json /etc/probebake/probebaked.json

ARG VERSION=0.1.0
ARG REVISION=unknown
LABEL org.opencontainers.image.title="probebaked" \
      org.opencontainers.image.description="probebaked serve: image-based lighting bakes from HDR probes over gRPC, OpenCL on PoCL" \
      org.opencontainers.image.version="${VERSION}" \
      org.opencontainers.image.revision="${REVISION}"

# The result cache (cache_dir) and, in its pocl/ folder, PoCL's kernel cache (cl_cache_dir's
# default): one volume, so a new container serves cached results and starts with compiled
# kernels, and a read-only root file system needs only this one writable mount.
VOLUME ["/var/cache/probebake"]
ENV HOME=/var/lib/probebake
USER 10001:10001
WORKDIR /var/lib/probebake

# grpc.health.v1 through the binary itself: probebaked health asks the first listen address of
# the same config serve reads (this file, then the PROBEBAKED_* variables), so a container
# configured by environment is checked where it listens. A config file elsewhere: mount it over
# this one, or override the health check.
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
    CMD ["probebaked", "health", "--config", "/etc/probebake/probebaked.json", "--timeout-seconds", "4"]

# Config: the file below, overridden by PROBEBAKED_<KEY> environment variables (lists
# comma-separated), overridden by flags appended to the command (docker run IMAGE serve --config
# ... --listen ...).
ENTRYPOINT ["probebaked"]
CMD ["serve", "--config", "/etc/probebake/probebaked.json"]
