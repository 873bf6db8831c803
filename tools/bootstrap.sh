#!/usr/bin/env bash
# The README's two set-up commands:
#   bash tools/bootstrap.sh demo   install what is missing, build, make an SD version of the built-in human
#   bash tools/bootstrap.sh test   install what is missing, build, run every test
# Only Debian packages are installed, and only those that are missing.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-demo}
pkgs="cmake g++ make python3 libeigen3-dev libglm-dev doctest-dev libstb-dev nlohmann-json3-dev"
[ "${1:-demo}" = test ] && pkgs="$pkgs clang-format clang libc++-dev libc++abi-dev"
# the glTF test runs the Khronos validator (npm gltf-validator) with node; a node installed
# otherwise (e.g. with its own npm) is used as it is
if [ "${1:-demo}" = test ] && ! { command -v node && command -v npm; } >/dev/null 2>&1; then
  pkgs="$pkgs nodejs npm"
fi
missing=""
for p in $pkgs; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  echo "bootstrap: installing$missing"
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq $missing
fi
build=${CHIBI_BUILD_DIR:-build}
jobs=${CHIBI_JOBS:-2}
case "$mode" in
  demo)
    cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCHIBI_BUILD_TESTS=OFF >/dev/null
    cmake --build "$build" --target chibify -j"$jobs"
    mkdir -p out
    "$build/examples/chibify/chibify" --sample human -o out/human_sd.obj --head-ratio 2.5 \
      --preview out/human_sd.png --report out/human_sd.json
    echo "bootstrap: wrote out/human_sd.obj, out/human_sd.png and out/human_sd.json"
    ;;
  test)
    cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCHIBI_BUILD_TESTS=ON >/dev/null
    cmake --build "$build" -j"$jobs"
    ctest --test-dir "$build" --output-on-failure -j"$jobs"
    ;;
  *)
    echo "usage: bash tools/bootstrap.sh demo|test" >&2
    exit 2
    ;;
esac
