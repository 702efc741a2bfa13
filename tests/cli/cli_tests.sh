#!/usr/bin/env bash
# Command-line tests. Usage: cli_tests.sh CASE TCAL TESTS_DIR CARTCONVERT
# Each case_NAME function is one CTest test (tests/CMakeLists.txt finds them).
set -euo pipefail
case_name=$1 TCAL=$2 TESTS=$3 CARTCONVERT=$4
EXAMPLES="$TESTS/../examples/campaign"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"

fail() { echo "FAIL: $*" >&2; exit 1; }
# expect_exit CODE CMD...: runs CMD, stores stdout/stderr in out/err.
expect_exit() {
  local want=$1; shift
  set +e; "$@" >out 2>err; local got=$?; set -e
  [ "$got" -eq "$want" ] || { cat err >&2; fail "exit $got, expected $want: $*"; }
}
expect_err() { grep -qF -- "$1" err || { cat err >&2; fail "stderr lacks: $1"; }; }
# Absolute difference check: near A B TOL
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= t) }' || fail "$1 vs $2 (tol $3)"; }
json_get() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))$2)" "$1"; }
col() { # col FILE NAME ROW -> value of column NAME in data row ROW (1-based)
  awk -F, -v name="$2" -v row="$3" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i; next }
    NR == row + 1 { print $c }' "$1"
}
ident_cal() {
  echo '{"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]]}' > "$1"
}

case_help_and_version() {
  expect_exit 0 "$TCAL" --help
  grep -q "coarse" out && grep -q "verify" out || fail "help lists the verbs"
  expect_exit 0 "$TCAL" --version
  grep -Eq "^tcal [0-9]+\.[0-9]+\.[0-9]+" out || fail "version"
  for v in coarse fine guide display target verify simulate study sightings report plan check compare; do expect_exit 0 "$TCAL" "$v" --help; done
  expect_exit 2 "$TCAL" nosuchverb
  expect_exit 2 "$TCAL"
}

case_target_matches_cartconvert() {
  expect_exit 0 "$TCAL" target --from 43.88,125.35,220 --to 43.83,125.25,200
  head -1 out | grep -qx "target_az_deg,target_el_deg,range_m" || fail "header"
  read -r x y z < <(echo "43.83 125.25 200" | "$CARTCONVERT" -p 9 -l 43.88 125.35 220)
  local az el rg
  az=$(awk -v x="$x" -v y="$y" 'BEGIN { a = atan2(x, y) * 45 / atan2(1, 1); if (a < 0) a += 360; printf "%.9f", a }')
  el=$(awk -v x="$x" -v y="$y" -v z="$z" 'BEGIN { printf "%.9f", atan2(z, sqrt(x*x + y*y)) * 45 / atan2(1, 1) }')
  rg=$(awk -v x="$x" -v y="$y" -v z="$z" 'BEGIN { printf "%.6f", sqrt(x*x + y*y + z*z) }')
  near "$(col out target_az_deg 1)" "$az" 1e-7
  near "$(col out target_el_deg 1)" "$el" 1e-7
  near "$(col out range_m 1)" "$rg" 1e-3
}

case_target_filter_keeps_rows() {
  printf 'name,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,target_lat_deg,target_lon_deg,target_h_m\r\nA,43.88,125.35,220,43.83,125.25,200\r\n# c\r\nB,0,0,0,0,0.0898315,0\r\n' > pos.csv
  expect_exit 0 "$TCAL" target pos.csv -o res.csv
  [ "$(wc -l < res.csv)" -eq 3 ] || fail "row count"
  [ "$(col res.csv name 2)" = B ] || fail "pass-through column"
  "$TCAL" target --from 43.88,125.35,220 --to 43.83,125.25,200 > one.csv
  [ "$(col res.csv target_az_deg 1)" = "$(col one.csv target_az_deg 1)" ] || fail "filter vs single"
  near "$(col res.csv target_az_deg 2)" 90 1e-6
  near "$(col res.csv range_m 2)" 10000 1
}

case_guide_display_round_trip() {
  cat > cal.json <<'J'
{"format":"tcal-calibration","version":1,"kind":"fine",
 "T_i_t":[[0.99980379,0.01900001,-0.00563539],[-0.01898740,0.99980934,0.00227101],[0.00567753,-0.00216355,0.99998154]]}
J
  # The matrix above is rounded to 8 digits: make it a rotation to 1e-9 first.
  /usr/bin/python3 - <<'P'
import json, numpy as np
c = json.load(open("cal.json")); m = np.array(c["T_i_t"]); u, s, vt = np.linalg.svd(m)
c["T_i_t"] = (u @ vt).tolist(); json.dump(c, open("cal.json", "w"))
P
  printf 'id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,target_az_deg,target_el_deg\n1,89.55,0.10,-0.10,1.01,0.50\n2,181.05,2.53,0.88,177.40,1.28\n3,10,1,1,359.9999,89.99\n' > t.csv
  expect_exit 0 "$TCAL" guide -c cal.json t.csv -o cmd.csv
  awk -F, 'NR == 1 { print "id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,target_az_deg,target_el_deg,encoder_az_deg,encoder_el_deg"; next } { print }' cmd.csv > enc.csv
  expect_exit 0 "$TCAL" display -c cal.json enc.csv -o disp.csv
  for r in 1 2 3; do near "$(col disp.csv error_deg "$r")" 0 1e-8; done
  near "$(col disp.csv display_az_deg 1)" 1.01 1e-8
}

case_coarse_writes_file_and_refuses_out_of_range() {
  expect_exit 0 "$TCAL" coarse --level-az0 120 --level-az180 -50 --level-az90 25 --level-unit digits --ins-pitch 0.1 --ins-roll -0.2 -o c.json
  grep -q '"kind": "coarse"' c.json || fail "kind"
  grep -q "heading offset" out || fail "report mentions the heading offset"
  # α0 = (α + α')/2 = 35 digits, P_t = 85 digits, R_t = −25 digits (1 digit = 1e-5 rad)
  local d=0.000572957795
  /usr/bin/python3 -c "
import json; c = json.load(open('c.json'))['coarse']
assert abs(c['alpha0_deg'] - 35 * $d) < 1e-6, c
assert abs(c['delta_pitch_deg'] - (85 * $d - 0.1)) < 1e-6, c
assert abs(c['delta_roll_deg'] - (-25 * $d + 0.2)) < 1e-6, c" || fail "coarse values"
  echo keep > c2.json
  expect_exit 2 "$TCAL" coarse --level-az0 2500 --level-az180 0 --level-az90 0 --level-unit digits --ins-pitch 0 --ins-roll 0 -o c2.json
  expect_err "outside the level's range"
  [ "$(cat c2.json)" = keep ] || fail "existing output changed"
  expect_exit 0 "$TCAL" coarse --level-az0 0.01 --level-az180 0.01 --level-az90 0 --ins-pitch 0 --ins-roll 0
  grep -q '"format": "tcal-calibration"' out || fail "JSON on stdout without -o"
}

case_bad_csv_names_line_and_column() {
  ident_cal cal.json
  printf 'ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg\n10,0,0,5,1\n10,0,0,abc,1\n' > bad.csv
  expect_exit 2 "$TCAL" display -c cal.json bad.csv -o res.csv
  expect_err "bad.csv:3:8: column 'encoder_az_deg': 'abc' is not a number"
  [ ! -e res.csv ] || fail "partial output left behind"
  ls -a | grep -q "^\.tcal-" && fail "temporary file left behind"
  echo precious > res.csv
  expect_exit 2 "$TCAL" display -c cal.json bad.csv -o res.csv
  [ "$(cat res.csv)" = precious ] || fail "existing output lost"
  expect_exit 2 "$TCAL" display -c cal.json missing.csv
  expect_err "missing.csv: cannot open file"
}

case_bad_calibration_is_refused() {
  printf 'ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg\n10,0,0,5,1\n' > s.csv
  echo '{"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1.001]]}' > nr.json
  expect_exit 2 "$TCAL" display -c nr.json s.csv
  expect_err "not a rotation"
  printf '{"format":"tcal-calibration",\n  "version": 1,,}' > mal.json
  expect_exit 2 "$TCAL" display -c mal.json s.csv
  expect_err "mal.json:2:16: malformed JSON"
}

case_fine_and_verify_on_example() {
  expect_exit 0 "$TCAL" fine "$EXAMPLES/sightings.csv" -o fine.json
  grep -q '"input_sha256"' fine.json || fail "provenance"
  expect_exit 0 "$TCAL" verify -c fine.json "$EXAMPLES/verify.csv" --csv table.csv
  grep -q "result: PASS" out || fail "verification passes"
  [ "$(wc -l < table.csv)" -eq 21 ] || fail "verify CSV rows"
  # The fine calibration is within 0.05° of the truth the campaign came from.
  /usr/bin/python3 -c "
import json, numpy as np
a = np.array(json.load(open('fine.json'))['T_i_t']); b = np.array(json.load(open('$EXAMPLES/truth.json'))['T_i_t'])
ang = np.degrees(np.arccos(min(1.0, (np.trace(a @ b.T) - 1) / 2)))
assert ang < 0.05, ang" || fail "fine far from truth"
  expect_exit 1 "$TCAL" verify -c fine.json "$EXAMPLES/verify.csv" --threshold 0.001
  grep -q "result: FAIL" out || fail "tight threshold fails"
}

case_fine_file_is_small_residuals_go_to_csv() {
  # 3000 sightings: the calibration file stays a few KB, the residuals CSV
  # has one row per sighting with the columns of docs/calibration-format.md.
  echo '{"seed": 7, "sightings": 3000, "verification": 5}' > big.json
  expect_exit 0 "$TCAL" simulate --config big.json -o camp
  expect_exit 0 "$TCAL" fine camp/sightings.csv -o fine.json --residuals res.csv --terms none
  [ "$(wc -c < fine.json)" -lt 16000 ] || fail "calibration file grows with N: $(wc -c < fine.json) bytes"
  [ "$(wc -l < res.csv)" -eq 3001 ] || fail "residual rows"
  head -1 res.csv | grep -qx 'id,line,residual_az_deg,residual_el_deg,residual_deg,normalized,outlier' \
    || fail "residual header"
  /usr/bin/python3 - <<'PY' || fail "residuals CSV disagrees with the file's summary"
import csv, json, math
j = json.load(open('fine.json'))
rows = list(csv.DictReader(open('res.csv')))
used = [r for r in rows if r['outlier'] == '0']
assert len(used) == j['fit']['used'], (len(used), j['fit']['used'])
rms = math.sqrt(sum(float(r['residual_deg'])**2 for r in used) / len(used))
assert abs(rms - j['fit']['rms_residual_deg']) < 1e-8, (rms, j['fit']['rms_residual_deg'])
assert j['covariance']['parameters'] == ['rot_x', 'rot_y', 'rot_z'], j['covariance']['parameters']
assert j['fit']['status']['converged'] is True
PY
}

case_fine_reads_tpoint_data() {
  local mmt="$TESTS/../../shared/external/mmt-2020-07-08/bino_20200708.dat"
  [ -f "$mmt" ] || { echo "skipped: $mmt absent (../shared/external)"; exit 77; }
  expect_exit 0 "$TCAL" fine --format tpoint "$mmt" --terms IE,CA,NPAE,TF --no-robust -o mmt.json
  /usr/bin/python3 - <<'PY' || fail "TPOINT's IE and TF not reproduced"
import json
j = json.load(open('mmt.json'))
m = j['parameters']['mount']
assert abs(m['IE']['value'] * 3600 + 51.8567) < 0.05, m['IE']
assert abs(m['TF']['value'] * 3600 + 46.4529) < 0.05, m['TF']
assert abs(j['tpoint_equivalent']['AN_deg'] * 3600 - 3.3511) < 0.05, j['tpoint_equivalent']
PY
  printf 'caption\n+31 41 19.6 2020 7 8\n1 2 3 x\n' > bad.dat
  expect_exit 2 "$TCAL" fine --format tpoint bad.dat -o x.json
  expect_err "bad.dat:3:7: E_raw 'x' is not a number"
  [ ! -e x.json ] || fail "output left behind"
}

case_fine_paper_method_needs_three() {
  expect_exit 2 "$TCAL" fine "$EXAMPLES/sightings.csv" --method paper -o p.json
  expect_err "exactly three sightings"
  [ ! -e p.json ] || fail "output left behind"
  head -4 "$EXAMPLES/sightings.csv" > three.csv
  expect_exit 0 "$TCAL" fine three.csv --method paper -o p.json
  grep -q '"eq11_orthogonality_error"' p.json || fail "eq. 11 departure reported"
}

case_simulate_is_reproducible() {
  expect_exit 0 "$TCAL" simulate --config "$EXAMPLES/config.json" -o a
  expect_exit 0 "$TCAL" simulate --config "$EXAMPLES/config.json" -o b
  for f in level.args sightings.csv verify.csv; do
    cmp -s "a/$f" "b/$f" || fail "$f differs between two runs"
    # The bundled campaign is exactly what the simulator makes of its config.
    cmp -s "a/$f" "$EXAMPLES/$f" || fail "examples/campaign/$f is not the simulator's output"
  done
  expect_exit 0 "$TCAL" simulate --config "$EXAMPLES/config.json" --seed 99 -o c
  cmp -s a/sightings.csv c/sightings.csv && fail "another seed gives the same campaign"
  echo '{"sightings": "x"}' > bad.json
  expect_exit 2 "$TCAL" simulate --config bad.json -o d
  expect_err "bad.json:1:2: 'sightings' must be a whole number"
}

case_study_compares_methods() {
  expect_exit 0 "$TCAL" study --config "$EXAMPLES/config.json" -n 8 -j 2 -o study.csv
  [ "$(wc -l < study.csv)" -eq $((1 + 8 * 6)) ] || fail "one row per campaign and method"
  for m in truth coarse paper svd ml-none ml-auto; do grep -q "^$m " out || fail "summary row $m"; done
  # The truth's ratio is 1; the default method stays near it, eq. 11 does not.
  awk -F, '$3 == "truth" && $7 != "1.000000" { exit 1 }' study.csv || fail "truth ratio"
  awk '$1 == "ml-auto" { exit !($4 < 1.5) }' out || fail "ml-auto median ratio"
  awk '$1 == "paper" { exit !($4 > 3) }' out || fail "eq. 11 median ratio"
  # A progress bar on a terminal only.
  grep -q "/8 campaigns" err && fail "progress bar without a terminal"
  script -qec "$TCAL study -n 4 -j 2" /dev/null > tty.txt
  grep -q "4/4 campaigns" tty.txt || fail "progress bar on a terminal"
}

