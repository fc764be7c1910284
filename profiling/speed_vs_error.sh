#!/bin/sh
# profiling/speed_vs_error.sh — wall time against error, over step sizes, for the scenes
# whose reference can be trusted today.
#
#   profiling/speed_vs_error.sh [BUILD_DIR] [OUT_DIR]     (defaults: build, results/speed_vs_error)
#
# Writes OUT_DIR/speed_vs_error.csv (case,setting,wall_s,error), speed_vs_error.png
# (log-log, one curve per case) and one panel per case, speed_vs_error_<case>.png (drying,
# wing, tolerance, terzaghi, bar: its configurations, with the reference in the title), and
# prints the table.  Cases:
#  - drying: the 1D drying column (flow only), time.step 120 s … 2 s, against the same scene
#    at 0.5 s; error = largest |suction − reference| over the probe line at 1 h, relative to
#    the reference's largest suction.
#  - wing3mm: the dry wing crack at 3 mm (physics.flow=false), time.step 50 s … 2 s, against
#    0.5 s (the scene's own step); error = the L1-in-time difference of the reaction curve, relative.
#  - the same two with adaptive steps (time.pressure_change; time.approach and
#    time.bonds_per_step), each against the same reference.
#  - tolerance: the wing crack at 3 mm and 10 s steps with the Newton tolerance 1e-4 … 1e-10,
#    against 1e-12 at the same step (the solver's share of the error).
#  - terzaghi: saturated consolidation, time.step 111 s … 0.1 s, default coupling and
#    `paper` beside it, and the default coupling with `discretization.surface_correction:
#    moments`; error = largest |p − p_exact| over the probe line at T = 0.5
#    (t = 111 s) relative to the 10 kPa load, p_exact the analytic series (evaluated here
#    from the scene's K, μ, k_w, ρ_w and height).
#  - bar4mm: the 3D bar at 4 mm (a coarse variant: 3 soil layers) to 1 h (drying, the
#    first cracks and their growth), fixed 2 s … 60 s and adaptive (time.pressure_change,
#    time.bonds_per_step 400, steps of 1 s to 5 min), against fixed 1 s (the paper's step);
#    error = the largest of three relative errors at 1 h: the water mass (against the water
#    the reference lost), the mean damage of each probe line (top layer at the outer face
#    and on the axis, lowest layer on the axis) and the crack count; each is written to
#    bar_parts.csv, with the pointwise damage difference on the lines (Σ|ζ − ζ_ref| / Σ ζ_ref)
#    beside them.  The pointwise one is not a measure of the step's error: the uniform bar's
#    cracks localise where round-off tips them, so two runs crack at different x.
# CASES="drying wing tolerance terzaghi bar" (the default) picks cases; with a subset, the
# other cases' rows of an existing OUT_DIR/speed_vs_error.csv are kept (from their own run).
# Each wall time is one whole `periporo run` (model build included), all in this invocation.
set -euf # no globbing: the scene --set values carry brackets
B=${1:-build}
OUT=${2:-results/speed_vs_error}
RUN=$B/periporo
PLOT=$B/profiling/periporo-plot-csv
for x in "$RUN" "$PLOT"; do
  [ -x "$x" ] || { echo "speed_vs_error.sh: $x is missing; configure with -Dbenchmarks=true and build" >&2; exit 2; }
done
mkdir -p "$OUT"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
export OMP_WAIT_POLICY=passive PERIPORO_NO_REEXEC=1

# run NAME ARGS... : one run into $TMP/NAME, prints its wall seconds
run() {
  name=$1
  shift
  s0=$(date +%s.%N)
  "$RUN" run "$@" -o "$TMP/$name" --quiet --set output.pictures=false > /dev/null
  s1=$(date +%s.%N)
  echo "$s0 $s1" | awk '{printf "%.3f", $2 - $1}'
}

