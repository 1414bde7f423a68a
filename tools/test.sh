#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The test command: builds the release preset (if needed) and runs the whole suite
# with ctest. Usage: tools/test.sh [release|asan] [extra ctest args]
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-release}
shift || true
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset"
ctest --preset "$preset" "$@"
