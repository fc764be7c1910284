#!/usr/bin/env bash
# What a breakage cascade costs on the cracking 3D bar, per cascade solver (solver.cascade),
# side by side in one invocation.
#
#   bash profiling/cascade.sh [BUILD]        # BUILD: a build folder, default build/
#
# 1. Makes, once, a checkpoint of the 2 mm bar after its cracks have formed: README's adaptive
#    settings to PERIPORO_CASCADE_FROM (default 3300 s; some 25-40 minutes of wall on two
#    threads), cached in build/cascade/from-<time>/ (delete it to make it again).
# 2. From there runs the same stretch of PERIPORO_CASCADE_STRETCH simulated seconds (default
#    100) with each mode of PERIPORO_CASCADE_MODES (default "strict inside") at each thread
#    count of PERIPORO_CASCADE_THREADS (default "1 2"), in turn, each from its own copy.
# 3. Prints one row per run: wall, directed bonds broken, wall per broken bond, re-solves,
#    linear solves (direct and CG), factorisations, Newton and CG iterations, and the answer
#    at the stretch's end (bonds broken in all, cracks, water), then each mode's wall per
#    bond over strict's at the same thread count.
set -uo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
exe=$(pwd)/$build/periporo
[ -x "$exe" ] || { echo "no $exe: build first (bash .ci/setup)" >&2; exit 1; }
from=${PERIPORO_CASCADE_FROM:-3300}
stretch=${PERIPORO_CASCADE_STRETCH:-100}
modes=${PERIPORO_CASCADE_MODES:-strict inside}
threads=${PERIPORO_CASCADE_THREADS:-1 2}
to=$((from + stretch))
cache=$(pwd)/build/cascade
base=$cache/from-$from
scene=inputs/desiccation_bar_3d.yaml
adaptive=(--set time.max_step=5min --set time.min_step=1s --set time.pressure_change=0.05
          --set time.bonds_per_step=400 --set output.pictures=false)
mkdir -p "$cache"

# the time the cached run has reached (0: none); a run stopped early (a checkpoint every 10
# minutes) is continued from its checkpoint
reached() {
  [ -f "$base/summary.json" ] && [ -f "$base/checkpoint.bin" ] || { echo 0; return; }
  python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['t_end'])" "$base/summary.json"
}
if python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) < float(sys.argv[2]) - 1e-6 else 1)" \
     "$(reached)" "$from"; then
  echo "cascade: making the 2 mm bar's checkpoint at ${from} s (once; cached in $base)" >&2
  cont=()
  if [ -f "$base/checkpoint.bin" ]; then cont=(--restart "$base"); else rm -rf "$base"; cont=(-o "$base"); fi
  t0=$(date +%s)
  "$exe" run "$scene" "${adaptive[@]}" --set time.end="${from}s" --set "output.times=[${from}s]" \
    --set output.checkpoint_interval=10min --threads 2 --quiet "${cont[@]}" ||
    { echo "cascade: the run to ${from} s failed (run the script again to continue it)" >&2; exit 1; }
  echo "cascade: checkpoint made in $(($(date +%s) - t0)) s of wall" >&2
fi

# a count of summary.json (the whole run's, restored from the checkpoint on a restart)
count() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }
keys=(bonds_broken resolves pcg_solves assemblies factorisations newton_iterations pcg_iterations)

printf '%-7s %3s %8s %8s %10s %8s %8s %6s %7s %7s %9s %6s %9s\n' mode thr wall_s bonds \
  ms/bond resolves cg_solve fact newton cg_iter bonds_all cracks water_g
declare -A per_bond
for t in $threads; do
  for mode in $modes; do
    dir=$cache/run-$mode-$t
    rm -rf "$dir"
    cp -r "$base" "$dir"
    t0=$(date +%s.%N)
    "$exe" run "$scene" "${adaptive[@]}" --set time.end="${to}s" --set "output.times=[${to}s]" \
      --set solver.cascade="$mode" --restart "$dir" --threads "$t" --quiet >/dev/null 2>"$dir.log" ||
      { echo "cascade: $mode at $t threads failed (see $dir.log)" >&2; continue; }
    wall=$(python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$t0" "$(date +%s.%N)")
    declare -A d=()
    for k in "${keys[@]}"; do d[$k]=$(($(count "$dir/summary.json" "$k") - $(count "$base/summary.json" "$k"))); done
    bonds=${d[bonds_broken]}
    pb=$(python3 -c "import sys; b=int(sys.argv[2]); print(f'{1e3 * float(sys.argv[1]) / b:.2f}' if b else 'inf')" "$wall" "$bonds")
    per_bond[$mode-$t]=$pb
    printf '%-7s %3s %8s %8s %10s %8s %8s %6s %7s %7s %9s %6s %9s\n' "$mode" "$t" "$wall" "$bonds" "$pb" \
      "${d[resolves]}" "${d[pcg_solves]}" "${d[factorisations]}" "${d[newton_iterations]}" \
      "${d[pcg_iterations]}" "$(count "$dir/summary.json" bonds_broken)" \
      "$(count "$dir/summary.json" cracks)" \
      "$(python3 -c "import json,sys; print(f'{1e3 * json.load(open(sys.argv[1]))[\"water_mass\"]:.4f}')" "$dir/summary.json")"
  done
done
for t in $threads; do
  for mode in $modes; do
    [ "$mode" = strict ] && continue
    s=${per_bond[strict-$t]:-} m=${per_bond[$mode-$t]:-}
    [ -n "$s" ] && [ -n "$m" ] &&
      python3 -c "import sys; print(f'cascade: wall per broken bond, strict / {sys.argv[1]} at {sys.argv[2]} thread(s): {float(sys.argv[3]) / float(sys.argv[4]):.2f}')" "$mode" "$t" "$s" "$m"
  done
done
