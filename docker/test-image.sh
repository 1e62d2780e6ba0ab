#!/usr/bin/env bash
# Builds the container image (docker/Dockerfile) and tests it: inside the image, the bundled skull meshed
# (mesh + report, stats of the mesh), volmesh info on it, the Slicer module's --xml, and a 2-case
# volmesh batch (skull, liver) run twice (the rerun skips both); then the image's size, which must be at
# most 1 GB. Exits non-zero on the first failure. Run as root from anywhere:
#   bash docker/test-image.sh               build (reusing the host's ccache if there is one), then test
#   bash docker/test-image.sh --no-ccache   build without the host's ccache (compiling from nothing: 7.5-9 min on 2 cores)
#   bash docker/test-image.sh --no-build    only test the image already built
# Environment: VOLMESH_IMAGE (default volmesh), CCACHE_DIR (the host's cache, default ~/.cache/ccache).
#
# Docker when its daemon answers (docker info); otherwise podman, installed with debootstrap if missing
# (apt). Without a reachable registry the debian:bookworm base image is made with debootstrap from the
# machine's Debian mirror and imported. podman builds with --isolation chroot (no OCI runtime needed) and
# the programs are run in the image's mounted root with chroot, in a private mount namespace (the /proc,
# /dev and /data binds vanish with it). The build and the runs are niced (shared machines). Idempotent:
# the image and the base image are kept (a rebuild reuses the cached layers), everything else the script
# creates (container, mounts, temporary folders) is removed on exit, a leftover of an earlier run first.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
image=${VOLMESH_IMAGE:-volmesh}
ccache_dir=${CCACHE_DIR:-$HOME/.cache/ccache}
limit=1000000000 # bytes: 1 GB
build=1
use_ccache=1
for arg in "$@"; do
  case "$arg" in
    --no-build) build=0 ;;
    --no-ccache) use_ccache=0 ;;
    *)
      sed -n '2,9p' "$0" >&2
      exit 64
      ;;
  esac
done

say() { echo "test-image: $*"; }
fail() {
  echo "test-image: FAIL: $*" >&2
  exit 1
}

