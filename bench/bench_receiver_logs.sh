#!/usr/bin/env bash
# `tcal sightings` on one simulated drive written as different receivers
# write NMEA (issue 26): the rows written and the summary's counts per
# variant, against the drive as tcal's simulator writes it. Each variant
# changes the log only as that receiver's published output does, so every
# variant should write the same sightings (the heights aside).
# Usage: bench/bench_receiver_logs.sh [BUILD_DIR=build/release] [TURNTABLE_ROWS=20000]
set -euo pipefail
B=${1:-build/release}
n=${2:-20000}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$B/bench/bench_drive_logs" "$work" "$n" nmea > /dev/null
base=$work/drive_ins.nmea tt=$work/drive_turntable.csv
# The variants, each as that receiver's published output differs (checksums
# recomputed, NMEA 0183 §5.3).
/usr/bin/python3 - "$base" "$work" <<'PY'
import re, sys
from functools import reduce
base, work = sys.argv[1], sys.argv[2]
def frame(body):
    return "$%s*%02X\r\n" % (body, reduce(lambda a, c: a ^ ord(c), body, 0))
lines = [l.rstrip("\r\n") for l in open(base)]
def body(l):  # the body of a line whose checksum is right; None for the simulator's faults
    if not (l.startswith("$") and len(l) > 3 and l[-3] == "*"): return None
    b = l[1:-3]
    ok = reduce(lambda a, c: a ^ ord(c), b, 0) == int(l[-2:], 16) if all(c in "0123456789ABCDEFabcdef" for c in l[-2:]) else False
    return b if ok else None
bodies = [body(l) for l in lines]
# The date of each GGA, from the ZDA before it (the instant nearest to it):
# a real receiver's RMC carries its own date.
import datetime
def tod_of(f): return float(f[:2]) * 3600 + float(f[2:4]) * 60 + float(f[4:])
first = next(b.split(",") for b in bodies if b and b[2:5] == "ZDA")
ref = datetime.datetime(int(first[4]), int(first[3]), int(first[2])) + datetime.timedelta(seconds=tod_of(first[1]))
dates = []
for b in bodies:
    if b and b[2:5] == "ZDA":
        f = b.split(",")
        ref = datetime.datetime(int(f[4]), int(f[3]), int(f[2])) + datetime.timedelta(seconds=tod_of(f[1]))
    d = ref.date()
    if b and b[2:5] == "GGA":
        t = datetime.datetime.combine(ref.date(), datetime.time()) + datetime.timedelta(seconds=tod_of(b.split(",")[1]))
        if (t - ref).total_seconds() > 43200: t -= datetime.timedelta(days=1)
        if (ref - t).total_seconds() > 43200: t += datetime.timedelta(days=1)
        d = t.date()
    dates.append(d)
def write(name, fn):
    with open(f"{work}/{name}.nmea", "w") as f:
        for k, b in enumerate(bodies):
            for out in fn(k, b):
                f.write(frame(out) if out is not None else lines[k] + "\r\n")
def rmc_no_zda(k, b):  # ArduPilot / most receivers' defaults: no ZDA, the date in RMC
    if b and b[2:5] == "ZDA": return []
    if b and b[2:5] == "GGA":
        f = b.split(",")
        return [None, "GPRMC,%s,A,%s,%s,%s,%s,0.0,0.0,%s,,,A" % (f[1], f[2], f[3], f[4], f[5],
                                                                 dates[k].strftime("%d%m%y"))]
    return [None]
def posmv_ingga(k, b):  # POS MV: $IN talker, GGA without altitude and separation
    if b and b[2:5] == "GGA":
        f = b.split(","); f[0] = "INGGA"; f[9:13] = ["", "", "", ""]
        return [",".join(f)]
    return [None]
def null_fields(k, b):  # a receiver that loses its fix now and then
    if b and b[2:5] == "GGA" and k % 7 == 0:
        return [None, "GPGGA,,,,,,0,00,99.99,,,,,,", "GPHDT,,T"]
    return [None]
def pashr_status0(k, b):  # an OxTS-style writer: INS status field 0
    if b and b.startswith("PASHR"): return [re.sub(r",\d+$", ",0", b)]
    return [None]
def gn_talker(k, b):  # the GNSS talker everywhere
    if b and b.startswith("GP"): return ["GN" + b[2:]]
    return [None]
for fn in (rmc_no_zda, posmv_ingga, null_fields, pashr_status0, gn_talker):
    write(fn.__name__, fn)
PY
printf '%-14s %-20s %8s %8s %6s %6s  %s\n' variant flags written "=base" corrupt "CPU s" "not used (summary)"
# The sightings without the vehicle_h_m column (a variant without heights
# must write every other cell as the simulator's log gives it).
strip_h() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "vehicle_h_m") h = i }
           { if (h) $h = ""; print }' OFS=, "$1"
}
run() {  # NAME FILE [FLAGS...]
  local name=$1 file=$2; shift 2
  local rc=0
  /usr/bin/time -f '%U %S' -o "$work/time" "$B/tcal" sightings --ins "$file" --turntable "$tt" \
    "$@" -o "$work/s.csv" 2> "$work/err" || rc=$?
  local cpu written corrupt unused
  cpu=$(tail -1 "$work/time" | awk '{ print $1 + $2 }')
  if [ "$rc" -eq 0 ]; then written=$(($(wc -l < "$work/s.csv") - 1)); else written="exit $rc"; fi
  corrupt=$(sed -n 's/^  corrupt lines: //p' "$work/err" | head -1 | tr ',' '\n' | awk '{ n += $1 } END { print n + 0 }')
  local same=-
  if [ "$rc" -eq 0 ]; then
    strip_h "$work/s.csv" > "$work/s.noh"
    [ -f "$work/base.noh" ] || cp "$work/s.noh" "$work/base.noh"
    if cmp -s "$work/s.noh" "$work/base.noh"; then same=yes; else same=NO; fi
  fi
  unused=$(sed -n 's/^  not used: //p' "$work/err" | head -1)
  [ "$rc" -eq 0 ] || unused=$(grep -o 'error: .*' "$work/err" | cut -c1-160)
  printf '%-14s %-20s %8s %8s %6s %6.2f  %s\n' "$name" "${*:-}" "$written" "$same" "${corrupt:-?}" "$cpu" "$unused"
}
run simulator "$base"
run rmc_no_zda "$work/rmc_no_zda.nmea"
run posmv_ingga "$work/posmv_ingga.nmea"
run null_fields "$work/null_fields.nmea"
run pashr_status0 "$work/pashr_status0.nmea"
run pashr_status0 "$work/pashr_status0.nmea" --pashr-status any
run gn_talker "$work/gn_talker.nmea"
