#include "cli_common.hpp"

#include <fstream>
#include <iostream>

#include "tcal/atomic_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"
#include "tcal/json_file.hpp"

namespace tcal::cli {

std::unique_ptr<std::istream> open_input(const std::string& path) {
  return std::make_unique<std::ifstream>(open_input_file(path));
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

std::ostream& report_stream(const std::optional<std::string>& output) {
  return output && *output != "-" ? std::cout : std::cerr;
}

void emit_calibration(const Calibration& cal, const std::optional<std::string>& output,
                      std::ostream& report) {
  // One path for every destination ("-", a device, a file): OutputFile.
  write_file_atomically(output.value_or("-"), calibration_to_json(cal));
  if (output && *output != "-") report << "wrote " << *output << "\n";
}

void add_calibrated_filter_options(CLI::App& cmd, CalibratedFilterOptions& o,
                                   const std::string& input_name, const std::string& input_help) {
  cmd.add_option("--calibration,-c", o.calibration, "calibration JSON (coarse or fine)")
      ->required();
  cmd.add_option(input_name, o.input, input_help + " ('-' for standard input)")->required();
  cmd.add_option("-o,--output", o.output, "output CSV (default: standard output)");
  add_refraction_option(cmd, o.refraction_k);
}

}  // namespace tcal::cli
