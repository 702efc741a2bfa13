#pragma once
/// @file tpoint.hpp
/// Reading a TPOINT alt-az pointing data file as sightings of a fixed mount,
/// so that a telescope user can compare tcal's fit with TPOINT's.
///
/// Format (TPOINT manual, "input data"): lines starting with `!` are
/// comments; a caption line; a run-parameter line (latitude ° ′ ″, date,
/// temperature, pressure, height, humidity); then one line per sighting,
/// `A_obs E_obs A_raw E_raw` in degrees (further fields ignored), optionally
/// ended by `END`. Columns 1–2 are the observed (true) direction, 3–4 the raw
/// (encoder) reading. Azimuth in these files runs south = 0, east = 90 (the
/// mirror image of SPEC's north-through-east): A_north = 180° − A_file.
///
/// Conventions of the result: INS attitude 0 (the "vehicle" never moves, so
/// T_i_t = T_n_t), target_n = the observed direction, encoder = the raw
/// reading, both with azimuth from north through east (SPEC section 1).
/// Refraction is not applied: TPOINT's data are already refracted.

#include <iosfwd>
#include <string>
#include <vector>

#include "tcal/sightings.hpp"

namespace tcal {

/// Parses a TPOINT alt-az data file. Throws tcal::InputError naming
/// `source`, line and column for a malformed line, a non-finite number or an
/// elevation outside [−90, 90], and for a file without sightings.
std::vector<Sighting> read_tpoint(std::istream& in, const std::string& source);
std::vector<Sighting> read_tpoint(const std::string& path);

}  // namespace tcal
