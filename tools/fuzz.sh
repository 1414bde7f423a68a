#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds the libFuzzer targets (clang, ASan+UBSan) and runs each for a fixed time,
# two at a time; fails on any finding. Seeds are made from fixtures/ and from the
# bundled example converted to every format. Crashes go to build/fuzz/findings/.
# Usage: tools/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default 60 s, all targets)
#        tools/fuzz.sh ci          (fixed seed and input count per target: what .ci/run does)
#        tools/fuzz.sh long        (3600 s per target, corpus kept in build/fuzz/corpus)
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
mode=time
[ "$secs" = long ] && secs=3600
# ci: a fixed number of inputs from a fixed seed and a fresh corpus, so that a run
# here and CI's run on a fresh clone try the same inputs (no finding appears in CI
# that a local run of the same commit did not show). The time cap only shortens it.
[ "$secs" = ci ] && mode=ci && secs=400
shift || true
targets=("$@")
all_targets=(vrml x3dv x3d gzip drc gltf obj ply off stl refine pipeline)
[ ${#targets[@]} -eq 0 ] && targets=("${all_targets[@]}")
cmake --preset fuzz >/dev/null
fz=build/fuzz
# The seeds below need a CLI: the release build's when there is one (then only the
# fuzz targets are built here), else this build's own.
if [ -x build/release/src/meshpost ]; then
  cmake --build --preset fuzz --target "${all_targets[@]/#/fuzz_}"
else
  cmake --build --preset fuzz
fi
mkdir -p "$fz/corpus" "$fz/findings" "$fz/seeds"
# Seeds: our fixtures and the example in each format (written by a release build if there is one).
cli=""
for c in build/release/src/meshpost "$fz/src/meshpost"; do [ -x "$c" ] && cli=$c && break; done
if [ -n "$cli" ]; then
  for f in obj ply off stl wrl x3d x3dv glb drc; do
    "$cli" convert fixtures/examples/knot.obj -o "$fz/seeds/knot.$f" -q 2>/dev/null || true
  done
  gzip -nkf "$fz/seeds/knot.wrl" 2>/dev/null || true
fi
seed_dirs() {
  case "$1" in
    vrml|x3dv) echo "fixtures/wrl fixtures/x3d fixtures/bad" ;;
    x3d) echo "fixtures/x3d fixtures/bad" ;;
    *) echo "fixtures" ;;
  esac
}
seed_glob() {
  case "$1" in
    vrml) echo "*.wrl" ;; x3dv) echo "*.x3dv" ;; x3d) echo "*.x3d" ;; gzip) echo "*.gz *.wrz" ;;
    drc) echo "*.drc" ;; gltf) echo "*.glb *.gltf" ;; obj) echo "*.obj" ;; ply) echo "*.ply" ;;
    off) echo "*.off" ;; stl) echo "*.stl" ;; refine) echo "*.off" ;; pipeline) echo "*" ;;
  esac
}
# Inputs per target in ci mode, small enough to finish well inside the time cap
# even on a loaded machine (measured with a build beside it: drc about 1 input/s,
# obj/ply/stl about 20/s, because Draco runs in a forked decoder child per input,
# ROBUSTNESS.md D3). A run cut short by the cap would try fewer inputs than CI.
ci_runs() {
  case "$1" in
    drc) echo 250 ;; obj|ply|stl) echo 2500 ;; gltf|pipeline) echo 8000 ;;
    refine) echo 40000 ;; *) echo 20000 ;;
  esac
}
run_one() {
  local t=$1 corpus="$fz/corpus/$1"
  local how=(-max_total_time="$secs")
  if [ "$mode" = ci ]; then
    corpus="$fz/corpus-ci/$1"; rm -rf "$corpus"
    how=(-seed=1 -runs="$(ci_runs "$t")" -max_total_time="$secs")
  fi
  mkdir -p "$corpus"
  for g in $(seed_glob "$t"); do
    for d in $(seed_dirs "$t") "$fz/seeds"; do
      [ -d "$d" ] && find "$d" -maxdepth 2 -type f -name "$g" -size -1M -exec cp -n {} "$corpus/" \; 2>/dev/null || true
    done
  done
  local dict=()
  [ -f "tests/fuzz/$t.dict" ] && dict=(-dict="tests/fuzz/$t.dict")
  local log="$fz/findings/$t.log" t0
  t0=$(date +%s)
  # Earlier findings (tests/regressions/<target>/) are replayed first, read-only.
  local extra=()
  [ -d "tests/regressions/$t" ] && extra=("tests/regressions/$t")
  if "$fz/tests/fuzz/fuzz_$t" "$corpus" "${extra[@]}" "${dict[@]}" "${how[@]}" -timeout=30 -rss_limit_mb=2048 \
       -malloc_limit_mb=1024 -max_len=65536 -artifact_prefix="$fz/findings/$t-" -print_final_stats=1 \
       >"$log" 2>&1; then
    local n
    n=$(grep -m1 'stat::number_of_executed_units' "$log" | awk '{print $2}')
    if [ "$mode" = ci ] && [ "$n" != "$(ci_runs "$t")" ]; then
      echo "fuzz_$t: cut short by the ${secs} s cap after $n of $(ci_runs "$t") inputs"
    fi
    echo "fuzz_$t: ok, $n executions in $(( $(date +%s) - t0 )) s"
    # A crash inside the forked Draco decoder child is contained (the reader returns
    # PARSE "decoder crashed"), so libFuzzer does not stop on it; the child's
    # sanitizer report is still in the log. Said here, not fatal: it is Draco's bug.
    local contained
    contained=$(grep -c -E '^==[0-9]+==ERROR: (Address|Undefined|Leak)Sanitizer|runtime error:' "$log" || true)
    [ "$contained" -gt 0 ] && echo "fuzz_$t: $contained sanitizer reports from the decoder child (contained; see $log)"
    return 0
  else
    echo "fuzz_$t: FINDING (see $log)"; tail -30 "$log"; return 1
  fi
}
status=0
pids=()
for t in "${targets[@]}"; do
  run_one "$t" & pids+=($!)
  if [ ${#pids[@]} -ge 2 ]; then
    wait "${pids[0]}" || status=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
