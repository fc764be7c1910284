#!/bin/sh
# profiling/scaling.sh — thread scaling of the kernels and of whole runs, against the
# machine's memory bandwidth.
#
#   profiling/scaling.sh [BUILD_DIR]        (default build; needs -Dbenchmarks=true)
#
# For OMP_NUM_THREADS = 1, 2, ... up to the cores this machine has (nproc), it measures
#  - the memory bandwidth (STREAM triad, periporo-stream),
#  - the kernels (bench/: LPS residual, flow residual, flow conductances, flow matrix,
#    LPS tangent rows, neighbour search of the bar): rate, speed-up and parallel efficiency
#    against 1 thread, and the kernel's streamed bytes as a fraction of the triad bandwidth
#    at the same thread count,
#  - whole runs (the wing crack at 3 mm to 3000 s, the drying column): wall time, speed-up.
# Every configuration of one table is measured in this one invocation, one after the other,
# so ratios are side by side.  Beyond nproc nothing is measured: the last lines give a
# bandwidth-bound *model* (rate at the triad bandwidth of all measured cores), labelled so.
set -eu
B=${1:-build}
BENCH=$B/bench/periporo-bench
STREAM=$B/profiling/periporo-stream
RUN=$B/periporo
for x in "$BENCH" "$STREAM" "$RUN"; do
  [ -x "$x" ] || { echo "scaling.sh: $x is missing; configure with -Dbenchmarks=true and build" >&2; exit 2; }
done
NP=$(nproc)
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
export OMP_WAIT_POLICY=passive PERIPORO_NO_REEXEC=1
KERNELS="lps_residual/bar3d flow_residual/bar3d flow_conductivity/bar3d flow_matrix/bar3d lps_tangent/bar3d neighbours/bar3d"

# value of column NAME in a one-benchmark CSV (header + one row)
col() {
  awk -F, -v want="$2" 'NR == 1 { for (i = 1; i <= NF; ++i) { h = $i; gsub(/"/, "", h); c[h] = i } }
    NR == 2 { if (want in c) print $c[want]; else print "" }' "$1"
}

t=1
while [ "$t" -le "$NP" ]; do
  OMP_NUM_THREADS=$t "$STREAM" 256 | awk '/^triad_GBps/ {print $2}' > "$TMP/stream.$t"
  for k in $KERNELS; do
    f=$TMP/$(echo "$k" | tr / _).$t
    OMP_NUM_THREADS=$t "$BENCH" --benchmark_filter="^$k" --benchmark_repetitions=3 \
      --benchmark_report_aggregates_only=true --benchmark_format=csv 2>/dev/null |
      awk 'NR == 1 || /_median/' > "$f"
  done
  for scene in wing drying; do
    if [ $scene = wing ]; then
      set -- inputs/oblique_crack_2d.yaml --set discretization.spacing=3mm --set time.step=10s
    else
      set -- inputs/drying_column_1d.yaml
    fi
    s0=$(date +%s.%N)
    OMP_NUM_THREADS=$t "$RUN" run "$@" -o "$TMP/out" --quiet --set output.pictures=false > /dev/null
    s1=$(date +%s.%N)
    echo "$s0 $s1" | awk '{printf "%.3f\n", $2 - $1}' > "$TMP/run_$scene.$t"
  done
  t=$((t + 1))
done

echo "memory bandwidth (STREAM triad), GB/s:"
t=1
while [ "$t" -le "$NP" ]; do printf "  %d thread(s): %s\n" "$t" "$(cat "$TMP/stream.$t")"; t=$((t + 1)); done
echo
printf "%-26s %3s %14s %9s %11s %9s\n" kernel thr "rate (/s)" speed-up efficiency "of triad"
for k in $KERNELS; do
  base=$TMP/$(echo "$k" | tr / _)
  r1=""
  t=1
  while [ "$t" -le "$NP" ]; do
    f=$base.$t
    rate=$(col "$f" bonds_per_s)
    [ -n "$rate" ] || rate=$(col "$f" rows_per_s)
    bytes=$(col "$f" stream_bytes_per_s)
    [ -n "$r1" ] || r1=$rate
    awk -v k="$k" -v t="$t" -v r="$rate" -v r1="$r1" -v b="$bytes" -v s="$(cat "$TMP/stream.$t")" 'BEGIN {
      frac = (b == "" ? "-" : sprintf("%.0f %%", 100 * b / (s * 1e9)));
      printf "%-26s %3d %14.4g %9.2f %10.0f%% %9s\n", k, t, r, r / r1, 100 * r / r1 / t, frac }'
    t=$((t + 1))
  done
done
echo
printf "%-26s %3s %10s %9s %11s\n" "whole run" thr "wall (s)" speed-up efficiency
for scene in wing drying; do
  w1=$(cat "$TMP/run_$scene.1")
  t=1
  while [ "$t" -le "$NP" ]; do
    awk -v n="$scene" -v t="$t" -v w="$(cat "$TMP/run_$scene.$t")" -v w1="$w1" 'BEGIN {
      printf "%-26s %3d %10.2f %9.2f %10.0f%%\n", n, t, w, w1 / w, 100 * w1 / w / t }'
    t=$((t + 1))
  done
done
echo
echo "modelled, not measured (beyond the $NP cores here): a kernel whose streamed bytes are the"
echo "only limit would reach at most (triad bandwidth of $NP threads) / (bytes per bond):"
for k in lps_residual/bar3d flow_residual/bar3d; do
  f=$TMP/$(echo "$k" | tr / _).$NP
  awk -v k="$k" -v r="$(col "$f" bonds_per_s)" -v b="$(col "$f" stream_bytes_per_s)" \
      -v s="$(cat "$TMP/stream.$NP")" 'BEGIN {
    printf "  %-24s %.3g bonds/s (now %.3g: %.0f %% of that ceiling)\n", k, r * s * 1e9 / b, r, 100 * b / (s * 1e9) }'
done
