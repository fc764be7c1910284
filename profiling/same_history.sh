#!/usr/bin/env bash
# Do two builds give the same answer?  Runs the paper's two scenes with each build and compares
# their history.csv (every column but wall_s) and probes.csv byte for byte.
#
#   bash profiling/same_history.sh BASE [NEW]
#
# BASE and NEW are git revisions (NEW defaults to the working tree's own build/).  A revision
# is checked out into build/same_history/src-<sha> (a git worktree) and built in
# build/same_history/build-<sha>; a revision's runs are cached in build/same_history/run-<sha>
# and reused, so a second comparison against the same BASE runs only NEW.  The cases:
#   wing  the main job: inputs/oblique_crack_2d.yaml at 2 mm, 6,000 steps to 3,000 s
#   bar   inputs/desiccation_bar_3d.yaml at 4 mm with README's adaptive settings to
#         PERIPORO_BAR_END (default 2 hr: onset at 2,681 s, cascades, cracks that join)
# PERIPORO_CASES="wing bar" picks cases; THREADS (default 2) is the thread count of every run,
# the same for both builds, so the comparison is bitwise.  Exit status 0 when every case
# agrees; the last line is "N passed, N failed" over the cases.
set -uo pipefail
cd "$(dirname "$0")/.."
top=$(pwd)
[ $# -ge 1 ] || { echo "usage: bash profiling/same_history.sh BASE [NEW]" >&2; exit 2; }
threads=${THREADS:-2}
cases=${PERIPORO_CASES:-wing bar}
bar_end=${PERIPORO_BAR_END:-2hr}
cache=$top/build/same_history
mkdir -p "$cache"
# shellcheck source=profiling/build_rev.sh
. profiling/build_rev.sh

# build REV: prints the path of that revision's periporo (the working tree: build/periporo)
build() {
  local rev=$1
  if [ "$rev" = "." ]; then
    ninja -C build periporo >/dev/null || return 1
    echo "$top/build/periporo"
    return
  fi
  local bld
  bld=$(build_rev "$rev" periporo -Dtests=false) || return 1
  echo "$bld/periporo"
}

# run EXE TAG CASE: runs one case into $cache/run-TAG/CASE unless it is there already
run_case() {
  local exe=$1 out=$cache/run-$2/$3
  [ "$2" != "." ] || out=$cache/run-worktree/$3
  if [ "$2" != "." ] && [ -f "$out/history.csv" ]; then echo "$out"; return; fi
  rm -rf "$out"; mkdir -p "$(dirname "$out")"
  local args=()
  case $3 in
    wing) args=(inputs/oblique_crack_2d.yaml --set discretization.spacing=2mm) ;;
    bar) args=(inputs/desiccation_bar_3d.yaml --set discretization.spacing=4mm
               --set time.max_step=5min --set time.min_step=1s
               --set time.pressure_change=0.05 --set time.bonds_per_step=400
               --set time.end="$bar_end" --set "output.times=[1 hr, $bar_end]") ;;
    *) echo "unknown case $3" >&2; return 1 ;;
  esac
  local t0=$SECONDS
  "$exe" run "${args[@]}" --set output.pictures=false --threads "$threads" -o "$out" --quiet \
    >"$out.log" 2>&1 || { echo "run failed: $exe $3 (see $out.log)" >&2; return 1; }
  echo "same_history: $3 with $exe: $((SECONDS - t0)) s of wall" >&2
  echo "$out"
}

# history.csv without its wall_s column
strip_wall() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "wall_s") w = i }
           { s = ""; for (i = 1; i <= NF; ++i) if (i != w) s = s (s == "" && i == 1 ? "" : ",") $i;
             print s }' "$1"
}

base_exe=$(build "$1") || { echo "cannot build $1" >&2; exit 1; }
new_rev=${2:-.}
new_exe=$(build "$new_rev") || { echo "cannot build $new_rev" >&2; exit 1; }
base_tag=$(git rev-parse --short=12 "$1^{commit}")
new_tag=$new_rev
[ "$new_rev" = "." ] || new_tag=$(git rev-parse --short=12 "$new_rev^{commit}")

passed=0
failed=0
for c in $cases; do
  a=$(run_case "$base_exe" "$base_tag" "$c") || { failed=$((failed + 1)); continue; }
  b=$(run_case "$new_exe" "$new_tag" "$c") || { failed=$((failed + 1)); continue; }
  rows=$(($(wc -l <"$a/history.csv") - 1))
  if cmp -s <(strip_wall "$a/history.csv") <(strip_wall "$b/history.csv") &&
     { [ ! -f "$a/probes.csv" ] || cmp -s "$a/probes.csv" "$b/probes.csv"; }; then
    echo "same_history: $c: the same history.csv ($rows steps, all but wall_s) and probes.csv"
    passed=$((passed + 1))
  else
    echo "same_history: $c: the histories differ; first differing rows:"
    diff <(strip_wall "$a/history.csv") <(strip_wall "$b/history.csv") | head -n 6
    failed=$((failed + 1))
  fi
done
echo "${passed} passed, ${failed} failed"
[ "$failed" -eq 0 ]