ctr_name=volmesh-test-image
work=""
ctr=""
rootfs=""
cleanup() {
  set +e
  if [ -n "$ctr" ]; then
    podman umount "$ctr" >/dev/null 2>&1
    podman rm -f "$ctr" >/dev/null 2>&1
  fi
  [ -n "$rootfs" ] && rm -rf "$rootfs" "$rootfs.log"
  [ -n "$work" ] && rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

if command -v docker >/dev/null 2>&1 && docker info >/dev/null 2>&1; then
  engine=docker
else
  engine=podman
  [ "$(id -u)" -eq 0 ] || fail "without a Docker daemon this needs root (podman, debootstrap, mount, chroot)"
fi
need=()
[ "$engine" = podman ] && { command -v podman >/dev/null || need+=(podman); command -v debootstrap >/dev/null || need+=(debootstrap); }
command -v python3 >/dev/null || need+=(python3) # checks the JSON reports
if [ ${#need[@]} -gt 0 ]; then
  [ "$(id -u)" -eq 0 ] || fail "missing ${need[*]} (install them, or run as root)"
  say "installing ${need[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
say "engine: $engine, image: $image, context: $root"

# The machine's Debian mirror (first deb822 URIs or sources.list entry ending in /debian), else deb.debian.org.
debian_mirror() {
  local m
  m=$(cat /etc/apt/sources.list /etc/apt/sources.list.d/*.sources /etc/apt/sources.list.d/*.list 2>/dev/null |
    grep -v '^\s*#' | grep -oE 'https?://[^ ]+/debian/?( |$)' | head -n 1 | tr -d ' ' || true)
  echo "${m:-http://deb.debian.org/debian}"
}

# debian:bookworm for FROM: the registry's if podman can pull it, else debootstrap's minbase system with the
# official image's apt sources (bookworm, -updates, -security), apt's lists and caches emptied.
base_image() {
  podman image exists debian:bookworm && return 0
  if timeout 60 podman pull -q docker.io/library/debian:bookworm >/dev/null 2>&1; then
    podman tag docker.io/library/debian:bookworm debian:bookworm
    return 0
  fi
  local mirror security
  mirror=$(debian_mirror)
  security=${mirror%/debian*}/debian-security
  say "no registry: making debian:bookworm with debootstrap from $mirror"
  rootfs=$(mktemp -d /var/tmp/volmesh-rootfs.XXXXXX)
  nice -n 19 debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$rootfs.log" 2>&1 ||
    { tail -n 20 "$rootfs.log" >&2; rm -f "$rootfs.log"; fail "debootstrap"; }
  rm -f "$rootfs.log" "$rootfs/etc/apt/sources.list"
  cat >"$rootfs/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  rm -rf "$rootfs"/var/lib/apt/lists/* "$rootfs"/var/cache/apt/*.bin "$rootfs"/var/cache/apt/archives/*.deb
  tar -C "$rootfs" -c . | podman import --change 'CMD ["bash"]' - debian:bookworm >/dev/null
  rm -rf "$rootfs"
  rootfs=""
}

if [ "$build" -eq 1 ]; then
  start=$(date +%s)
  if [ "$engine" = docker ]; then
    # A classic docker build has no build-time mounts: the build stage starts with an empty ccache.
    nice -n 19 docker build -f "$root/docker/Dockerfile" -t "$image" "$root"
  else
    base_image
    volumes=()
    if [ "$use_ccache" -eq 1 ] && [ -d "$ccache_dir" ]; then
      say "reusing the host's ccache $ccache_dir"
      volumes=(-v "$ccache_dir:/root/.cache/ccache")
    fi
    nice -n 19 podman build --isolation chroot --network host "${volumes[@]}" \
      -f "$root/docker/Dockerfile" -t "$image" "$root"
  fi
  say "build: $(($(date +%s) - start)) s"
fi

# The test data folder, /data inside: the batch's manifest and inputs; every output lands here.
work=$(mktemp -d /var/tmp/volmesh-test-image.XXXXXX)
chmod 755 "$work"
data=$work/data
mkdir -p "$data/in"
cp "$root/testdata/skull_2.9.inr" "$root/testdata/liver.inr.gz" "$data/in/"
cat >"$data/cases.csv" <<'CSV'
case_id,input,iso,options
skull,in/skull_2.9.inr,2.9,
liver,in/liver.inr.gz,,"--facet-size 6 --facet-distance 4 --cell-size 8 --radius-edge 3 --labels 127,255"
CSV

if [ "$engine" = podman ]; then
  podman rm -f "$ctr_name" >/dev/null 2>&1 || true # a leftover of an interrupted run
  ctr=$(podman create --name "$ctr_name" "$image")
  mnt=$(podman mount "$ctr")
fi
# in_image PROGRAM ARGS...: runs PROGRAM inside the image with $data as /data, the working folder.
in_image() {
  if [ "$engine" = docker ]; then
    # As the caller, so that the outputs in $data are theirs to remove.
    nice -n 19 docker run --rm --user "$(id -u):$(id -g)" -v "$data:/data" --entrypoint "$1" "$image" "${@:2}"
  else
    nice -n 19 unshare --mount --propagation private sh -ec '
      mnt=$1 data=$2
      shift 2
      mount -t proc proc "$mnt/proc"
      mount --bind /dev "$mnt/dev"
      mkdir -p "$mnt/data"
      mount --bind "$data" "$mnt/data"
      exec chroot "$mnt" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
        sh -c "cd /data && exec \"\$@\"" sh "$@"' sh "$mnt" "$data" "$@"
  fi
}
# run NAME PROGRAM ARGS...: in_image, its output in $work/NAME.out and .err, failing with both on a non-zero exit.
run() {
  local name=$1 rc=0
  shift
  in_image "$@" >"$work/$name.out" 2>"$work/$name.err" || rc=$?
  [ $rc -eq 0 ] || { cat "$work/$name.out" "$work/$name.err" >&2; fail "$name: exit $rc"; }
  say "$name: ok"
}

run version volmesh --version
say "version: $(cat "$work/version.out")"

# The demo: the skull bundled in the image, meshed into /data with a report; its mesh read back by stats.
run demo volmesh mesh /usr/local/share/volmesh/testdata/skull_2.9.inr --iso 2.9 \
  -o /data/skull.vtu -o /data/skull.msh --report /data/skull.json
for f in skull.vtu skull.faces.vtu skull.msh skull.json; do [ -s "$data/$f" ] || fail "demo: $f missing"; done
python3 - "$data/skull.json" <<'PY' || fail "demo: report $(head -c 400 "$data/skull.json")"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["vertices"] > 1000 and r["tets"] > 5000, r
assert r["check"]["inverted_tets"] == 0 and r["check"]["missing_faces"] == 0, r["check"]
print(f"test-image: demo: {r['vertices']} vertices, {r['tets']} tets, no inverted tets or missing faces")
PY
run stats volmesh stats /data/skull.msh --json
python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); assert r["tets"] > 5000, r' "$work/stats.out" ||
  fail "stats: $(head -c 400 "$work/stats.out")"

run info volmesh info in/skull_2.9.inr --iso 2.9
grep -q '64 x 64 x 64' "$work/info.out" || fail "info: no 64x64x64 in: $(cat "$work/info.out")"
sed 's/^/  /' "$work/info.out"

run slicer /usr/local/lib/volmesh/slicer/VolmeshTetMesh --xml
grep -q '<executable>' "$work/slicer.out" || fail "slicer: --xml is no module description"

# The batch: both cases meshed (each folder complete, the summary says ok); the rerun skips both.
run batch volmesh batch cases.csv --out runs --jobs 2
for c in skull liver; do
  for f in mesh.vtu report.json log.txt done.json; do [ -s "$data/runs/$c/$f" ] || fail "batch: $c/$f missing"; done
done
python3 - "$data/runs" <<'PY' || fail "batch: summary $(cat "$data/runs/summary.csv")"
import csv, json, sys
rows = {r["case_id"]: r for r in csv.DictReader(open(f"{sys.argv[1]}/summary.csv"))}
assert [rows[c]["status"] for c in ("skull", "liver")] == ["ok", "ok"], rows
assert all(int(rows[c]["tets"]) > 100 and rows[c]["valid"] == "yes" for c in rows), rows
s = json.load(open(f"{sys.argv[1]}/summary.json"))
assert (s["ok"], s["skipped"], s["failed"]) == (2, 0, 0), s
for c in ("skull", "liver"):
    r = json.load(open(f"{sys.argv[1]}/{c}/report.json"))
    assert r["check"]["inverted_tets"] == 0, r["check"]
print("test-image: batch: " + ", ".join(f"{c} {rows[c]['tets']} tets" for c in ("skull", "liver")))
PY
run rerun volmesh batch cases.csv --out runs --jobs 2
python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); assert (s["ok"], s["skipped"], s["failed"]) == (0, 2, 0), s' \
  "$data/runs/summary.json" || fail "rerun: $(cat "$data/runs/summary.json")"

size=$($engine image inspect --format '{{.Size}}' "$image")
say "image $image: $size bytes ($(awk -v s="$size" 'BEGIN { printf "%.0f MB", s / 1e6 }'))"
[ "$size" -le "$limit" ] || fail "image $image is over 1 GB"
say "all passed"