case_plot_verify_writes_png() {
  expect_exit 0 "$TCAL" verify -c "$EXAMPLES/truth.json" "$EXAMPLES/verify.csv" --csv table.csv
  expect_exit 0 "$TESTS/../scripts/plot-verify" table.csv v.png --fov 1
  [ "$(head -c 8 v.png | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "not a PNG"
  echo "x,y" > junk.csv
  expect_exit 2 "$TESTS/../scripts/plot-verify" junk.csv j.png
  expect_err "junk.csv: not a \`tcal verify --csv\` table"
  [ ! -e j.png ] || fail "output left behind"
}

case_target_celestial_matches_astropy() {
  local T=2024-08-01T21:00:00Z
  expect_exit 0 "$TCAL" target --at "$T" --from 45,7,300 --ra 279.23473479 --dec 38.78368896 \
    --pm-ra 200.94 --pm-dec 286.23 --parallax 130.23 --pressure 950 --temperature 12 \
    --humidity 0.4 --wavelength-um 1.5
  head -1 out | grep -qx "target_az_deg,target_el_deg" || fail "header"
  cp out star.csv
  expect_exit 0 "$TCAL" target --at "$T" --from 45,7,300 --body jupiter --pressure 0
  cp out jup.csv
  if ! /usr/bin/python3 -c 'import astropy' 2>/dev/null; then
    echo "skipped the astropy comparison: /usr/bin/python3 with astropy is absent"; exit 77
  fi
  read -r az el < <(echo "star,$T,45,7,300,0,950,12,0.4,1.5,279.23473479,38.78368896,200.94,286.23,130.23,2000" |
    /usr/bin/python3 "$TESTS/astropy_reference.py")
  near "$(col star.csv target_az_deg 1)" "$az" 3e-6   # 0.01"
  near "$(col star.csv target_el_deg 1)" "$el" 3e-6
  read -r az el < <(echo "body,$T,45,7,300,0,0,10,0.5,4,jupiter" | /usr/bin/python3 "$TESTS/astropy_reference.py")
  near "$(col jup.csv target_az_deg 1)" "$az" 3e-6
  near "$(col jup.csv target_el_deg 1)" "$el" 3e-6
}

case_target_csv_with_celestial_columns() {
  printf 'name,time_utc,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,target_lat_deg,target_lon_deg,target_h_m,target_ra_deg,target_dec_deg,target_body,pressure_hpa\n' > c.csv
  printf 'S,2024-08-01T21:00:00Z,45,7,300,,,,279.23473479,38.78368896,,\n' >> c.csv
  printf 'M,2024-08-01T21:00:00Z,45,7,300,,,,,,moon,0\n' >> c.csv
  printf 'P,,43.88,125.35,220,43.83,125.25,200,,,,\n' >> c.csv
  expect_exit 0 "$TCAL" target c.csv -o r.csv
  "$TCAL" target --at 2024-08-01T21:00:00Z --from 45,7,300 --ra 279.23473479 --dec 38.78368896 > s1.csv
  "$TCAL" target --at 2024-08-01T21:00:00Z --from 45,7,300 --body moon --pressure 0 > m1.csv
  "$TCAL" target --from 43.88,125.35,220 --to 43.83,125.25,200 > p1.csv
  [ "$(col r.csv target_el_deg 1)" = "$(col s1.csv target_el_deg 1)" ] || fail "star row"
  [ "$(col r.csv target_az_deg 2)" = "$(col m1.csv target_az_deg 1)" ] || fail "body row"
  [ "$(col r.csv range_m 3)" = "$(col p1.csv range_m 1)" ] || fail "position row"
  [ -z "$(col r.csv range_m 1)" ] || fail "a star has no range"
  [ "$(col r.csv name 2)" = M ] || fail "pass-through"
  # The output is a valid input again: its target_* columns are recomputed, not read.
  expect_exit 0 "$TCAL" target r.csv -o r2.csv
  cmp -s r.csv r2.csv || fail "target on its own output"
  # Bad cells name line and column.
  printf 'time_utc,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,target_body\nnot-a-time,45,7,0,sun\n' > bad.csv
  expect_exit 2 "$TCAL" target bad.csv -o x.csv
  expect_err "bad.csv:2:1: time 'not-a-time'"
  [ ! -e x.csv ] || fail "output left behind"
  printf 'vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,target_body\n45,7,0,sun\n' > nt.csv
  expect_exit 2 "$TCAL" target nt.csv
  expect_err "nt.csv:1: celestial targets ('target_body') need column 'time_utc'"
  expect_exit 2 "$TCAL" target --at 2024-08-01T21:00:00Z --from 45,7,300 --body pluto
  expect_err "--body: unknown body 'pluto'"
}

case_lever_arm_in_every_verb() {
  # A 2 m arm (forward, up) at a target 500 m away: the calibration's arm and
  # --lever-arm give the same commands, and differ from no arm by ~0.2°.
  ident_cal plain.json
  echo '{"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"lever_arm_i_m":[0.3,2.0,0.8]}' > arm.json
  printf 'ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,target_lat_deg,target_lon_deg,target_h_m\n350,1.5,-2,45,7,100,45.0005,7.006,120\n' > t.csv
  expect_exit 0 "$TCAL" guide -c arm.json t.csv -o a.csv
  expect_exit 0 "$TCAL" guide -c plain.json t.csv --lever-arm 0.3,2.0,0.8 -o f.csv
  expect_exit 0 "$TCAL" guide -c plain.json t.csv -o p.csv
  [ "$(col a.csv command_az_deg 1)" = "$(col f.csv command_az_deg 1)" ] || fail "flag vs calibration"
  awk -v a="$(col a.csv command_az_deg 1)" -v b="$(col p.csv command_az_deg 1)" \
    'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d > 0.1) }' || fail "the arm has no effect"
  # --lever-arm overrides the calibration's (here: back to none).
  expect_exit 0 "$TCAL" guide -c arm.json t.csv --lever-arm 0,0,0 -o z.csv
  [ "$(col z.csv command_az_deg 1)" = "$(col p.csv command_az_deg 1)" ] || fail "override"
  # tcal target with the attitude columns, and --attitude for --from/--to.
  expect_exit 0 "$TCAL" target t.csv --lever-arm 0.3,2.0,0.8 -o tt.csv
  expect_exit 0 "$TCAL" target --from 45,7,100 --to 45.0005,7.006,120 --lever-arm 0.3,2.0,0.8 --attitude 350,1.5,-2
  [ "$(col out target_az_deg 1)" = "$(col tt.csv target_az_deg 1)" ] || fail "--attitude vs columns"
  # display and verify take it too: the encoder values guide computed with the
  # arm verify to zero error with the arm, not without.
  paste -d, t.csv <(cut -d, -f"$(head -1 a.csv | tr , '\n' | grep -n command_az_deg | cut -d: -f1)"- a.csv | sed '1s/command_az_deg,command_el_deg/encoder_az_deg,encoder_el_deg/') > s.csv
  expect_exit 0 "$TCAL" display -c arm.json s.csv -o d.csv
  near "$(col d.csv error_deg 1)" 0 1e-8
  expect_exit 0 "$TCAL" display -c plain.json s.csv --lever-arm 0.3,2.0,0.8 -o d2.csv
  near "$(col d2.csv error_deg 1)" 0 1e-8
  expect_exit 0 "$TCAL" verify -c arm.json s.csv --fov 0.01
  expect_exit 1 "$TCAL" verify -c plain.json s.csv --fov 0.01
  expect_exit 2 "$TCAL" guide -c plain.json t.csv --lever-arm 1,2
  expect_err "--lever-arm: expected X,Y,Z"
  expect_exit 2 "$TCAL" target --from 45,7,100 --to 45.0005,7.006,120 --lever-arm 0,2,0
  expect_err "--lever-arm: needs the INS attitude"
}

case_stars_through_guide_display_and_simulate() {
  # guide on star rows, the commands as encoder readings, display: zero error.
  cat > cal.json <<'J'
{"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[0.99980379,0.01900001,-0.00563539],[-0.01898740,0.99980934,0.00227101],[0.00567753,-0.00216355,0.99998154]]}
J
  /usr/bin/python3 - <<'P'
import json, numpy as np
c = json.load(open("cal.json")); m = np.array(c["T_i_t"]); u, s, vt = np.linalg.svd(m)
c["T_i_t"] = (u @ vt).tolist(); json.dump(c, open("cal.json", "w"))
P
  printf 'id,time_utc,ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,target_ra_deg,target_dec_deg,target_body\n' > s.csv
  printf 'vega,2024-08-01T21:00:00Z,10,1,-1,45,7,300,279.23473479,38.78368896,\n' >> s.csv
  printf 'jup,2024-08-02T03:00:00Z,200,-1,2,45,7,300,,,jupiter\n' >> s.csv
  expect_exit 0 "$TCAL" guide -c cal.json s.csv -o g.csv
  awk -F, 'NR == 1 { sub(/command_az_deg,command_el_deg/, "encoder_az_deg,encoder_el_deg") } { print }' g.csv > e.csv
  expect_exit 0 "$TCAL" display -c cal.json e.csv -o d.csv
  for r in 1 2; do near "$(col d.csv error_deg "$r")" 0 1e-8; done
  # A simulated night on stars verifies with its truth.
  cat > night.json <<'J'
{"seed": 3, "sightings": 16, "verification": 10,
 "stars": [{"ra_deg": 213.9153, "dec_deg": 19.1824}, {"ra_deg": 279.2347, "dec_deg": 38.7837},
           {"ra_deg": 79.1723, "dec_deg": 45.9980}, {"ra_deg": 165.9320, "dec_deg": 61.7510}],
 "night_start_utc": "2026-04-12T12:00:00Z", "night_duration_s": 21600}
J
  expect_exit 0 "$TCAL" simulate --config night.json -o sim
  head -1 sim/sightings.csv | grep -q "target_az_deg,target_el_deg" || fail "star drive columns"
  expect_exit 0 "$TCAL" verify -c sim/truth.json sim/verify.csv --fov 1
}


# --- Output paths and failed writes (issue 11) -------------------------------
COARSE_ARGS=(coarse --level-az0 120 --level-az180 -50 --level-az90 25 --level-unit digits --ins-pitch 0.1 --ins-roll -0.2)
no_temporaries() { ! ls -a "${1:-.}" | grep -q '^\.tcal-' || fail "temporary file left behind in ${1:-.}"; }

case_output_dash_is_standard_output() {
  for cmd in "${COARSE_ARGS[*]}" "fine $EXAMPLES/sightings.csv"; do
    # shellcheck disable=SC2086
    expect_exit 0 "$TCAL" $cmd -o -
    grep -q '"format": "tcal-calibration"' out || fail "$cmd -o -: JSON on standard output"
    [ ! -e ./- ] || fail "$cmd -o - wrote a file named '-'"
  done
  expect_exit 0 "$TCAL" display -c "$EXAMPLES/truth.json" "$EXAMPLES/verify.csv" -o -
  grep -q '^id,.*display_az_deg' out || fail "display -o -"
  expect_exit 0 "$TCAL" verify -c "$EXAMPLES/truth.json" - --csv - < "$EXAMPLES/verify.csv"
  # The CSV on standard output comes alone: the table goes to standard error.
  grep -q "result: PASS" err && grep -q '^id,ins_heading_deg' out || fail "verify - --csv -"
  expect_exit 0 "$TCAL" study -n 2 -j 1 -o -
  grep -q '^campaign,seed,method' out || fail "study -o -"
  [ ! -e ./- ] || fail "a file named '-'"
}

case_output_keeps_mode_follows_symlinks_long_names() {
  echo old > keep.json && chmod 600 keep.json
  expect_exit 0 "$TCAL" "${COARSE_ARGS[@]}" -o keep.json
  [ "$(stat -c %a keep.json)" = 600 ] || fail "mode of the replaced file lost: $(stat -c %a keep.json)"
  grep -q '"kind": "coarse"' keep.json || fail "not replaced"
  mkdir real && echo old > real/target.json && ln -s real/target.json link.json
  expect_exit 0 "$TCAL" "${COARSE_ARGS[@]}" -o link.json
  [ -L link.json ] || fail "the symlink was replaced"
  grep -q '"kind": "coarse"' real/target.json || fail "the symlink's target is stale"
  ln -s real/new.json dangling.json
  expect_exit 0 "$TCAL" "${COARSE_ARGS[@]}" -o dangling.json
  [ -L dangling.json ] && [ -s real/new.json ] || fail "a dangling symlink's target is created"
  local long
  long=$(printf 'n%.0s' $(seq 255))
  expect_exit 0 "$TCAL" "${COARSE_ARGS[@]}" -o "$long"
  expect_exit 0 "$TCAL" "${COARSE_ARGS[@]}" -o "$long"
  [ -s "$long" ] || fail "a 255-byte name"
  mkdir d
  expect_exit 2 "$TCAL" "${COARSE_ARGS[@]}" -o d
  expect_err "d: is a directory"
  no_temporaries . && no_temporaries real
}

case_signals_remove_temporaries() {
  ident_cal cal.json
  for sig in TERM HUP INT; do
    rm -f in.fifo && mkfifo in.fifo
    echo precious > out.csv
    # Job control on, so that the background job does not ignore SIGINT.
    set -m
    "$TCAL" display -c cal.json in.fifo -o out.csv 2>err &
    local pid=$!
    set +m
    exec 3> in.fifo
    printf 'ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg\n' >&3
    for _ in $(seq 2000); do echo "10,0,0,5,1"; done >&3
    local n=0
    until ls -a | grep -q '^\.tcal-'; do
      sleep 0.05; n=$((n + 1)); [ $n -lt 200 ] || fail "no temporary appeared"
    done
    kill -"$sig" "$pid"
    set +e; wait "$pid"; local rc=$?; set -e
    exec 3>&-
    [ "$rc" -gt 128 ] || fail "SIG$sig: exit $rc, expected death by the signal"
    no_temporaries .
    [ "$(cat out.csv)" = precious ] || fail "SIG$sig: the old output changed"
  done
}

# Runs the rest of a case inside a private mount namespace with its own tmpfs
# /dev, so that device files are never written on the real /dev. Exits 77
# (skipped) when namespaces are not permitted.
in_private_dev() {
  if ! unshare -m true 2>/dev/null; then
    echo "SKIP: unshare -m is not permitted here; special files are tested only in a private mount namespace" >&2
    exit 77
  fi
  cat > inner.sh <<'INNER'
set -euo pipefail
TCAL=$1 EXAMPLES=$2
mount --make-rprivate /
mount -t tmpfs none /dev
mknod -m 666 /dev/null c 1 3
mknod -m 666 /dev/full c 1 7
mknod -m 666 /dev/zero c 1 5
ln -s /proc/self/fd /dev/fd
ln -s /proc/self/fd/1 /dev/stdout
ln -s /proc/self/fd/2 /dev/stderr
fail() { echo "FAIL: $*" >&2; exit 1; }
expect_exit() {
  local want=$1; shift
  set +e; "$@" >out 2>err; local got=$?; set -e
  [ "$got" -eq "$want" ] || { cat err >&2; fail "exit $got, expected $want: $*"; }
}
# expect_full CMD...: CMD with standard output on /dev/full fails with exit 1.
expect_full() {
  set +e; "$@" > /dev/full 2>err; local got=$?; set -e
  [ "$got" -eq 1 ] || { cat err >&2; fail "exit $got on a full standard output, expected 1: $*"; }
  grep -q "tcal: failure: .*failed" err || { cat err >&2; fail "no message: $*"; }
}
COARSE_ARGS=(coarse --level-az0 120 --level-az180 -50 --level-az90 25 --level-unit digits --ins-pitch 0.1 --ins-roll -0.2)
INNER
  cat >> inner.sh
  unshare -m bash inner.sh "$TCAL" "$EXAMPLES"
}

case_output_special_files_in_private_dev() {
  in_private_dev <<'INNER'
for cmd in "coarse" "fine" "display" "target"; do
  case $cmd in
    coarse) expect_exit 0 "$TCAL" "${COARSE_ARGS[@]}" -o /dev/null ;;
    fine) expect_exit 0 "$TCAL" fine "$EXAMPLES/sightings.csv" -o /dev/null ;;
    display) expect_exit 0 "$TCAL" display -c "$EXAMPLES/truth.json" "$EXAMPLES/verify.csv" -o /dev/null ;;
    target) printf 'vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,target_lat_deg,target_lon_deg,target_h_m\n0,0,0,0,0.1,0\n' > p.csv
            expect_exit 0 "$TCAL" target p.csv -o /dev/null ;;
  esac
  [ -c /dev/null ] || fail "$cmd -o /dev/null replaced the device"
  ls -a /dev | grep -q '^\.tcal-' && fail "a temporary in /dev"
done
# /dev/stdout is the descriptor: appending through it appends.
echo first > log
"$TCAL" "${COARSE_ARGS[@]}" -o /dev/stdout >> log
[ -L /dev/stdout ] || fail "/dev/stdout replaced"
[ "$(head -1 log)" = first ] && grep -q '"kind": "coarse"' log || fail "-o /dev/stdout >> log"
# A FIFO is written, not replaced.
mkfifo f
cat f > from_fifo &
expect_exit 0 "$TCAL" "${COARSE_ARGS[@]}" -o f
wait
[ -p f ] || fail "the FIFO was replaced"
grep -q '"kind": "coarse"' from_fifo || fail "nothing came through the FIFO"
INNER
}

