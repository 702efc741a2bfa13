#pragma once
/// @file tpoint.hpp
/// Reading a TPOINT alt-az pointing data file as sightings of a fixed mount,
/// so that a telescope user can compare tcal's fit with TPOINT's.
///
/// Format: TPOINT's input data file, defined in the TPOINT manual (P. T.
/// Wallace, "TPOINT — a telescope pointing analysis system", Tpoint
/// Software; v18.20 of 2011 is www.apo.nmsu.edu/Telescopes/TCC/tpoint.pdf),
/// chapter "input data"; the MMT files of ../shared/external cite its p. 23
/// for the run parameters, and TPOINT writers such as RTS2's `rts2-tpm`
/// (`:EQUAT`, `:NODA`) and SDSS's pointing scripts (`: ALTAZ`, `: ALLSKY`)
/// put option records between the caption and the run parameters. In order:
///  1. the caption: one line of text;
///  2. option records: lines starting with `:` (`: ALTAZ`, `: NODA`,
///     `: ALLSKY`, `:J2000` …), anywhere before the run parameters (before
///     or after the caption); they are skipped, except `EQUAT`, which
///     announces equatorial (RA/Dec) data and is refused;
///  3. the run parameters: latitude ° ′ ″ (whole degrees, whole arcminutes
///     0–59, arcseconds in [0, 60)), then optionally year month day (a
///     four-digit year; all three), then further numbers (temperature °C,
///     pressure mbar, height m, relative humidity, wavelength µm, lapse
///     rate K/m). Read for their syntax only: refraction is not applied,
///     TPOINT's data are already refracted;
///  4. one line per sighting, `A_obs E_obs A_raw E_raw` in degrees (further
///     fields ignored), optionally ended by a line `END` (the rest of the
///     file is then not read).
/// Lines starting with `!` are comments and blank lines are skipped
/// anywhere; a field starting with `!` ends a run-parameter or sighting
/// line. CRLF line ends are accepted. Every number (the run parameters'
/// and a sighting's four angles) has tcal's one number syntax (number.hpp):
/// `+-27.17`, `0x10`, `1e`, `inf` and `nan` are refused as the CSV reader
/// refuses them. A caption made of numbers only, shaped like the run
/// parameters or a sighting, is refused as a missing caption (and a
/// sighting in the run parameters' place as missing run parameters), so
/// that a headerless file does not lose its first sightings to the header.
///
/// Columns 1–2 are the observed (true) direction, 3–4 the raw (encoder)
/// reading. Azimuth in these files runs south = 0, east = 90 (the mirror
/// image of SPEC's north-through-east): A_north = 180° − A_file.
///
/// Conventions of the result: INS attitude 0 (the "vehicle" never moves, so
/// T_i_t = T_n_t), target_n = the observed direction, encoder = the raw
/// reading, both with azimuth from north through east (SPEC section 1);
/// Sighting::id is the 1-based number of the sighting, Sighting::line its
/// line in the file.

#include <cstddef>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "tcal/sightings.hpp"

namespace tcal {

/// Parses a TPOINT alt-az data file line by line and hands each sighting to
/// `each` without keeping it, so that a large file need not be held; returns
/// the number of sightings. Throws tcal::InputError naming `source`, line
/// and column for a missing or malformed caption, run-parameter line or
/// sighting, a number outside the number syntax, an elevation outside
/// [−90, 90] or an azimuth outside [−720, 720], an option record after the
/// run parameters or an `EQUAT` one, and for a file without sightings.
/// `each` may have been called for the sightings before the error.
std::size_t for_each_tpoint_sighting(std::istream& in, const std::string& source,
                                     const std::function<void(const Sighting&)>& each);

/// Reads a whole TPOINT alt-az data file (for_each_tpoint_sighting()).
std::vector<Sighting> read_tpoint(std::istream& in, const std::string& source);
std::vector<Sighting> read_tpoint(const std::string& path);

}  // namespace tcal
