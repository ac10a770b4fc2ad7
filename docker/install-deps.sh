#!/usr/bin/env bash
# Installs every Debian package Inhabit needs to build, test and run, on Debian 12 (bookworm).
# Idempotent and non-interactive; runs as root or through sudo. README, .ci/run and the
# Dockerfile all call this one script, so a package missing here is missing everywhere.
set -euo pipefail

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps.sh: needs root or sudo to run apt-get" >&2; exit 1
  fi
fi

PACKAGES=(
  # build tools
  build-essential cmake ninja-build ccache pkg-config git clang-format clang-tidy
  # clang + its runtime for the libFuzzer targets (fuzz preset)
  clang libclang-rt-14-dev
  # DDS: Fast DDS 2.9 + Fast CDR; fastddsgen is a Java tool
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools default-jre-headless
  # a second DDS implementation, for the interop test (a subscriber we did not write)
  cyclonedds-dev cyclonedds-tools
  # math and geometry
  libeigen3-dev libfcl-dev libccd-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev libassimp-dev
  # networks and training. Without libopenblas0-pthread libtorch falls back to reference BLAS
  # and runs 25-45x slower.
  libtorch-dev libopenblas0-pthread
  # JSON, command lines, logging
  nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  # tests and benchmarks; Recast/Detour is a bench-only peer
  libgtest-dev libgmock-dev libbenchmark-dev librecast-dev
  # the viewer: headless Chromium for its tests, rsvg-convert for PNG plots
  chromium librsvg2-bin
  # the viewer's live bridge (a local HTTP server between the DDS stream and the page)
  libcpp-httplib-dev
)
# node + npm bundle three.js into the viewer at build time. Debian's nodejs and npm, unless a
# node with its own npm is already there (a NodeSource node conflicts with Debian's npm).
if ! command -v npm >/dev/null 2>&1; then
  PACKAGES+=(nodejs npm)
fi

# Skip apt entirely when everything is already there (fast re-runs, offline rebuilds).
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps.sh: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

echo "install-deps.sh: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install-deps.sh: done"