# suction error of probes.csv at the last time against the reference's
suction_error() {
  awk -F, 'FNR == 1 { next }
    FNR == NR { if ($1 != tr) { tr = $1; nr = 0 } ref[++nr] = $6; next }
    { if ($1 != t) { t = $1; n = 0 } val[++n] = $6 }
    END { m = 0; e = 0
      for (k = 1; k <= nr; ++k) { if (ref[k] > m) m = ref[k]; d = val[k] - ref[k]; if (d < 0) d = -d; if (d > e) e = d }
      printf "%.4g", e / m }' "$1/probes.csv" "$2/probes.csv"
}

# the reaction curve against the reference's: ∫|R − R_ref| dt / ∫|R_ref| dt over the
# reference's steps, R interpolated linearly between the run's steps (an L1 norm in time: a
# load drop that comes a little early or late costs its area, not its height)
curve_error() {
  awk -F, 'FNR == 1 { for (i = 1; i <= NF; ++i) if ($i == "reaction_y") c = i; next }
    FNR == NR { na++; ta[na] = $2 + 0; ra[na] = $c; next }
    { nb++; tb[nb] = $2 + 0; rb[nb] = $c }
    END { j = 1
      for (k = 2; k <= na; ++k) {
        t = ta[k]; while (j < nb && tb[j + 1] < t) j++
        if (t <= tb[1]) v = rb[1] * t / tb[1]; else if (j >= nb) v = rb[nb]
        else v = rb[j] + (t - tb[j]) / (tb[j + 1] - tb[j]) * (rb[j + 1] - rb[j])
        w = ta[k] - ta[k - 1]; d = v - ra[k]; if (d < 0) d = -d; num += d * w
        den += (ra[k] < 0 ? -ra[k] : ra[k]) * w }
      e = num / den; if (e == 0) e = 1e-16; printf "%.4g", e }' "$1/history.csv" "$2/history.csv"
}

# Terzaghi: max |p − series| / p0 over the probe line at time T (s) of probes.csv in DIR
terzaghi_error() {
  awk -F, -v T="$2" 'BEGIN { K = 2.2e6; mu = 1.67e6; kw = 1e-7; rw = 1000; g = 9.81; h = 0.1; p0 = 1e4
      cv = kw * (K + 4 * mu / 3) / (rw * g); pi = 3.14159265358979 }
    FNR == 1 { next }
    ($1 - T) < 1e-6 && (T - $1) < 1e-6 { z = h - $4; s = 0
      for (m = 0; m < 300; ++m) { M = pi * (2 * m + 1) / 2; s += 2 * p0 / M * sin(M * z / h) * exp(-M * M * cv * T / (h * h)) }
      d = $5 - s; if (d < 0) d = -d; if (d > e) e = d }
    END { printf "%.4g", e / p0 }' "$1/probes.csv"
}

# the bar at its last time: the largest of the water-mass, probe-damage and crack-count errors
# against the reference (the three are appended to $PARTS)
bar_error() {
  awk -F, -v parts="$PARTS" -v name="$3" '
    FNR == 1 { for (i = 1; i <= NF; ++i) { if ($i == "water_mass") w = i; if ($i == "cracks") c = i; if ($i == "damage") d = i } file++; next }
    file == 1 { if (!m0) m0 = $w; mr = $w; cr = $c; next }
    file == 2 { m = $w; cc = $c; next }
    file == 3 { zr[$2 "," $3 "," $4 "," $5] = $d; next }
    file == 4 { z[$2 "," $3 "," $4 "," $5] = $d }
    END { ew = (m - mr) / (m0 - mr); if (ew < 0) ew = -ew
      num = 0; den = 0
      for (k in zr) {
        if (!(k in z)) { num = 1e300; break }
        split(k, f, ","); sr[f[1]] += zr[k]; sz[f[1]] += z[k]
        dd = z[k] - zr[k]; num += dd < 0 ? -dd : dd; den += zr[k] }
      ep = den > 0 ? num / den : num
      el = 0
      for (l in sr) { dd = sz[l] - sr[l]; if (dd < 0) dd = -dd; dd = sr[l] > 0 ? dd / sr[l] : dd; if (dd > el) el = dd }
      ec = cc - cr; if (ec < 0) ec = -ec; ec /= (cr > 1 ? cr : 1)
      e = ew; if (el > e) e = el; if (ec > e) e = ec; if (e == 0) e = 1e-16
      printf "%s,%.4g,%.4g,%.4g,%d,%d,%.4g\n", name, ew, el, ec, cc, cr, ep >> parts
      printf "%.4g", e }' "$1/history.csv" "$2/history.csv" "$1/probes.csv" "$2/probes.csv"
}

