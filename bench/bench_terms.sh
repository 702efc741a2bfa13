#!/usr/bin/env bash
# Cost of term selection: `tcal fine` with its defaults (--terms auto)
# against `tcal fine --terms <the terms it selected>` and `--terms none` on
# the same N simulated sightings, run alternately K times (this VM's speed
# drifts by tens of per cent between runs; alternation shares the drift
# out). Prints each run's wall seconds, then the medians and the ratio of
# the medians auto / fixed.
# Usage: bench/bench_terms.sh [TCAL] [N] [K]   (defaults: build/release/tcal 1000000 3)
set -euo pipefail
TCAL=${1:-build/release/tcal}
N=${2:-1000000}
K=${3:-3}
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed -e "s/\"sightings\": 12,/\"sightings\": $N,/" -e 's/"verification": 20,/"verification": 1,/' \
  "$here/examples/campaign/config.json" > "$work/config.json"
"$TCAL" simulate --config "$work/config.json" -o "$work/campaign" > /dev/null
s="$work/campaign/sightings.csv"
wall() { /usr/bin/time -f '%e' -o "$work/time" "$TCAL" fine "$s" "$@" -o "$work/cal.json" \
  > /dev/null 2> "$work/stderr" || { cat "$work/stderr" >&2; exit 1; }; cat "$work/time"; }
# The terms the default selects, from its calibration file.
wall > /dev/null
terms=$(/usr/bin/python3 -c '
import json, sys
m = json.load(open(sys.argv[1]))["mount"]
t = [k[:-4] for k, v in m.items() if k.endswith("_deg") and v != 0]
print(",".join(t) if t else "none")' "$work/cal.json")
echo "selected: $terms"
auto=() fixed=() none=()
for ((k = 0; k < K; ++k)); do
  auto+=("$(wall)")
  fixed+=("$(wall --terms "$terms")")
  none+=("$(wall --terms none)")
  echo "run $((k + 1)): auto ${auto[-1]} s, --terms $terms ${fixed[-1]} s, --terms none ${none[-1]} s"
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
ma=$(median "${auto[@]}") mf=$(median "${fixed[@]}") mn=$(median "${none[@]}")
awk -v a="$ma" -v f="$mf" -v n="$mn" -v t="$terms" 'BEGIN {
  printf "median: auto %.2f s, --terms %s %.2f s, --terms none %.2f s; auto / fixed %.2f\n", a, t, f, n, a / f }'
