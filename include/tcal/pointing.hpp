#pragma once
/// @file pointing.hpp
/// Digital guidance (数引) and display values (SPEC section 1).
///
/// Conventions: target angles (A_n, E_n) in the geographic frame n (ENU),
/// encoder angles (A_t, E_t) as read off the turntable, INS attitude as in
/// rotation.hpp; all degrees. Guidance inverts display exactly:
/// `display(cal, att, guide(cal, att, x)) == x` to ≈1e-10° (mount terms
/// included), except at the zenith/nadir where the azimuth is undefined.

#include <string>

#include "tcal/calibration.hpp"
#include "tcal/direction.hpp"

namespace tcal {

/// Encoder command that puts the LOS on a target at `target_n`: the az/el of
/// `T_i_t T_n_i u(A_n, E_n)` (eq. 4, 5, 7), through the mount model's exact
/// inverse. `az_hint_deg` is the azimuth to keep when the target is at the
/// zenith of t.
AzElDeg guide(const Calibration& cal, const Attitude& att, const AzElDeg& target_n,
              double az_hint_deg = 0.0);

/// Geographic angles of the LOS for given encoder readings: the az/el of
/// `(T_i_t T_n_i)ᵀ v_t(A_t, E_t)`.
AzElDeg display(const Calibration& cal, const Attitude& att, const AzElDeg& encoder);

/// Pointing error of a display value against the true target direction.
struct PointingError {
  double az_deg = 0.0;     ///< displayed minus true azimuth, in (−180, 180]
  double el_deg = 0.0;     ///< displayed minus true elevation
  double total_deg = 0.0;  ///< great-circle angle between the two directions
};
PointingError pointing_error(const AzElDeg& shown, const AzElDeg& truth);

/// Where a predicted pointing accuracy holds, as the summary and the report
/// say it: "where the sightings are: encoder elevations LO° to HI°, all
/// azimuths|azimuths FROM° to TO° clockwise; not predicted elsewhere" (the
/// arc 0 to 360 is every azimuth; FineResult::pointing_azimuths_deg).
std::string pointing_domain_text(double el_lo_deg, double el_hi_deg, double az_from_deg,
                                 double az_to_deg);

}  // namespace tcal