case_failed_writes_exit_1_in_private_dev() {
  in_private_dev <<'INNER'
expect_full "$TCAL" fine "$EXAMPLES/sightings.csv"
expect_full "$TCAL" "${COARSE_ARGS[@]}"
expect_full "$TCAL" target --from 43.88,125.35,220 --to 43.83,125.25,200
expect_full "$TCAL" verify -c "$EXAMPLES/truth.json" "$EXAMPLES/verify.csv"
expect_full "$TCAL" display -c "$EXAMPLES/truth.json" "$EXAMPLES/verify.csv"
expect_full "$TCAL" study -n 2 -j 1
expect_full "$TCAL" simulate --config "$EXAMPLES/config.json" -o camp
expect_exit 1 "$TCAL" fine "$EXAMPLES/sightings.csv" -o /dev/full
expect_exit 1 "$TCAL" display -c "$EXAMPLES/truth.json" "$EXAMPLES/verify.csv" -o /dev/full
# A full disk: the old files stay, whole, and no temporary is left.
mkdir small
mount -t tmpfs -o size=64k none small
expect_exit 0 "$TCAL" simulate --config "$EXAMPLES/config.json" -o small/camp
cp -r small/camp old
echo precious > small/out.json
cat /dev/zero > small/fill 2>/dev/null || true
expect_exit 1 "$TCAL" fine "$EXAMPLES/sightings.csv" -o small/out.json
grep -q "small/out.json: write failed: No space left on device" err || { cat err >&2; fail "message"; }
[ "$(cat small/out.json)" = precious ] || fail "the old output was damaged"
expect_exit 1 "$TCAL" simulate --config "$EXAMPLES/config.json" --seed 7 -o small/camp
diff -r old small/camp > /dev/null || fail "simulate on a full disk changed the old campaign"
ls -a small small/camp | grep -q '^\.tcal-' && fail "a temporary left on the full disk"
umount small
INNER
}

# --- Numeric flags (issue 11): finite, in range, decimal; the error names the flag.
case_numeric_flags_are_checked() {
  ident_cal cal.json
  printf 'ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg\n10,0,0,5,1\n' > enc.csv
  local S="$EXAMPLES/sightings.csv" V="$EXAMPLES/verify.csv"
  local STAR="target --at 2024-08-01T21:00:00Z --from 45,7,300"
  local LOGS="--ins $TESTS/bad_inputs/ins_good.csv --turntable $TESTS/bad_inputs/tt_good.csv"
  # Each line: FLAG then the command it is given to (FLAG VALUE appended).
  local cases=(
    "--level-az0|coarse --level-az180 0 --level-az90 0 --ins-pitch 0 --ins-roll 0"
    "--level-az180|coarse --level-az0 0 --level-az90 0 --ins-pitch 0 --ins-roll 0"
    "--level-az90|coarse --level-az0 0 --level-az180 0 --ins-pitch 0 --ins-roll 0"
    "--ins-pitch|coarse --level-az0 0 --level-az180 0 --level-az90 0 --ins-roll 0"
    "--ins-roll|coarse --level-az0 0 --level-az180 0 --level-az90 0 --ins-pitch 0"
    "--encoder-el|${COARSE_ARGS[*]}"
    "--level-digit|${COARSE_ARGS[*]}"
    "--level-range|${COARSE_ARGS[*]}"
    "--heading-tolerance|${COARSE_ARGS[*]}"
    "--fov|${COARSE_ARGS[*]}"
    "--sigma-heading|fine $S" "--sigma-pitch|fine $S" "--sigma-roll|fine $S"
    "--sigma-tracking|fine $S" "--sigma-encoder|fine $S" "--sigma-target|fine $S"
    "--sigma-position|fine $S" "--refraction-k|fine $S"
    "--refraction-k|display -c cal.json enc.csv" "--refraction-k|guide -c cal.json enc.csv"
    "--refraction-k|target --from 0,0,0 --to 0,0.1,0"
    "--fov|verify -c cal.json $V" "--threshold|verify -c cal.json $V"
    "--refraction-k|verify -c cal.json $V"
    "--campaigns|study -j 1" "--threads|study -n 1" "--seed|study -n 1 -j 1" "--fov|study -n 1 -j 1"
    "--seed|simulate -o sim"
    # Issue 13: the star, weather, wavelength and lever-arm flags.
    "--ra|$STAR --dec 38" "--dec|$STAR --ra 279" "--pm-ra|$STAR --ra 279 --dec 38"
    "--pm-dec|$STAR --ra 279 --dec 38" "--parallax|$STAR --ra 279 --dec 38"
    "--epoch|$STAR --ra 279 --dec 38" "--pressure|$STAR --body sun"
    "--temperature|$STAR --body sun" "--humidity|$STAR --body sun" "--dut1|$STAR --body sun"
    "--wavelength-um|$STAR --body sun" "--wavelength-um|display -c cal.json enc.csv"
    "--wavelength-um|guide -c cal.json enc.csv"
    "--lever-arm|guide -c cal.json enc.csv" "--lever-arm|display -c cal.json enc.csv"
    "--lever-arm|verify -c cal.json $V"
    "--lever-arm|target --from 0,0,0 --to 0,0.1,0 --attitude 0,0,0"
    "--attitude|target --from 0,0,0 --to 0,0.1,0 --lever-arm 0,1,0"
    "--max-gap|sightings $LOGS" "--max-position-gap|sightings $LOGS" "--rate-window|sightings $LOGS"
  )
  local entry flag cmd value
  for entry in "${cases[@]}"; do
    flag=${entry%%|*} cmd=${entry#*|}
    for value in nan inf -inf 0x10 1e 1.5x +-1 1e999 99999999999; do
      # shellcheck disable=SC2086
      expect_exit 2 "$TCAL" $cmd "$flag" "$value"
      grep -qF -- "$flag" err || { cat err >&2; fail "the error does not name $flag ($cmd $flag $value)"; }
    done
  done
  [ ! -e sim ] || fail "simulate wrote something"
  # Integers where integers are meant; in range.
  for value in 2.5 1e3 -1 4294967296; do expect_exit 2 "$TCAL" simulate -o sim --seed "$value"; done
  expect_exit 2 "$TCAL" study -n 2.5
  expect_exit 2 "$TCAL" study -n 3 -j 1 --seed 4294967294
  expect_err "--seed: 4294967294 + 3 campaigns passes the largest seed 4294967295"
  # Out of range in the coarse's own terms.
  expect_exit 2 "$TCAL" coarse --level-az0 0 --level-az180 0 --level-az90 0 --ins-pitch 95 --ins-roll 0
  expect_err "--ins-pitch: 95 is outside [-90, 90]"
  # Good values still pass.
  expect_exit 0 "$TCAL" "${COARSE_ARGS[@]}" --encoder-el 0.5 --fov 2 --level-digit +0.02
  expect_exit 0 "$TCAL" target --from 43.88,125.35,220 --to 43.83,125.25,200 --refraction-k 0.13
}

case_target_positions_are_strict() {
  for bad in 0x10,0,0 1,2,3, 1,2 1,2,3,4 ",1,2" "1, 2,3" 1,2,3e 91,0,0 0,0,-13000 0,0,2e7 nan,0,0; do
    expect_exit 2 "$TCAL" target --from "$bad" --to 0,0.1,0
    expect_err "--from"
  done
  expect_exit 2 "$TCAL" target --from 0,0,0 --to 1,2,3,
  expect_err "--to: expected LAT,LON,H"
  expect_exit 0 "$TCAL" target --from 0,0,-11000 --to +0,0.1,0
}

case_celestial_and_lever_flags_are_strict() {
  # The star, weather and lever-arm flags take the strict numbers of the
  # other flags: NaN, inf, hex and a bare exponent are refused by name.
  local A=(target --at 2024-08-01T21:00:00Z --from 45,7,300 --ra 279.23473479 --dec 38.78368896)
  for bad in "--pressure|nan|'nan' is not finite" "--temperature|inf|'inf' is not finite" \
      "--humidity|0x1|'0x1' is not a number" "--dut1|1e|'1e' is not a number" \
      "--wavelength-um|nan|'nan' is not finite" "--pm-ra|nan|'nan' is not finite" \
      "--epoch|3001|3001 is outside [1000, 3000]" "--lever-arm|0x1,0,0|'0x1' is not a number" \
      "--lever-arm|nan,0,0|'nan' is not finite" "--lever-arm|1,2,3,|expected X,Y,Z"; do
    IFS='|' read -r flag value message <<< "$bad"
    expect_exit 2 "$TCAL" "${A[@]}" "$flag" "$value"
    expect_err "$flag: $message"
  done
  expect_exit 2 "$TCAL" target --from 45,7,100 --to 45.0005,7.006,120 --lever-arm 0,2,0 --attitude 350,nan,0
  expect_err "--attitude: 'nan' is not finite"
  expect_exit 2 "$TCAL" target --from 45,7,100 --to 45.0005,7.006,120 --lever-arm 0,2,0 --attitude "350, 1,0"
  expect_err "--attitude: ' 1' is not a number"
  expect_exit 0 "$TCAL" "${A[@]}" --pressure 950 --temperature -5 --humidity 0.3 --dut1 -0.2 --epoch 2000
}

case_streaming_errors_are_located() {
  echo '{"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"mount":{"IE_deg":-0.5}}' > ie.json
  printf 'id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,target_az_deg,target_el_deg\n1,0,0,0,10,10\n2,0,0,0,10,89.9\n' > t.csv
  expect_exit 2 "$TCAL" guide -c ie.json t.csv -o cmd.csv
  expect_err "tcal: error: t.csv:3: the command elevation 90.400000° is outside [-90, 90]"
  [ ! -e cmd.csv ] || fail "output left behind"
  # The last reachable elevation still works.
  printf 'id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,target_az_deg,target_el_deg\n1,0,0,0,10,89.5\n' > ok.csv
  expect_exit 0 "$TCAL" guide -c ie.json ok.csv -o cmd.csv
  near "$(col cmd.csv command_el_deg 1)" 90 1e-9
}

case_directory_inputs_and_stdin() {
  mkdir d
  ident_cal cal.json
  expect_exit 2 "$TCAL" display -c cal.json d
  expect_err "tcal: error: d: is a directory"
  expect_exit 2 "$TCAL" display -c d "$EXAMPLES/verify.csv"
  expect_err "tcal: error: d: is a directory"
  expect_exit 2 "$TCAL" fine d
  expect_err "tcal: error: d: is a directory"
  expect_exit 2 "$TCAL" simulate --config d -o x
  expect_err "tcal: error: d: is a directory"
  expect_exit 2 "$TCAL" fine "$EXAMPLES/sightings.csv" --noise d
  expect_err "tcal: error: d: is a directory"
  expect_exit 0 "$TCAL" verify -c "$EXAMPLES/truth.json" - < "$EXAMPLES/verify.csv"
  grep -q "result: PASS" out || fail "verify reads standard input"
}

case_fine_hashes_what_it_reads() {
  local want
  want=$(sha256sum < "$EXAMPLES/sightings.csv" | cut -d' ' -f1)
  sha() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['provenance']['input_sha256'])" "$1"; }
  expect_exit 0 "$TCAL" fine "$EXAMPLES/sightings.csv" -o a.json
  [ "$(sha a.json)" = "$want" ] || fail "file hash"
  # A process substitution and a FIFO can be read once only: no hang, same hash.
  expect_exit 0 timeout 60 "$TCAL" fine <(cat "$EXAMPLES/sightings.csv") -o b.json
  [ "$(sha b.json)" = "$want" ] || fail "hash of <(...)"
  mkfifo f
  cat "$EXAMPLES/sightings.csv" > f &
  expect_exit 0 timeout 60 "$TCAL" fine f -o c.json
  wait
  [ "$(sha c.json)" = "$want" ] || fail "hash of a FIFO"
  expect_exit 0 "$TCAL" fine - -o d.json < "$EXAMPLES/sightings.csv"
  [ "$(sha d.json)" = "$want" ] || fail "hash of standard input"
}

