// tcal monitor (issue 29 part 3, docs/in-service.md): a stored calibration
// watched over a stream of sightings. One JSON line per event on standard
// output, flushed as it happens; a summary line at the end. Degrees at the
// interface (monitor.hpp).
#include "tcal/monitor.hpp"

#include <fmt/format.h>

#include <fstream>
#include <iostream>
#include <optional>

#include "cli_common.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/error.hpp"
#include "tcal/input_file.hpp"
#include "tcal/json_file.hpp"
#include "tcal/sightings.hpp"

namespace tcal::cli {

void register_monitor(CLI::App& app, Action& action) {
  struct Opts {
    std::string calibration, input = "-";
    std::optional<std::string> output, lever_arm;
    double refraction_k = 0.0, wavelength_um = kDefaultWavelengthUm;
    double arl0 = MonitorOptions{}.arl0, k = MonitorOptions{}.k;
    std::int64_t window = static_cast<std::int64_t>(MonitorOptions{}.window), every = 0;
    bool residuals = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "monitor",
      "watch a stored calibration over a stream of sightings: CUSUM alarms and a sliding-window "
      "correction, one JSON line per event (exit 0 no alarm, 3 alarm)");
  cmd->add_option("--calibration,-c", o->calibration, "calibration JSON (tcal fine)")->required();
  cmd->add_option("SIGHTINGS.csv", o->input,
                  "sightings with encoder readings and known targets; '-' or none: standard input, "
                  "read as rows arrive");
  cmd->add_option("--arl", o->arl0,
                  "in-control average run length of the detector, in sightings (mean sightings "
                  "between false alarms)")
      ->capture_default_str()
      ->check(finite_in(2, 1e15));
  cmd->add_option("--k", o->k, "the CUSUM's reference value on d²/2 − 1")
      ->capture_default_str()
      ->check(finite_in(0, 100));
  cmd->add_option("--window", o->window, "sightings in the sliding window of the correction")
      ->capture_default_str()
      ->check(whole_in(3, 10'000'000));
  cmd->add_option("--every", o->every, "an estimate event every M sightings (0: at alarms only)")
      ->capture_default_str()
      ->check(whole_in(0, 1'000'000'000));
  cmd->add_flag("--residuals", o->residuals,
                "a 'sighting' event for every sighting (its d² and the detector statistic)");
  cmd->add_option("-o,--output", o->output, "also write the summary as JSON to this file");
  add_refraction_option(*cmd, o->refraction_k);
  add_lever_arm_option(*cmd, o->lever_arm, "the calibration's lever_arm_i_m");
  add_wavelength_option(*cmd, o->wavelength_um);
  cmd->callback([o, &action] {
    action = [o] {
      std::vector<NamedOutput> outputs{{"standard output", "-"}};
      if (o->output) outputs.push_back({"-o", *o->output});
      check_distinct_outputs(outputs);
      const ReadCalibration rc = read_with_uncertainty(o->calibration);
      SightingRequirements req{true, true, o->refraction_k};
      req.lever_arm_i_m = lever_arm_from(o->lever_arm, rc.cal.lever_arm_i_m);
      req.wavelength_um = o->wavelength_um;
      MonitorOptions mo;
      mo.arl0 = o->arl0;
      mo.k = o->k;
      mo.window = static_cast<std::size_t>(o->window);
      mo.every = static_cast<std::size_t>(o->every);
      Monitor m(rc.cal, rc.u, mo);
      std::size_t dubious = 0;
      auto each = [&](const Sighting& s) {
        dubious += s.time_dubious;
        for (const MonitorEvent& e : m.feed(s)) {
          if (e.kind == MonitorEvent::Kind::sighting && !o->residuals) continue;
          std::cout << m.to_json(e).dump() << '\n' << std::flush;
        }
      };
      if (o->input == "-") {
        for_each_sighting(std::cin, "<stdin>", req, each);
      } else {
        std::ifstream in = open_input_file(o->input);
        for_each_sighting(in, o->input, req, each);
      }
      warn_dubious_time(dubious);
      const nlohmann::ordered_json sum = m.summary();
      if (o->output) {
        OutputFile f(*o->output);
        f.stream() << sum.dump(2) << "\n";
        f.commit();
      }
      std::cout << sum.dump() << '\n' << std::flush;
      return m.alarms() ? 3 : 0;
    };
  });
}

}  // namespace tcal::cli
