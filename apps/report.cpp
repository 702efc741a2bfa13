// tcal report: one self-contained HTML page of a calibration, its residuals
// and its verification (tcal/report.hpp).
#include "tcal/report.hpp"

#include <iostream>
#include <optional>

#include "cli_common.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"
#include "tcal/input_file.hpp"

namespace tcal::cli {

void register_report(CLI::App& app, Action& action) {
  struct Opts {
    std::string calibration, output;
    std::optional<std::string> residuals, sightings, verify, in_service;
    double fov = 1.0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "report",
      "an HTML report of a calibration: terms, σ, correlations, residual plots, verification");
  cmd->add_option("CAL.json", o->calibration, "calibration JSON (fine or coarse)")->required();
  cmd->add_option("--residuals", o->residuals, "residuals CSV of tcal fine --residuals");
  cmd->add_option("--sightings", o->sightings,
                  "the sightings CSV the fine calibration read, for the residuals against encoder "
                  "azimuth and elevation (joined by line)");
  cmd->add_option("--verify", o->verify, "verification table of tcal verify --csv");
  cmd->add_option("--fov", o->fov, "field of view of the tracker, deg (the boxes of the plots)")
      ->check(positive_up_to(180))
      ->capture_default_str();
  cmd->add_option("--in-service", o->in_service,
                  "a check's JSON (tcal check --json) or a monitor's lines (tcal monitor "
                  "--residuals)");
  cmd->add_option("-o,--output", o->output, "the HTML file ('-' for standard output)")->required();
  cmd->callback([o, &action] {
    action = [o] {
      if (o->sightings && !o->residuals)
        throw InputError("--sightings: needs --residuals (the sightings only place the residuals)");
      ReportInput in;
      const std::string text = read_text_file(o->calibration);
      in.calibration = parse_calibration(text, o->calibration);
      in.calibration_source = o->calibration;
      in.fov_deg = o->fov;
      if (o->residuals) {
        auto f = open_input(*o->residuals);
        in.residuals = read_residuals(*f, *o->residuals);
        in.residuals_source = *o->residuals;
        if (o->sightings) {
          auto s = open_input(*o->sightings);
          join_encoder_readings(*in.residuals, *s, *o->sightings);
        }
      }
      if (o->in_service) {
        auto f = open_input(*o->in_service);
        in.in_service = read_in_service(*f, *o->in_service);
        in.in_service_source = *o->in_service;
      }
      if (o->verify) {
        auto f = open_input(*o->verify);
        in.verify = read_verify_table(*f, *o->verify);
        in.verify_source = *o->verify;
      }
      // Rendered whole before the output is opened: bad input leaves nothing.
      const std::string html = render_report(in, text);
      write_file_atomically(o->output, html);
      if (o->output != "-") std::cout << "wrote " << o->output << "\n";
      return 0;
    };
  });
}

}  // namespace tcal::cli
