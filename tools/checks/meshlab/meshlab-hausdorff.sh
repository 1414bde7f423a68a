#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Symmetric Hausdorff / mean / RMS surface distance between two meshes with MeshLab 2020.09's
# meshlabserver (Debian: apt-get install meshlab xvfb xauth). Inputs: any format MeshLab reads
# (.ply .obj .off .stl .wrl .x3d ...; NOT .gltf/.glb/.drc). Needs a GL context -> runs under xvfb-run.
# Usage: meshlab-hausdorff.sh A B [SAMPLES] [MODE]   -> one JSON line on stdout; exit 0, or 1 on failure.
# MODE "all" (default): samples on vertices, edges and faces (MeshLab's default; best for the max).
# MODE "faces": area samples only (Montecarlo on faces), the same distribution as meshpost's
#   mean and RMS, which MeshLab's vertex and edge samples would otherwise bias.
# Project copy of ../shared/tools/meshlab-hausdorff.sh (used by tests/quality/compare_meshlab_test.cpp
# and tools/checks/meshlab/check_hausdorff_meshlab.sh).
set -euo pipefail
[[ $# -ge 2 ]] || { echo "usage: $0 A B [SAMPLES]" >&2; exit 2; }
a=$(realpath "$1"); b=$(realpath "$2"); n=${3:-200000}; mode=${4:-all}
here=$(dirname "$(realpath "$0")"); work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
sed "s/name=\"SampleNum\" value=\"[0-9]*\"\|value=\"200000\" name=\"SampleNum\"/value=\"$n\" name=\"SampleNum\"/" "$here/hausdorff.mlx" > "$work/h.mlx"
if [[ $mode == faces ]]; then
  sed -i 's/value="true" name="SampleVert"/value="false" name="SampleVert"/; s/value="true" name="SampleEdge"/value="false" name="SampleEdge"/' "$work/h.mlx"
elif [[ $mode != all ]]; then
  echo "$0: MODE must be all or faces" >&2; exit 2
fi
export XDG_RUNTIME_DIR="$work" LIBGL_ALWAYS_SOFTWARE=1
run() { # $1 sampled, $2 target, $3 log
  timeout 300 xvfb-run -a meshlabserver -i "$1" -i "$2" -s "$work/h.mlx" -l "$3" > "$work/out" 2>&1 \
    || { tail -5 "$work/out" >&2; exit 1; }
  # first "min : .. max .. mean .. RMS .." line = absolute units; second = relative to bbox diagonal
  grep -m1 -E '^ *min :' "$3" | awk '{print $3, $5, $8, $11}'
}
read -r _ ab_max ab_mean ab_rms < <(run "$a" "$b" "$work/ab.log")
read -r _ ba_max ba_mean ba_rms < <(run "$b" "$a" "$work/ba.log")
diag=$(grep -m1 -oE 'BBox Diag \([0-9.eE+-]+\)' "$work/ab.log" | tr -dc '0-9.eE+-')
awk -v a="$ab_max" -v b="$ba_max" -v am="$ab_mean" -v bm="$ba_mean" -v ar="$ab_rms" -v br="$ba_rms" -v d="$diag" \
  'BEGIN{h=(a>b)?a:b; printf "{\"hausdorff\":%g,\"a_to_b\":{\"max\":%g,\"mean\":%g,\"rms\":%g},\"b_to_a\":{\"max\":%g,\"mean\":%g,\"rms\":%g},\"bbox_diag\":%g,\"hausdorff_rel\":%g}\n", h,a,am,ar,b,bm,br,d,(d>0)?h/d:0}'
