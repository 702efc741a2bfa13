#pragma once
/// @file celestial.hpp
/// Observed directions of stars, the Sun, the Moon and the planets from a
/// site on the Earth (SPEC 5.3), with ERFA (the IAU SOFA algorithms).
///
/// Conventions:
///  * Results are *observed* topocentric azimuth and elevation in the local
///    frame n at the site (SPEC section 1): azimuth from north towards east in
///    [0, 360), elevation up from the horizontal; they include annual and
///    diurnal aberration, light deflection by the Sun, parallax from the site
///    (not the geocentre), light time for solar-system bodies and, unless the
///    pressure is 0, atmospheric refraction (ERFA's `eraRefco` model as used
///    by `eraAtco13`).
///  * Input angles in degrees, proper motions in mas/yr with the RA component
///    as μα cos δ (the catalogue convention; ERFA wants dα/dt, converted
///    here), parallax in mas, epochs as Julian years (TT), radial velocity 0.
///  * Time is UTC; UT1 = UTC + dut1_s; polar motion 0 (its effect, ≤ 0.5″ on
///    the horizon frame, is far below the tracker's noise and no sighting
///    file carries it).
///  * Site: WGS84 geodetic latitude, east longitude, ellipsoidal height.
///  * Everything throws tcal::InputError on bad input (bad time, unknown body,
///    values out of range); ERFA's "dubious year" status (a UTC too far in the
///    future or past for the leap-second table to be trusted) is reported in
///    ObservedPlace::dubious_year, not thrown.

#include <optional>
#include <string>
#include <string_view>

#include "tcal/direction.hpp"
#include "tcal/geodesy.hpp"