# NMEA 0183 framing (NMEA 0183 §5.3): "$" body "*" XOR of the body's bytes in hex.
nmea_line() {
  local body=$1 x=0 i c
  for ((i = 0; i < ${#body}; i++)); do
    printf -v c '%d' "'${body:i:1}"
    x=$((x ^ c))
  done
  printf '$%s*%02X\r\n' "$body" "$x"
}

case_sightings_from_csv_logs() {
  cat > ins.csv <<'EOF2'
time_utc,ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m
2027-01-01T00:00:00.00Z,10,1,2,43.88,125.35,200
2027-01-01T00:00:00.05Z,11,1,2,43.88,125.35,200
2027-01-01T00:00:00.10Z,12,1,2,43.88,125.35,200
2027-01-01T00:00:00.30Z,13,1,2,43.88,125.35,200
bad,13,1,2,43.88,125.35,200
EOF2
  cat > tt.csv <<'EOF2'
time_utc,encoder_az_deg,encoder_el_deg,tracker_x_deg,tracker_y_deg,locked,target,note
2027-01-01T00:00:00.025Z,10,5,0,0.5,1,T1,a
2027-01-01T00:00:00.075Z,10,5,0,0,0,T1,b
2027-01-01T00:00:00.200Z,10,5,0,0,1,T1,c
2027-01-01T00:00:00.400Z,10,5,0,0,1,T1,d
2027-01-01T00:00:00.080Z,10,5,0.1,0,1,T2,"e, quoted"
2027-01-01T00:00:00.090Z,10,5,0.1
EOF2
  printf 'target,target_lat_deg,target_lon_deg,target_h_m\nT1,43.83,125.25,200\nT2,43.9,125.3,300\n' > targets.csv
  expect_exit 0 "$TCAL" sightings --ins ins.csv --turntable tt.csv --targets targets.csv -o s.csv
  expect_err "6 rows read, 4 locked, 2 written; dropped by gaps: 2 (attitude gap > 0.1 s: 1"
  expect_err "outside the INS log: 1"
  expect_err "corrupt lines: 1 CSV: bad time_utc"
  expect_err "corrupt rows: 1 malformed row"
  [ "$(grep -c . s.csv)" -eq 3 ] || fail "two sightings expected"
  [ "$(col s.csv note 1)" = a ] || fail "input column carried"
  grep -q '"e, quoted"' s.csv || fail "quoted input field carried"
  near "$(col s.csv ins_heading_deg 1)" 10.5 1e-9
  near "$(col s.csv ins_heading_rate_deg_s 1)" 20 1e-9
  near "$(col s.csv encoder_el_deg 1)" 5.5 1e-9
  near "$(col s.csv raw_encoder_el_deg 1)" 5 1e-9
  # x = 0.1° right at E = 5°: A' = A + atan(tan x / cos E) to first order.
  local want
  want=$(awk 'BEGIN { d = atan2(1, 1) / 45; printf "%.9f", 10 + atan2(sin(0.1 * d), cos(0.1 * d) * cos(5 * d)) / d }')
  near "$(col s.csv encoder_az_deg 2)" "$want" 1e-6
  near "$(col s.csv target_h_m 1)" 200 1e-9  # row 2 has a quoted comma: col() would miscount
  near "$(col s.csv vehicle_lat_deg 1)" 43.88 1e-9
  # The output is a sightings file: display reads it.
  ident_cal cal.json
  expect_exit 0 "$TCAL" display --calibration cal.json s.csv -o d.csv
  # Without --targets the named targets are an error, and nothing is written.
  expect_exit 2 "$TCAL" sightings --ins ins.csv --turntable tt.csv -o t.csv
  expect_err "tt.csv:1:"
  expect_err "give --targets"
  [ ! -e t.csv ] || fail "output left behind"
}

case_sightings_from_nmea() {
  {
    nmea_line "GPZDA,235959.90,31,12,2026,00,00"
    local k tod
    for k in 0 1 2 3 4; do
      tod=$(awk -v k="$k" 'BEGIN { t = 86399.9 + 0.05 * k; if (t >= 86400) t -= 86400;
        h = int(t / 3600); m = int((t - h * 3600) / 60); printf "%02d%02d%05.2f", h, m, t - h * 3600 - m * 60 }')
      nmea_line "PASHR,$tod,$(awk -v k="$k" 'BEGIN { printf "%.2f", 359 + k }' | awk '{ v = $1; if (v >= 360) v -= 360; printf "%.2f", v }'),T,+1.00,-0.50,+0.00,0.010,0.010,0.050,2,1"
      [ "$k" -eq 2 ] && echo '$PASHR,000000.00,0.00,T,+1.00,-0.50,+0.00,0.010,0.010,0.050,2,1*00'
      [ "$k" -eq 0 ] && nmea_line "GPGGA,$tod,4352.8000,N,12521.0000,E,4,12,0.8,200.0,M,-12.5,M,,"
      [ "$k" -eq 4 ] && nmea_line "GPGGA,$tod,4352.8000,N,12521.0000,E,4,12,0.8,200.0,M,-12.5,M,,"
    done
  } > drive.nmea
  printf 'time_utc,encoder_az_deg,encoder_el_deg,target_az_deg,target_el_deg\n2026-12-31T23:59:59.975Z,0,0,0,0\n2027-01-01T00:00:00.075Z,0,0,0,0\n' > tt.csv
  expect_exit 0 "$TCAL" sightings --ins drive.nmea --turntable tt.csv -o s.csv
  expect_err "(NMEA 0183)"
  expect_err "corrupt lines: 1 PASHR: bad checksum"
  expect_err "2 written"
  # Headings 359, 0, 1, 2, 3 at 23:59:59.90 … 00:00:00.10 (midnight passed
  # after the ZDA): 23:59:59.975 lies halfway between 0 and 1.
  near "$(col s.csv ins_heading_deg 1)" 0.5 1e-4
  near "$(col s.csv ins_heading_deg 2)" 2.5 1e-4
  near "$(col s.csv ins_heading_rate_deg_s 1)" 20 1e-6
  near "$(col s.csv vehicle_h_m 1)" 187.5 1e-6
  near "$(col s.csv ins_roll_deg 1)" 1 1e-6
}

case_sightings_from_receivers_defaults() {
  # As ArduPilot and most receivers write NMEA (issue 26): the date in RMC
  # (no ZDA), POS MV's $INGGA without altitude or separation, null fields,
  # and an OxTS-style $PASHR whose INS status field is 0.
  {
    nmea_line "GPGGA,,,,,,0,00,99.99,,,,,,"
    nmea_line "GPHDT,,T"
    local k tod
    for k in 0 1 2 3 4; do
      tod=$(awk -v k="$k" 'BEGIN { printf "1706%05.2f", 55 + 0.05 * k }')
      nmea_line "PASHR,$tod,$(awk -v k="$k" 'BEGIN { printf "%.2f", 10 + k }'),T,+1.00,-0.50,+0.00,0.010,0.010,0.050,2,0"
      nmea_line "INGGA,$tod,4352.8000,N,12521.0000,E,2,10,0.9,,,,,1.0,0000"
      nmea_line "GNRMC,$tod,A,4352.8000,N,12521.0000,E,0.0,0.0,040526,,,A"
    done
  } > ardu.nmea
  printf 'time_utc,encoder_az_deg,encoder_el_deg,target_az_deg,target_el_deg\n2026-05-04T17:06:55.075Z,0,0,0,0\n2026-05-04T17:06:55.125Z,0,0,0,0\n' > tt.csv
  expect_exit 2 "$TCAL" sightings --ins ardu.nmea --turntable tt.csv -o s.csv
  expect_err "5 \$PASHR lines were skipped for their INS status field"
  expect_err "give --pashr-status any"
  [ ! -e s.csv ] || fail "output left behind"
  expect_exit 2 "$TCAL" sightings --ins ardu.nmea --turntable tt.csv --pashr-status aligned -o s.csv
  expect_err "--pashr-status"
  expect_exit 0 "$TCAL" sightings --ins ardu.nmea --turntable tt.csv --pashr-status any -o s.csv
  expect_err "2 written"
  expect_err "corrupt lines: none"
  expect_err "GGA: no data (no fix)"
  expect_err "HDT: no data (empty heading)"
  near "$(col s.csv ins_heading_deg 1)" 11.5 1e-6
  near "$(col s.csv vehicle_lat_deg 1)" 43.88 1e-9
  [ -z "$(col s.csv vehicle_h_m 1)" ] || fail "the height of a fix without one"
  # Angle targets do not need the height: fine and display read the rows.
  ident_cal cal.json
  expect_exit 0 "$TCAL" display --calibration cal.json s.csv -o d.csv
  # A log of one attitude epoch serves a row at its very time, rates empty.
  { nmea_line "GPZDA,170655.00,04,05,2026,00,00"
    nmea_line "PASHR,170655.00,33.00,T,+1.00,-0.50,+0.00,0.010,0.010,0.050,2,1"; } > one.nmea
  printf 'time_utc,encoder_az_deg,encoder_el_deg,target_az_deg,target_el_deg\n2026-05-04T17:06:55Z,0,0,0,0\n' > one.csv
  expect_exit 0 "$TCAL" sightings --ins one.nmea --turntable one.csv -o s1.csv
  expect_err "1 written"
  near "$(col s1.csv ins_heading_deg 1)" 33 1e-9
  [ -z "$(col s1.csv ins_heading_rate_deg_s 1)" ] || fail "the rate of a one-epoch log"
  expect_exit 0 "$TCAL" display --calibration cal.json s1.csv -o d1.csv
}

case_output_to_a_pipe_keeps_the_pipe() {
  # -o on a device or FIFO writes into it; a rename would replace the node
  # (as root, -o /dev/null would have replaced /dev/null by a file).
  printf 'time_utc,ins_heading_deg,ins_pitch_deg,ins_roll_deg\n2027-01-01T00:00:00Z,1,0,0\n2027-01-01T00:00:01Z,2,0,0\n' > ins.csv
  printf 'time_utc,encoder_az_deg,encoder_el_deg\n2027-01-01T00:00:00.5Z,0,0\n' > tt.csv
  mkfifo p
  cat p > got &
  local reader=$!
  expect_exit 0 "$TCAL" sightings --ins ins.csv --turntable tt.csv --max-gap 2 -o p
  [ -p p ] || { kill "$reader"; fail "the FIFO was replaced"; }
  wait "$reader"
  near "$(col got ins_heading_deg 1)" 1.5 1e-9
}

case_simulated_drive_logs_through_sightings() {
  # Raw logs from the truth, without latency: the sightings' display values
  # must match the known targets to the interpolation error.
  expect_exit 0 "$TCAL" simulate -o sim --logs novatel --latency 0 --exact-logs
  grep -q "drive_turntable.csv (6000 rows" out || fail "turntable rows"
  expect_exit 0 "$TCAL" sightings --ins sim/drive_ins.log --turntable sim/drive_turntable.csv -o drive.csv
  expect_err "(NovAtel OEM ASCII)"
  expect_err "6000 rows read"
  expect_exit 0 "$TCAL" display --calibration sim/truth.json drive.csv -o shown.csv
  local worst
  worst=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "error_deg") c = i; next }
    { if ($c > m) m = $c } END { printf "%.9f", m }' shown.csv)
  near "$worst" 0 2e-4
  expect_exit 0 "$TCAL" simulate -o sim2 --logs nmea
  expect_exit 0 "$TCAL" sightings --ins sim2/drive_ins.nmea --turntable sim2/drive_turntable.csv -o d2.csv
  expect_err "PASHR: bad checksum"
}

case_drive_logs_calibrate_with_their_latency() {
  # Noisy logs of a 120 s drive with a 30 ms latency: the fine fit finds the
  # latency from the INS rates (within a few ms) and the rotation of the
  # truth (alpha -1.088, beta 0.186, gamma -0.051) to a few hundredths.
  expect_exit 0 "$TCAL" simulate -o sim --logs novatel --latency 0.03
  expect_exit 0 "$TCAL" sightings --ins sim/drive_ins.log --turntable sim/drive_turntable.csv \
    --rate-window 0.1 -o drive.csv
  expect_exit 0 "$TCAL" fine drive.csv --terms none -o cal.json
  grep -q "latency_s" out || fail "no latency in the report"
  grep -q "successive sightings share their errors" out || fail "no serial correlation in the report"
  local lat sig
  lat=$(json_get cal.json "['time']['latency_s']")
  sig=$(json_get cal.json "['time']['latency_sigma_s']")
  near "$lat" 0.03 0.005
  awk -v s="$sig" 'BEGIN { exit !(s > 1e-4 && s < 0.005) }' || fail "latency sigma $sig"
  near "$(json_get cal.json "['angles_deg']['alpha']")" -1.088 0.05
  near "$(json_get cal.json "['angles_deg']['gamma']")" -0.051 0.05
  # Fixed at 0 it is not in the file's time block, and the fit is worse.
  expect_exit 0 "$TCAL" fine drive.csv --terms none --latency 0 -o cal0.json
  /usr/bin/python3 -c "import json,sys; sys.exit('time' in json.load(open('cal0.json')))" ||
    fail "time block at latency 0"
}

case_sightings_bad_logs() {
  printf 'not a log at all\n' > junk.txt
  printf 'time_utc,encoder_az_deg,encoder_el_deg\n2027-01-01T00:00:00Z,0,0\n' > tt.csv
  expect_exit 2 "$TCAL" sightings --ins junk.txt --turntable tt.csv -o s.csv
  expect_err "junk.txt:1: missing column 'time_utc'"
  expect_exit 2 "$TCAL" sightings --ins missing.nmea --turntable tt.csv -o s.csv
  expect_err "missing.nmea: cannot open file"
  echo precious > s.csv
  nmea_line "PASHR,000000.00,0.00,T,+1.00,-0.50,+0.00,0.010,0.010,0.050,2,1" > bad.nmea
  expect_exit 2 "$TCAL" sightings --ins bad.nmea --turntable tt.csv -o s.csv
  expect_err "bad.nmea: the date of the NMEA times is unknown"
  [ "$(cat s.csv)" = precious ] || fail "existing output changed"
  expect_exit 2 "$TCAL" sightings --ins bad.nmea --turntable tt.csv --max-gap -1 -o s.csv
}


# An independent implementation of SPEC section 1 (eq. 1, 4, 7) in numpy,
# for the expected values of the display/verify cases below.
numpy_spec() {
  cat <<'P'
import numpy as np
d2r = np.pi / 180
def rz(a): c, s = np.cos(a), np.sin(a); return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
def rx(b): c, s = np.cos(b), np.sin(b); return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
def ry(g): c, s = np.cos(g), np.sin(g); return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
def eq1(a, b, g): return ry(g) @ rx(b) @ rz(a)
def T_n_i(H, P, R): return eq1(-H * d2r, P * d2r, R * d2r)
def u(A, E): A, E = A * d2r, E * d2r; return np.array([np.cos(E) * np.sin(A), np.cos(E) * np.cos(A), np.sin(E)])
def azel(v): return np.degrees(np.arctan2(v[0], v[1])) % 360, np.degrees(np.arctan2(v[2], np.hypot(v[0], v[1])))
def gc(a, b): return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b))
def wrap(d): d = (d + 180) % 360 - 180; return 180.0 if d == -180 else d
P
}
case_display_error_columns_are_displayed_minus_true() {
  # Expected display values and errors from numpy (numpy_spec): displayed
  # minus true, azimuth wrapped to (−180, 180], rows across north and of
  # both signs; `verify --csv` must give the same columns.
  { numpy_spec; cat <<'P'
import csv, json
T = eq1(0.9 * d2r, -0.35 * d2r, 0.6 * d2r)
json.dump({"format": "tcal-calibration", "version": 1, "kind": "fine", "T_i_t": T.tolist()}, open("cal.json", "w"))
# (desired display az, el, attitude, error az, error el)
rows = [(0.05, 1.0, (12.0, 1.5, -0.7), 0.12, -0.03),
        (359.97, -0.5, (200.0, -2.0, 1.1), -0.08, 0.05),
        (120.0, 10.0, (95.0, 0.3, 0.2), 0.31, 0.22),
        (250.0, 30.0, (300.0, -0.4, -1.9), -0.27, -0.18),
        (180.0, 0.2, (0.0, 0.0, 0.0), 179.5, 0.0)]
w = csv.writer(open("s.csv", "w", newline="")); w.writerow(["id", "ins_heading_deg", "ins_pitch_deg",
    "ins_roll_deg", "encoder_az_deg", "encoder_el_deg", "target_az_deg", "target_el_deg"])
x = csv.writer(open("expected.csv", "w", newline="")); x.writerow(["display_az_deg", "display_el_deg",
    "error_az_deg", "error_el_deg", "error_deg"])
for k, (A, E, att, dA, dE) in enumerate(rows):
    M = T @ T_n_i(*att)
    ea, ee = (round(v, 9) for v in azel(M @ u(A, E)))   # the encoders that show (A, E)
    da, de = azel(M.T @ u(ea, ee))                       # what they show, exactly
    ta, te = (da - dA) % 360, de - dE
    w.writerow([k + 1, *att, f"{ea:.9f}", f"{ee:.9f}", f"{ta:.9f}", f"{te:.9f}"])
    x.writerow([da, de, wrap(da - ta), de - te, gc(u(da, de), u(ta, te))])
P
  } | /usr/bin/python3 - || fail "numpy reference"
  expect_exit 0 "$TCAL" display -c cal.json s.csv -o disp.csv
  expect_exit 0 "$TCAL" verify -c cal.json s.csv --threshold 180 --csv table.csv
  /usr/bin/python3 - <<'P' || fail "display/verify columns differ from the numpy reference"
import csv
exp = list(csv.DictReader(open("expected.csv")))
for name in ("disp.csv", "table.csv"):
    got = list(csv.DictReader(open(name)))
    assert len(got) == len(exp), (name, len(got))
    for k, (g, e) in enumerate(zip(got, exp)):
        for c in e:
            d = float(g[c]) - float(e[c])
            if c == "display_az_deg": d = (d + 180) % 360 - 180
            assert abs(d) < 2e-6, (name, k + 1, c, g[c], e[c])
P
  # The signs by themselves, as a reader of the table sees them.
  near "$(col disp.csv error_az_deg 1)" 0.12 1e-6
  near "$(col disp.csv error_el_deg 1)" -0.03 1e-6
  near "$(col disp.csv error_az_deg 2)" -0.08 1e-6
  near "$(col disp.csv error_el_deg 2)" 0.05 1e-6
}
case_verify_default_threshold_is_half_the_fov() {
  # Identity calibration, zero attitude: the error is encoder − target.
  ident_cal cal.json
  local h='id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg,target_az_deg,target_el_deg'
  printf '%s\n1,0,0,0,100.1,0,100,0\n2,0,0,0,30,0.7,30,0\n' "$h" > worst07.csv
  printf '%s\n1,0,0,0,100.1,0,100,0\n2,0,0,0,30,0.3,30,0\n' "$h" > worst03.csv
  # Worst 0.7°: between fov/2 = 0.5° and the fov 1°, so it fails by default.
  expect_exit 1 "$TCAL" verify -c cal.json worst07.csv
  grep -q "result: FAIL (every total error ≤ 0.5000°: 1 of 2)" out || { cat out; fail "default threshold 0.5"; }
  expect_exit 0 "$TCAL" verify -c cal.json worst03.csv
  grep -q "result: PASS" out || fail "0.3° passes"
  expect_exit 0 "$TCAL" verify -c cal.json worst07.csv --fov 2
  grep -q "≤ 1.0000°" out || fail "threshold follows --fov"
  expect_exit 1 "$TCAL" verify -c cal.json worst07.csv --fov 1.2
  expect_exit 0 "$TCAL" verify -c cal.json worst07.csv --threshold 0.75
  expect_exit 1 "$TCAL" verify -c cal.json worst03.csv --threshold 0.25 --csv t.csv
  [ "$(col t.csv pass 1)" = 1 ] && [ "$(col t.csv pass 2)" = 0 ] || fail "pass column"
  near "$(col t.csv error_el_deg 2)" 0.3 1e-9
  near "$(col t.csv error_az_deg 1)" 0.1 1e-9
  # Summary of worst07: RMS √((0.1² + 0.7²)/2) = 0.5, max 0.7.
  expect_exit 1 "$TCAL" verify -c cal.json worst07.csv
  grep -q "summary: 2 rows, RMS error 0.5000° (az 0.0707°, el 0.4950°), max 0.7000°, 50.0% inside" out ||
    { cat out; fail "summary line"; }
  # In the field of view is judged on the sky: 0.8° of azimuth at 60° of
  # elevation is 0.4° off the boresight, inside half of a 1° field.
  printf '%s\n1,0,0,0,10.8,60,10,60\n' "$h" > high.csv
  expect_exit 0 "$TCAL" verify -c cal.json high.csv --csv hi.csv
  [ "$(col hi.csv in_fov 1)" = 1 ] || fail "in_fov on the sky"
  near "$(col hi.csv error_az_deg 1)" 0.8 1e-9
}
case_display_target_angles_win_over_positions() {
  # A row with both target groups uses the angles (SPEC section 3); a row
  # without angles uses the positions, checked against CartConvert.
  ident_cal cal.json
  printf 'id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg,target_az_deg,target_el_deg,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,target_lat_deg,target_lon_deg,target_h_m\n' > s.csv
  printf 'a,0,0,0,100.2,0,100,0,43.88,125.35,220,43.83,125.25,200\n' >> s.csv
  printf 'b,0,0,0,240,0,,,43.88,125.35,220,43.83,125.25,200\n' >> s.csv
  expect_exit 0 "$TCAL" display -c cal.json s.csv -o d.csv
  near "$(col d.csv error_az_deg 1)" 0.2 1e-9
  near "$(col d.csv error_el_deg 1)" 0 1e-9
  read -r x y z < <(echo "43.83 125.25 200" | "$CARTCONVERT" -p 9 -l 43.88 125.35 220)
  local az el
  az=$(awk -v x="$x" -v y="$y" 'BEGIN { a = atan2(x, y) * 45 / atan2(1, 1); if (a < 0) a += 360; printf "%.9f", a }')
  el=$(awk -v x="$x" -v y="$y" -v z="$z" 'BEGIN { printf "%.9f", atan2(z, sqrt(x*x + y*y)) * 45 / atan2(1, 1) }')
  near "$(col d.csv error_az_deg 2)" "$(awk -v a="$az" 'BEGIN { printf "%.9f", 240 - a }')" 1e-7
  near "$(col d.csv error_el_deg 2)" "$(awk -v e="$el" 'BEGIN { printf "%.9f", -e }')" 1e-7
  # --refraction-k raises a position target by k θ/2 (θ = range / R): the
  # displayed-minus-true elevation drops by as much; the angle row is unchanged.
  expect_exit 0 "$TCAL" display -c cal.json s.csv -o k.csv --refraction-k 0.13
  local rg lift
  rg=$(awk -v x="$x" -v y="$y" -v z="$z" 'BEGIN { printf "%.6f", sqrt(x*x + y*y + z*z) }')
  lift=$(awk -v r="$rg" 'BEGIN { printf "%.9f", 0.13 * r / 6.38e6 / 2 * 45 / atan2(1, 1) }')
  near "$(awk -v a="$(col d.csv error_el_deg 2)" -v b="$(col k.csv error_el_deg 2)" 'BEGIN { printf "%.9f", a - b }')" "$lift" "$(awk -v l="$lift" 'BEGIN { print 0.01 * l }')"
  near "$(col k.csv error_el_deg 1)" 0 1e-9
  expect_exit 0 "$TCAL" verify -c cal.json s.csv --refraction-k 0.13 --threshold 50 --csv v.csv
  near "$(col v.csv error_el_deg 2)" "$(col k.csv error_el_deg 2)" 1e-9
}

