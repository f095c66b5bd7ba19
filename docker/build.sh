#!/usr/bin/env bash
# Builds the probebaked image on a machine that reaches no image registry, offline except for the
# machine's own Debian mirror:
#   1. a Docker daemon: the one that answers (DOCKER_HOST, the system's), else a private dockerd
#      with its data root and socket in the state folder and no bridge network (docker/dockerd.sh);
#   2. the Dockerfile's base image (ARG BASE_IMAGE, debian:bookworm), when the daemon lacks it: a
#      minbase debootstrap of Debian 12 from the machine's configured mirror, cached as a tar file
#      per mirror and day, cleaned of everything host-specific and given the public image's apt
#      sources, then `docker import`ed under that tag;
#   3. `docker build --network host` of docker/Dockerfile with the repository's tracked files as
#      the context (mtimes set to the last commit's time) and the machine's apt sources and
#      Acquire settings as build secrets (never in a layer);
#   4. tags probebake:<version>-<git describe> and probebake:latest, prints the image's size.
#
# docker/build.sh [--state DIR] [--tmp] [--keep-daemon] [--no-cache] [--tag NAME] [--rootfs-cache DIR]
#   --state DIR          the private daemon's folder (default $PROBEBAKE_DOCKER_STATE, else
#                        /var/tmp/probebake-docker): its data root keeps images and build cache
#   --tmp                a temporary state folder, removed at the end (with --keep-daemon: kept)
#   --keep-daemon        leave a private dockerd this script started running (prints DOCKER_HOST)
#   --no-cache           a build from scratch (no build cache; the base image is kept)
#   --tag NAME           image name (default probebake)
#   --rootfs-cache DIR   where debootstrap trees are cached (default $PROBEBAKE_ROOTFS_CACHE, else
#                        ${XDG_CACHE_HOME:-/var/tmp}/probebake-rootfs)
# The image reference is printed last on stdout; progress goes to stderr.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
PB_LOG_NAME=build.sh
# shellcheck source=docker/dockerd.sh
source "$here/dockerd.sh"

state=${PROBEBAKE_DOCKER_STATE:-/var/tmp/probebake-docker}
rootfs_cache=${PROBEBAKE_ROOTFS_CACHE:-${XDG_CACHE_HOME:-/var/tmp}/probebake-rootfs}
name=probebake
tmp_state=0
no_cache=()
while (($#)); do
  case $1 in
    --state) state=$2; shift 2 ;;
    --tmp) tmp_state=1; shift ;;
    --keep-daemon) export PB_KEEP_DAEMON=1; shift ;;
    --no-cache) no_cache=(--no-cache); shift ;;
    --tag) name=$2; shift 2 ;;
    --rootfs-cache) rootfs_cache=$2; shift 2 ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//'; exit 0 ;;
    *) pb_log "unknown argument $1 (--help)"; exit 2 ;;
  esac
done

