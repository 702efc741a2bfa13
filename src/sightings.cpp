#include "tcal/sightings.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <fstream>
#include <iostream>

#include "tcal/error.hpp"
#include "tcal/closest_name.hpp"
#include "tcal/input_file.hpp"
#include "tcal/lever_arm.hpp"
#include "tcal/utc_time.hpp"

namespace tcal {
namespace {
constexpr const char* kPositionColumns[6] = {"vehicle_lat_deg", "vehicle_lon_deg", "vehicle_h_m",
                                             "target_lat_deg",  "target_lon_deg",  "target_h_m"};
constexpr const char* kRateColumns[3] = {"ins_heading_rate_deg_s", "ins_pitch_rate_deg_s",
                                         "ins_roll_rate_deg_s"};

std::string list_columns(const std::optional<std::size_t>* cols, int from, int to, bool missing) {
  std::string out;
  for (int k = from; k < to; ++k)
    if (cols[k].has_value() != missing)
      out += std::string(out.empty() ? "'" : ", '") + kPositionColumns[k] + "'";
  return out;
}
}  // namespace

std::string dubious_time_warning(std::size_t rows) {
  if (rows == 0) return {};
  return "warning: " + std::to_string(rows) +
         " celestial row(s) have a UTC outside the years ERFA's leap-second table is trusted "
         "for; TT and UT1 may be off by the leap seconds it does not know";
}

Attitude attitude_at(const Sighting& s, double latency_s) {
  if (!s.ins_rate_deg_s) return s.attitude;
  const Eigen::Vector3d& r = *s.ins_rate_deg_s;
  return {s.attitude.heading_deg + r[0] * latency_s, s.attitude.pitch_deg + r[1] * latency_s,
          s.attitude.roll_deg + r[2] * latency_s};
}

namespace {

/// Every column a sightings file can have (SPEC section 3).
const std::vector<std::string>& sighting_columns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v = {"id",
                                  "ins_heading_deg",
                                  "ins_pitch_deg",
                                  "ins_roll_deg",
                                  "encoder_az_deg",
                                  "encoder_el_deg",
                                  "target_az_deg",
                                  "target_el_deg",
                                  "target_ra_deg",
                                  "target_dec_deg",
                                  "target_pm_ra_mas_yr",
                                  "target_pm_dec_mas_yr",
                                  "target_parallax_mas",
                                  "target_epoch",
                                  "target_body",
                                  "time_utc",
                                  "dut1_s",
                                  "pressure_hpa",
                                  "temperature_c",
                                  "relative_humidity",
                                  "wavelength_um"};
    v.insert(v.end(), std::begin(kPositionColumns), std::end(kPositionColumns));
    v.insert(v.end(), std::begin(kRateColumns), std::end(kRateColumns));
    return v;
  }();
  return names;
}

}  // namespace

// A column tcal does not read is left alone, unless it looks like one it
// reads that the file lacks: then it is a misspelling ("pressure_hPa",
// "dut1", "target_pmra_mas_yr"), and reading on without it would change
// the result silently (an optional column's default taken instead).
void SightingParser::refuse_near_misses() const {
  const std::vector<std::string>& known = sighting_columns();
  const auto& header = r_.header();
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (std::find(known.begin(), known.end(), header[c]) != known.end()) continue;
    const std::string guess = closest_key(header[c], known);
    if (!guess.empty() && !r_.find(guess))
      r_.fail_header(c, "column '" + header[c] + "' is not a sightings column: did you mean '" +
                            guess + "'? (rename it; a column tcal does not read must not look like "
                            "one it does)");
  }
}

