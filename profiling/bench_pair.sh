#!/usr/bin/env bash
# The kernels' benchmarks of two builds, side by side in one invocation.
#
#   bash profiling/bench_pair.sh BASE [FILTER]
#
# BASE is a git revision; it is checked out and built (with its benchmarks) under
# build/same_history/, as profiling/same_history.sh does.  The working tree's own
# build/bench/periporo-bench is the other side.  The two run in turn, BASE then the working
# tree, ROUNDS times (default 5), each round one repetition of every benchmark that FILTER
# matches (a Google Benchmark regex; default: the kernels of a cracking 3D step and the wing's
# solve), at OMP_NUM_THREADS (default 2).  Prints, per benchmark, the median real time of each
# side over the rounds and the ratio working tree / BASE: a ratio near 1, inside the spread of
# the rounds, is "unchanged within noise".
set -uo pipefail
cd "$(dirname "$0")/.."
top=$(pwd)
[ $# -ge 1 ] || { echo "usage: bash profiling/bench_pair.sh BASE [FILTER]" >&2; exit 2; }
filter=${2:-'lps_residual|lps_tangent|flow_residual|flow_jvp|flow_matrix|neighbours/bar3d|symv|cholmod/solve$|pcg_stale|mech_solve'}
rounds=${ROUNDS:-5}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_WAIT_POLICY=passive
# shellcheck source=profiling/build_rev.sh
. profiling/build_rev.sh
sha=$(git rev-parse --short=12 "$1^{commit}") || exit 1
bld=$(build_rev "$1" bench/periporo-bench -Dbenchmarks=true -Dtests=false) ||
  { echo "cannot build $1's benchmarks" >&2; exit 1; }
ninja -C build bench/periporo-bench >/dev/null || { echo "cannot build build/'s benchmarks" >&2; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for r in $(seq "$rounds"); do
  for side in base new; do
    exe=$bld/bench/periporo-bench
    [ "$side" = new ] && exe=$top/build/bench/periporo-bench
    "$exe" --benchmark_filter="$filter" --benchmark_format=json >"$out/$side.$r.json" 2>/dev/null ||
      { echo "benchmark run failed: $exe" >&2; exit 1; }
  done
done
python3 - "$out" "$rounds" "$sha" <<'EOF'
import json, os, statistics, sys
out, rounds, sha = sys.argv[1], int(sys.argv[2]), sys.argv[3]
t = {}
for side in ("base", "new"):
    for r in range(1, rounds + 1):
        for b in json.load(open(os.path.join(out, f"{side}.{r}.json")))["benchmarks"]:
            t.setdefault(b["name"], {}).setdefault(side, []).append((b["real_time"], b["time_unit"]))
print(f"{rounds} rounds in turn, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}; median real "
      f"time (min-max); ratio = working tree / {sha}")
print(f"{'benchmark':34s} {'base':>24s} {'working tree':>24s} {'ratio':>6s}")
for name, s in t.items():
    if "base" not in s or "new" not in s:
        continue
    unit = s["base"][0][1]
    def cell(v):
        xs = [x for x, _ in v]
        return f"{statistics.median(xs):.4g} ({min(xs):.3g}-{max(xs):.3g}) {unit}"
    ratio = statistics.median(x for x, _ in s["new"]) / statistics.median(x for x, _ in s["base"])
    print(f"{name:34s} {cell(s['base']):>24s} {cell(s['new']):>24s} {ratio:6.3f}")
EOF