namespace tcal {

/// A UTC instant as ERFA's two-part quasi Julian Date (eraDtf2d's
/// convention: the day part counts UTC days of 86399, 86400 or 86401 s, so
/// leap seconds are representable).
struct UtcTime {
  double jd1 = 0.0;  ///< Julian Date of the UTC day's start (an integer + 0.5)
  double jd2 = 0.0;  ///< the fraction of that day
};

/// Parses a UTC time by the one grammar of tcal's time stamps
/// (parse_iso8601() in utc_time.hpp: ISO 8601 extended format, seconds
/// optional, zero offsets only, leap seconds on the days that have one) into
/// ERFA's two-part quasi-JD. Throws tcal::InputError with
/// Iso8601Error::message() (what, and at which character) on anything else.
UtcTime parse_utc(std::string_view text);

/// Weather at the site for the refraction model.
struct Weather {
  double pressure_hpa = 0.0;       ///< 0 turns refraction off
  double temperature_c = 0.0;      ///< ambient air temperature
  double relative_humidity = 0.0;  ///< fraction 0–1
};

/// The standard atmosphere of SPEC 5.3 at height `h_m`: p = 1013.25 hPa ×
/// (1 − 2.25577e-5 h)^5.25588, T = 15 °C − 0.0065 h, humidity 0.5 (ISA
/// troposphere, meant for orthometric heights; with the ellipsoidal height
/// the geoid undulation, |N| ≲ 100 m, shifts the pressure by ≲ 1.2 %, i.e. the
/// refraction by ≲ 0.7″ at 45° elevation). Pressure 0 above 44 km.
Weather standard_atmosphere(double h_m);

/// The default wavelength for refraction: the IR tracker's band (SPEC 5.3).
inline constexpr double kDefaultWavelengthUm = 4.0;
/// The wavelengths tcal accepts, micrometres (>= 100: ERFA's radio model).
inline constexpr double kMinWavelengthUm = 0.1, kMaxWavelengthUm = 1e6;

/// When and where, and the air between.
struct ObservingConditions {
  UtcTime utc;
  double dut1_s = 0.0;  ///< UT1 − UTC, seconds, |dut1| ≤ 1
  GeodeticPosition site;
  Weather weather;  ///< callers without weather use standard_atmosphere(site.h_m)
  double wavelength_um = kDefaultWavelengthUm;  ///< ≥ 100 selects ERFA's radio model
};

/// A star by its ICRS catalogue entry (SPEC 5.3).
struct Star {
  double ra_deg = 0.0;
  double dec_deg = 0.0;
  double pm_ra_cosdec_mas_yr = 0.0;  ///< μα cos δ
  double pm_dec_mas_yr = 0.0;
  double parallax_mas = 0.0;    ///< ≥ 0; 0 = unknown (far away)
  double epoch_jyear = 2000.0;  ///< epoch of the position (Gaia DR3: 2016.0)
};

/// The solar-system bodies ERFA has ephemerides for.
enum class Body { sun, moon, mercury, venus, mars, jupiter, saturn, uranus, neptune };

/// `sun`, `moon`, `mercury` … `neptune`, case-insensitive; throws
/// tcal::InputError naming the accepted names otherwise.
Body parse_body(std::string_view name);
const char* to_string(Body b);

/// An observed place.
struct ObservedPlace {
  double az_deg = 0.0;  ///< [0, 360), from north towards east
  double el_deg = 0.0;  ///< observed (refracted unless the pressure is 0)
  /// Distance from the site at the time the light left (bodies only), metres.
  std::optional<double> distance_m;
  /// ERFA's warning: the UTC is outside the years its leap-second table
  /// can be trusted for (before 1960 or more than 5 years after its release).
  bool dubious_year = false;
  AzElDeg azel() const { return {az_deg, el_deg}; }
};

/// Observed place of a star: the catalogue entry is first carried from its
/// epoch to J2000.0 by `eraPmsafe` (rigorous space motion, radial velocity
/// 0), then `eraAtco13` does the rest (space motion to the date, parallax,
/// deflection, aberration, precession-nutation, Earth rotation, refraction).
/// Accuracy: that of the IAU 2006/2000A models and the catalogue; the
/// refraction model agrees with ray tracing to 62 mas worst case at zenith
/// distances ≤ 75° (ERFA's eraRefco notes), the real atmosphere much less so.
/// Agreement with astropy 5.2's AltAz (tests/test_celestial.cpp): ≤ 0.0009″
/// with parallax, with or without refraction; ≤ 0.005″ for stars without a
/// parallax but with proper motions of arcseconds per year (astropy gives
/// them eraPmsafe's made-up distance; docs/night-calibration.md).
ObservedPlace observe_star(const Star& star, const ObservingConditions& c);

/// Observed place of the Sun, the Moon or a planet, topocentric, built as
/// `eraAtco13` builds a star's: the body's BCRS position at the time the light
/// left (light time iterated to 1e-12 d) minus the site's BCRS position at the
/// observation (ERFA's `eb` from `eraApco13`, so parallax is from the site),
/// then light deflection by the Sun (`eraLd` with the body's own distance; none
/// for the Sun itself), aberration (`eraAb`, annual + diurnal), the
/// bias-precession-nutation matrix, and `eraAtioq` (Earth rotation, polar
/// motion 0, refraction). Ephemerides: `eraEpv00` (Earth, Sun), `eraMoon98`
/// (Moon, geocentric GCRS), `eraPlan94` (planets, heliocentric, mean J2000
/// frame, rotated to ICRS by the frame bias of `eraBp06`), all evaluated in
/// TT as `eraApco13` does (TDB − TT ≤ 1.7 ms: ≤ 1 mas for the Moon).
/// Accuracy is the ephemerides': Sun ≈ 0.01″, Moon 2.9″ RMS / 18″ worst
/// (Meeus), planets 1–80″ (plan94 notes). Agreement with astropy's
/// get_body + AltAz (the same ephemerides): ≤ 0.0009″ for the Moon and the
/// planets (with the frame bias applied on both sides), ≤ 0.02″ for the Sun,
/// whose own light astropy deflects by the Sun and tcal does not.
ObservedPlace observe_body(Body body, const ObservingConditions& c);

}  // namespace tcal