SightingParser::SightingParser(const CsvReader& reader, SightingRequirements req)
    : r_(reader), req_(std::move(req)) {
  id_ = r_.find("id");
  heading_ = r_.find("ins_heading_deg");
  pitch_ = r_.find("ins_pitch_deg");
  roll_ = r_.find("ins_roll_deg");
  enc_az_ = r_.find("encoder_az_deg");
  enc_el_ = r_.find("encoder_el_deg");
  if (req_.angle_targets) {
    tgt_az_ = r_.find("target_az_deg");
    tgt_el_ = r_.find("target_el_deg");
  }
  for (int k = 0; k < 6; ++k) pos_[k] = r_.find(kPositionColumns[k]);
  ra_ = r_.find("target_ra_deg");
  dec_ = r_.find("target_dec_deg");
  pm_ra_ = r_.find("target_pm_ra_mas_yr");
  pm_dec_ = r_.find("target_pm_dec_mas_yr");
  parallax_ = r_.find("target_parallax_mas");
  epoch_ = r_.find("target_epoch");
  body_ = r_.find("target_body");
  time_ = r_.find("time_utc");
  dut1_ = r_.find("dut1_s");
  pressure_ = r_.find("pressure_hpa");
  temperature_ = r_.find("temperature_c");
  humidity_ = r_.find("relative_humidity");
  wavelength_ = r_.find("wavelength_um");
  for (int k = 0; k < 3; ++k) rate_[k] = r_.find(kRateColumns[k]);
  refuse_near_misses();

  auto header_error = [&](const std::string& msg) { r_.fail_header(CsvReader::kNoColumn, msg); };
  const bool has_attitude = heading_ || pitch_ || roll_;
  if (req_.attitude || has_attitude)
    for (const auto& [col, name] :
         {std::pair{heading_, "ins_heading_deg"}, std::pair{pitch_, "ins_pitch_deg"},
          std::pair{roll_, "ins_roll_deg"}})
      if (!col) header_error(std::string("missing column '") + name + "'");
  if (enc_az_.has_value() != enc_el_.has_value())
    header_error(std::string("missing column '") + (enc_az_ ? "encoder_el_deg" : "encoder_az_deg") +
                 "'");
  if (req_.encoder && !enc_az_) header_error("missing columns 'encoder_az_deg', 'encoder_el_deg'");
  if (tgt_az_.has_value() != tgt_el_.has_value())
    header_error(std::string("missing column '") + (tgt_az_ ? "target_el_deg" : "target_az_deg") +
                 "'");
  // Position columns: the vehicle's three together, the target's three
  // together and only with the vehicle's.
  const int nveh = !!pos_[0] + !!pos_[1] + !!pos_[2], ntgt = !!pos_[3] + !!pos_[4] + !!pos_[5];
  if ((nveh != 0 && nveh != 3) || (ntgt != 0 && ntgt != 3) || (ntgt == 3 && nveh == 0)) {
    const std::string missing = list_columns(pos_, 0, ntgt == 0 ? 3 : 6, true);
    header_error("incomplete position columns: missing " + missing);
  }
  if (ra_.has_value() != dec_.has_value())
    header_error(std::string("missing column '") + (ra_ ? "target_dec_deg" : "target_ra_deg") +
                 "'");
  for (const auto& [col, name] :
       {std::pair{pm_ra_, "target_pm_ra_mas_yr"}, std::pair{pm_dec_, "target_pm_dec_mas_yr"},
        std::pair{parallax_, "target_parallax_mas"}, std::pair{epoch_, "target_epoch"}})
    if (col && !ra_)
      header_error(std::string("column '") + name + "' needs 'target_ra_deg', 'target_dec_deg'");
  if (ra_ || body_) {
    const char* what = ra_ ? "'target_ra_deg'" : "'target_body'";
    if (!time_)
      header_error(std::string("celestial targets (") + what + ") need column 'time_utc'");
    if (nveh != 3)
      header_error(std::string("celestial targets (") + what +
                   ") need the vehicle position columns 'vehicle_lat_deg', 'vehicle_lon_deg', "
                   "'vehicle_h_m'");
  }
  const int nrate = rate_[0].has_value() + rate_[1].has_value() + rate_[2].has_value();
  if (nrate != 0 && nrate != 3)
    header_error(
        "give all three rate columns 'ins_heading_rate_deg_s', 'ins_pitch_rate_deg_s', "
        "'ins_roll_rate_deg_s' or none");
  if (!req_.lever_arm_i_m.isZero() && ntgt == 3 && !heading_ && !req_.fixed_attitude)
    header_error(
        "a lever arm needs the INS attitude: columns 'ins_heading_deg', 'ins_pitch_deg', "
        "'ins_roll_deg' (or tcal target --attitude)");
  if (req_.target && !has_target())
    header_error(std::string("no target columns: give ") +
                 (req_.angle_targets ? "'target_az_deg', 'target_el_deg', " : "") +
                 "the six position columns, 'target_ra_deg', 'target_dec_deg' or 'target_body'");
}

