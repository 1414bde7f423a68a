#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The quality suite of issue 19: every model of tools/bench/quality_suite.txt simplified
# by `meshpost roundtrip` at its ratios and Draco-coded at its qps (plus the Draco
# files as they are), each decoded mesh refined by `meshpost refine` three ways
# (uniform MBS, the paper's adaptive rules, and the defaults with no flags),
# compared with the original by `meshpost compare`, drawn by `meshpost render`.
# Writes OUTDIR/suite.md (one row per case), OUTDIR/suite.json, OUTDIR/pictures/,
# and per case OUTDIR/cases/ID/ (the meshes, the compare JSON, a log).
#
# It is a shell script, not a C++ mode, on purpose: "default" must mean exactly
# `meshpost refine IN -o OUT` as a user types it, with whatever defaults the CLI
# gives, so every refinement goes through the binary under test.
#
# usage: tools/bench/quality_suite.sh [options] OUTDIR
#   -j N            cases in parallel (default: number of cores)
#   --quick         a few small cases (a few seconds; the ctest test runs this)
#   --only REGEX    only the cases whose id matches (grep -E)
#   --samples N     compare samples per direction (default 200000; --quick 20000)
#   --no-images     no pictures
#   --models DIR    the shared models (default: ../shared/models beside the repo)
#   --reuse DIR     take each case's decoded mesh from an earlier run's DIR/cases/ID/
#                   when it is there (the same simplification and Draco bytes; saves
#                   the simplification time)
# environment:
#   MESHPOST        the binary under test: every `refine` (default build/release/src/meshpost)
#   MESHPOST_TOOLS  the binary of the instrument: roundtrip, compare, render,
#                   quality-check (default: $MESHPOST). Lets another branch's refiner
#                   be measured with this branch's instrument.
#   PAPER_FLAGS     refine flags of the paper's rules (default: --paper if the
#                   binary has it, else none: today's default is the paper's rules)
#   UNIFORM_FLAGS   refine flags of plain MBS (default: --uniform --no-tension)
# exit: 0 when every case ran (violations are reported, not an error), 1 when a
# case failed to run, 2 on usage errors.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
MESHPOST=${MESHPOST:-$repo/build/release/src/meshpost}
TOOLS=${MESHPOST_TOOLS:-$MESHPOST}
UNIFORM_FLAGS=${UNIFORM_FLAGS:---uniform --no-tension}

