#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Cross-check `meshpost compare` against MeshLab's Hausdorff filter on one pair of files.
#
#   tools/checks/meshlab/check_hausdorff_meshlab.sh A B [SAMPLES]
#
# Runs tools/checks/meshlab/meshlab-hausdorff.sh twice — MeshLab's default sampling (vertices + edges + faces,
# 5 x SAMPLES points) for the maxima, and face-only sampling (SAMPLES points) for mean and RMS,
# which is the area-uniform distribution meshpost's mean and RMS use — and `meshpost compare
# --json --samples SAMPLES`, prints both side by side and exits 0 if every value agrees within
# 1 %, 1 if not, 2 on usage errors or a failed run. Needs meshlabserver, xvfb-run (apt-get install
# -y --no-install-recommends meshlab xvfb xauth) and python3. Inputs: formats both read (.ply, .off,
# .stl, .obj; MeshLab reads no glTF/Draco, convert with `meshpost convert` first). MeshLab aborts on
# faces with a repeated vertex (coarse Draco quantization makes them) and samples unreferenced
# vertices, which meshpost ignores: compare clean meshes. MeshLab prints 6 decimals, so scale tiny
# models up. The test suite runs the same check in tests/compare_meshlab_test.cpp.
set -euo pipefail
[[ $# -ge 2 ]] || { echo "usage: $0 A B [SAMPLES]" >&2; exit 2; }
here=$(dirname "$(realpath "$0")")
meshpost=${MESHPOST:-$here/../build/src/meshpost}
[[ -x $meshpost ]] || { echo "$0: $meshpost not built (set MESHPOST=path/to/meshpost)" >&2; exit 2; }
n=${3:-200000}
all=$("$here/meshlab-hausdorff.sh" "$1" "$2" $((5 * n)) all) || exit 2
faces=$("$here/meshlab-hausdorff.sh" "$1" "$2" "$n" faces) || exit 2
ours=$("$meshpost" compare "$1" "$2" --json --samples "$n") || exit 2
python3 - "$all" "$faces" "$ours" <<'PY'
import json, sys
all_, faces, ours = (json.loads(a) for a in sys.argv[1:4])
rows = [("hausdorff", ours["hausdorff"], all_["hausdorff"]),
        ("A->B max", ours["a_to_b"]["max"], all_["a_to_b"]["max"]),
        ("B->A max", ours["b_to_a"]["max"], all_["b_to_a"]["max"]),
        ("A->B mean", ours["a_to_b"]["mean"], faces["a_to_b"]["mean"]),
        ("B->A mean", ours["b_to_a"]["mean"], faces["b_to_a"]["mean"]),
        ("A->B rms", ours["a_to_b"]["rms"], faces["a_to_b"]["rms"]),
        ("B->A rms", ours["b_to_a"]["rms"], faces["b_to_a"]["rms"]),
        ("bbox diagonal", ours["bbox_diagonal_a"], all_["bbox_diag"])]
bad = 0
print(f"{'':14} {'meshpost':>12} {'MeshLab':>12} {'diff':>9}")
for name, a, b in rows:
    d = (a - b) / b * 100 if b else 0.0
    ok = abs(d) <= 1.0
    bad += not ok
    print(f"{name:14} {a:12.6g} {b:12.6g} {d:+8.3f}% {'' if ok else '  > 1 %'}")
sys.exit(1 if bad else 0)
PY