Sighting SightingParser::parse(const CsvRow& row) const {
  Sighting s;
  s.line = row.line;
  s.id = id_ && !row.fields[*id_].empty() ? row.fields[*id_] : std::to_string(row.index);
  if (time_ && !row.fields[*time_].empty()) {
    try {
      s.time_utc_ns = parse_iso8601_utc_ns(row.fields[*time_]);
    } catch (const InputError& e) {
      r_.fail(row, *time_, e.what());
    }
  }
  auto ranged = [&](std::size_t col, double lo, double hi) {
    const double v = r_.number(row, col);
    if (v < lo || v > hi)
      r_.fail(row, col,
              "column '" + r_.header()[col] +
                  "': " + (std::abs(v) < 1e9 ? format_fixed(v, 6) : fmt::format("{:g}", v)) +
                  " is outside [" + format_fixed(lo, 0) + ", " + format_fixed(hi, 0) + "]");
    return v;
  };
  if (heading_) {
    s.attitude.heading_deg = ranged(*heading_, -360, 720);  // like the azimuths
    s.attitude.pitch_deg = ranged(*pitch_, -90, 90);
    s.attitude.roll_deg = ranged(*roll_, -180, 180);
  } else if (req_.fixed_attitude) {
    s.attitude = *req_.fixed_attitude;
  }

  if (rate_[0]) {
    int filled = 0;
    for (const auto& c : rate_) filled += !row.fields[*c].empty();
    if (filled != 0 && filled != 3)
      for (const auto& c : rate_)
        if (row.fields[*c].empty()) r_.fail(row, *c, "rate column is empty");
    if (filled == 3)
      s.ins_rate_deg_s = Eigen::Vector3d(r_.number(row, *rate_[0]), r_.number(row, *rate_[1]),
                                         r_.number(row, *rate_[2]));
  }
  auto pair_filled = [&](std::size_t a, std::size_t b, bool required, const char* what) {
    const bool fa = !row.fields[a].empty(), fb = !row.fields[b].empty();
    if (fa != fb) r_.fail(row, fa ? b : a, std::string("half of the ") + what + " is empty");
    if (!fa && required) r_.fail(row, a, std::string("the ") + what + " is empty");
    return fa;
  };
  if (enc_az_ && pair_filled(*enc_az_, *enc_el_, req_.encoder, "encoder reading"))
    s.encoder = AzElDeg{ranged(*enc_az_, -360, 720), ranged(*enc_el_, -90, 90)};

  const bool other_targets = pos_[3] || ra_ || body_;
  if (tgt_az_ &&
      pair_filled(*tgt_az_, *tgt_el_, req_.target && !other_targets, "target angle pair")) {
    s.target_n = AzElDeg{ranged(*tgt_az_, -360, 720), ranged(*tgt_el_, -90, 90)};
    s.target_source = TargetSource::angles;
  }
  // The group's cells all filled (true), all empty (false), else an error.
  auto group_filled = [&](int from, int to, const char* what) {
    int filled = 0;
    for (int k = from; k < to; ++k) filled += !row.fields[*pos_[k]].empty();
    if (filled != 0 && filled != to - from)
      for (int k = from; k < to; ++k)
        if (row.fields[*pos_[k]].empty())
          r_.fail(row, *pos_[k], std::string("the ") + what + " is incomplete");
    return filled != 0;
  };
  // `tcal sightings` leaves the height empty where the INS log's fix had
  // none (an NMEA GGA without altitude or geoid separation): such a row
  // serves targets given by angles, and is refused for any that needs the
  // vehicle's position.
  const bool no_height = pos_[0] && !row.fields[*pos_[0]].empty() &&
                         !row.fields[*pos_[1]].empty() && row.fields[*pos_[2]].empty();
  const bool vehicle = pos_[0] && !no_height && group_filled(0, 3, "vehicle position");
  if (vehicle)
    s.vehicle_position = GeodeticPosition{ranged(*pos_[0], -90, 90), ranged(*pos_[1], -540, 540),
                                          ranged(*pos_[2], kMinHeightM, kMaxHeightM)};
  if (no_height) {
    ranged(*pos_[0], -90, 90);
    ranged(*pos_[1], -540, 540);
  }
  const bool target_pos = pos_[3] && group_filled(3, 6, "target position");
  const bool celestial =
      (ra_ && !row.fields[*ra_].empty()) || (body_ && !row.fields[*body_].empty());
  if (no_height && (target_pos || celestial))
    r_.fail(row, *pos_[2],
            "the vehicle height is empty (the INS log's fix had no altitude or geoid "
            "separation): a target given by position or a celestial target needs it");
  if (target_pos) {
    if (!vehicle) r_.fail(row, *pos_[0], "the vehicle position is empty");
    const GeodeticPosition tgt{ranged(*pos_[3], -90, 90), ranged(*pos_[4], -540, 540),
                               ranged(*pos_[5], kMinHeightM, kMaxHeightM)};
    s.target_position = tgt;
    TargetAngles ta;
    try {
      ta = target_angles_from_centre(*s.vehicle_position, s.attitude, req_.lever_arm_i_m, tgt,
                                     req_.refraction_k);
    } catch (const InputError& e) {
      r_.fail(row, *pos_[3], e.what());
    }
    s.range_m = ta.range_m;
    if (!s.target_n) {
      s.target_n = ta.azel();
      s.target_source = TargetSource::positions;
    }
  }
  parse_celestial(row, s);
  if (req_.target && !s.target_n) {
    const std::size_t at = tgt_az_ ? *tgt_az_ : pos_[3] ? *pos_[3] : ra_ ? *ra_ : *body_;
    r_.fail(row, at,
            pos_[3] && !tgt_az_ && !ra_ && !body_ ? "the target position is empty"
                                                  : "the row gives no target");
  }
  return s;
}