work=$(mktemp -d /tmp/probebake-build.XXXXXX)
chmod 0700 "$work"
if ((tmp_state)); then state=$work/state; fi
cleanup() {
  local rc=$?
  pb_docker_down || true
  if ((tmp_state)) && [[ ${PB_KEEP_DAEMON:-0} != 1 ]]; then pb_docker_remove_state "$state"; fi
  if ((tmp_state)) && [[ ${PB_KEEP_DAEMON:-0} == 1 ]]; then
    # The kept daemon's state stays; only the build's own files go.
    find "$work" -mindepth 1 -maxdepth 1 ! -name state -exec rm -rf {} +
  else
    rm -rf "$work"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN {printf "%.1f s", b - a}'; }

pb_docker_up "$state" || { pb_log "no Docker daemon can run here"; exit 1; }

# The base image the Dockerfile names.
base=$(sed -n 's/^ARG BASE_IMAGE=\([^[:space:]]*\).*/\1/p' "$here/Dockerfile" | head -n1)
[[ -n $base ]] || { pb_log "docker/Dockerfile names no ARG BASE_IMAGE"; exit 1; }
if "$PB_DOCKER" image inspect "$base" >/dev/null 2>&1; then
  pb_log "base image $base: present ($("$PB_DOCKER" image inspect -f '{{.Id}}' "$base" | cut -c1-19))"
else
  suite=${base##*:}
  [[ $suite == bookworm ]] || { pb_log "can only make debian:bookworm, not $base"; exit 1; }
  # The machine's mirror of bookworm main, as apt itself resolves the configured sources.
  mirror=$(apt-get indextargets --format '$(REPO_URI) $(RELEASE) $(COMPONENT)' 'Identifier: Packages' |
    awk '$2 == "bookworm" && $3 == "main" {print $1; exit}')
  [[ -n $mirror ]] || { pb_log "no bookworm main source in the machine's apt configuration"; exit 1; }
  day=$(date -u +%Y%m%d)
  key="bookworm-minbase-$(printf '%s' "$mirror" | sed -e 's|^[a-z]*://||' -e 's|[^A-Za-z0-9.]\+|_|g' -e 's|_$||')"
  tarball=$rootfs_cache/$key-$day.tar
  if [[ -f $tarball ]]; then
    pb_log "debootstrap: cached $tarball"
  else
    command -v debootstrap >/dev/null || { pb_log "debootstrap is not installed (apt-get install debootstrap)"; exit 1; }
    mkdir -p "$rootfs_cache"
    tree=$work/rootfs
    t0=$(now)
    pb_log "debootstrap --variant=minbase bookworm from $mirror (log $work/debootstrap.log)"
    if ! debootstrap --variant=minbase bookworm "$tree" "$mirror" >"$work/debootstrap.log" 2>&1; then
      tail -n 20 "$work/debootstrap.log" >&2
      exit 1
    fi
    pb_log "debootstrap: $(since "$t0")"
    # Nothing of this machine or of this run in the tree: the host's name and resolver (Docker
    # supplies both at run time), logs, apt's lists (named after the mirror) and caches; the
    # public image's apt sources instead of the mirror debootstrap wrote.
    rm -f "$tree/etc/hostname" "$tree/etc/apt/sources.list" "$tree/var/cache/ldconfig/aux-cache"
    : >"$tree/etc/resolv.conf"
    rm -rf "$tree"/var/lib/apt/lists/* "$tree"/var/cache/apt/*.bin "$tree"/var/cache/apt/archives/*.deb \
      "$tree"/var/log/bootstrap.log "$tree"/var/cache/debconf/*-old "$tree"/var/lib/dpkg/*-old
    find "$tree/var/log" -type f -exec truncate -s 0 {} +
    mkdir -p "$tree/var/lib/apt/lists/partial"
    cat >"$tree/etc/apt/sources.list.d/debian.sources" <<'EOF'
Types: deb
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
    # One tar per day: sorted, numeric owners, times clamped to that day's start.
    tar -C "$tree" --sort=name --numeric-owner --clamp-mtime --mtime="@$(date -u -d "$day" +%s)" \
      --xattrs --xattrs-include='security.capability' -cf "$tarball.part" .
    mv "$tarball.part" "$tarball"
    rm -rf "$tree"
    find "$rootfs_cache" -maxdepth 1 -name "$key-*.tar" ! -name "$key-$day.tar" -delete
    pb_log "rootfs: $tarball ($(du -h "$tarball" | cut -f1))"
  fi
  t0=$(now)
  "$PB_DOCKER" import --change 'CMD ["bash"]' "$tarball" "$base" >/dev/null
  pb_log "docker import $tarball as $base: $(since "$t0")"
fi

# The context: the files git tracks (with their working-tree content), mtimes set to the last
# commit's, owned by root, so the same commit gives the same context on every machine.
cd "$root"
epoch=$(git log -1 --format=%ct 2>/dev/null || echo 0)
describe=$(git describe --always --dirty --abbrev=12 2>/dev/null || echo unknown)
revision=$(git rev-parse HEAD 2>/dev/null || echo unknown)
version=$(sed -n 's/^project(probebake VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
if git rev-parse --git-dir >/dev/null 2>&1; then
  git ls-files -z --cached | while IFS= read -r -d '' f; do [[ -e $f || -L $f ]] && printf '%s\0' "$f"; done \
    >"$work/files"
  untracked=$(git ls-files --others --exclude-standard | wc -l)
  ((untracked == 0)) || pb_log "context: $untracked untracked file(s) left out (git add them to include them)"
else
  pb_log "not a git checkout: the context is the whole tree (docker/Dockerfile.dockerignore applies)"
  find . -path ./build -prune -o -path ./.git -prune -o ! -type d -print0 >"$work/files"
fi
tar --null -T "$work/files" --sort=name --owner=0 --group=0 --numeric-owner --mode='u+rw,go=u,go-w' \
  --mtime="@$epoch" -cf "$work/context.tar"
pb_log "context: $(tr -cd '\0' <"$work/files" | wc -c) files, $(du -h "$work/context.tar" | cut -f1), SOURCE_DATE_EPOCH=$epoch"

# The machine's apt configuration, for the build's RUN steps only (docker/Dockerfile, "apt sources"):
# deb822 sources, one-line sources, and apt.conf files that set Acquire:: options (proxy,
# Check-Valid-Until, ...).
: >"$work/apt-sources"
: >"$work/apt-list"
: >"$work/apt-conf"
for f in /etc/apt/sources.list.d/*.sources; do [[ -f $f ]] && { cat "$f"; echo; } >>"$work/apt-sources"; done
for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do [[ -f $f ]] && cat "$f" >>"$work/apt-list"; done
conf_files=()
for f in /etc/apt/apt.conf /etc/apt/apt.conf.d/*; do
  [[ -f $f ]] && grep -q '^[[:space:]]*Acquire' "$f" && { cat "$f"; echo; } >>"$work/apt-conf" && conf_files+=("${f##*/}")
done
pb_log "apt sources for the build: $(grep -hc '^URIs:' "$work/apt-sources") deb822 stanza(s), $(grep -hc '^deb ' "$work/apt-list") one-line entries, Acquire settings from ${conf_files[*]:-no file} (build secrets)"

image=$name:$version-$describe
t0=$(now)
pb_log "docker build --network host -f docker/Dockerfile ${no_cache[*]} -t $image -t $name:latest (log $work/build.log)"
set +e
DOCKER_BUILDKIT=1 "$PB_DOCKER" build --network host --progress plain "${no_cache[@]}" \
  -f docker/Dockerfile \
  --secret "id=apt-sources,src=$work/apt-sources" --secret "id=apt-list,src=$work/apt-list" \
  --secret "id=apt-conf,src=$work/apt-conf" \
  --build-arg "SOURCE_DATE_EPOCH=$epoch" --build-arg "VERSION=$version" --build-arg "REVISION=$revision" \
  -t "$image" -t "$name:latest" - <"$work/context.tar" 2>&1 | tee "$work/build.log" |
  grep --line-buffered -E '^#[0-9]+ (\[|DONE|ERROR|CACHED)|build packages:|runtime packages|^#[0-9]+ [0-9.]+ [a-z0-9.+-]+=[0-9]' >&2
rc=${PIPESTATUS[0]}
set -e
if ((rc != 0)); then
  pb_log "docker build failed (exit $rc); the end of its log:"
  tail -n 40 "$work/build.log" >&2
  exit 1
fi
pb_log "docker build: $(since "$t0")"
size=$("$PB_DOCKER" image inspect -f '{{.Size}}' "$image")
pb_log "image $image ($name:latest): $("$PB_DOCKER" image inspect -f '{{.Id}}' "$image" | cut -c1-19), $((size / 1000000)) MB ($size bytes)"
# The binaries' digests: the same commit should give the same ones on any machine.
"$PB_DOCKER" run --rm --network none --entrypoint sha256sum "$image" /usr/local/bin/probebaked \
  /usr/local/bin/probebake | sed 's/^/build.sh: /' >&2
"$PB_DOCKER" history --format '{{.Size}}\t{{.CreatedBy}}' "$image" | cut -c1-110 >&2
echo "$image"