CASES=${CASES:-drying wing tolerance terzaghi bar}
has() { case " $CASES " in *" $1 "*) return 0 ;; esac; return 1; }
CSV=$OUT/speed_vs_error.csv
PARTS=$OUT/bar_parts.csv
echo "case,setting,wall_s,error" > "$CSV.tmp"
# keep the rows of the cases not run now
if [ -f "$CSV" ]; then
  for c in drying wing tolerance terzaghi bar; do
    has $c && continue
    case $c in
      drying) pat='^drying' ;; wing) pat='^wing3mm' ;; tolerance) pat='^tolerance' ;;
      terzaghi) pat='^terzaghi' ;; bar) pat='^bar4mm' ;;
    esac
    grep "$pat" "$CSV" >> "$CSV.tmp" || true
  done
fi

if has drying; then
DRY=inputs/drying_column_1d.yaml
run dry_ref "$DRY" --set time.step=0.5s > /dev/null
for dt in 120 60 30 10 5 2; do
  w=$(run dry_$dt "$DRY" --set time.step=${dt}s)
  echo "drying,time.step=${dt}s,$w,$(suction_error "$TMP/dry_ref" "$TMP/dry_$dt")" >> "$CSV.tmp"
done
for pc in 0.2 0.05 0.01; do
  w=$(run dry_a$pc "$DRY" --set time.max_step=10min --set time.pressure_change=$pc)
  echo "drying adaptive,pressure_change=$pc,$w,$(suction_error "$TMP/dry_ref" "$TMP/dry_a$pc")" >> "$CSV.tmp"
done
fi

WING="inputs/oblique_crack_2d.yaml --set discretization.spacing=3mm --set physics.flow=false"
if has wing; then
# shellcheck disable=SC2086
run wing_ref $WING --set time.step=0.5s > /dev/null
for dt in 50 20 10 5 2; do
  # shellcheck disable=SC2086
  w=$(run wing_$dt $WING --set time.step=${dt}s)
  echo "wing3mm,time.step=${dt}s,$w,$(curve_error "$TMP/wing_ref" "$TMP/wing_$dt")" >> "$CSV.tmp"
done
for cfg in "0.5 400" "0.25 200" "0.1 100"; do
  set -- $cfg
  # shellcheck disable=SC2086
  w=$(run wing_a$1 $WING --set time.step=5s --set time.max_step=200s --set time.approach=$1 \
    --set time.bonds_per_step=$2)
  echo "wing3mm adaptive,approach=$1 bonds_per_step=$2,$w,$(curve_error "$TMP/wing_ref" "$TMP/wing_a$1")" >> "$CSV.tmp"
done
fi

if has tolerance; then

# shellcheck disable=SC2086
run tol_ref $WING --set time.step=10s --set solver.tolerance=1e-12 > /dev/null
for tol in 1e-4 1e-6 1e-8 1e-10; do
  # shellcheck disable=SC2086
  w=$(run tol_$tol $WING --set time.step=10s --set solver.tolerance=$tol)
  echo "tolerance,solver.tolerance=$tol,$w,$(curve_error "$TMP/tol_ref" "$TMP/tol_$tol")" >> "$CSV.tmp"
done
fi