void SightingParser::parse_celestial(const CsvRow& row, Sighting& s) const {
  const bool star = ra_ && (!row.fields[*ra_].empty() || !row.fields[*dec_].empty());
  if (star && (row.fields[*ra_].empty() || row.fields[*dec_].empty()))
    r_.fail(row, row.fields[*ra_].empty() ? *ra_ : *dec_,
            "half of the target RA/Dec pair is empty");
  const bool body = body_ && row.fields[*body_].find_first_not_of(" \t") != std::string::npos;
  if (!star && !body) return;
  const std::size_t at = star ? *ra_ : *body_;
  if (star && body) r_.fail(row, *body_, "both a star (target_ra_deg) and a body are given");
  if (s.target_position)
    r_.fail(row, at, "both a target position and a celestial target are given");
  if (s.target_source == TargetSource::angles) return;  // angle columns first
  if (!s.vehicle_position) r_.fail(row, *pos_[0], "a celestial target needs the vehicle position");
  if (row.fields[*time_].empty()) r_.fail(row, *time_, "a celestial target needs 'time_utc'");

  auto optional_in = [&](const std::optional<std::size_t>& col, double lo, double hi, double dflt) {
    if (!col) return dflt;
    const auto v = r_.optional_number(row, *col);
    if (!v) return dflt;
    if (*v < lo || *v > hi)
      r_.fail(row, *col,
              "column '" + r_.header()[*col] +
                  "': " + (std::abs(*v) < 1e9 ? format_fixed(*v, 6) : fmt::format("{:g}", *v)) +
                  " is outside [" + format_fixed(lo, lo == 0.1 ? 1 : 0) + ", " +
                  format_fixed(hi, 0) + "]");
    return *v;
  };
  ObservingConditions c;
  try {
    c.utc = parse_utc(row.fields[*time_]);
  } catch (const InputError& e) {
    r_.fail(row, *time_, e.what());
  }
  c.site = *s.vehicle_position;
  c.dut1_s = optional_in(dut1_, -1, 1, 0.0);
  const Weather std_atm = standard_atmosphere(c.site.h_m);
  c.weather.pressure_hpa = optional_in(pressure_, 0, 2000, std_atm.pressure_hpa);
  c.weather.temperature_c = optional_in(temperature_, -100, 80, std_atm.temperature_c);
  c.weather.relative_humidity = optional_in(humidity_, 0, 1, std_atm.relative_humidity);
  c.wavelength_um = optional_in(wavelength_, 0.1, 1e6, req_.wavelength_um);
  ObservedPlace o;
  try {
    if (star) {
      Star st;
      st.ra_deg = optional_in(ra_, -360, 720, 0.0);
      st.dec_deg = optional_in(dec_, -90, 90, 0.0);
      st.pm_ra_cosdec_mas_yr = optional_in(pm_ra_, -1e5, 1e5, 0.0);
      st.pm_dec_mas_yr = optional_in(pm_dec_, -1e5, 1e5, 0.0);
      st.parallax_mas = optional_in(parallax_, 0, 1000, 0.0);
      st.epoch_jyear = optional_in(epoch_, 1000, 3000, 2000.0);
      o = observe_star(st, c);
      s.target_source = TargetSource::star;
    } else {
      Body b{};
      try {
        b = parse_body(row.fields[*body_]);
      } catch (const InputError& e) {
        r_.fail(row, *body_, e.what());
      }
      o = observe_body(b, c);
      s.target_source = TargetSource::body;
    }
  } catch (const InputError& e) {
    if (e.line() == 0) r_.fail(row, at, e.what());  // from celestial.cpp: locate it
    throw;
  }
  s.target_n = o.azel();
  s.time_dubious = o.dubious_year;
  dubious_rows_ += o.dubious_year;
}

std::size_t for_each_sighting(std::istream& in, const std::string& source, SightingRequirements req,
                              const std::function<void(const Sighting&)>& each) {
  CsvReader reader(in, source);
  SightingParser parser(reader, req);
  std::size_t n = 0;
  CsvRow row;
  while (reader.next(row)) {
    each(parser.parse(row));
    ++n;
  }
  if (n == 0) throw InputError(source, 0, 0, "no data rows after the header");
  return n;
}

std::vector<Sighting> read_sightings(std::istream& in, const std::string& source,
                                     SightingRequirements req) {
  std::vector<Sighting> out;
  for_each_sighting(in, source, std::move(req), [&](const Sighting& s) { out.push_back(s); });
  return out;
}

std::vector<Sighting> read_sightings(const std::string& path, SightingRequirements req) {
  if (path == "-") return read_sightings(std::cin, "<stdin>", req);
  std::ifstream in = open_input_file(path);
  return read_sightings(in, path, req);
}

}  // namespace tcal
