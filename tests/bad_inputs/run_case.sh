#!/usr/bin/env bash
# Runs one case of MANIFEST: run_case.sh NAME TCAL CORPUS_DIR
set -euo pipefail
name=$1 TCAL=$2 DIR=$3
line=$(awk -F'\t' -v n="$name" '$1 == n' "$DIR/MANIFEST")
[ -n "$line" ] || { echo "no case $name" >&2; exit 1; }
IFS=$'\t' read -r _ verb input expected <<< "$line"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cp "$DIR"/* "$WORK"/
cd "$WORK"
fail() { echo "FAIL [$name]: $*" >&2; exit 1; }
run() {  # run OUT: the case's command writing to OUT
  case $verb in
    display|ok) "$TCAL" display --calibration identity.json "$input" -o "$1" ;;
    calib) "$TCAL" display --calibration "$input" good.csv -o "$1" ;;
    target) "$TCAL" target "$input" -o "$1" ;;
    sightings) "$TCAL" sightings --ins "$input" --turntable tt_good.csv -o "$1" ;;
    sightings_tt) "$TCAL" sightings --ins ins_good.csv --turntable "$input" -o "$1" ;;
  esac
}
if [ "$verb" = ok ]; then
  run out.csv 2>err || { cat err >&2; fail "valid input refused"; }
  [ "$(grep -vc '^#' out.csv)" -eq 3 ] || fail "expected a header and two rows"
  grep -q "keep me" out.csv && grep -q '"quoted, text"' out.csv || fail "extra column not carried"
  exit 0
fi
set +e; run out.csv 2>err; rc=$?; set -e
[ "$rc" -eq 2 ] || { cat err >&2; fail "exit $rc, expected 2"; }
head -1 err | grep -qF -- "tcal: error: $expected" || { cat err >&2; fail "message should start: $expected"; }
[ ! -e out.csv ] || fail "output file left behind"
echo precious > out.csv
set +e; run out.csv 2>/dev/null; set -e
[ "$(cat out.csv)" = precious ] || fail "existing output file changed"
ls -a | grep -q '\.tmp-' && fail "temporary file left behind"
exit 0
