// tcal target: azimuth, elevation and slant range between WGS84 positions
// (SPEC section 4), and observed az/el of stars and solar-system bodies
// (SPEC 5.3).
#include <cmath>
#include <iostream>
#include <optional>

#include "cli_common.hpp"
#include "tcal/celestial.hpp"
#include "tcal/error.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/lever_arm.hpp"
#include "tcal/sightings.hpp"

namespace tcal::cli {
namespace {

GeodeticPosition parse_position(const std::string& text, const std::string& flag) {
  const auto v = parse_numbers(text, flag, 3, "LAT,LON,H");
  const GeodeticPosition p{v[0], v[1], v[2]};
  validate_position(p, flag);
  return p;
}

std::optional<Attitude> parse_attitude(const std::optional<std::string>& text) {
  if (!text) return std::nullopt;
  const auto v = parse_numbers(*text, "--attitude", 3, "H,P,R");
  if (std::abs(v[1]) > 90 || std::abs(v[2]) > 180)
    throw InputError("--attitude: pitch must be within [-90, 90] and roll within [-180, 180]");
  return Attitude{v[0], v[1], v[2]};
}

}  // namespace

void register_target(CLI::App& app, Action& action) {
  struct Opts {
    std::string from, to, input, at, body;
    std::optional<std::string> output, lever_arm, attitude;
    std::optional<double> ra, dec, pressure, temperature, humidity;
    double pm_ra = 0, pm_dec = 0, parallax = 0, epoch = 2000.0, dut1 = 0;
    double refraction_k = 0.0, wavelength_um = kDefaultWavelengthUm;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "target",
      "target azimuth, elevation (frame n) and slant range from WGS84 positions (--from/--to), "
      "the observed azimuth and elevation of a star or body (--from/--at with --ra/--dec or "
      "--body), or either for each row of a CSV");
  auto* from = cmd->add_option("--from", o->from, "vehicle LAT,LON,H (deg, deg, m ellipsoidal)");
  auto* to = cmd->add_option("--to", o->to, "target LAT,LON,H (deg, deg, m ellipsoidal)");
  auto* at = cmd->add_option("--at", o->at, "time of a celestial sighting, ISO 8601 UTC");
  auto* ra = cmd->add_option("--ra", o->ra, "star's ICRS right ascension, deg")
                 ->check(finite_in(-360.0, 720.0));
  auto* dec = cmd->add_option("--dec", o->dec, "star's ICRS declination, deg")
                  ->check(finite_in(-90.0, 90.0));
  auto* pm_ra =
      cmd->add_option("--pm-ra", o->pm_ra, "star's proper motion in RA (mu_a cos d), mas/yr")
          ->check(finite_in(-1e5, 1e5));
  auto* pm_dec = cmd->add_option("--pm-dec", o->pm_dec, "star's proper motion in Dec, mas/yr")
                     ->check(finite_in(-1e5, 1e5));
  auto* plx = cmd->add_option("--parallax", o->parallax, "star's parallax, mas (0: unknown)")
                  ->check(finite_in(0.0, 1000.0));
  auto* epoch = cmd->add_option("--epoch", o->epoch, "epoch of the star's position, Julian year")
                    ->check(finite_in(1000.0, 3000.0))
                    ->capture_default_str();
  auto* body = cmd->add_option(
      "--body", o->body, "sun, moon, mercury, venus, mars, jupiter, saturn, uranus or neptune");
  auto* pres = cmd->add_option("--pressure", o->pressure,
                               "pressure at the vehicle, hPa (default: standard atmosphere at its "
                               "height; 0 turns refraction off)")
                   ->check(finite_in(0.0, 2000.0));
  auto* temp = cmd->add_option("--temperature", o->temperature,
                               "air temperature, deg C (default: standard atmosphere)")
                   ->check(finite_in(-100.0, 80.0));
  auto* hum = cmd->add_option("--humidity", o->humidity, "relative humidity 0-1 (default 0.5)")
                  ->check(finite_in(0.0, 1.0));
  auto* dut1 =
      cmd->add_option("--dut1", o->dut1, "UT1 - UTC, seconds")->check(finite_in(-1.0, 1.0));
  auto* in = cmd->add_option("POSITIONS.csv", o->input,
                             "CSV with vehicle and target positions or celestial target columns "
                             "('-' for standard input)");
  cmd->add_option(
      "--attitude", o->attitude,
      "INS attitude H,P,R (deg) for the lever arm: with --from/--to, or for a CSV without "
      "the ins_* attitude columns");
  for (auto* opt : {from, to, at}) in->excludes(opt);
  to->needs(from);
  to->excludes(at);
  at->needs(from);
  ra->needs(dec);
  dec->needs(ra);
  ra->needs(at);
  body->needs(at);
  body->excludes(ra);
  for (auto* opt : {pm_ra, pm_dec, plx, epoch}) opt->needs(ra);
  for (auto* opt : {pres, temp, hum, dut1}) opt->needs(at);
  cmd->add_option("-o,--output", o->output, "output CSV (default: standard output)");
  add_refraction_option(*cmd, o->refraction_k);
  add_lever_arm_option(*cmd, o->lever_arm, "0; needs the INS attitude");
  add_wavelength_option(*cmd, o->wavelength_um);
  cmd->callback([o, &action] {
    if (o->input.empty() && o->from.empty())
      throw CLI::ValidationError("give --from and --to, --from and --at, or a POSITIONS.csv");
    if (!o->from.empty() && o->to.empty() && o->at.empty())
      throw CLI::ValidationError("--from needs --to (a position) or --at (a celestial target)");
    if (!o->at.empty() && !o->ra && o->body.empty())
      throw CLI::ValidationError("--at needs --ra/--dec (a star) or --body");
    action = [o] {
      const Eigen::Vector3d lever = lever_arm_from(o->lever_arm, Eigen::Vector3d::Zero());
      const std::optional<Attitude> attitude = parse_attitude(o->attitude);
      if (!o->to.empty()) {
        if (!lever.isZero() && !attitude)
          throw InputError("--lever-arm: needs the INS attitude, --attitude H,P,R");
        const TargetAngles t = target_angles_from_centre(
            parse_position(o->from, "--from"), attitude.value_or(Attitude{}), lever,
            parse_position(o->to, "--to"), o->refraction_k);
        std::cout << "target_az_deg,target_el_deg,range_m\n"
                  << format_fixed(t.az_deg) << ',' << format_fixed(t.el_deg) << ','
                  << format_fixed(t.range_m, 4) << '\n';
        return 0;
      }
      if (!o->at.empty()) {
        ObservingConditions c;
        c.site = parse_position(o->from, "--from");
        try {
          c.utc = parse_utc(o->at);
        } catch (const InputError& e) {
          throw InputError(std::string("--at: ") + e.what());
        }
        c.dut1_s = o->dut1;
        c.weather = standard_atmosphere(c.site.h_m);
        if (o->pressure) c.weather.pressure_hpa = *o->pressure;
        if (o->temperature) c.weather.temperature_c = *o->temperature;
        if (o->humidity) c.weather.relative_humidity = *o->humidity;
        c.wavelength_um = o->wavelength_um;
        ObservedPlace p;
        if (o->ra) {
          p = observe_star({*o->ra, *o->dec, o->pm_ra, o->pm_dec, o->parallax, o->epoch}, c);
        } else {
          Body b{};
          try {
            b = parse_body(o->body);
          } catch (const InputError& e) {
            throw InputError(std::string("--body: ") + e.what());
          }
          p = observe_body(b, c);
        }
        warn_dubious_time(p.dubious_year);
        std::cout << "target_az_deg,target_el_deg\n"
                  << format_fixed(p.az_deg) << ',' << format_fixed(p.el_deg) << '\n';
        return 0;
      }
      SightingRequirements req{false, true, o->refraction_k};
      req.lever_arm_i_m = lever;
      req.wavelength_um = o->wavelength_um;
      req.attitude = false;
      req.fixed_attitude = attitude;
      req.angle_targets = false;  // this verb writes them
      std::optional<SightingParser> parser;
      filter_csv(
          o->input, o->output, {"target_az_deg", "target_el_deg", "range_m"},
          [&](CsvReader& r) { parser.emplace(r, req); },
          [&](const CsvRow& row, std::vector<std::string>& out) {
            const Sighting s = parser->parse(row);
            out[0] = format_fixed(s.target_n->az_deg);
            out[1] = format_fixed(s.target_n->el_deg);
            if (s.range_m) out[2] = format_fixed(*s.range_m, 4);
          });
      warn_dubious_time(parser->dubious_time_rows());
      return 0;
    };
  });
}

}  // namespace tcal::cli
