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
  [ -f "$mmt" ] || { echo "skipped: $mmt absent (../shared/external)"; return 0; }
  expect_exit 0 "$TCAL" fine --format tpoint "$mmt" --terms IE,CA,NPAE,TF --no-robust -o mmt.json
  /usr/bin/python3 - <<'PY' || fail "TPOINT's IE and TF not reproduced"
import json
j = json.load(open('mmt.json'))
m = j['parameters']['mount']
assert abs(m['IE']['value'] * 3600 + 51.8567) < 0.05, m['IE']
assert abs(m['TF']['value'] * 3600 + 46.4529) < 0.05, m['TF']
assert abs(j['tpoint_equivalent']['AN_deg'] * 3600 - 3.3511) < 0.05, j['tpoint_equivalent']
PY
  printf 'caption\nparams\n1 2 3\n' > bad.dat
  expect_exit 2 "$TCAL" fine --format tpoint bad.dat -o x.json
  expect_err "bad.dat:3:1:"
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
  expect_exit 0 "$TCAL" verify -c cal.json s.csv --threshold 200 --csv table.csv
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

"case_$case_name"
echo "ok: $case_name"
