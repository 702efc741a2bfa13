#!/usr/bin/python3
"""Independent reference for tests/test_celestial.cpp: observed az/el from
astropy's AltAz frame (Debian python3-astropy).

Reads lines from standard input, one case each, comma separated:
  star,TIME_UTC,LAT,LON,H,DUT1,P_HPA,T_C,RH,WL_UM,RA,DEC,PMRA_COSDEC,PMDEC,PLX_MAS,EPOCH
  body,TIME_UTC,LAT,LON,H,DUT1,P_HPA,T_C,RH,WL_UM,NAME
and prints "AZ_DEG EL_DEG" per line (or "error MESSAGE").

Offline and with the same Earth orientation as tcal: no IERS download, a
table of zeros (polar motion 0, UT1 = UTC), UT1 - UTC set per case on the
Time object. The 'builtin' ephemeris is ERFA's epv00 (Earth, Sun), moon98
(Moon) and plan94 (planets), the same theories tcal uses.
"""
import os
import sys
import warnings

warnings.simplefilter("ignore")

import erfa  # noqa: E402
import numpy as np  # noqa: E402
import astropy.units as u  # noqa: E402
from astropy.coordinates import (AltAz, Distance, EarthLocation, SkyCoord,  # noqa: E402
                                 get_body, solar_system_ephemeris)
from astropy.table import QTable  # noqa: E402
from astropy.time import Time  # noqa: E402
from astropy.utils import iers  # noqa: E402

iers.conf.auto_download = False
iers.conf.auto_max_age = None
zeros = QTable({"MJD": np.array([20000.0, 120000.0]) * u.d,
                "UT1_UTC": np.zeros(2) * u.s,
                "PM_x": np.zeros(2) * u.arcsec,
                "PM_y": np.zeros(2) * u.arcsec})
iers.earth_orientation_table.set(iers.IERS(zeros))
solar_system_ephemeris.set("builtin")

# eraPlan94 is referred to the mean equator and equinox of J2000; tcal turns
# it to ICRS by the frame bias (<= 23 mas, eraBp06), astropy's 'builtin'
# ephemeris does not. Do it here too, so that the comparison tests the rest of
# the chain (without this the planets differ by up to 0.06", up to 2.5 x the
# bias for Venus near inferior conjunction). Set TCAL_ASTROPY_NO_BIAS=1 to see.
if not os.environ.get("TCAL_ASTROPY_NO_BIAS"):
    _plan94 = erfa.plan94

    def _plan94_icrs(date1, date2, np_):
        pv = _plan94(date1, date2, np_)
        rbt = erfa.tr(erfa.bp06(date1, date2)[0])
        pv["p"] = erfa.rxp(rbt, pv["p"])
        pv["v"] = erfa.rxp(rbt, pv["v"])
        return pv

    erfa.plan94 = _plan94_icrs


def observe(fields):
    kind = fields[0]
    t = Time(fields[1].rstrip("Zz"), scale="utc")
    lat, lon, h, dut1, p, tc, rh, wl = (float(x) for x in fields[2:10])
    t.delta_ut1_utc = dut1
    loc = EarthLocation.from_geodetic(lon * u.deg, lat * u.deg, h * u.m, ellipsoid="WGS84")
    frame = AltAz(obstime=t, location=loc, pressure=p * u.hPa, temperature=tc * u.deg_C,
                  relative_humidity=rh, obswl=wl * u.micron)
    if kind == "star":
        ra, dec, pmra, pmdec, plx, epoch = (float(x) for x in fields[10:16])
        kw = dict(ra=ra * u.deg, dec=dec * u.deg, pm_ra_cosdec=pmra * u.mas / u.yr,
                  pm_dec=pmdec * u.mas / u.yr, frame="icrs",
                  obstime=Time(epoch, format="jyear", scale="tt"))
        if plx > 0:
            kw["distance"] = Distance(parallax=plx * u.mas)
            kw["radial_velocity"] = 0 * u.km / u.s
        moved = SkyCoord(**kw).apply_space_motion(new_obstime=t)
        c = SkyCoord(moved.icrs.data.without_differentials(), frame="icrs")
    elif kind == "body":
        c = get_body(fields[10].strip(), t, location=loc)
    else:
        raise ValueError("unknown kind " + kind)
    aa = c.transform_to(frame)
    return aa.az.to_value(u.deg), aa.alt.to_value(u.deg)


for line in sys.stdin:
    line = line.strip()
    if not line:
        continue
    try:
        az, el = observe(line.split(","))
        print(f"{az:.12f} {el:.12f}")
    except Exception as e:  # reported, the C++ side fails the case
        print("error", str(e).replace("\n", " "))
    sys.stdout.flush()