# --- one case (run by xargs in parallel): __case OUTDIR LINE_NUMBER -------------------
if [[ ${1:-} == __case ]]; then
    out=$2
    IFS='|' read -r id kind name class orig src ratio qp view < <(sed -n "${3}p" "$out/cases.tsv")
    samples=$(cat "$out/samples")
    images=$(cat "$out/images")
    read -r -a paper_flags <<<"$(cat "$out/paper_flags")"
    read -r -a uniform_flags <<<"$UNIFORM_FLAGS"
    d=$out/cases/$id
    rm -rf "$d"
    mkdir -p "$d"
    log=$d/log.txt
    now() { date +%s.%N; }
    status=ok
    err=""
    declare -A seconds
    run() {  # run STEP STDOUT CMD...: logs the command, times it, records a failure
        local step=$1 stdout=$2
        shift 2
        [[ $stdout == - ]] && stdout=$log
        echo "\$ $*" >>"$log"
        local t0
        t0=$(now)
        local rc=0
        "$@" >>"$stdout" 2>>"$log" || rc=$?
        if [[ $rc != 0 ]]; then
            status=failed
            err="$step failed (exit $rc): see $log"
            echo "meshpost quality suite: $id: $err" >&2
            return 1
        fi
        seconds[$step]=$(echo "$(now) - $t0" | bc)
    }
    if [[ $kind == hard ]]; then
        # Refined as it is; measured against the input itself.
        for v in paper default; do
            if [[ $v == paper ]]; then flags=("${paper_flags[@]}"); else flags=(); fi
            run "$v" - "$MESHPOST" refine "$src" -o "$d/$v.glb" "${flags[@]}" || continue
            run "check_$v" "$d/$v.json" "$TOOLS" quality-check "$src" "$d/$v.glb" --json \
                --samples "$samples" --uv-samples "$samples" || rm -f "$d/$v.json"
        done
        picture=""
        if [[ $images == 1 && -f $d/paper.glb && -f $d/default.glb ]]; then
            picture=pictures/$id.png
            run render - "$TOOLS" render "$src" "$d/paper.glb" "$d/default.glb" \
                -o "$out/$picture" --size 600x600 --view "$view" --label input \
                --label "paper adaptive" --label default --title "$id (as is)" || picture=""
        fi
        args=(--arg id "$id" --arg name "$name" --arg input "$src" --arg status "$status"
            --arg error "$err" --arg picture "$picture")
        for v in paper default; do
            if [[ -f $d/$v.json ]]; then args+=(--slurpfile "$v" "$d/$v.json"); else args+=(--argjson "$v" '[]'); fi
        done
        jq -n "${args[@]}" '{id: $id, kind: "hard", model: $name, input: $input, status: $status,
            error: $error, picture: $picture, paper: ($paper[0] // null),
            default: ($default[0] // null)}' >"$d/case.json"
        [[ $status == ok ]]
        exit
    fi
    if [[ $kind == rt ]]; then
        dec=$d/decoded.drc
        reuse=$(cat "$out/reuse" 2>/dev/null || true)
        if [[ -n $reuse && -f $reuse/cases/$id/decoded.drc ]]; then
            echo "decoded mesh from $reuse/cases/$id/decoded.drc" >>"$log"
            cp "$reuse/cases/$id/decoded.drc" "$dec"
            seconds[decode]=0
        else
            run decode - "$TOOLS" roundtrip "$orig" --ratio "$ratio" --qp "$qp" --decoded "$dec" \
                --decode-only || true
        fi
    else
        dec=$src
        seconds[decode]=0
    fi
    if [[ $status == ok ]]; then
        run uniform - "$MESHPOST" refine "$dec" -o "$d/uniform.glb" "${uniform_flags[@]}" || true
        run paper - "$MESHPOST" refine "$dec" -o "$d/paper.glb" "${paper_flags[@]}" || true
        run default - "$MESHPOST" refine "$dec" -o "$d/default.glb" || true
    fi
    for v in decoded uniform paper default; do
        f=$d/$v.glb
        [[ $v == decoded ]] && f=$dec
        [[ -f $f ]] || continue
        run "compare_$v" "$d/$v.json" "$TOOLS" compare "$orig" "$f" --json \
            --samples "$samples" -j 1 || rm -f "$d/$v.json"
    done
    picture=""
    # Smooth scans shaded smooth everywhere; sharp content with a 40 degree crease
    # angle, so that a box is drawn as a box.
    crease=40
    [[ $class == smooth ]] && crease=180
    if [[ $images == 1 && -f $d/default.json && -f $d/uniform.json && -f $d/paper.json ]]; then
        labels=()
        for v in decoded uniform paper default; do
            what=$v
            [[ $v == uniform ]] && what="uniform MBS"
            [[ $v == paper ]] && what="paper adaptive"
            labels+=(--label "$(jq -r --arg w "$what" \
                '"\($w)\n\(.b.faces) faces\nRMS \(.rms_rel * 100 | tostring | .[0:6])% H \(.hausdorff_rel * 100 | tostring | .[0:5])%"' \
                "$d/$v.json")")
        done
        picture=pictures/$id.png
        run render - "$TOOLS" render "$orig" "$dec" "$d/uniform.glb" "$d/paper.glb" \
            "$d/default.glb" -o "$out/$picture" --size 600x600 --view "$view" --crease-angle "$crease" \
            --label $'original\n'"$(jq -r '.a.faces' "$d/decoded.json") faces"$'\n ' \
            "${labels[@]}" --title "$id" || picture=""
    fi
    # One JSON per case: the four comparisons and the timings.
    args=(--arg id "$id" --arg kind "$kind" --arg name "$name" --arg class "$class"
        --arg original "$orig" --arg decoded_file "$dec" --arg ratio "$ratio" --arg qp "$qp"
        --arg status "$status" --arg error "$err" --arg picture "$picture")
    for v in decoded uniform paper default; do
        if [[ -f $d/$v.json ]]; then
            args+=(--slurpfile "$v" "$d/$v.json")
        else
            args+=(--argjson "$v" '[]')
        fi
    done
    times="{"
    for k in "${!seconds[@]}"; do times+="\"$k\": ${seconds[$k]},"; done
    times="${times%,}}"
    jq -n "${args[@]}" --argjson seconds "$times" '
        def row(r): if (r | length) == 0 then null else r[0] |
            {faces: .b.faces, vertices: .b.vertices, rms_rel, hausdorff_rel,
             a_to_b_max_rel: .a_to_b.max_rel, b_to_a_max_rel: .b_to_a.max_rel,
             normal_mean_deg, normal_max_deg} end;
        {id: $id, kind: $kind, model: $name, class: $class, original: $original,
         decoded_file: $decoded_file,
         ratio: (if $kind == "rt" then ($ratio | tonumber) else null end),
         qp: (if $kind == "rt" then ($qp | tonumber) else null end),
         status: $status, error: $error, picture: $picture,
         original_faces: ($decoded[0].a.faces // null),
         decoded: row($decoded), uniform: row($uniform), paper: row($paper),
         default: row($default), seconds: $seconds}' >"$d/case.json"
    [[ $status == ok ]]
    exit
fi

# --- the driver -----------------------------------------------------------------------
jobs=$(nproc)
quick=0
only=""
samples=""
images=1
reuse=""
models="$repo/../shared/models"
out=""
while [[ $# -gt 0 ]]; do
    case $1 in
    -j) jobs=$2; shift 2 ;;
    -j*) jobs=${1#-j}; shift ;;
    --quick) quick=1; shift ;;
    --only) only=$2; shift 2 ;;
    --samples) samples=$2; shift 2 ;;
    --no-images) images=0; shift ;;
    --models) models=$2; shift 2 ;;
    --reuse) reuse=$(cd "$2" && pwd); shift 2 ;;
    -h | --help) sed -n '2,30p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "suite.sh: unknown option $1" >&2; exit 2 ;;
    *) [[ -z $out ]] || { echo "suite.sh: one OUTDIR only" >&2; exit 2; }; out=$1; shift ;;
    esac
