#!/usr/bin/env bash
# `tcal sightings` on a long drive: time and peak memory against the number
# of turntable rows (issue 12: 10^6 rows in a few seconds, flat memory).
# Usage: bench/bench_sightings.sh [BUILD_DIR=build/release] [ROWS...=1e4 1e5 1e6]
set -euo pipefail
B=${1:-build/release}; shift || true
if [ $# -gt 0 ]; then rows=("$@"); else rows=(10000 100000 1000000); fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '%-10s %-8s %10s %10s %12s %10s\n' rows format seconds "CPU s" "rows/CPU s" "peak MB"
for n in "${rows[@]}"; do
  for fmt in novatel nmea; do
    "$B/bench/bench_drive_logs" "$work" "$n" "$fmt" > /dev/null
    ins=$work/drive_ins.log; [ "$fmt" = nmea ] && ins=$work/drive_ins.nmea
    /usr/bin/time -f '%e %U %S %M' -o "$work/time" "$B/tcal" sightings --ins "$ins" \
      --turntable "$work/drive_turntable.csv" --rate-window 0.1 -o "$work/s.csv" 2> /dev/null
    read -r secs user sys kb < "$work/time"
    cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }')
    printf '%-10s %-8s %10.2f %10.2f %12.0f %10.1f\n' "$n" "$fmt" "$secs" "$cpu" \
      "$(awk -v n="$n" -v s="$cpu" 'BEGIN { print n / (s > 0 ? s : 1e-3) }')" \
      "$(awk -v k="$kb" 'BEGIN { print k / 1024 }')"
    rm -f "$work"/drive_ins.* "$work/s.csv"
  done
done
