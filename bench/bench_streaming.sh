#!/usr/bin/env bash
# Whole-program streaming throughput over N rows (default 10^6), ratios in one run:
#  * tcal target over N positions against GeographicLib's CartConvert -l
#    over the same positions (one vehicle position, as CartConvert -l needs);
#  * tcal display over N sightings.
# Usage: bench/bench_streaming.sh [TCAL] [N]
set -euo pipefail
TCAL=${1:-build/release/tcal} N=${2:-1000000}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
awk -v n="$N" 'BEGIN {
  srand(1); print "vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,target_lat_deg,target_lon_deg,target_h_m"
  for (i = 0; i < n; i++) printf "43.88,125.35,220,%.9f,%.9f,%.3f\n", 43.88 + 0.2 * (rand() - 0.5), 125.35 + 0.2 * (rand() - 0.5), 200 + 100 * rand()
}' > "$work/pos.csv"
awk -F, 'NR > 1 { print $4, $5, $6 }' "$work/pos.csv" > "$work/pos.txt"
awk -v n="$N" 'BEGIN {
  srand(2); print "ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg,target_az_deg,target_el_deg"
  for (i = 0; i < n; i++) printf "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", 360 * rand(), 5 * (rand() - .5), 5 * (rand() - .5), 360 * rand(), 10 * rand(), 360 * rand(), 10 * rand()
}' > "$work/sight.csv"
echo '{"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]]}' > "$work/cal.json"
secs() { local t0 t1; t0=$(date +%s.%N); "$@" > /dev/null; t1=$(date +%s.%N); awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }'; }
div() { awk -v a="$1" -v b="$2" 'BEGIN { print a / b }'; }
t_cart=$(secs CartConvert -l 43.88 125.35 220 -p 9 --input-file "$work/pos.txt")
t_target=$(secs "$TCAL" target "$work/pos.csv" -o "$work/out.csv")
t_display=$(secs "$TCAL" display -c "$work/cal.json" "$work/sight.csv" -o "$work/disp.csv")
printf '%-48s %10s %14s\n' "run ($N rows)" "seconds" "rows/s"
printf '%-48s %10.2f %14.0f\n' "CartConvert -l (ENU only)" "$t_cart" "$(div "$N" "$t_cart")"
printf '%-48s %10.2f %14.0f\n' "tcal target (az, el, range; CSV in and out)" "$t_target" "$(div "$N" "$t_target")"
printf '%-48s %10.2f %14.0f\n' "tcal display (display values and errors)" "$t_display" "$(div "$N" "$t_display")"
printf 'ratio tcal target / CartConvert: %.2f\n' "$(div "$t_target" "$t_cart")"