if has terzaghi; then
TZ=inputs/terzaghi_1d.yaml
for c in fixed_stress paper; do
  for dt in 111 55.5 11.1 1 0.1; do
    w=$(run tz_${c}_$dt "$TZ" --set time.step=${dt}s --set solver.coupling=$c --set time.end=111s \
      --set 'output.times=[111 s]')
    echo "terzaghi $c,time.step=${dt}s,$w,$(terzaghi_error "$TMP/tz_${c}_$dt" 111)" >> "$CSV.tmp"
  done
done
for dt in 111 55.5 11.1 1 0.1; do # the surface correction, default coupling
  w=$(run tz_moments_$dt "$TZ" --set time.step=${dt}s --set time.end=111s \
    --set 'output.times=[111 s]' --set discretization.surface_correction=moments)
  echo "terzaghi moments,time.step=${dt}s,$w,$(terzaghi_error "$TMP/tz_moments_$dt" 111)" >> "$CSV.tmp"
done
fi

if has bar; then
BAR="inputs/desiccation_bar_3d.yaml --set discretization.spacing=4mm --set time.end=1hr --set output.times=[1hr]"
echo "setting,water,damage_lines,cracks,cracks_run,cracks_ref,damage_pointwise" > "$PARTS"
# shellcheck disable=SC2086
w=$(run bar_ref $BAR --set time.step=1s)
echo "reference time.step=1s (wall $w s),0,0,0,$(tail -n 1 "$TMP/bar_ref/history.csv" | cut -d, -f11),,0" >> "$PARTS"
for dt in 2 5 20 60; do
  # shellcheck disable=SC2086
  w=$(run bar_$dt $BAR --set time.step=${dt}s)
  echo "bar4mm,time.step=${dt}s,$w,$(bar_error "$TMP/bar_ref" "$TMP/bar_$dt" time.step=${dt}s)" >> "$CSV.tmp"
done
for pc in 0.2 0.05 0.01; do
  # shellcheck disable=SC2086
  w=$(run bar_a$pc $BAR --set time.step=1s --set time.max_step=5min --set time.min_step=1s \
    --set time.pressure_change=$pc --set time.bonds_per_step=400)
  echo "bar4mm adaptive,pressure_change=$pc,$w,$(bar_error "$TMP/bar_ref" "$TMP/bar_a$pc" pressure_change=$pc)" >> "$CSV.tmp"
done
fi

mv "$CSV.tmp" "$CSV"
"$PLOT" "$CSV" "$OUT/speed_vs_error.png"
# one panel per case: each configuration's curve, log10 wall against log10 error, with the
# reference it is measured against in the title
panel() { # name, row prefix, title
  awk -F, -v pre="$2" 'NR == 1 { print "series,x,y"; next }
    index($1, pre) == 1 && $3 > 0 && $4 > 0 { printf "%s,%.6g,%.6g\n", $1, log($3) / log(10), log($4) / log(10) }' \
    "$CSV" > "$TMP/panel_$1.csv"
  if [ "$(wc -l < "$TMP/panel_$1.csv")" -gt 1 ]; then
    "$PLOT" --curves "$TMP/panel_$1.csv" "$OUT/speed_vs_error_$1.png" "$3" "log10 wall time (s)" "log10 relative error"
  fi
}
panel drying drying "drying column: suction at 1 h against 0.5 s steps"
panel wing wing3mm "dry wing crack, 3 mm: reaction curve (L1 in time) against 0.5 s steps"
panel tolerance tolerance "dry wing crack, 3 mm, 10 s steps: against the Newton tolerance 1e-12"
panel terzaghi terzaghi "Terzaghi: pore pressure at T = 0.5 against the analytic series"
panel bar bar4mm "bar at 4 mm to 1 h: water, damage lines and cracks against 1 s steps"
column -t -s, "$CSV" 2>/dev/null || cat "$CSV"
echo "table: $CSV  pictures: $OUT/speed_vs_error.png and one speed_vs_error_<case>.png per case"
