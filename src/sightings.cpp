#include "tcal/sightings.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <iostream>

#include "tcal/error.hpp"
#include "tcal/json_file.hpp"

namespace tcal {
namespace {
constexpr const char* kPositionColumns[6] = {"vehicle_lat_deg", "vehicle_lon_deg", "vehicle_h_m",
                                             "target_lat_deg",  "target_lon_deg",  "target_h_m"};
constexpr const char* kRateColumns[3] = {"ins_heading_rate_deg_s", "ins_pitch_rate_deg_s",
                                         "ins_roll_rate_deg_s"};
}  // namespace

Attitude attitude_at(const Sighting& s, double latency_s) {
  if (!s.ins_rate_deg_s) return s.attitude;
  const Eigen::Vector3d& r = *s.ins_rate_deg_s;
  return {s.attitude.heading_deg + r[0] * latency_s, s.attitude.pitch_deg + r[1] * latency_s,
          s.attitude.roll_deg + r[2] * latency_s};
}

SightingParser::SightingParser(const CsvReader& reader, SightingRequirements req)
    : r_(reader), req_(req) {
  id_ = r_.find("id");
  heading_ = r_.find("ins_heading_deg");
  pitch_ = r_.find("ins_pitch_deg");
  roll_ = r_.find("ins_roll_deg");
  enc_az_ = r_.find("encoder_az_deg");
  enc_el_ = r_.find("encoder_el_deg");
  tgt_az_ = r_.find("target_az_deg");
  tgt_el_ = r_.find("target_el_deg");
  for (int k = 0; k < 6; ++k) pos_[k] = r_.find(kPositionColumns[k]);
  for (int k = 0; k < 3; ++k) rate_[k] = r_.find(kRateColumns[k]);

  auto header_error = [&](const std::string& msg) { r_.fail_header(CsvReader::kNoColumn, msg); };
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
  int npos = 0;
  for (const auto& p : pos_) npos += p.has_value();
  if (npos != 0 && npos != 6) {
    std::string missing;
    for (int k = 0; k < 6; ++k)
      if (!pos_[k])
        missing += std::string(missing.empty() ? "'" : ", '") + kPositionColumns[k] + "'";
    header_error("incomplete position columns: missing " + missing);
  }
  const int nrate = rate_[0].has_value() + rate_[1].has_value() + rate_[2].has_value();
  if (nrate != 0 && nrate != 3)
    header_error(
        "give all three rate columns 'ins_heading_rate_deg_s', 'ins_pitch_rate_deg_s', "
        "'ins_roll_rate_deg_s' or none");
  if (req_.target && !has_target())
    header_error(
        "no target columns: give 'target_az_deg', 'target_el_deg' or the six position columns");
}

Sighting SightingParser::parse(const CsvRow& row) const {
  Sighting s;
  s.line = row.line;
  s.id = id_ && !row.fields[*id_].empty() ? row.fields[*id_] : std::to_string(row.index);
  auto ranged = [&](std::size_t col, double lo, double hi) {
    const double v = r_.number(row, col);
    if (v < lo || v > hi)
      r_.fail(row, col,
              "column '" + r_.header()[col] +
                  "': " + (std::abs(v) < 1e9 ? format_fixed(v, 6) : fmt::format("{:g}", v)) +
                  " is outside [" + format_fixed(lo, 0) + ", " + format_fixed(hi, 0) + "]");
    return v;
  };
  s.attitude.heading_deg = ranged(*heading_, -360, 720);  // like the azimuths
  s.attitude.pitch_deg = ranged(*pitch_, -90, 90);
  s.attitude.roll_deg = ranged(*roll_, -180, 180);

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

  bool have_target = false;
  if (tgt_az_ && pair_filled(*tgt_az_, *tgt_el_, req_.target && !pos_[0], "target angle pair")) {
    s.target_n = AzElDeg{ranged(*tgt_az_, -360, 720), ranged(*tgt_el_, -90, 90)};
    have_target = true;
  }
  if (pos_[0]) {
    int filled = 0;
    for (const auto& p : pos_) filled += !row.fields[*p].empty();
    if (filled != 0 && filled != 6) {
      for (const auto& p : pos_)
        if (row.fields[*p].empty()) r_.fail(row, *p, "position column is empty");
    }
    if (filled == 0 && req_.target && !have_target)
      r_.fail(row, *pos_[0], "the target position is empty");
    if (filled == 6) {
      const GeodeticPosition veh{ranged(*pos_[0], -90, 90), ranged(*pos_[1], -540, 540),
                                 ranged(*pos_[2], kMinHeightM, kMaxHeightM)};
      const GeodeticPosition tgt{ranged(*pos_[3], -90, 90), ranged(*pos_[4], -540, 540),
                                 ranged(*pos_[5], kMinHeightM, kMaxHeightM)};
      s.vehicle_position = veh;
      s.target_position = tgt;
      TargetAngles ta;
      try {
        ta = target_angles(veh, tgt, req_.refraction_k);
      } catch (const InputError& e) {
        r_.fail(row, *pos_[3], e.what());
      }
      s.range_m = ta.range_m;
      if (!have_target) s.target_n = ta.azel();
    }
  }
  return s;
}

std::vector<Sighting> read_sightings(std::istream& in, const std::string& source,
                                     SightingRequirements req) {
  CsvReader reader(in, source);
  SightingParser parser(reader, req);
  std::vector<Sighting> out;
  CsvRow row;
  while (reader.next(row)) out.push_back(parser.parse(row));
  if (out.empty()) throw InputError(source, 0, 0, "no data rows after the header");
  return out;
}

std::vector<Sighting> read_sightings(const std::string& path, SightingRequirements req) {
  if (path == "-") return read_sightings(std::cin, "<stdin>", req);
  std::ifstream in = open_input_file(path);
  return read_sightings(in, path, req);
}

}  // namespace tcal
