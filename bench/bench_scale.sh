#!/usr/bin/env bash
# Scale of the fine calibration: `tcal fine` (defaults: robust, noise
# estimated, --terms auto) against `tcal display` on the same rows, N = 10^3
# … 10^6 sightings simulated from the bundled campaign, in one run: wall,
# user and system seconds and peak resident memory (GNU time), the ratio of
# fine's wall time to display's, and the size of the calibration file.
# Usage: bench/bench_scale.sh [TCAL] [N ...]   (default N: 1000 10000 100000 1000000)
# Extra `tcal fine` options: FINE_ARGS="--terms none" bench/bench_scale.sh
set -euo pipefail
TCAL=${1:-build/release/tcal}
shift || true
NS=(${@:-1000 10000 100000 1000000})
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
big=0
for n in "${NS[@]}"; do ((n > big)) && big=$n; done
sed -e "s/\"sightings\": 12,/\"sightings\": $big,/" -e 's/"verification": 20,/"verification": 1,/' \
  "$here/examples/campaign/config.json" > "$work/config.json"
"$TCAL" simulate --config "$work/config.json" -o "$work/campaign" > /dev/null
# GNU time: wall s, user s, system s, peak RSS kB.
measure() { /usr/bin/time -f '%e %U %S %M' -o "$work/time" "$@" > /dev/null 2> "$work/stderr" || {
  cat "$work/stderr" >&2; exit 1; }; cat "$work/time"; }
printf '%-9s %-8s %8s %8s %8s %10s %10s\n' N verb wall_s user_s sys_s peak_MB out_kB
for n in "${NS[@]}"; do
  head -n $((n + 1)) "$work/campaign/sightings.csv" > "$work/s.csv"
  read -r fw fu fs fm < <(measure "$TCAL" fine "$work/s.csv" ${FINE_ARGS:-} -o "$work/cal.json")
  read -r dw du ds dm < <(measure "$TCAL" display -c "$work/cal.json" "$work/s.csv" -o "$work/d.csv")
  fk=$(( $(stat -c %s "$work/cal.json") / 1024 ))
  dk=$(( $(stat -c %s "$work/d.csv") / 1024 ))
  printf '%-9s %-8s %8.2f %8.2f %8.2f %10.1f %10s\n' "$n" fine "$fw" "$fu" "$fs" "$(awk -v m="$fm" 'BEGIN{print m/1024}')" "$fk"
  printf '%-9s %-8s %8.2f %8.2f %8.2f %10.1f %10s\n' "$n" display "$dw" "$du" "$ds" "$(awk -v m="$dm" 'BEGIN{print m/1024}')" "$dk"
  awk -v a="$fw" -v b="$dw" -v n="$n" 'BEGIN { printf "%-9s ratio fine/display wall: %.2f\n", n, a / (b > 0 ? b : 0.01) }'
done
