#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# The restore table of docs/restore.md (issue 24): for each Draco-encoded model,
# RMS distance (% of the original's bounding-box diagonal) and mean normal
# deviation (degrees) against the original, for the decoded mesh, restored only
# (refine -l 0), refined only (--no-restore) and restored + refined (the default);
# and the restore time against the first refinement level's time (--stats).
# Usage: tools/bench/restore_table.sh [MESHPOST] [MODELS_DIR]
set -eu
MP=${1:-build/release/src/meshpost}
M=${2:-../shared/models}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
C=$M/common-3d-test-models
# Inputs: the shared .drc files, and more encoded here with meshpost (Draco, --cl 7).
for m in horse.ply spot.obj rocker-arm.obj; do
    for qp in 8 10 11; do
        "$MP" convert "$C/$m" -o "$T/${m%.*}_qp$qp.drc" --qp "$qp" --cl 7 -q
    done
done
for qp in 10; do
    for m in stanford-bunny.obj fandisk.obj; do
        "$MP" convert "$C/$m" -o "$T/${m%.*}_qp$qp.drc" --qp "$qp" --cl 7 -q
    done
done
row() {  # original drc label
    orig=$1 drc=$2 label=$3
    "$MP" refine "$drc" -o "$T/r.ply" -l 0 -q --stats 2>"$T/rs.txt"
    "$MP" refine "$drc" -o "$T/f.ply" --no-restore -q --stats 2>"$T/fs.txt"
    "$MP" refine "$drc" -o "$T/rf.ply" -q
    out="| $label"
    for x in "$drc" "$T/r.ply" "$T/f.ply" "$T/rf.ply"; do
        "$MP" compare "$orig" "$x" --json >"$T/c.json"
        out="$out | $(python3 -c 'import json,sys;j=json.load(open(sys.argv[1]));print("%.5f / %.2f" % (100*j["rms_rel"], j["normal_mean_deg"]))' "$T/c.json")"
    done
    rms=$(sed -n "s/.*mean \([0-9.]*\) max.*/\1/p" "$T/rs.txt")
    rt=$(sed -n 's/.*cell, \([0-9.]*\) ms/\1/p' "$T/rs.txt")
    lt=$(awk '$1 == "1" {print $NF}' "$T/fs.txt")
    echo "$out | $rms | $rt | $lt |"
}
echo "| input | decoded | restored | refined | restored + refined | mean move (cell) | restore ms | level 1 ms |"
echo "|---|---|---|---|---|---|---|---|"
for m in bunny fandisk; do
    case $m in bunny) o=$C/stanford-bunny.obj ;; fandisk) o=$C/fandisk.obj ;; esac
    for qp in 8 11 14; do row "$o" "$M/draco-encoded/${m}_qp$qp.drc" "$m qp $qp (shared)"; done
done
row "$C/stanford-bunny.obj" "$T/stanford-bunny_qp10.drc" "bunny qp 10"
row "$C/fandisk.obj" "$T/fandisk_qp10.drc" "fandisk qp 10"
for m in horse.ply spot.obj rocker-arm.obj; do
    for qp in 8 10 11; do row "$C/$m" "$T/${m%.*}_qp$qp.drc" "${m%.*} qp $qp"; done
done