case_latency_is_applied_to_rows_with_rates() {
  # SPEC 5.1: with the rate columns, display/guide/verify use attitude +
  # rate × latency; the same rows with the attitude moved by hand and no
  # rate columns give the same values.
  printf '{"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"time":{"latency_s":0.05}}\n' > lat.json
  printf 'ins_heading_deg,ins_pitch_deg,ins_roll_deg,ins_heading_rate_deg_s,ins_pitch_rate_deg_s,ins_roll_rate_deg_s,encoder_az_deg,encoder_el_deg,target_az_deg,target_el_deg\n10,1,-2,10,-2,4,30,5,40,5\n' > r.csv
  printf 'ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg,target_az_deg,target_el_deg\n10.5,0.9,-1.8,30,5,40,5\n' > m.csv
  for v in display guide; do
    expect_exit 0 "$TCAL" "$v" -c lat.json r.csv -o a.csv
    expect_exit 0 "$TCAL" "$v" -c lat.json m.csv -o b.csv
    for c in display_az_deg display_el_deg command_az_deg command_el_deg; do
      grep -q "$c" a.csv || continue
      [ "$(col a.csv $c 1)" = "$(col b.csv $c 1)" ] || fail "$v $c: latency not applied"
    done
  done
  # Without the latency the display differs by about the 0.5° heading shift.
  ident_cal id.json
  expect_exit 0 "$TCAL" display -c id.json r.csv -o c.csv
  expect_exit 0 "$TCAL" display -c lat.json r.csv -o a.csv
  near "$(col a.csv display_az_deg 1)" "$(awk -v x="$(col c.csv display_az_deg 1)" 'BEGIN { print x + 0.5 }')" 0.02
}

# The report of the bundled campaign: the fine calibration, its residuals and
# its verification (tcal report).
report_example() {
  # shellcheck disable=SC2046
  expect_exit 0 "$TCAL" coarse $(cat "$EXAMPLES/level.args") -o coarse.json
  expect_exit 0 "$TCAL" fine "$EXAMPLES/sightings.csv" --coarse coarse.json -o fine.json --residuals res.csv
  expect_exit 0 "$TCAL" verify -c fine.json "$EXAMPLES/verify.csv" --csv table.csv
  expect_exit 0 "$TCAL" report fine.json --residuals res.csv --sightings "$EXAMPLES/sightings.csv" \
    --verify table.csv -o report.html
}

case_report_of_the_example() {
  report_example
  grep -q '<span class="pass">PASS</span>, 20 of 20 rows pass' report.html || fail "verdict"
  # 12 residuals in 5 plots, 20 verification errors in 2.
  [ "$(grep -c '<circle class="pt"' report.html)" -eq $((12 * 5 + 20 * 2)) ] || fail "point count"
  for t in "ΔA·cos E vs azimuth" "ΔE vs azimuth" "ΔA·cos E vs elevation" "ΔE vs elevation" \
           "residuals in the field of view" "verification errors in the field of view"; do
    grep -qF "$t" report.html || fail "plot '$t'"
  done
  # The angle α as the calibration file gives it, to the 6 decimals shown.
  local alpha
  alpha=$(awk '/"alpha"/ { gsub(/[",]/, "", $2); printf "%.6f", $2; exit }' fine.json)
  grep -qF ">$alpha<" report.html || fail "alpha $alpha not in the report"
  # Self-contained: no script, nothing fetched.
  ! grep -qi '<script\|<link\|src="http\|href="http\|@import' report.html || fail "external reference"
  expect_exit 0 "$TCAL" report fine.json --residuals res.csv -o -
  grep -q '</html>' out || fail "report to standard output"
  grep -qF "give the sightings" out || fail "note without encoder readings"
  expect_exit 0 "$TCAL" report coarse.json -o coarse.html
  grep -q 'coarse calibration' coarse.html || fail "coarse report"
}

case_report_escapes_sighting_ids() {
  # shellcheck disable=SC2016
  awk -F, -v OFS=, 'NR == 2 { $1 = "<script>alert(1)</script>" } { print }' "$EXAMPLES/sightings.csv" > s.csv
  expect_exit 0 "$TCAL" fine s.csv -o fine.json --residuals res.csv
  grep -qF '<script>alert(1)</script>' res.csv || fail "the id reached the residuals"
  expect_exit 0 "$TCAL" report fine.json --residuals res.csv --sightings s.csv -o r.html
  ! grep -qi '<script' r.html || fail "unescaped id"
  grep -qF '&lt;script&gt;alert(1)&lt;/script&gt;' r.html || fail "escaped id"
}

case_report_bad_input() {
  report_example
  echo keep > old.html
  printf '{"format":"tcal-calibration",\n "version":1, "kind":"fine",\n  "T_i_t": [[1,0,0],[0,1,0],[0,0,1]] x}\n' > bad.json
  expect_exit 2 "$TCAL" report bad.json -o old.html
  expect_err "bad.json:3:"
  [ "$(cat old.html)" = keep ] || fail "existing output damaged"
  expect_exit 2 "$TCAL" report bad.json -o new.html
  [ ! -e new.html ] || fail "output left behind"
  cut -d, -f1-6 res.csv > res6.csv
  expect_exit 2 "$TCAL" report fine.json --residuals res6.csv -o new.html
  expect_err "res6.csv:1: missing column 'outlier'"
  sed '3s/,0$/,2/' res.csv > res2.csv
  expect_exit 2 "$TCAL" report fine.json --residuals res2.csv -o new.html
  expect_err "res2.csv:3:"
  sed '4s/,1,1$/,1,x/' table.csv > t2.csv
  expect_exit 2 "$TCAL" report fine.json --verify t2.csv -o new.html
  expect_err "t2.csv:4:"
  expect_exit 2 "$TCAL" report fine.json --residuals res.csv --sightings "$EXAMPLES/verify.csv" -o new.html
  expect_err "verify.csv:2:"
  expect_exit 2 "$TCAL" report fine.json --sightings "$EXAMPLES/sightings.csv" -o new.html
  expect_err "--sightings"
  expect_exit 2 "$TCAL" report missing.json -o new.html
  expect_err "missing.json"
  printf '{"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],\n"fit":{"warnings":[1]}}\n' > w.json
  expect_exit 2 "$TCAL" report w.json -o new.html
  expect_err "w.json:2:8: 'warnings'"
  [ ! -e new.html ] || fail "output left behind"
  expect_exit 1 "$TCAL" report fine.json -o /dev/full
}

# The report renders in a real browser (headless Chromium) with its plots.
case_report_renders_in_chromium() {
  local chromium
  # TCAL_CHROMIUM overrides the browser (empty: none, to check the skip).
  chromium=${TCAL_CHROMIUM-$(command -v chromium || command -v chromium-browser || true)}
  if [ -z "$chromium" ]; then echo "SKIP: chromium is not installed (Debian package chromium)" >&2; exit 77; fi
  /usr/bin/python3 -c 'import numpy, PIL' 2>/dev/null ||
    { echo "SKIP: python3-numpy and python3-pil are needed" >&2; exit 77; }
  report_example
  timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --user-data-dir="$WORK/chromium" \
    --screenshot="$WORK/shot.png" --window-size=1280,4000 "file://$WORK/report.html" 2>chromium.log ||
    { cat chromium.log >&2; fail "chromium"; }
  /usr/bin/python3 "$TESTS/report/check_png.py" shot.png 1000 || fail "the report did not render"
  # The checker sees a blank page as blank.
  echo '<!DOCTYPE html><html><body></body></html>' > blank.html
  timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --user-data-dir="$WORK/chromium" \
    --screenshot="$WORK/blank.png" --window-size=1280,4000 "file://$WORK/blank.html" 2>/dev/null
  ! /usr/bin/python3 "$TESTS/report/check_png.py" blank.png 1000 2>/dev/null || fail "blank page passed"
}

case_fine_latency_and_lever_arm_flags() {
  # Flags of the time and lever-arm blocks: bad values are refused at the
  # flag, a lever arm needs target positions, and the angle-target file has
  # none.
  local ex="$EXAMPLES"
  expect_exit 2 "$TCAL" fine "$ex/sightings.csv" --latency 11 -o cal.json
  expect_err "--latency"
  expect_exit 2 "$TCAL" fine "$ex/sightings.csv" --latency nan -o cal.json
  [ ! -e cal.json ] || fail "a calibration was written"
  printf 'ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg,target_az_deg,target_el_deg\n' > a.csv
  for h in 0 60 120 180 240 300; do
    printf '%s,1,0,%s,0.5,0,0.5\n%s,-1,0,%s,10.5,0,10\n' "$h" "$((360 - h))" "$h" "$((360 - h))" >> a.csv
  done
  expect_exit 2 "$TCAL" fine a.csv --estimate-lever-arm -o cal.json
  expect_err "finite range"
  expect_exit 2 "$TCAL" fine a.csv --estimate-lever-arm --method svd -o cal.json
  expect_err "--method ml"
  [ ! -e cal.json ] || fail "a calibration was written"
  # The example's positions: the arm is estimated and written with its σ.
  expect_exit 0 "$TCAL" fine "$ex/sightings.csv" --estimate-lever-arm -o cal.json
  json_get cal.json "['lever_arm_sigma_m']" > /dev/null || fail "no lever_arm_sigma_m"
}

case_plan_predicts_the_bundled_campaign() {
  expect_exit 0 "$TCAL" plan --config "$EXAMPLES/config.json" --json -o plan.csv
  cp out one.json
  /usr/bin/python3 - <<'P'
import json
d = json.load(open("one.json"))
assert d["parameters"] == ["rot_x", "rot_y", "rot_z", "IE"], d["parameters"]
# bench_plan: 0.0078° predicted, the Monte Carlo of 200 fits agrees within 15 %.
assert 0.005 < d["predicted_pointing_sigma_deg"] < 0.012, d
assert all(s > 0 for s in d["sigma"]) and d["determined"]
assert d["calibration_stops"] == 12 and d["verification_directions"] == 20
P
  [ "$(grep -c ',calibration,' plan.csv)" -eq 12 ] || fail "12 calibration rows"
  [ "$(grep -c ',verification,' plan.csv)" -eq 20 ] || fail "20 verification rows"
  # The stops are those of the simulated campaign: the truth's guidance on
  # the plan lands on the campaign's (noisy) encoder readings.
  expect_exit 0 "$TCAL" guide -c "$EXAMPLES/truth.json" plan.csv -o g.csv
  for r in 1 6 12; do
    near "$(col g.csv command_az_deg "$r")" "$(col "$EXAMPLES/sightings.csv" encoder_az_deg "$r")" 0.1
    near "$(col g.csv command_el_deg "$r")" "$(col "$EXAMPLES/sightings.csv" encoder_el_deg "$r")" 0.05
    near "$(col plan.csv ins_heading_deg "$r")" "$(col "$EXAMPLES/sightings.csv" ins_heading_deg "$r")" 0.1
  done
  # Twice the noise, twice the predicted error.
  sed 's/"heading_deg": 0.02, "pitch_deg": 0.005, "roll_deg": 0.005, "tracking_deg": 0.003,/"heading_deg": 0.04, "pitch_deg": 0.01, "roll_deg": 0.01, "tracking_deg": 0.006,/; s/"encoder_deg": 0.001, "position_m": 1.0/"encoder_deg": 0.002, "position_m": 2.0/' \
    "$EXAMPLES/config.json" > twice.json
  cmp -s twice.json "$EXAMPLES/config.json" && fail "the noise was not doubled"
  expect_exit 0 "$TCAL" plan --config twice.json --json
  /usr/bin/python3 -c 'import json,sys; a=json.load(open("one.json"))["predicted_pointing_sigma_deg"]; b=json.load(open("out"))["predicted_pointing_sigma_deg"]; sys.exit(abs(b/a-2)>1e-6)' || fail "noise x2"
  # Terms the geometry cannot separate are named.
  expect_exit 0 "$TCAL" plan --config "$EXAMPLES/config.json" --terms IE,TF
  grep -q "warning: IE and TF correlated" out || fail "IE/TF degeneracy"
}

