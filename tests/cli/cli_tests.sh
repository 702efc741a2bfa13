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
  for v in coarse fine guide display target verify simulate study; do expect_exit 0 "$TCAL" "$v" --help; done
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
  ls | grep -q tmp && fail "temporary file left behind"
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
  expect_err "'sightings' must be a number"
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
    echo "skipped the astropy comparison: /usr/bin/python3 with astropy is absent"; return 0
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

"case_$case_name"
echo "ok: $case_name"
