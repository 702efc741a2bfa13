// tcal guide: digital guidance — encoder commands for targets (SPEC section 4).
#include <fmt/format.h>

#include <cmath>
#include <optional>

#include "cli_common.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"
#include "tcal/pointing.hpp"
#include "tcal/sightings.hpp"

namespace tcal::cli {

void register_guide(CLI::App& app, Action& action) {
  auto o = std::make_shared<CalibratedFilterOptions>();
  auto* cmd = app.add_subcommand(
      "guide", "encoder commands (command_az_deg, command_el_deg) for the targets of a CSV");
  add_calibrated_filter_options(*cmd, *o, "TARGETS.csv",
                                "CSV with INS attitude and target angles or positions");
  cmd->callback([o, &action] {
    action = [o] {
      const Calibration cal = read_calibration(o->calibration);
      SightingRequirements req{false, true, o->refraction_k};
      req.lever_arm_i_m = lever_arm_from(o->lever_arm, cal.lever_arm_i_m);
      req.wavelength_um = o->wavelength_um;
      std::optional<SightingParser> parser;
      filter_csv(
          o->input, o->output, {"command_az_deg", "command_el_deg"},
          [&](CsvReader& r) {
            parser.emplace(r, req);
          },
          [&](const CsvRow& row, std::vector<std::string>& out) {
            const Sighting s = parser->parse(row);
            const AzElDeg cmd = guide(cal, attitude_at(s, cal.latency_s), *s.target_n);
            out[0] = format_fixed(cmd.az_deg);
            out[1] = format_fixed(cmd.el_deg);
          });
      warn_dubious_time(parser->dubious_time_rows());
      return 0;
    };
  });
}

}  // namespace tcal::cli