case_plan_chooses_stops() {
  expect_exit 0 "$TCAL" plan --config "$EXAMPLES/config.json" --choose 6 --json -o plan.csv --png fig.png
  [ "$(head -c 8 fig.png | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "not a PNG"
  /usr/bin/python3 - <<'P'
import csv, json
d = json.load(open("out"))
a = d["predicted_after_each_stop"]
assert len(a) == 6 and a[0] is None and all(x is not None for x in a[2:]), a
assert all(a[k] <= a[k - 1] for k in range(3, 6)), a
assert a[-1] == d["predicted_pointing_sigma_deg"]
rows = list(csv.DictReader(open("plan.csv")))
cal = [r for r in rows if r["role"] == "calibration"]
assert len(cal) == 72 and sum(r["role"] == "verification" for r in rows) == 20
order = sorted((int(r["order"]), r["id"]) for r in cal if r["order"])
assert [o for o, _ in order] == [1, 2, 3, 4, 5, 6], order
assert [i for _, i in order] == d["chosen"], (order, d["chosen"])
P
  # The plan's own rows as candidates give the same choice.
  cut -d, -f1,2,4- plan.csv > cand.csv
  expect_exit 0 "$TCAL" plan --config "$EXAMPLES/config.json" --choose 6 --candidates cand.csv --json
  /usr/bin/python3 -c 'import json,sys; d=json.load(open("out")); sys.exit(d["candidates"] != 72)' || fail "candidates"
  expect_exit 0 "$TCAL" plan --config "$EXAMPLES/config.json" --choose 3
  grep -q "^    3  c" out || fail "driving order table"
}

case_plan_bad_input() {
  echo keep > plan.csv
  printf '{"seed": 1,\n "sightngs": 3}\n' > typo.json
  expect_exit 2 "$TCAL" plan --config typo.json -o plan.csv
  expect_err "typo.json:2:2: unknown key 'sightngs' (did you mean 'sightings'?)"
  printf '{"seed": 1,\n  ]' > broken.json
  expect_exit 2 "$TCAL" plan --config broken.json -o plan.csv
  expect_err "broken.json:2:3: malformed JSON"
  [ "$(cat plan.csv)" = keep ] || fail "existing output changed"
  expect_exit 2 "$TCAL" plan --config "$EXAMPLES/config.json" --choose 0
  expect_err "--choose"
  expect_exit 2 "$TCAL" plan --config "$EXAMPLES/config.json" --choose 100 -o new.csv --png new.png
  expect_err "--choose: 100 stops from 72 candidates"
  [ ! -e new.csv ] && [ ! -e new.png ] || fail "output left behind"
  expect_exit 2 "$TCAL" plan --config "$EXAMPLES/config.json" --terms auto
  expect_err "--terms: 'auto'"
  expect_exit 2 "$TCAL" plan --config "$EXAMPLES/config.json" --terms XYZ
  expect_err "--terms"
  expect_exit 2 "$TCAL" plan --config "$EXAMPLES/config.json" --png f.png
  expect_err "--png needs --choose"
  printf 'id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,target_az_deg,target_el_deg\na,10,0,0,20,1\nb,100,0,abc,30,2\n' > cand.csv
  expect_exit 2 "$TCAL" plan --config "$EXAMPLES/config.json" --choose 1 --candidates cand.csv -o new.csv
  expect_err "cand.csv:3:"
  expect_err "'abc' is not a number"
  printf 'id,role,ins_heading_deg,ins_pitch_deg,ins_roll_deg,target_az_deg,target_el_deg\na,drive,10,0,0,20,1\n' > role.csv
  expect_exit 2 "$TCAL" plan --config "$EXAMPLES/config.json" --choose 1 --candidates role.csv
  expect_err "role.csv:2:3: role 'drive'"
  [ ! -e new.csv ] || fail "output left behind"
  expect_exit 2 "$TCAL" plan --config missing.json
  expect_err "missing.json"
}

case_simulate_follows_a_plan() {
  # tcal plan --choose 6 → tcal simulate --plan: the six chosen stops, in
  # their order (the first sighting at the order-1 row's heading, within
  # the INS noise), and the plan's verification rows.
  expect_exit 0 "$TCAL" plan --config "$EXAMPLES/config.json" --choose 6 -o plan.csv
  expect_exit 0 "$TCAL" simulate --config "$EXAMPLES/config.json" --plan plan.csv -o sim
  [ "$(grep -c . sim/sightings.csv)" -eq 7 ] || fail "six sightings expected"
  [ "$(grep -c . sim/verify.csv)" -eq "$(grep -c ',verification,' plan.csv | awk '{ print $1 + 1 }')" ] ||
    fail "the plan's verification rows"
  local first
  first=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
    $h["order"] == 1 { print $h["ins_heading_deg"] }' plan.csv)
  near "$(col sim/sightings.csv ins_heading_deg 1)" "$first" 0.2
  expect_exit 0 "$TCAL" fine sim/sightings.csv -o cal.json
  # A plan of other targets is refused at the row and column, nothing written.
  awk -F, -v OFS=, 'NR == 2 { $10 = $10 + 0.01 } { print }' plan.csv > other.csv
  expect_exit 2 "$TCAL" simulate --config "$EXAMPLES/config.json" --plan other.csv -o sim2
  expect_err "other.csv:2:82: no target of the config within 1 m"
  [ ! -e sim2/sightings.csv ] || fail "a campaign was written"
}

# Issue 25: drive logs of 20 s at 100 Hz (attitude 10 deg/s of yaw) and 900
# locked turntable rows, each with one bad line: exactly that line is lost.
drive_logs_issue25() {
  /usr/bin/python3 - "$@" <<'PY'
import sys
def nmea(body):
    x = 0
    for c in body.encode(): x ^= c
    return "$%s*%02X\r\n" % (body, x)
T = []
for i in range(256):
    c = i
    for _ in range(8): c = (c >> 1) ^ 0xEDB88320 if c & 1 else c >> 1
    T.append(c)
def novatel(body):
    c = 0
    for b in body.encode(): c = (c >> 8) ^ T[(c ^ b) & 0xFF]
    return "#%s*%08x\r\n" % (body, c)
def hms(t):
    h, m = int(t // 3600), int(t // 60) % 60
    return "%02d%02d%05.2f" % (h, m, t - 3600 * h - 60 * m)
def iso(t, day="2027-01-01"):
    return "%sT%02d:%02d:%06.3fZ" % (day, int(t // 3600), int(t // 60) % 60, t % 60)
with open("ins.nmea", "w") as f:
    f.write(nmea("GPZDA,000000.00,01,01,2027,00,00"))
    for k in range(2001):
        t = 0.01 * k + (3600 if k == 700 else 0)  # one valid $PASHR 1 h ahead
        f.write(nmea("PASHR,%s,%.2f,T,+0.50,-0.25,+0.00,0.010,0.010,0.050,2,1" % (hms(t), 0.1 * k)))
def inspva(week, sow, az):
    return novatel("INSPVAA,COM1,0,31.0,FINESTEERING,%d,%.3f,02040000,5615,1541;%d,%.9f,43.88,"
                   "125.35,220.0,0,0,0,0.5,-0.25,%.9f,INS_SOLUTION_GOOD" % (week, sow, week, sow, az))
with open("ins.log", "w") as f:  # 2027-01-01T00:00:00 UTC is GPS week 2451, 432018 s
    for k in range(2001):
        f.write(inspva(2452 if k == 700 else 2451, 432018 + 0.01 * k, 0.1 * k))
rows = [(0.5 + 0.02 * j) for j in range(900)]
head = "time_utc,encoder_az_deg,encoder_el_deg,locked,target_az_deg,target_el_deg\n"
def tt(name, order, late=-1, year2300=-1):
    with open(name, "w") as f:
        f.write(head)
        for j in order:
            text = iso(rows[j], "2027-01-02" if j == late else "2027-01-01")  # a day late
            if j == year2300: text = "2300" + text[4:]
            f.write("%s,%.3f,5,1,0,0\n" % (text, j * 0.1))
tt("tt.csv", range(900))
tt("late.csv", range(900), late=300)
tt("rev.csv", reversed(range(900)))
tt("y2300.csv", range(900), year2300=450)
with open("rev.nmea", "w") as f:
    f.write(nmea("GPZDA,000000.00,01,01,2027,00,00"))
    for k in reversed(range(2001)):
        f.write(nmea("PASHR,%s,%.2f,T,+0.50,-0.25,+0.00,0.010,0.010,0.050,2,1" % (hms(0.01 * k), 0.1 * k)))
# The leap second of 2016-12-31 (GPS week 1930: 23:59:60.x is 17.x s): yaw
# 10 deg/s from 10 s of the week, rows every 50 ms from 23:59:56.005 to
# 00:00:02 (labels: second 43 + seconds of week before 18 s).
with open("leap.log", "w") as f:
    for k in range(1501):
        f.write(inspva(1930, 10 + 0.01 * k, 0.1 * k))
with open("leap.csv", "w") as f:
    f.write(head)
    for j in range(120):
        sow = 13.005 + 0.05 * j
        label = ("2016-12-31T23:59:%06.3fZ" % (43 + sow)) if sow < 18 else ("2017-01-01T00:00:%06.3fZ" % (sow - 18))
        f.write("%s,%.3f,5,1,0,0\n" % (label, 10 * (sow - 10)))  # encoder az = expected heading
PY
}

case_sightings_one_bad_line_costs_only_itself() {
  drive_logs_issue25
  expect_exit 0 "$TCAL" sightings --ins ins.nmea --turntable tt.csv -o s.csv
  expect_err "2000 attitude samples"
  expect_err "corrupt lines: 1 time stamp far from its neighbours"
  expect_err "900 locked, 900 written"
  [ "$(grep -c . s.csv)" -eq 901 ] || fail "900 sightings expected"
  # Heading 10 deg/s x (0.5 s + 20 ms x row) = 5 + 2 x the row's encoder azimuth.
  local worst
  worst=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
    { d = $h["ins_heading_deg"] - 5 - 2 * $h["raw_encoder_az_deg"]; if (d < 0) d = -d; if (d > m) m = d }
    END { printf "%.9f", m }' s.csv)
  near "$worst" 0 0.006
  expect_exit 0 "$TCAL" sightings --ins ins.log --turntable tt.csv -o n.csv
  expect_err "(NovAtel OEM ASCII)"
  expect_err "corrupt lines: 1 time stamp far from its neighbours"
  expect_err "900 locked, 900 written"
  expect_exit 0 "$TCAL" sightings --ins ins.nmea --turntable late.csv -o l.csv
  expect_err "900 rows read, 899 locked, 899 written"
  expect_err "corrupt rows: 1 time stamp far from its neighbours (first at 302:1"
  expect_exit 0 "$TCAL" sightings --ins ins.nmea --turntable y2300.csv -o y.csv
  expect_err "899 written"
  expect_err "1 time_utc outside the years 1970..2261"
  expect_err "time span 2027-01-01T00:00:00.500Z to 2027-01-01T00:00:18.480Z"
}

# bench/bench_corrupt_lines.sh cases 6, 6c, 7c in one drive: a GGA 100 km
# off its path and a GGA stamped 0.5 s ahead (10 Hz among 100 Hz $PASHR),
# and a turntable row 1.503 s late among 50 Hz rows: each dropped alone and
# counted in the summary; every row's position is the path's.
case_sightings_position_and_row_out_of_place() {
  /usr/bin/python3 - <<'PY'
def nmea(body):
    x = 0
    for c in body.encode(): x ^= c
    return "$%s*%02X\r\n" % (body, x)
def hms(t):
    h, m = int(t // 3600), int(t // 60) % 60
    return "%02d%02d%05.2f" % (h, m, t - 3600 * h - 60 * m)
def iso(t):
    return "2027-01-01T%02d:%02d:%06.3fZ" % (int(t // 3600), int(t // 60) % 60, t % 60)
def lat(t):  # 43.88 N + 20 m/s north (1 deg = 111 km here: the log's own path)
    return 43.88 + 20.0 * t / 111000.0
def dm(deg):
    d = int(deg)
    return "%02d%09.6f" % (d, (deg - d) * 60)
with open("ins.nmea", "w") as f:
    f.write(nmea("GPZDA,000000.00,01,01,2027,00,00"))
    for k in range(2001):
        t = 0.01 * k
        f.write(nmea("PASHR,%s,45.00,T,+0.50,-0.25,+0.00,0.010,0.010,0.050,2,1" % hms(t)))
        if k % 10: continue
        j = k // 10
        la = lat(t) + (0.9 if j == 50 else 0.0)  # 100 km north
        f.write(nmea("GPGGA,%s,%s,N,12521.000000,E,4,12,0.8,200.000,M,0.0,M,," %
                     (hms(t + (0.5 if j == 120 else 0.0)), dm(la))))
with open("tt.csv", "w") as f:
    f.write("time_utc,encoder_az_deg,encoder_el_deg,locked,target_az_deg,target_el_deg\n")
    for j in range(900):
        t = 0.5 + 0.02 * j
        f.write("%s,1,5,1,0,0\n" % iso(t + (1.503 if j == 300 else 0.0)))
PY
  expect_exit 0 "$TCAL" sightings --ins ins.nmea --turntable tt.csv -o s.csv
  expect_err "corrupt lines: 1 position far from its neighbours, 1 time stamp far from its neighbours"
  expect_err "900 rows read, 899 locked, 899 written"
  expect_err "corrupt rows: 1 time stamp far from its neighbours (first at 302:1"
  grep -q "out-of-order" err && fail "no fix skipped as out of order"
  [ "$(grep -c . s.csv)" -eq 900 ] || fail "899 sightings expected"
  # The path: latitude 43.88 + 20 m/s x t / 111 km; the worst row in metres.
  local worst
  worst=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
    { split($h["time_utc"], a, ":"); t = a[3] + 0
      d = ($h["vehicle_lat_deg"] - 43.88 - 20 * t / 111000) * 111000; if (d < 0) d = -d; if (d > m) m = d }
    END { printf "%.6f", m }' s.csv)
  near "$worst" 0 0.01
}

case_sightings_refuses_logs_out_of_time_order() {
  drive_logs_issue25
  expect_exit 2 "$TCAL" sightings --ins ins.nmea --turntable rev.csv -o r.csv
  expect_err "rev.csv:103:1: the turntable log is not in time order"
  expect_err "from line 3 on"
  head -1 err | grep -q "^tcal: error: rev.csv:103:1:" || fail "the error comes first"
  expect_err "corrupt lines: 1 time stamp far from its neighbours"  # the summary, after the error
  expect_err "turntable log rev.csv: "
  [ ! -e r.csv ] || fail "output left behind"
  expect_exit 2 "$TCAL" sightings --ins rev.nmea --turntable tt.csv -o r.csv
  expect_err "rev.nmea: the INS log is not in time order"
  expect_err "INS log rev.nmea (NMEA 0183)"
  [ ! -e r.csv ] || fail "output left behind"
}

case_sightings_through_a_leap_second() {
  # Rows in 23:59:60.x and after get the attitude of their instant (the
  # encoder azimuth column holds the expected heading).
  drive_logs_issue25
  expect_exit 0 "$TCAL" sightings --ins leap.log --turntable leap.csv -o s.csv
  expect_err "120 written"
  local worst
  worst=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
    { d = $h["ins_heading_deg"] - $h["raw_encoder_az_deg"]; if (d < 0) d = -d; if (d > m) m = d }
    END { printf "%.9f", m }' s.csv)
  near "$worst" 0 1e-5
  grep -q "^2016-12-31T23:59:60.505Z," s.csv || fail "the leap second's rows"
}

# --- issue 25: outputs -------------------------------------------------------

case_fine_refuses_two_outputs_to_one_file() {
  local s="$EXAMPLES/sightings.csv"
  expect_exit 2 "$TCAL" fine "$s" -o x.json --residuals x.json
  expect_err "-o 'x.json' and --residuals 'x.json' are the same file"
  [ ! -e x.json ] || fail "an output was written"
  # The same file by another name: a dangling link (its target is what
  # would be written), a path through "..", an existing file behind a link.
  ln -s new.json link.json
  expect_exit 2 "$TCAL" fine "$s" -o new.json --residuals link.json
  expect_err "-o 'new.json' and --residuals 'link.json' are the same file"
  mkdir d
  expect_exit 2 "$TCAL" fine "$s" -o d/../y.json --residuals y.json
  expect_err "are the same file"
  echo old > old.csv && ln -s old.csv old_link.csv
  expect_exit 2 "$TCAL" fine "$s" -o old_link.csv --residuals "$PWD/old.csv"
  [ "$(cat old.csv)" = old ] || fail "the existing file changed"
  # Standard output for at most one output, -o's default included.
  expect_exit 2 "$TCAL" fine "$s" -o - --residuals -
  expect_err "-o '-' and --residuals '-' both write to standard output"
  expect_exit 2 "$TCAL" fine "$s" --residuals -
  expect_err "both write to standard output"
  expect_exit 2 "$TCAL" fine "$s" --residuals /dev/stdout
  expect_err "both write to standard output"
  # Distinct files, and /dev/null twice, are fine.
  expect_exit 0 "$TCAL" fine "$s" -o /dev/null --residuals /dev/null
  expect_exit 0 "$TCAL" fine "$s" -o cal.json --residuals res.csv
  [ -s cal.json ] && [ -s res.csv ] || fail "outputs missing"
  # The residuals alone on standard output: the report goes to stderr.
  expect_exit 0 "$TCAL" fine "$s" -o cal2.json --residuals -
  cmp out res.csv || fail "standard output is not the residuals CSV alone"
  grep -q "fine calibration" err || fail "the report belongs on standard error"
}

case_verify_csv_on_stdout_comes_alone() {
  expect_exit 0 "$TCAL" verify -c "$EXAMPLES/truth.json" "$EXAMPLES/verify.csv" --csv -
  head -1 out | grep -q '^id,ins_heading_deg,' || fail "stdout starts with the CSV header"
  [ "$(grep -c . out)" -eq "$(grep -c . "$EXAMPLES/verify.csv")" ] || fail "CSV rows only"
  awk -F, 'NF != 13 { exit 1 }' out || fail "a line of stdout is not a CSV row"
  grep -q "^summary: 20 rows" err || fail "the table belongs on standard error"
  # With the CSV in a file the table stays on standard output.
  expect_exit 0 "$TCAL" verify -c "$EXAMPLES/truth.json" "$EXAMPLES/verify.csv" --csv t.csv
  grep -q "^summary: 20 rows" out || fail "the table on standard output"
}

case_plan_refuses_two_outputs_to_one_file() {
  local cfg="$EXAMPLES/config.json"
  expect_exit 2 "$TCAL" plan --config "$cfg" --choose 3 -o x.csv --png x.csv
  expect_err "-o 'x.csv' and --png 'x.csv' are the same file"
  [ ! -e x.csv ] || fail "an output was written"
  echo keep > old.csv && ln -s old.csv link.csv
  expect_exit 2 "$TCAL" plan --config "$cfg" --choose 3 -o old.csv --png link.csv
  expect_err "-o 'old.csv' and --png 'link.csv' are the same file"
  [ "$(cat old.csv)" = keep ] || fail "the existing file changed"
  # Standard output for at most one of them.
  expect_exit 2 "$TCAL" plan --config "$cfg" --choose 3 -o - --png -
  expect_err "-o '-' and --png '-' both write to standard output"
  [ ! -s out ] || fail "something was written to standard output"
  expect_exit 2 "$TCAL" plan --config "$cfg" --choose 3 -o - --png /dev/stdout
  expect_err "both write to standard output"
  # --json prints on standard output too.
  expect_exit 2 "$TCAL" plan --config "$cfg" -o - --json
  expect_err "-o '-' and --json '-' both write to standard output"
  expect_exit 0 "$TCAL" plan --config "$cfg" -o p.csv --json
  /usr/bin/python3 -c "import json; json.load(open('out'))" || fail "--json with -o FILE: stdout is not the JSON alone"
}

case_plan_data_on_stdout_comes_alone() {
  local cfg="$EXAMPLES/config.json"
  expect_exit 0 "$TCAL" plan --config "$cfg" -o -
  head -1 out | grep -q '^id,role,ins_heading_deg,' || fail "stdout starts with the plan's header"
  [ "$(grep -c . out)" -eq 33 ] || fail "the header and 32 plan rows only"
  awk -F, 'NR == 1 { n = NF } NF != n { exit 1 }' out || fail "a line of stdout is not a CSV row"
  grep -q "^plan: 12 calibration stops" err || fail "the summary belongs on standard error"
  expect_exit 0 "$TCAL" plan --config "$cfg" --choose 3 -o -
  head -1 out | grep -q '^id,role,order,' || fail "stdout starts with the plan's header"
  awk -F, 'NR == 1 { n = NF } NF != n { exit 1 }' out || fail "a line of stdout is not a CSV row"
  grep -q "^    3  c" err || fail "the driving order belongs on standard error"
  # The figure on standard output comes alone too.
  expect_exit 0 "$TCAL" plan --config "$cfg" --choose 3 -o p.csv --png -
  [ "$(head -c 8 out | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "stdout is not the PNG"
  grep -q "^plan: 3 calibration stops" err || fail "the summary belongs on standard error"
  # With the data in files the summary stays on standard output.
  expect_exit 0 "$TCAL" plan --config "$cfg" -o p.csv
  grep -q "^plan: 12 calibration stops" out || fail "the summary on standard output"
}

case_study_csv_on_stdout_comes_alone() {
  expect_exit 0 "$TCAL" study --config "$EXAMPLES/config.json" -n 2 -j 1 -o -
  head -1 out | grep -qx 'campaign,seed,method,status,rms_deg,max_deg,ratio_to_truth,excluded' ||
    fail "stdout starts with the CSV header"
  [ "$(grep -c . out)" -eq 13 ] || fail "the header and 2 x 6 rows only"
  awk -F, 'NF != 8 { exit 1 }' out || fail "a line of stdout is not a CSV row"
  grep -q "^2 campaigns (" err && grep -q "^method " err || fail "the table belongs on standard error"
  # With the CSV in a file the table stays on standard output.
  expect_exit 0 "$TCAL" study --config "$EXAMPLES/config.json" -n 2 -j 1 -o s.csv
  grep -q "^2 campaigns (" out || fail "the table on standard output"
}

# A big sightings file: enough output to outlast the pipe's buffer.
big_sightings() {
  head -1 "$EXAMPLES/verify.csv" > "$1"
  for _ in $(seq 300); do tail -n +2 "$EXAMPLES/verify.csv"; done >> "$1"
}

case_display_and_verify_into_a_closed_pipe_exit_1() {
  big_sightings big.csv
  # SIGPIPE at its default (the harness may have it ignored, which would
  # hide the death this case is about).
  set +e
  env --default-signal=PIPE "$TCAL" display -c "$EXAMPLES/truth.json" big.csv 2>err | head -1 >/dev/null
  local rc=${PIPESTATUS[0]}
  set -e
  [ "$rc" -eq 1 ] || fail "display into a closed pipe: exit $rc, expected 1"
  expect_err "tcal: failure: write to standard output failed"
  set +e
  env --default-signal=PIPE "$TCAL" verify -c "$EXAMPLES/truth.json" big.csv 2>err | head -1 >/dev/null
  rc=${PIPESTATUS[0]}
  set -e
  [ "$rc" -eq 1 ] || fail "verify into a closed pipe: exit $rc, expected 1"
  expect_err "tcal: failure: write to standard output failed"
}

case_display_error_says_what_was_streamed() {
  head -3 "$EXAMPLES/verify.csv" > bad.csv
  tail -n 1 "$EXAMPLES/verify.csv" | awk -F, -v OFS=, '{ $6 = 95; print }' >> bad.csv
  expect_exit 2 "$TCAL" display -c "$EXAMPLES/truth.json" bad.csv
  [ "$(grep -c . out)" -eq 3 ] || fail "the header and two rows streamed"
  expect_err "bad.csv:4:"
  expect_err "(standard output streams: the header and 2 rows before this one were written)"
  # To a file nothing is written, and nothing needs saying.
  expect_exit 2 "$TCAL" display -c "$EXAMPLES/truth.json" bad.csv -o d.csv
  [ ! -e d.csv ] || fail "output left behind"
  if grep -q "streams" err; then fail "a file output does not stream"; fi
  # A first row refused: only the header went out.
  { head -1 bad.csv; tail -n 1 bad.csv; } > first.csv
  expect_exit 2 "$TCAL" display -c "$EXAMPLES/truth.json" first.csv
  expect_err "first.csv:2:"
  expect_err "(standard output streams: only the header was written)"
}

no_nan_or_inf() {
  if grep -Eiow -- '-?(nan|inf)' "$1" | head -3 | grep -q .; then fail "nan or inf in $1"; fi
}

case_report_refuses_numbers_beyond_any_tcal_writes() {
  report_example
  no_nan_or_inf report.html
  # 1e308 where the sightings place the residuals: refused at its cell.
  awk -F, -v OFS=, 'NR == 3 { $5 = "1e308" } { print }' "$EXAMPLES/sightings.csv" > s.csv
  expect_exit 2 "$TCAL" report fine.json --residuals res.csv --sightings s.csv -o r2.html
  expect_err "s.csv:3:32: column 'encoder_az_deg': 1e+308 is outside [-360, 720]"
  [ ! -e r2.html ] || fail "a report was written"
  # The extremes of the ranges make a page of finite numbers.
  awk -F, -v OFS=, 'NR == 2 { $3 = 180; $4 = -180; $5 = 180; $6 = 1e12 } { print }' res.csv > res2.csv
  awk -F, -v OFS=, 'NR == 2 { $9 = -180; $10 = 180; $11 = 180 } { print }' table.csv > table2.csv
  expect_exit 0 "$TCAL" report fine.json --residuals res2.csv --sightings "$EXAMPLES/sightings.csv" \
    --verify table2.csv -o edge.html
  no_nan_or_inf edge.html
}

case_guide_commands_below_the_nadir_are_refused() {
  # An elevation index of +0.02° puts a target at -89.99° in t at an encoder
  # elevation of -90.01°, which display (and the encoder) cannot take: guide
  # refuses the row, and what it does write display reads back.
  echo '{"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"mount":{"IE_deg":0.02}}' > ie.json
  printf 'id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,target_az_deg,target_el_deg\n1,0,0,0,10,-89.97\n2,0,0,0,10,-89.99\n' > t.csv
  expect_exit 2 "$TCAL" guide -c ie.json t.csv -o cmd.csv
  expect_err "t.csv:3: the command elevation -90.010000° is outside [-90, 90]"
  [ ! -e cmd.csv ] || fail "output left behind"
  head -2 t.csv > t1.csv
  expect_exit 0 "$TCAL" guide -c ie.json t1.csv -o cmd.csv
  sed '1s/command_az_deg,command_el_deg/encoder_az_deg,encoder_el_deg/' cmd.csv > enc.csv
  expect_exit 0 "$TCAL" display -c ie.json enc.csv -o disp.csv
  near "$(col disp.csv error_deg 1)" 0 1e-8
}

case_simulate_refuses_a_bad_plan() {
  # A hand-edited plan is held to the sightings reader's ranges (fine reads
  # the campaign), and its order column to the stop numbers 1, 2, ...
  expect_exit 0 "$TCAL" plan --config "$EXAMPLES/config.json" --choose 6 -o plan.csv
  bad_plan() {  # bad_plan AWK MESSAGE
    awk -F, -v OFS=, "$1" plan.csv > p.csv
    expect_exit 2 "$TCAL" simulate --config "$EXAMPLES/config.json" --plan p.csv -o sim
    expect_err "$2"
    [ "$(wc -c < err)" -lt 200 ] || fail "an overlong message: $(cut -c1-80 err)"
    [ ! -e sim ] || fail "a campaign was written"
  }
  bad_plan 'NR == 2 { $5 = 95 } { print }' "p.csv:2:28: column 'ins_pitch_deg': 95.000000 is outside [-90, 90]"
  bad_plan 'NR == 2 { $4 = "1e300" } { print }' "p.csv:2:17: column 'ins_heading_deg': 1e+300 is outside [-360, 720]"
  bad_plan 'NR == 2 { $12 = "1e300" } { print }' "p.csv:2:109: column 'target_h_m': 1e+300 is outside [-12000, 1e+07]"
  bad_plan '$3 == 2 { $3 = -2.5 } { print }' "column 'order': expected a stop number (1, 2, ...), got '-2.5'"
  bad_plan '$3 == 2 { $3 = 1 } { print }' "column 'order': stop 1 is already taken"
}

case_unknown_verbs_and_empty_values_are_named() {
  expect_exit 2 "$TCAL" calibrate
  expect_err "tcal: error: unknown verb 'calibrate'"
  expect_err "coarse, fine, guide, display, target, verify, simulate, study, sightings, report, plan"
  expect_exit 2 "$TCAL" fien x.csv
  expect_err "did you mean 'fine'?"
  expect_exit 2 "$TCAL"
  expect_err "a verb is required (coarse, fine,"
  # An empty value names its flag (or argument), not an empty file name.
  expect_exit 2 "$TCAL" display -c '' "$EXAMPLES/verify.csv"
  expect_err "tcal: error: --calibration: an empty value"
  expect_exit 2 "$TCAL" fine ''
  expect_err "tcal: error: SIGHTINGS.csv: an empty value"
  expect_exit 2 "$TCAL" fine "$EXAMPLES/sightings.csv" --residuals ''
  expect_err "tcal: error: --residuals: an empty value"
}

case_fine_term_prior() {
  # --term-prior fits a term with a Gaussian prior (issue 24): the file says
  # its σ and whether the prior or the data determined it; bad values name
  # the flag.
  expect_exit 0 "$TCAL" fine "$EXAMPLES/sightings.csv" --terms IE,NPAE --term-prior NPAE=0.0001 -o p.json
  /usr/bin/python3 -c "
import json
j = json.load(open('p.json'))
p = j['fit']['term_priors']['NPAE']
assert p == {'sigma_deg': 0.0001, 'determined_by': 'prior'}, p
assert abs(j['mount']['NPAE_deg']) < 5e-4, j['mount']
assert 'IE' not in j['fit']['term_priors'], j['fit']['term_priors']" || fail "term prior in the file"
  expect_exit 2 "$TCAL" fine "$EXAMPLES/sightings.csv" --term-prior NPAE=0
  expect_err "--term-prior: the prior sigma of NPAE must be a number of degrees in [1e-09, 90] or none, got '0'"
  expect_exit 2 "$TCAL" fine "$EXAMPLES/sightings.csv" --term-prior XX=1
  expect_err "--term-prior: expected TERM=DEG or TERM=none"
  expect_exit 2 "$TCAL" fine "$EXAMPLES/sightings.csv" --terms IE --term-prior CA=0.1
  expect_err "--term-prior: CA is not fitted (terms listed without it)"
}

case_fine_positions_apart() {
  # Near targets surveyed to 2 cm, the fit told the default profile's 1 m:
  # the file gives the positions their own factor and says why; the
  # summary and a warning say it too (issue 24). Told the right figure,
  # they stay with the line of sight, and the file says why.
  /usr/bin/python3 - "$EXAMPLES/config.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c.update(sightings=60, vehicle_move_m=30,
         targets=[{"az_deg": 20, "range_m": 300, "dh_m": 5}, {"az_deg": 110, "range_m": 700, "dh_m": -8},
                  {"az_deg": 200, "range_m": 1200, "dh_m": 15}, {"az_deg": 290, "range_m": 2000, "dh_m": -20}])
c.setdefault("noise", {})["position_m"] = 0.02
json.dump(c, open("near.json", "w"))
PY
  expect_exit 0 "$TCAL" simulate --config near.json -o near
  expect_exit 0 "$TCAL" fine near/sightings.csv -o p.json
  # With -o the report is on standard output.
  grep -qF "target positions " out || fail "summary lacks the positions' line"
  grep -qF "warning: the target positions' error is estimated at" out || fail "no warning"
  /usr/bin/python3 -c "
import json
j = json.load(open('p.json'))
ne = j['noise_estimation']
assert ne['method'].endswith(', positions apart'), ne['method']
assert ne['positions']['apart'] is True and ne['positions']['likelihood_ratio'] > 10.83, ne
assert ne['positions']['note'].startswith('apart from the rest of the line of sight'), ne
f = ne['variance_factors']['positions']
assert 0.005 < j['noise_model']['position_m'] < 0.08, j['noise_model']
assert abs(j['noise_model']['position_m'] - f ** 0.5) < 1e-9, (j['noise_model'], f)
assert ne['redundancy']['positions'] > 5, ne['redundancy']" || fail "positions apart in the file"
  expect_exit 0 "$TCAL" fine near/sightings.csv --sigma-position 0.02 -o q.json
  /usr/bin/python3 -c "
import json
ne = json.load(open('q.json'))['noise_estimation']
assert ne['positions']['apart'] is False, ne
assert 'positions' not in ne['variance_factors'], ne
assert ne['positions']['note'].startswith(('kept with', 'not told apart')), ne" || fail "positions kept in the file"
}

case_fine_review_skips_tracks() {
  # Leave-one-out is not honest on a track (neighbours share their errors):
  # on 3000 sightings of a drive the review must not run, and the default
  # must not fit the look-alike terms at ±1° (issue 24, review finding).
  expect_exit 0 "$TCAL" simulate --config "$EXAMPLES/config.json" -o trk --logs nmea
  expect_exit 0 "$TCAL" sightings --ins trk/drive_ins.nmea --turntable trk/drive_turntable.csv -o track.csv
  head -3001 track.csv > t3k.csv
  expect_exit 0 "$TCAL" fine t3k.csv -o t.json
  /usr/bin/python3 -c "
import json
f = json.load(open('t.json'))['fit']
assert 'model_review' not in f, f['term_selection']
assert any(l.startswith('review: not by leave-one-out') for l in f['term_selection']), f['term_selection']
assert not set(f['terms_fitted']) & {'CA', 'NPAE', 'TF'}, f['terms_fitted']" || fail "review on a track"
}

case_sightings_streamed_error_says_how_many_rows() {
  # To standard output sightings stream: an error after rows were written
  # must say how many the reader has (issue 25), and to a file nothing.
  expect_exit 0 "$TCAL" simulate --config "$EXAMPLES/config.json" -o c --logs nmea
  t=c/drive_turntable.csv
  (head -1 "$t"; sed -n 3000,6001p "$t"; sed -n 2,2999p "$t") > rev.csv
  expect_exit 2 "$TCAL" sightings --ins c/drive_ins.nmea --turntable rev.csv
  rows=$(($(wc -l < out) - 1))
  [ "$rows" -gt 0 ] || fail "no rows streamed before the error"
  expect_err "the turntable log is not in time order"
  expect_err "(standard output streams: the header and $rows rows before this one were written)"
  expect_exit 2 "$TCAL" sightings --ins c/drive_ins.nmea --turntable rev.csv -o s.csv
  [ ! -e s.csv ] || fail "a partial output file"
  if grep -qF "standard output streams" err; then fail "the streamed note for a file"; fi
}


# tcal check / compare (issue 29, docs/in-service.md).
check_campaign() { # check_campaign DIR ALPHA_DEG SEED: a simulated campaign of 30 + 6 sightings
  printf '{"truth": {"alpha_deg": %s}, "sightings": 30, "verification": 6}\n' "$2" > "cfg_$1.json"
  expect_exit 0 "$TCAL" simulate --config "cfg_$1.json" -o "$1" --seed "$3"
}

case_check_holds_and_recalibrate() {
  check_campaign a -1.088 5
  expect_exit 0 "$TCAL" fine a/sightings.csv -o cal.json
  expect_exit 0 "$TCAL" check -c cal.json a/verify.csv
  grep -q "verdict: HOLDS (exit 0)" out || { cat out; fail "holds"; }
  grep -q "on 12 dof" out || { cat out; fail "dof = 2 × 6 sightings"; }
  expect_exit 0 "$TCAL" check -c cal.json a/verify.csv --json -o res.json
  cmp -s out res.json || fail "--json and -o write the same JSON"
  /usr/bin/python3 - <<'P'
import json
d = json.load(open("res.json"))
assert d["verdict"] == "holds" and d["exit_status"] == 0, d
t = d["test"]
assert t["dof"] == 12 and t["level"] == 0.05 and t["p_value"] >= 0.05, t
assert t["statistic"] in ("F", "chi2") and t["chi2"] >= 0, t
assert [p["name"] for p in d["correction"]] == ["rot_x", "rot_y", "rot_z", "IE"], d["correction"]
assert len(d["residuals"]) == 6 and d["pointing"]["domain"]["from_calibration"], d
P
  # The turntable turned by 0.3° about its azimuth axis since: recalibrate.
  check_campaign b -0.788 6
  expect_exit 3 "$TCAL" check -c cal.json b/verify.csv -o moved.json
  grep -q "verdict: RECALIBRATE (exit 3)" out || { cat out; fail "recalibrate"; }
  /usr/bin/python3 - <<'P'
import json
d = json.load(open("moved.json"))
assert d["verdict"] == "recalibrate" and d["exit_status"] == 3, d["verdict"]
m = d["moved_most"]
assert m["name"] == "rot_z", m
# α is the heading offset: the turntable's azimuth axis, −rot_z for a small tilt.
assert abs(abs(m["step"]) - 0.3) < 3 * m["step_sigma"], m
assert d["pointing"]["shift_max_deg"] > 0.1, d["pointing"]
P
}

case_check_bad_input() {
  check_campaign a -1.088 5
  expect_exit 0 "$TCAL" fine a/sightings.csv -o cal.json
  expect_exit 2 "$TCAL" check a/verify.csv
  expect_err "--calibration"
  head -3 a/verify.csv > two.csv
  expect_exit 2 "$TCAL" check -c cal.json two.csv -o res.json
  expect_err "two.csv: 2 sightings; check needs at least 3"
  [ ! -e res.json ] || fail "nothing written on bad input"
  # A covariance that is not square: the file, line and column of the key.
  /usr/bin/python3 - <<'P'
import json
c = json.load(open("cal.json"))
c["covariance"]["matrix"] = c["covariance"]["matrix"][:2]
open("bad.json", "w").write(json.dumps(c, indent=1))
P
  expect_exit 2 "$TCAL" check -c bad.json a/verify.csv -o res.json
  grep -Eq "^tcal: error: bad.json:[0-9]+:[0-9]+: 'covariance.matrix' must be 3×3" err || { cat err; fail "file:line:col"; }
  [ ! -e res.json ] || fail "nothing written on bad input"
  expect_exit 2 "$TCAL" check -c cal.json a/verify.csv --json -o -
  expect_exit 2 "$TCAL" check -c nosuch.json a/verify.csv
  expect_err "nosuch.json"
  printf 'id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg\n1,0,0,0,1,1\n' > noenc.csv
  expect_exit 2 "$TCAL" check -c cal.json noenc.csv
}

case_compare_calibrations() {
  check_campaign a -1.088 5
  expect_exit 0 "$TCAL" fine a/sightings.csv -o cal.json
  expect_exit 0 "$TCAL" compare cal.json cal.json --json
  /usr/bin/python3 - <<'P'
import json
d = json.load(open("out"))
assert d["test"]["chi2"] == 0 and d["test"]["dof"] == 3 and d["verdict"] == "consistent", d["test"]
assert all(p["diff"] == 0 and p["z"] == 0 and p["sigma"] > 0 for p in d["parameters"]), d["parameters"]
assert d["pointing"]["max_deg"] == 0, d["pointing"]
P
  # Against its truth (no covariance): the σ are the calibration's alone.
  expect_exit 0 "$TCAL" compare cal.json a/truth.json -o cmp.json
  grep -q "verdict: CONSISTENT (exit 0)" out || { cat out; fail "consistent with its truth"; }
  /usr/bin/python3 - <<'P'
import json, math
d = json.load(open("cmp.json")); c = json.load(open("cal.json"))
for p in d["parameters"]:
    s = c["parameters"]["T_i_t"][p["name"]]["sigma"]
    assert abs(p["sigma"] - s) < 1e-12 and abs(p["z"] - p["diff"] / s) < 1e-12, (p, s)
P
  # A calibration of the turntable turned by 0.3°: different (exit 3), and
  # the pointing differs by about the turn.
  check_campaign b -0.788 6
  expect_exit 0 "$TCAL" fine b/sightings.csv -o moved.json
  expect_exit 3 "$TCAL" compare cal.json moved.json --json
  /usr/bin/python3 - <<'P'
import json
d = json.load(open("out"))
assert d["verdict"] == "different" and d["test"]["p_value"] < 0.05, d["test"]
assert 0.2 < d["pointing"]["max_deg"] < 0.4, d["pointing"]
P
  expect_exit 2 "$TCAL" compare cal.json
  expect_exit 2 "$TCAL" compare cal.json nosuch.json
  expect_err "nosuch.json"
}

monitor_campaign() { # monitor_campaign DIR ALPHA_DEG SEED N: 30 calibration sightings, N verification
  printf '{"truth": {"alpha_deg": %s}, "sightings": 30, "verification": %s}\n' "$2" "$4" > "cfg_$1.json"
  expect_exit 0 "$TCAL" simulate --config "cfg_$1.json" -o "$1" --seed "$3"
}

case_monitor_stream_and_step() {
  monitor_campaign a -1.088 5 600
  expect_exit 0 "$TCAL" fine a/sightings.csv -o cal.json
  expect_exit 0 "$TCAL" monitor -c cal.json a/verify.csv --every 200 -o sum.json
  cp out file.out
  /usr/bin/python3 - <<'P'
import json
lines = [json.loads(l) for l in open("file.out")]
assert [l["event"] for l in lines] == ["estimate"] * 3 + ["summary"], [l["event"] for l in lines]
assert [l["index"] for l in lines[:3]] == [200, 400, 600], lines[:3]
assert [l["window"] for l in lines[:3]] == [200, 400, 600], "the window grows to 600"
s = lines[-1]
assert s["alarms"] == 0 and s["exit_status"] == 0 and s["sightings"] == 600, s
assert s["detector"]["arl0"] == 1e7 and s["detector"]["k"] == 1.0 and s["detector"]["threshold"] > 10, s
assert [p["name"] for p in s["estimate"]["correction"]] == ["rot_x", "rot_y", "rot_z", "IE"], s
assert json.load(open("sum.json")) == s, "-o holds the summary line"
P
  # From a pipe, '-' or no file: the same lines.
  cat a/verify.csv | "$TCAL" monitor -c cal.json --every 200 > pipe.out || fail "monitor from a pipe"
  cmp -s file.out pipe.out || fail "a pipe gives what the file gives"
  cat a/verify.csv | "$TCAL" monitor -c cal.json - --every 200 > dash.out || fail "monitor -"
  cmp -s file.out dash.out || fail "'-' gives what the file gives"
  # Rows are read as they arrive: the first rows' events come out while the
  # writer still holds the pipe open.
  mkfifo fifo
  : > live.out
  "$TCAL" monitor -c cal.json --residuals > live.out < fifo &
  local pid=$!
  exec 3> fifo
  head -4 a/verify.csv >&3
  local n=0
  while [ "$(wc -l < live.out)" -lt 3 ] && [ $n -lt 100 ]; do sleep 0.1; n=$((n + 1)); done
  [ "$(wc -l < live.out)" -eq 3 ] || { exec 3>&-; wait $pid; fail "events not flushed as rows arrive"; }
  exec 3>&-
  wait $pid || fail "monitor on a FIFO"
  /usr/bin/python3 - <<'P'
import json
lines = [json.loads(l) for l in open("live.out")]
assert [l["event"] for l in lines] == ["sighting"] * 3 + ["summary"], lines
assert all(l["normalized2"] >= 0 and l["statistic"] >= 0 for l in lines[:3]), lines
P
  # The turntable turned by 0.3° about its azimuth axis after 600 sightings:
  # one alarm within 10 sightings, and the window of the 200 after it names
  # rot_z with the step.
  monitor_campaign b -0.788 6 200
  { cat a/verify.csv; tail -n +2 b/verify.csv; } > step.csv
  expect_exit 3 "$TCAL" monitor -c cal.json step.csv --window 200
  /usr/bin/python3 - <<'P'
import json
lines = [json.loads(l) for l in open("out")]
alarms = [l for l in lines if l["event"] == "alarm"]
assert len(alarms) == 1 and 600 < alarms[0]["index"] <= 610, alarms
assert alarms[0]["statistic"] > alarms[0]["threshold"], alarms[0]
s = lines[-1]
assert s["event"] == "summary" and s["exit_status"] == 3 and s["first_alarm"]["index"] == alarms[0]["index"], s
m = s["estimate"]["moved_most"]
assert s["estimate"]["window"] == 200 and m["name"] == "rot_z", s["estimate"]
assert abs(abs(m["step"]) - 0.3) < 3 * m["step_sigma"], m
P
}

case_monitor_bad_input() {
  monitor_campaign a -1.088 5 50
  expect_exit 0 "$TCAL" fine a/sightings.csv -o cal.json
  # A bad cell in row 20: file:line:col, no summary, nothing written.
  /usr/bin/python3 - <<'P'
rows = open("a/verify.csv").read().splitlines()
head = rows[0].split(",")
c = head.index("encoder_el_deg")
cells = rows[20].split(","); cells[c] = "x"; rows[20] = ",".join(cells)
open("bad.csv", "w").write("\n".join(rows) + "\n")
P
  expect_exit 2 "$TCAL" monitor -c cal.json bad.csv -o sum.json
  grep -Eq "^tcal: error: bad.csv:21:[0-9]+:" err || { cat err; fail "file:line:col"; }
  ! grep -q '"summary"' out || fail "no summary on bad input"
  [ ! -e sum.json ] || fail "nothing written on bad input"
  cat bad.csv | "$TCAL" monitor -c cal.json > /dev/null 2> err && fail "bad row on a pipe"
  grep -Eq "^tcal: error: <stdin>:21:[0-9]+:" err || { cat err; fail "<stdin>:line:col"; }
  expect_exit 2 "$TCAL" monitor a/verify.csv
  expect_err "--calibration"
  expect_exit 2 "$TCAL" monitor -c cal.json a/verify.csv --window 2
  expect_err "--window"
  expect_exit 2 "$TCAL" monitor -c cal.json a/verify.csv --arl 1
  expect_err "--arl"
  expect_exit 2 "$TCAL" monitor -c cal.json a/verify.csv -o -
  expect_exit 2 "$TCAL" monitor -c nosuch.json a/verify.csv
  expect_err "nosuch.json"
  head -1 a/verify.csv > empty.csv
  expect_exit 2 "$TCAL" monitor -c cal.json empty.csv
  expect_err "empty.csv"
}

case_report_in_service() {
  monitor_campaign a -1.088 5 300
  monitor_campaign b -0.788 6 100
  expect_exit 0 "$TCAL" fine a/sightings.csv -o cal.json
  { cat a/verify.csv; tail -n +2 b/verify.csv; } > step.csv
  set +e; "$TCAL" monitor -c cal.json step.csv --residuals --window 100 > mon.jsonl; local rc=$?; set -e
  [ "$rc" -eq 3 ] || fail "monitor exit $rc, expected 3"
  expect_exit 0 "$TCAL" report cal.json --in-service mon.jsonl -o mon.html
  grep -q '<h2 id="in-service">In service</h2>' mon.html || fail "in-service section"
  grep -q '1 ALARM(S)</span> over 400 sightings' mon.html || fail "monitor verdict"
  grep -q 'moved most: rot_z' mon.html || fail "moved parameter"
  grep -q '<line class="threshold"' mon.html || fail "threshold line"
  grep -q 'the monitor raised an alarm' mon.html || fail "warning"
  # A check of 6 sightings of the turned system (as case_check_holds_and_recalibrate).
  check_campaign c -0.788 6
  set +e; "$TCAL" check -c cal.json c/verify.csv --json > chk.json; set -e
  expect_exit 0 "$TCAL" report cal.json --in-service chk.json -o chk.html
  grep -q 'RECALIBRATE' chk.html || fail "check verdict"
  grep -q 'check: squared normalised residual per sighting' chk.html || fail "check plot"
  printf '{"event":"sighting"}\njunk\n' > bad.jsonl
  expect_exit 2 "$TCAL" report cal.json --in-service bad.jsonl -o bad.html
  expect_err "bad.jsonl:2:1:"
  [ ! -e bad.html ] || fail "nothing written on bad input"
}

"case_$case_name"
echo "ok: $case_name"
