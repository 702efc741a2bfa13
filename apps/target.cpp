// tcal target: azimuth, elevation and slant range between WGS84 positions.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli_common.hpp"
#include "tcal/error.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/number.hpp"

namespace tcal::cli {
namespace {

GeodeticPosition parse_position(const std::string& text, const std::string& flag) {
  // Exactly three numbers separated by commas (tcal/number.hpp syntax, no
  // blanks): "1,2,3," and "0x1,2,3" are refused.
  GeodeticPosition p;
  double v[3];
  std::size_t start = 0;
  for (int n = 0; n < 3; ++n) {
    const std::size_t comma = text.find(',', start);
    if ((n < 2) != (comma != std::string::npos))
      throw InputError(flag + ": expected LAT,LON,H (three numbers separated by commas)");
    const std::string part = text.substr(start, comma == std::string::npos ? comma : comma - start);
    const ParsedNumber parsed = parse_number(part);
    if (parsed.status != NumberStatus::ok)
      throw InputError(flag + ": '" + part + "' " + describe(parsed.status));
    v[n] = parsed.value;
    start = comma + 1;
  }
  p = {v[0], v[1], v[2]};
  validate_position(p, flag);
  return p;
}

}  // namespace

void register_target(CLI::App& app, Action& action) {
  struct Opts {
    std::string from, to, input;
    std::optional<std::string> output;
    double refraction_k = 0.0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "target",
      "target azimuth, elevation (frame n) and slant range from WGS84 positions: one pair by "
      "--from/--to, or each row of a CSV with the six position columns");
  auto* from = cmd->add_option("--from", o->from, "vehicle LAT,LON,H (deg, deg, m ellipsoidal)");
  auto* to = cmd->add_option("--to", o->to, "target LAT,LON,H (deg, deg, m ellipsoidal)");
  from->needs(to);
  to->needs(from);
  auto* in = cmd->add_option("POSITIONS.csv", o->input,
                             "CSV with vehicle_lat_deg ... target_h_m ('-' for standard input)");
  in->excludes(from);
  in->excludes(to);
  cmd->add_option("-o,--output", o->output, "output CSV (default: standard output)");
  add_refraction_option(*cmd, o->refraction_k);
  cmd->callback([o, &action] {
    if (o->input.empty() && o->from.empty())
      throw CLI::ValidationError("give --from and --to, or a POSITIONS.csv");
    action = [o] {
      if (!o->from.empty()) {
        const TargetAngles t = target_angles(parse_position(o->from, "--from"),
                                             parse_position(o->to, "--to"), o->refraction_k);
        std::cout << "target_az_deg,target_el_deg,range_m\n"
                  << format_fixed(t.az_deg) << ',' << format_fixed(t.el_deg) << ','
                  << format_fixed(t.range_m, 4) << '\n';
        return 0;
      }
      std::size_t cols[6];
      const CsvReader* rd = nullptr;
      filter_csv(
          o->input, o->output, {"target_az_deg", "target_el_deg", "range_m"},
          [&](CsvReader& r) {
            const char* names[6] = {"vehicle_lat_deg", "vehicle_lon_deg", "vehicle_h_m",
                                    "target_lat_deg",  "target_lon_deg",  "target_h_m"};
            for (int k = 0; k < 6; ++k) {
              const auto c = r.find(names[k]);
              if (!c)
                r.fail_header(CsvReader::kNoColumn,
                              std::string("missing column '") + names[k] + "'");
              cols[k] = *c;
            }
            rd = &r;
          },
          [&](const CsvRow& row, std::vector<std::string>& out) {
            double v[6];
            for (int k = 0; k < 6; ++k) v[k] = rd->number(row, cols[k]);
            const GeodeticPosition veh{v[0], v[1], v[2]}, tgt{v[3], v[4], v[5]};
            TargetAngles t;
            try {
              validate_position(veh, "vehicle position");
              validate_position(tgt, "target position");
              t = target_angles(veh, tgt, o->refraction_k);
            } catch (const InputError& e) {
              rd->fail(row, cols[std::string(e.what()).rfind("vehicle", 0) == 0 ? 0 : 3], e.what());
            }
            out[0] = format_fixed(t.az_deg);
            out[1] = format_fixed(t.el_deg);
            out[2] = format_fixed(t.range_m, 4);
          });
      return 0;
    };
  });
}

}  // namespace tcal::cli
