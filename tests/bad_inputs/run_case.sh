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
# An input named *.dir is a directory (the corpus holds files only).
case $input in *.dir) mkdir -p "$input" ;; esac
run() {  # run OUT: the case's command writing to OUT
  case $verb in
    display|ok) "$TCAL" display --calibration identity.json "$input" -o "$1" ;;
    calib) "$TCAL" display --calibration "$input" good.csv -o "$1" ;;
    target) "$TCAL" target "$input" -o "$1" ;;
    guide) "$TCAL" guide --calibration identity.json "$input" -o "$1" ;;
    guide_mount) "$TCAL" guide --calibration mount_ie.json "$input" -o "$1" ;;
    fine) "$TCAL" fine "$input" -o "$1" ;;
    fine_tpoint) "$TCAL" fine --format tpoint "$input" -o "$1" ;;
    fine_coarse) "$TCAL" fine good_sightings.csv --coarse "$input" -o "$1" ;;
    verify) "$TCAL" verify --calibration identity.json "$input" --csv "$1" ;;
    verify_calib) "$TCAL" verify --calibration "$input" good_sightings.csv --csv "$1" ;;
    noise) "$TCAL" fine good_sightings.csv --noise "$input" -o "$1" ;;
    config) "$TCAL" simulate --config "$input" -o "$1" ;;
    study) "$TCAL" study --config "$input" -n 1 -j 1 -o "$1" ;;
    # INPUT holds the level flags, as simulate writes them to level.args.
    # shellcheck disable=SC2046
    level) "$TCAL" coarse $(cat "$input") -o "$1" ;;
    sightings) "$TCAL" sightings --ins "$input" --turntable tt_good.csv -o "$1" ;;
    report_calib) "$TCAL" report "$input" -o "$1" ;;
    report_residuals) "$TCAL" report identity.json --residuals "$input" -o "$1" ;;
    report_verify) "$TCAL" report identity.json --verify "$input" -o "$1" ;;
    check) "$TCAL" check --calibration good_cal.json "$input" -o "$1" ;;
    check_calib) "$TCAL" check --calibration "$input" good_sightings.csv -o "$1" ;;
    compare_calib) "$TCAL" compare good_cal.json "$input" -o "$1" ;;
    sightings_tt) "$TCAL" sightings --ins ins_good.csv --turntable "$input" -o "$1" ;;
  esac
}
case $verb in
  ok_*)  # must be accepted by the verb after ok_, and write its output
    verb=${verb#ok_}
    run out.json 2>err || { cat err >&2; fail "valid input refused"; }
    [ -s out.json ] || fail "no output written"
    exit 0 ;;
esac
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
ls -a | grep -q '^\.tcal-' && fail "temporary file left behind"
exit 0
