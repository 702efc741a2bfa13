#!/usr/bin/env bash
# One bad line costs that line (issue 25): `tcal sightings` on a clean
# simulated drive (`bench_drive_logs ... clean`: no lost, corrupt or
# truncated line, no INS outage; the lock losses stay), then on the same
# drive with exactly ONE bad line put in, per case. NMEA checksums and
# NovAtel CRCs of the changed lines are recomputed, so each line is well
# formed and only its content is wrong, as issue 25 describes.
#
# Per case: the rows written clean and with the fault, the rows lost, and
# the rows that line may cost by the reader's own rules (docs/logs.md), as
# computed here from the clean logs without tcal: the bad line dropped alone,
# a clean-written row is lost only when its bracketing attitude samples are
# then more than --max-gap (0.1 s) apart, its position fixes more than
# --max-position-gap (1 s), or it falls outside the remaining samples; a
# turntable case may cost its own row (1 when that row was written clean).
# "bracket" counts the rows whose interpolation used the changed sample
# (they may change value, nothing else may); "changed" the rows written in
# both runs whose cells differ, with the largest attitude (deg) and
# position (m) change among them.
#
# Usage: bench/bench_corrupt_lines.sh [BUILD_DIR=build/release] [TURNTABLE_ROWS=20000]
set -euo pipefail
B=${1:-build/release}
n=${2:-20000}
[ "$n" -ge 10000 ] || { echo "TURNTABLE_ROWS: at least 10000 (200 s of drive)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/nmea" "$work/novatel"
"$B/bench/bench_drive_logs" "$work/nmea" "$n" nmea clean > /dev/null
"$B/bench/bench_drive_logs" "$work/novatel" "$n" novatel clean > /dev/null
/usr/bin/python3 - "$B/tcal" "$work" <<'PY'
import bisect, calendar, datetime, math, os, random, re, subprocess, sys, time, zlib
from functools import reduce

tcal, work = sys.argv[1], sys.argv[2]
MAX_GAP_NS, MAX_POS_GAP_NS = 100_000_000, 1_000_000_000  # tcal sightings' defaults
NS = 1_000_000_000

def nmea(body):
    return "$%s*%02X" % (body, reduce(lambda a, c: a ^ ord(c), body, 0))
def novatel(body):  # CalculateBlockCRC32: reflected 0xEDB88320, initial 0, no final inversion
    return "#%s*%08x" % (body, zlib.crc32(body.encode(), 0xFFFFFFFF) ^ 0xFFFFFFFF)
def checked_body(line):  # body of a well-formed NMEA line (the clean log has no other)
    assert line.startswith("$") and line[-3] == "*", line
    b = line[1:-3]
    assert nmea(b) == line, line
    return b
def novatel_body(line):
    b = line[1:line.rindex("*")]
    assert novatel(b) == line, line
    return b

def iso_ns(s):  # 2027-01-01T00:00:45.003700Z -> ns since 1970 (no leap second in the drive)
    day, frac = s.rstrip("Z").split(".")
    secs = calendar.timegm(datetime.datetime.strptime(day, "%Y-%m-%dT%H:%M:%S").timetuple())
    return secs * NS + int(frac.ljust(9, "0"))
def tod_ns(f):
    return (int(f[:2]) * 3600 + int(f[2:4]) * 60 + int(f[4:6])) * NS + int(f[7:].ljust(9, "0"))
def tod_str(ns):
    ns %= 86400 * NS
    s, f = divmod(ns, NS)
    return "%02d%02d%02d.%03d" % (s // 3600, s // 60 % 60, s % 60, f // 1_000_000)
def read_lines(p):
    with open(p, newline="") as f:
        return [l.rstrip("\r\n") for l in f]

# --- the clean logs and the times of their samples --------------------------
nm = read_lines(f"{work}/nmea/drive_ins.nmea")
nv = read_lines(f"{work}/novatel/drive_ins.log")
tt = read_lines(f"{work}/nmea/drive_turntable.csv")
assert tt == read_lines(f"{work}/novatel/drive_turntable.csv")

def nmea_times(lines):  # per line: (kind, UTC ns); the date from the first ZDA, midnight by the time of day
    out, day, prev = [], None, None
    for l in lines:
        f = checked_body(l).split(",")
        if day is None:
            assert f[0] == "GPZDA", "the simulator's log starts with a ZDA"
            day = calendar.timegm((int(f[4]), int(f[3]), int(f[2]), 0, 0, 0)) * NS
        t = day + tod_ns(f[1])
        if prev is not None and t < prev - 43200 * NS: t += 86400 * NS
        elif prev is not None and t > prev + 43200 * NS: t -= 86400 * NS
        day, prev = t - tod_ns(f[1]), t
        out.append(("PASHR" if f[0] == "PASHR" else f[0][-3:], t))
    return out
GPS_EPOCH = calendar.timegm((1980, 1, 6, 0, 0, 0)) * NS
def novatel_time(body):
    h = body.split(";")[0].split(",")
    week, sow = int(h[5]), h[6]
    s, f = sow.split(".")
    return GPS_EPOCH + (week * 604800 + int(s)) * NS + int(f.ljust(9, "0")) - 18 * NS  # GPS - UTC = 18 s

nm_t = nmea_times(nm)
att_nm = [t for k, t in nm_t if k == "PASHR"]
pos_nm = [t for k, t in nm_t if k == "GGA"]
nv_t = [novatel_time(novatel_body(l)) for l in nv]
tt_hdr, tt_rows = tt[0], tt[1:]
tt_t = [iso_ns(r.split(",")[0]) for r in tt_rows]
t0 = tt_t[0]

def row_ok(t, att, pos):  # the reader's rules (docs/logs.md, "Interpolation, gaps, rates")
    def ok(v, lim):
        if len(v) < 2 or t < v[0] or t > v[-1]: return False
        k = bisect.bisect_right(v, t)
        if k == len(v): k -= 1
        return v[k] - v[k - 1] <= lim
    return ok(att, MAX_GAP_NS) and ok(pos, MAX_POS_GAP_NS)
def bracket_rows(times, t_sample, keys):  # the rows between the neighbours of the sample
    k = times.index(t_sample)
    lo = times[k - 1] if k > 0 else -1
    hi = times[k + 1] if k + 1 < len(times) else 1 << 62
    return {r for r in keys if lo < iso_ns(r) < hi}

# --- the cases ---------------------------------------------------------------
# Each: name, INS lines, turntable lines, and how to bound its cost:
# ("ins", attitude times after, position times after, the changed sample's
# times, the times of its kind) or ("tt", the row's time_utc) or ("none",)
cases = []
def at_index(lines_t, kind, t_target):  # the first line of a kind at or after the drive time
    for i, (k, t) in enumerate(lines_t):
        if k == kind and t >= t_target: return i
    raise SystemExit("no " + kind)
T = t0 + int(105.3 * NS)  # mid-drive, after midnight, in a locked stretch (lock lost 1 s in 20)

def replace(lines, i, new):
    out = list(lines); out[i] = new; return out
def edit_fields(line, fn):
    f = checked_body(line).split(","); fn(f); return nmea(",".join(f))
def without(v, t): return [x for x in v if x != t]

def pashr_shift(i, dt, name):
    t = nm_t[i][1]
    new = edit_fields(nm[i], lambda f: f.__setitem__(1, tod_str(t + dt)))
    cases.append((name, "nmea", replace(nm, i, new), tt, ("ins", without(att_nm, t), pos_nm, [t], att_nm)))
i = at_index(nm_t, "PASHR", T)
pashr_shift(i, 3600 * NS, "1 $PASHR 1 h ahead (mid-drive)")
pashr_shift(i, -3600 * NS, "2 $PASHR 1 h behind (mid-drive)")
pashr_shift(at_index(nm_t, "PASHR", 0), 3600 * NS, "1b $PASHR 1 h ahead, the first one")
pashr_shift(i, NS // 2, "1d $PASHR 0.5 s ahead (in the 1 s tolerance)")
pashr_shift(i, 3 * NS, "1e $PASHR 3 s ahead")
pashr_shift(max(k for k, (kind, _) in enumerate(nm_t) if kind == "PASHR"), 3600 * NS,
            "1c $PASHR 1 h ahead, the last one")

# 3: one #INSPVAA of the next GPS week (header and body), CRC recomputed.
j = min(range(len(nv_t)), key=lambda k: abs(nv_t[k] - T))
def next_week(line):
    h, b = novatel_body(line).split(";")
    h, b = h.split(","), b.split(",")
    h[5] = str(int(h[5]) + 1); b[0] = str(int(b[0]) + 1)
    return novatel(",".join(h) + ";" + ",".join(b))
cases.append(("3 #INSPVAA GPS week + 1 (NovAtel log)", "novatel", replace(nv, j, next_week(nv[j])), tt,
              ("ins", without(nv_t, nv_t[j]), without(nv_t, nv_t[j]), [nv_t[j]], nv_t)))
def half_second_ahead(line):
    h, b = novatel_body(line).split(";")
    h, b = h.split(","), b.split(",")
    h[6] = "%.3f" % (float(h[6]) + 0.5); b[1] = "%.9f" % (float(b[1]) + 0.5)
    return novatel(",".join(h) + ";" + ",".join(b))
cases.append(("3c #INSPVAA 0.5 s ahead (NovAtel log)", "novatel", replace(nv, j, half_second_ahead(nv[j])), tt,
              ("ins", without(nv_t, nv_t[j]), without(nv_t, nv_t[j]), [nv_t[j]], nv_t)))
cases.append(("3b #INSPVAA GPS week + 1, the first line", "novatel", replace(nv, 0, next_week(nv[0])), tt,
              ("ins", nv_t[1:], nv_t[1:], [nv_t[0]], nv_t)))

# 4, 5: one ZDA with a wrong year, a wrong day.
def zda(i, fn, name):
    cases.append((name, "nmea", replace(nm, i, edit_fields(nm[i], fn)), tt, ("ins", att_nm, pos_nm, [], att_nm)))
iz = at_index(nm_t, "ZDA", T)
zda(iz, lambda f: f.__setitem__(4, str(int(f[4]) + 1)), "4 $GPZDA year + 1 (mid-drive)")
zda(iz, lambda f: f.__setitem__(2, "%02d" % (int(f[2]) + 1)), "5 $GPZDA day + 1 (mid-drive)")
zda(at_index(nm_t, "ZDA", 0), lambda f: f.__setitem__(4, str(int(f[4]) - 1)), "4b $GPZDA year - 1, the first line")
# The ZDA of the first second after midnight still dated the day before (a
# receiver late with its date): 24 h off.
im = next(k for k, (kind, t) in enumerate(nm_t) if kind == "ZDA" and t % (86400 * NS) < NS)
zda(im, lambda f: f.__setitem__(slice(2, 5), ["31", "12", str(int(f[4]) - 1)]),
    "5b $GPZDA 00:00:00 dated the day before")

# 6: one GGA 100 km off (latitude + 0.9 deg), one GGA stamped 1 h ahead.
ig = at_index(nm_t, "GGA", T)
tg = nm_t[ig][1]
def north(f):
    lat = int(f[2][:2]) + float(f[2][2:]) / 60 + 0.9
    f[2] = "%02d%09.6f" % (int(lat), (lat - int(lat)) * 60)
cases.append(("6 $GPGGA position 100 km off", "nmea", replace(nm, ig, edit_fields(nm[ig], north)), tt,
              ("ins", att_nm, pos_nm, [tg], pos_nm)))
cases.append(("6b $GPGGA 1 h ahead", "nmea",
              replace(nm, ig, edit_fields(nm[ig], lambda f: f.__setitem__(1, tod_str(tg + 3600 * NS)))), tt,
              ("ins", att_nm, without(pos_nm, tg), [tg], pos_nm)))

cases.append(("6c $GPGGA 0.5 s ahead", "nmea",
              replace(nm, ig, edit_fields(nm[ig], lambda f: f.__setitem__(1, tod_str(tg + NS // 2)))), tt,
              ("ins", att_nm, without(pos_nm, tg), [tg], pos_nm)))

# 7-10: one turntable row a day late, a day early, too few fields, a non-number.
def locked_row_at(t):
    for k, r in enumerate(tt_rows):
        if tt_t[k] >= t and r.split(",")[5] == "1": return k
    raise SystemExit("no locked row")
def tt_case(name, k, fn):
    rows = list(tt_rows); rows[k] = fn(rows[k])
    cases.append((name, "nmea", nm, [tt_hdr] + rows, ("tt", tt_rows[k].split(",")[0])))
def shift_row(dt):
    def fn(r):
        f = r.split(",")
        ns = iso_ns(f[0]) + dt
        s, frac = divmod(ns, NS)
        f[0] = time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(s)) + ".%06dZ" % (frac // 1000)
        return ",".join(f)
    return fn
k = locked_row_at(T)
tt_case("7 turntable row a day late (mid-drive)", k, shift_row(86400 * NS))
tt_case("7b turntable row a day late, the last row", len(tt_rows) - 1, shift_row(86400 * NS))
tt_case("7c turntable row 1.503 s late (in the 2 s tolerance)", k, shift_row(1_503_000_000))
tt_case("7d turntable row 3 s late", k, shift_row(3 * NS))
tt_case("8 turntable row a day early (mid-drive)", k, shift_row(-86400 * NS))
tt_case("8b turntable row a day early, the first locked", locked_row_at(t0), shift_row(-86400 * NS))
tt_case("9 turntable row with 3 of 9 fields", k, lambda r: ",".join(r.split(",")[:3]))
tt_case("10 turntable row, encoder_az_deg 'x1.5'", k,
        lambda r: ",".join([r.split(",")[0], "x1.5"] + r.split(",")[2:]))

# 11: the turntable log in descending order.
cases.append(("11 turntable log in descending order", "nmea", nm, [tt_hdr] + tt_rows[::-1], ("none",)))

# 12: the last INS line cut short (NMEA: a GGA; NovAtel: an INSPVAA).
tl = nm_t[-1]
cases.append(("12 last NMEA line ($GPGGA) cut short", "nmea", nm[:-1] + [nm[-1][:len(nm[-1]) // 2]], tt,
              ("ins", att_nm if tl[0] == "GGA" else without(att_nm, tl[1]),
               without(pos_nm, tl[1]) if tl[0] == "GGA" else pos_nm, [tl[1]],
               pos_nm if tl[0] == "GGA" else att_nm)))
cases.append(("12b last #INSPVAA cut short (NovAtel log)", "novatel", nv[:-1] + [nv[-1][:len(nv[-1]) // 2]], tt,
              ("ins", nv_t[:-1], nv_t[:-1], [nv_t[-1]], nv_t)))

# 13: a line of binary garbage (80 random bytes, no line end) put in mid-drive.
rng = random.Random(25)
garbage = bytes(rng.choice([b for b in range(256) if b not in (10, 13)]) for _ in range(80))
cases.append(("13 binary garbage line put in (NMEA)", "nmea", nm[:i] + [garbage] + nm[i:], tt,
              ("ins", att_nm, pos_nm, [], att_nm)))

cases.sort(key=lambda c: (int(re.match(r"\d+", c[0]).group()), c[0].split()[0]))

# --- runs --------------------------------------------------------------------
def write(path, lines, crlf):
    with open(path, "wb") as f:
        for l in lines:
            f.write((l if isinstance(l, bytes) else l.encode("latin-1")) + (b"\r\n" if crlf else b"\n"))
def run(ins, ttp):
    out = f"{work}/s.csv"
    if os.path.exists(out): os.remove(out)
    p = subprocess.run([tcal, "sightings", "--ins", ins, "--turntable", ttp, "-o", out],
                       capture_output=True, text=True, errors="replace")
    rows = {}
    if p.returncode == 0:
        lines = read_lines(out)
        hdr = lines[0].split(",")
        for l in lines[1:]:
            f = l.split(",")
            assert f[0] not in rows, "two rows at " + f[0]
            rows[f[0]] = f
        run.hdr = hdr
    return p.returncode, rows, p.stderr.splitlines()
ins_clean = {"nmea": f"{work}/nmea/drive_ins.nmea", "novatel": f"{work}/novatel/drive_ins.log"}
clean = {fmt: run(ins_clean[fmt], f"{work}/nmea/drive_turntable.csv") for fmt in ins_clean}
for fmt, (rc, rows, err) in clean.items():
    if rc != 0: raise SystemExit(f"clean {fmt} run failed: {err[:1]}")
hdr = run.hdr
col = {c: k for k, c in enumerate(hdr)}
ATT = [col[c] for c in ("ins_heading_deg", "ins_pitch_deg", "ins_roll_deg")]
def pos_m(a, b):  # metres between two rows' vehicle positions (local sphere)
    la, lb = float(a[col["vehicle_lat_deg"]]), float(b[col["vehicle_lat_deg"]])
    dlo = float(a[col["vehicle_lon_deg"]]) - float(b[col["vehicle_lon_deg"]])
    dn, de = (la - lb) * 111320, dlo * 111320 * math.cos(math.radians(la))
    dh = float(a[col["vehicle_h_m"]] or 0) - float(b[col["vehicle_h_m"]] or 0)
    return math.sqrt(dn * dn + de * de + dh * dh)
def counted(err, base):  # the summary lines the fault changed (the error first)
    keep = [l.strip() for l in err if l.startswith("tcal: error") or
            (l.startswith("  corrupt") or l.startswith("  not used")) and l not in base]
    return ("; ".join(keep) or "(nothing counted)").replace(work + "/", "")

print("%-52s %6s %6s %5s %8s %7s %12s %9s %9s %4s  %s" % ("case", "clean", "fault", "lost", "may cost",
      "bracket", "changed", "d_att_deg", "d_pos_m", "exit", "counted in the summary"))
for name, fmt, ins_lines, tt_lines, bound in cases:
    ins = f"{work}/case.{'nmea' if fmt == 'nmea' else 'log'}"
    write(ins, ins_lines, True)
    ttp = f"{work}/case_tt.csv"
    write(ttp, tt_lines, False)
    rc0, rows0, err0 = clean[fmt]
    t1 = time.time()
    rc, rows, err = run(ins, ttp)
    if bound[0] == "ins":
        _, att, pos, changed_samples, times = bound
        may = sum(1 for r in rows0 if not row_ok(iso_ns(r), att, pos))
        brkt = set()
        for s in changed_samples: brkt |= bracket_rows(times, s, rows0)
    elif bound[0] == "tt":
        may = 1 if bound[1] in rows0 else 0
        brkt = {bound[1]} if bound[1] in rows0 else set()
    else:
        may, brkt = None, set()
    if rc == 0:
        lost = len(set(rows0) - set(rows))
        added = len(set(rows) - set(rows0))
        ch = [r for r in rows if r in rows0 and rows[r] != rows0[r]]
        outside = [r for r in ch if r not in brkt]
        datt = max((abs(float(rows[r][c]) - float(rows0[r][c])) for r in ch for c in ATT), default=0.0)
        dpos = max((pos_m(rows[r], rows0[r]) for r in ch), default=0.0)
        chs = "%d%s" % (len(ch), "" if not outside else " (%d out)" % len(outside))
        if added: chs += " +%d new" % added
        fault = str(len(rows))
    else:
        lost, chs, datt, dpos, fault = "-", "-", "-", "-", "exit %d" % rc
    num = lambda x: x if isinstance(x, str) else "%.2g" % x
    print("%-52s %6d %6s %5s %8s %7d %12s %9s %9s %4d  %s" % (name, len(rows0), fault, lost,
          "-" if may is None else may, len(brkt), chs, num(datt), num(dpos), rc, counted(err, err0)))
    sys.stdout.flush()
PY
