#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs every Debian package meshpost's build, tests and external checks need,
# plus the npm validators (Khronos glTF-Validator, draco3d) into tools/checks/node/.
# Usage: tools/setup.sh [--no-npm]      (run as root on Debian 12)
#        tools/setup.sh --build-only    only what building and running the tool needs:
#                                       no test, benchmark, fuzzing or checker tools
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
# Building the library and the tool (the binary then needs at run time only
# libdraco7, libopenmesh1, libpugixml1v5, libmeshoptimizer2d, zlib1g, libpng16-16,
# libjpeg62-turbo and libstdc++6).
build_packages=(
  build-essential cmake pkg-config git
  libdraco-dev libeigen3-dev libopenmesh-dev
  zlib1g-dev libpugixml-dev nlohmann-json3-dev libcli11-dev libmeshoptimizer-dev
  libpng-dev libjpeg62-turbo-dev
)
# The tests, benchmark, fuzzers and external checkers.
test_packages=(
  ninja-build clang clang-format clang-tidy-16 libclang-rt-14-dev draco
  libgtest-dev libgmock-dev libbenchmark-dev
  view3dscene meshlab xvfb xauth
  zsh
)
packages=("${build_packages[@]}")
if [ "${1:-}" != "--build-only" ]; then packages+=("${test_packages[@]}"); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
else
  echo "setup: all Debian packages present"
fi
if [ "${1:-}" = "--build-only" ]; then exit 0; fi
if ! command -v npm >/dev/null 2>&1; then
  # The machine image ships Node 20 and npm 11; Debian's npm conflicts with it.
  $SUDO apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
fi
if [ "${1:-}" != "--no-npm" ]; then
  node_dir="$here/checks/node"
  need_npm=0
  for m in $(node -e 'console.log(Object.keys(require(process.argv[1]).dependencies).join(" "))' "$node_dir/package.json"); do
    [ -d "$node_dir/node_modules/$m" ] || need_npm=1
  done
  if [ "$need_npm" = 1 ]; then
    echo "setup: installing the npm checkers (tools/checks/node/package.json) into tools/checks/node"
    (cd "$node_dir" && npm install --no-audit --no-fund --silent >/dev/null)
  fi
fi