done
[[ -n $out ]] || { echo "usage: suite.sh [-j N] [--quick] [--only REGEX] OUTDIR" >&2; exit 2; }
[[ -x $MESHPOST ]] || { echo "suite.sh: no meshpost binary at $MESHPOST (set MESHPOST)" >&2; exit 2; }
[[ -x $TOOLS ]] || { echo "suite.sh: no meshpost binary at $TOOLS (MESHPOST_TOOLS)" >&2; exit 2; }
"$TOOLS" quality-check --help >/dev/null 2>&1 ||
    { echo "suite.sh: $TOOLS has no quality-check: set MESHPOST_TOOLS to a binary of this branch" >&2; exit 2; }
[[ -d $models ]] || { echo "suite.sh: no models directory $models (--models DIR)" >&2; exit 2; }
command -v jq >/dev/null || { echo "suite.sh: needs jq" >&2; exit 2; }
[[ -n $samples ]] || samples=$([[ $quick == 1 ]] && echo 20000 || echo 200000)
if [[ -z ${PAPER_FLAGS+x} ]]; then
    # Captured, not piped into grep -q: with pipefail the help writer's SIGPIPE would
    # fail the test. tr: the help holds raw NUL bytes (CLI11's rendering of the
    # --attr-interp enum).
    refine_help=$("$MESHPOST" refine --help 2>/dev/null | tr -d '\000' || true)
    if [[ $refine_help == *--paper* ]]; then PAPER_FLAGS=--paper; else PAPER_FLAGS=""; fi
