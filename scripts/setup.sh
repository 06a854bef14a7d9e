#!/usr/bin/env bash
# Installs the Debian packages the project needs (by name), then configures and
# builds Release into build/ (binaries in build/bin/) with ccache. Idempotent:
# packages already present are not reinstalled, and the build is incremental.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git clang-format
  clang-14 libclang-rt-14-dev
  libeigen3-dev libspdlog-dev libfmt-dev nlohmann-json3-dev libyaml-cpp-dev libcli11-dev
  zlib1g-dev libisal-dev libjemalloc-dev libstb-dev libtinygltf-dev libutfcpp-dev fonts-dejavu-core
  libembree-dev librecast-dev
  libprotobuf-dev protobuf-compiler
  cyclonedds-dev cyclonedds-tools libddsc0debian openssl
  prometheus-cpp-dev prometheus curl python3 iproute2 openssh-client
  libtorch-dev libopenblas0-pthread libblas-dev
  libgtest-dev libgmock-dev libbenchmark-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

export CCACHE_DIR="${CCACHE_DIR:-$PWD/.cache/ccache}"
# Paths relative to the checkout, so clones and worktrees sharing CCACHE_DIR hit each other's objects.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
JOBS="${JOBS:-2}"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
  -DCMAKE_C_COMPILER_LAUNCHER=ccache > build-configure.log 2>&1 || { cat build-configure.log; exit 1; }
rm -f build-configure.log
cmake --build build -j "$JOBS"
echo "setup: built into build/bin/"
