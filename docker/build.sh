#!/usr/bin/env bash
# One entry point for a fresh Debian 12 machine (run as root from anywhere):
#   bash docker/build.sh demo   installs what is missing, builds, and meshes the bundled skull (build/skull.vtu)
#   bash docker/build.sh test   installs what is missing, builds, and runs the whole test suite (ctest)
# The build goes to build/ in the source tree; ccache (installed by install-deps.sh) makes rebuilds cheap.
set -euo pipefail

mode=${1:-}
case "$mode" in
  demo | test) ;;
  *)
    echo "usage: bash docker/build.sh demo|test" >&2
    exit 64
    ;;
esac

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=$(nproc)
# Paths below the source tree are hashed relative to it, so every clone (CI's are fresh ones) shares the
# cache instead of missing on its own absolute include paths.
export CCACHE_BASEDIR="$root"

bash "$root/docker/install-deps.sh"
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$root/build" -j "$jobs"

if [ "$mode" = demo ]; then
  "$root/build/bin/volmesh" mesh "$root/testdata/skull_2.9.inr" --iso 2.9 \
    -o "$root/build/skull.vtu" -o "$root/build/skull.msh" --report "$root/build/skull.json"
  echo "meshes: $root/build/skull.vtu (+ skull.faces.vtu), $root/build/skull.msh; report: $root/build/skull.json"
else
  ctest --test-dir "$root/build" --output-on-failure -j "$jobs"
fi
