#!/usr/bin/env bash
# Installs every Debian package meshpost's build, tests and external checks need,
# plus the npm validators (Khronos glTF-Validator, draco3d) into tools/checks/node/.
# Usage: tools/setup.sh [--no-npm]      (run as root on Debian 12)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
packages=(
  build-essential cmake ninja-build pkg-config git
  clang clang-format libclang-rt-14-dev
  libdraco-dev draco libeigen3-dev
  libopenmesh-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  zlib1g-dev libpugixml-dev nlohmann-json3-dev libcli11-dev
  view3dscene meshlab xvfb xauth
)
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
