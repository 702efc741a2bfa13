#include "cli_common.hpp"

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "tcal/atomic_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/celestial.hpp"
#include "tcal/error.hpp"
#include "tcal/lever_arm.hpp"
#include "tcal/sightings.hpp"

namespace tcal::cli {

std::unique_ptr<std::istream> open_input(const std::string& path) {
  auto f = std::make_unique<std::ifstream>(path, std::ios::binary);
  if (!*f) throw InputError(path, 0, 0, "cannot open file");
  return f;
}

void filter_csv(const std::string& input, const std::optional<std::string>& output,
                const std::vector<std::string>& added, const std::function<void(CsvReader&)>& bind,
                const std::function<void(const CsvRow&, std::vector<std::string>&)>& compute) {
  std::unique_ptr<std::istream> in_file;
  std::istream* in = nullptr;
  if (input == "-") {
    in = &std::cin;
  } else {
    in_file = open_input(input);
    in = in_file.get();
  }
  CsvReader reader(*in, input == "-" ? "<stdin>" : input);
  bind(reader);
  // Columns that the input already has are overwritten in place.
  std::vector<std::string> header = reader.header();
  std::vector<std::size_t> slot;
  for (const auto& name : added) {
    if (const auto at = reader.find(name)) {
      slot.push_back(*at);
    } else {
      slot.push_back(header.size());
      header.push_back(name);
    }
  }
  Output out(output);
  CsvWriter writer(out.stream());
  writer.write_row(header);
  CsvRow row;
  std::vector<std::string> values(added.size()), fields;
  while (reader.next(row)) {
    std::fill(values.begin(), values.end(), std::string());
    compute(row, values);
    fields = std::move(row.fields);
    fields.resize(header.size());
    for (std::size_t k = 0; k < added.size(); ++k) fields[slot[k]] = std::move(values[k]);
    writer.write_row(fields);
  }
  if (reader.rows_read() == 0)
    throw InputError(reader.source(), 0, 0, "no data rows after the header");
  out.commit();
}

void add_refraction_option(CLI::App& cmd, double& k) {
  cmd.add_option("--refraction-k", k,
                 "terrestrial refraction coefficient for targets given by positions "
                 "(0 = off, ~0.13 by day)")
      ->check(CLI::Range(-1.0, 1.0));
}

std::vector<double> parse_numbers(const std::string& text, const std::string& flag, int n,
                                  const std::string& expected) {
  std::vector<double> v;
  std::istringstream ss(text);
  std::string part;
  const std::string usage = flag + ": expected " + expected + " (" + std::to_string(n) +
                            " numbers separated by commas)";
  while (std::getline(ss, part, ',')) {
    if (static_cast<int>(v.size()) == n) throw InputError(usage);
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || part.find_first_not_of(" \t", used) != std::string::npos || !std::isfinite(x))
      throw InputError(flag + ": '" + part + "' is not a number");
    v.push_back(x);
  }
  if (static_cast<int>(v.size()) != n || (!text.empty() && text.back() == ','))
    throw InputError(usage);
  return v;
}

void add_lever_arm_option(CLI::App& cmd, std::optional<std::string>& text,
                          const std::string& what_default) {
  cmd.add_option("--lever-arm", text,
                 "turntable centre relative to the vehicle position point, frame i (right, "
                 "forward, up), metres, X,Y,Z; used for targets given by positions (default: " +
                     what_default + ")");
}

Eigen::Vector3d lever_arm_from(const std::optional<std::string>& text,
                               const Eigen::Vector3d& fallback) {
  if (!text) return fallback;
  const auto v = parse_numbers(*text, "--lever-arm", 3, "X,Y,Z");
  const Eigen::Vector3d l(v[0], v[1], v[2]);
  validate_lever_arm(l, "--lever-arm");
  return l;
}

void add_wavelength_option(CLI::App& cmd, double& wavelength_um) {
  cmd.add_option("--wavelength-um", wavelength_um,
                 "wavelength for the refraction of stars and bodies, micrometres (a "
                 "wavelength_um cell wins; >= 100 selects ERFA's radio model)")
      ->check(CLI::Range(0.1, 1e6))
      ->capture_default_str();
}

void warn_dubious_time(std::size_t rows) {
  if (rows) std::cerr << "tcal: " << dubious_time_warning(rows) << "\n";
}

std::ostream& report_stream(const std::optional<std::string>& output) {
  return output ? std::cout : std::cerr;
}

void emit_calibration(const Calibration& cal, const std::optional<std::string>& output,
                      std::ostream& report) {
  if (output) {
    write_calibration(cal, *output);
    report << "wrote " << *output << "\n";
  } else {
    std::cout << calibration_to_json(cal);
  }
}

void add_calibrated_filter_options(CLI::App& cmd, CalibratedFilterOptions& o,
                                   const std::string& input_name, const std::string& input_help) {
  cmd.add_option("--calibration,-c", o.calibration, "calibration JSON (coarse or fine)")
      ->required();
  cmd.add_option(input_name, o.input, input_help + " ('-' for standard input)")->required();
  cmd.add_option("-o,--output", o.output, "output CSV (default: standard output)");
  add_refraction_option(cmd, o.refraction_k);
  add_lever_arm_option(cmd, o.lever_arm, "the calibration's lever_arm_i_m");
  add_wavelength_option(cmd, o.wavelength_um);
}

}  // namespace tcal::cli
