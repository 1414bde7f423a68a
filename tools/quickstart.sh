#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs the dependencies, builds meshpost, and refines the bundled example,
# printing what it did. Usage: tools/quickstart.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release
mkdir -p out
example=fixtures/examples/knot.obj
echo "+ meshpost info $example"
build/release/src/meshpost info "$example"
echo "+ meshpost refine $example -o out/knot-refined.obj --stats"
build/release/src/meshpost refine "$example" -o out/knot-refined.obj --stats
echo "+ meshpost refine $example -o out/knot-uniform.obj --uniform --levels 2"
build/release/src/meshpost refine "$example" -o out/knot-uniform.obj --uniform --levels 2
echo "quickstart: done; outputs are in out/"