fi
mkdir -p "$out/cases" "$out/pictures"
out=$(cd "$out" && pwd)
echo "$samples" >"$out/samples"
echo "$images" >"$out/images"
echo "$PAPER_FLAGS" >"$out/paper_flags"
echo "$reuse" >"$out/reuse"

# Expand quality_suite.txt into cases.tsv: id|kind|name|class|original|source|ratio|qp|view.
missing=()
: >"$out/cases.tsv"
while read -r first rest; do
    [[ -z $first || $first == \#* ]] && continue
    if [[ $first == drc ]]; then
        read -r name class file original view <<<"$rest"
        [[ -f $models/$file && -f $models/$original ]] || { missing+=("$name"); continue; }
        printf '%s|drc|%s|%s|%s|%s|||%s\n' "$name" "$name" "$class" "$models/$original" \
            "$models/$file" "$view" >>"$out/cases.tsv"
        continue
    fi
    if [[ $first == hard ]]; then
        read -r name file view <<<"$rest"
        [[ -f $models/$file ]] || { missing+=("$name"); continue; }
        printf 'hard-%s|hard|%s|hard||%s|||%s\n' "$name" "$name" "$models/$file" "$view" \
            >>"$out/cases.tsv"
        continue
    fi
    name=$first
    read -r class original ratios qps view <<<"$rest"
    [[ -f $models/$original ]] || { missing+=("$name"); continue; }
    for r in ${ratios//,/ }; do
        for q in ${qps//,/ }; do
            printf '%s-r%s-qp%s|rt|%s|%s|%s||%s|%s|%s\n' "$name" "$r" "$q" "$name" "$class" \
                "$models/$original" "$r" "$q" "$view" >>"$out/cases.tsv"
        done
    done
done <"$here/quality_suite.txt"
if [[ $quick == 1 ]]; then
    only='^(cube-r1-qp11|fandisk-r10-qp11|spot-r10-qp8|decimated-knight-r1-qp11|fandisk_qp14\.drc|Box_Draco\.glb|hard-Box_Draco\.glb|hard-cube_att\.drc)$'
fi
if [[ -n $only ]]; then
    awk -F'|' -v re="$only" '$1 ~ re' "$out/cases.tsv" >"$out/cases.tmp" || true
    mv "$out/cases.tmp" "$out/cases.tsv"
fi
n=$(wc -l <"$out/cases.tsv")
[[ $n -gt 0 ]] || { echo "suite.sh: no case selected" >&2; exit 2; }
echo "meshpost quality suite: $n cases, $jobs in parallel, refine by $MESHPOST, measured by $TOOLS" >&2
[[ ${#missing[@]} -eq 0 ]] || echo "meshpost quality suite: missing models: ${missing[*]}" >&2

t0=$(date +%s.%N)
rc=0
seq 1 "$n" | xargs -P "$jobs" -I{} "$0" __case "$out" {} || rc=1
wall=$(echo "$(date +%s.%N) - $t0" | bc)

# --- the table ------------------------------------------------------------------------
cut -d"|" -f1 "$out/cases.tsv" | while read -r id; do
    if [[ -f $out/cases/$id/case.json ]]; then cat "$out/cases/$id/case.json"; fi
done | jq -s --arg wall "$wall" --arg binary "$MESHPOST" --arg tools "$TOOLS" --arg paper "$PAPER_FLAGS" \
    --arg uniform "$UNIFORM_FLAGS" --arg date "$(date -u +%Y-%m-%dT%H:%M:%SZ)" \
    --arg version "$("$MESHPOST" --version 2>/dev/null || echo unknown)" \
    --arg missing "${missing[*]:-}" --argjson jobs "$jobs" --argjson samples "$samples" -f "$here/quality_criteria.jq" >"$out/suite.json"

jq -r -f "$here/quality_table.jq" "$out/suite.json" >"$out/suite.md"
rm -f "$out/samples" "$out/images" "$out/paper_flags" "$out/reuse"
cat "$out/suite.md"
echo "meshpost quality suite: wall time ${wall%.*} s; $out/suite.md, $out/suite.json" >&2
exit $rc
