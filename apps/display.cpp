// tcal display: geographic display values from encoder readings (SPEC section 4).
#include <optional>

#include "cli_common.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/pointing.hpp"
#include "tcal/sightings.hpp"

namespace tcal::cli {

void register_display(CLI::App& app, Action& action) {
  auto o = std::make_shared<CalibratedFilterOptions>();
  auto* cmd = app.add_subcommand(
      "display",
      "target angles in n (display_az_deg, display_el_deg) from encoder readings, and their "
      "errors where the target is known");
  add_calibrated_filter_options(*cmd, *o, "SIGHTINGS.csv",
                                "CSV with INS attitude and encoder readings");
  cmd->callback([o, &action] {
    action = [o] {
      const Calibration cal = read_calibration(o->calibration);
      SightingRequirements req{true, false, o->refraction_k};
      req.lever_arm_i_m = lever_arm_from(o->lever_arm, cal.lever_arm_i_m);
      req.wavelength_um = o->wavelength_um;
      std::optional<SightingParser> parser;
      filter_csv(
          o->input, o->output,
          {"display_az_deg", "display_el_deg", "error_az_deg", "error_el_deg", "error_deg"},
          [&](CsvReader& r) {
            parser.emplace(r, req);
          },
          [&](const CsvRow& row, std::vector<std::string>& out) {
            const Sighting s = parser->parse(row);
            const AzElDeg shown = display(cal, attitude_at(s, cal.latency_s), *s.encoder);
            out[0] = format_fixed(shown.az_deg);
            out[1] = format_fixed(shown.el_deg);
            if (s.target_n) {
              const PointingError e = pointing_error(shown, *s.target_n);
              out[2] = format_fixed(e.az_deg);
              out[3] = format_fixed(e.el_deg);
              out[4] = format_fixed(e.total_deg);
            }
          });
      warn_dubious_time(parser->dubious_time_rows());
      return 0;
    };
  });
}

}  // namespace tcal::cli
