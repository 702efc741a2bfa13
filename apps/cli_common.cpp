#include "cli_common.hpp"

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "tcal/atomic_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/celestial.hpp"
#include "tcal/error.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/input_file.hpp"
#include "tcal/lever_arm.hpp"
#include "tcal/number.hpp"
#include "tcal/options.hpp"
#include "tcal/sightings.hpp"

namespace tcal::cli {

std::unique_ptr<std::istream> open_input(const std::string& path) {
  return std::make_unique<std::ifstream>(open_input_file(path));
}

std::string streamed_note(const std::string& error, std::size_t written) {
  if (written == 0) return error + " (standard output streams: only the header was written)";
  return fmt::format(
      "{} (standard output streams: the header and {} row{} before this one were written)", error,
      written, written == 1 ? "" : "s");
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
  // To a file nothing appears unless every row succeeds (OutputFile); to
  // standard output the rows stream as they are computed, so an error names
  // how many rows its reader has already been given.
  const bool streamed = !output || writes_to_standard_output(*output);
  std::size_t written = 0;
  CsvRow row;
  std::vector<std::string> values(added.size()), fields;
  try {
    while (reader.next(row)) {
      std::fill(values.begin(), values.end(), std::string());
      // A model that fails on one row (an unreachable direction) or an error
      // raised without a place is located at that row: a stream of a million
      // rows must say which one.
      try {
        compute(row, values);
      } catch (const ModelError& e) {
        throw ModelError(fmt::format("{}:{}: {}", reader.source(), row.line, e.what()));
      } catch (const InputError& e) {
        if (e.line() != 0) throw;
        throw InputError(reader.source(), row.line, 0, e.what());
      }
      fields = std::move(row.fields);
      fields.resize(header.size());
      for (std::size_t k = 0; k < added.size(); ++k) fields[slot[k]] = std::move(values[k]);
      writer.write_row(fields);
      ++written;
      // A reader gone (a closed pipe) or a full disk: stop now with the write
      // error (commit throws it), not after computing rows nobody will read.
      if (!out.stream()) out.commit();
    }
  } catch (const InputError& e) {
    if (!streamed) throw;
    throw InputError(streamed_note(e.what(), written));
  } catch (const ModelError& e) {
    if (!streamed) throw;
    throw ModelError(streamed_note(e.what(), written));
  }
  if (reader.rows_read() == 0)
    throw InputError(reader.source(), 0, 0, "no data rows after the header");
  out.commit();
}

namespace {

CLI::Validator number_check(double lo, double hi, bool open_low) {
  const std::string range = NumberRange{lo, hi, open_low}.text();
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const ParsedNumber p = parse_number(text);
        if (p.status != NumberStatus::ok) return "'" + text + "' " + describe(p.status);
        // The words of every face (options.hpp): "2 is outside [-1, 1]".
        return range_problem(p.value, NumberRange{lo, hi, open_low});
      },
      "NUMBER in " + range);
}

}  // namespace

CLI::Validator finite_in(double lo, double hi) {
  return number_check(lo, hi, false);
}

CLI::Validator positive_up_to(double hi) {
  return number_check(0.0, hi, true);
}

CLI::Validator whole_in(std::int64_t lo, std::int64_t hi) {
  const std::string range = fmt::format("[{}, {}]", lo, hi);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const ParsedInteger p = parse_integer(text);
        if (p.status != NumberStatus::ok)
          return "'" + text + "' " +
                 (p.status == NumberStatus::not_a_number ? std::string("is not a whole number")
                                                         : describe(p.status));
        if (p.value < lo || p.value > hi) return "'" + text + "' is outside " + range;
        return {};
      },
      "INTEGER in " + range);
}

void add_refraction_option(CLI::App& cmd, double& k) {
  cmd.add_option("--refraction-k", k,
                 "terrestrial refraction coefficient for targets given by positions "
                 "(0 = off, ~0.13 by day)")
      ->check(finite_in(-kMaxRefractionK, kMaxRefractionK));
}

std::vector<double> parse_numbers(const std::string& text, const std::string& flag, int n,
                                  const std::string& expected) {
  std::vector<double> v;
  std::istringstream ss(text);
  std::string part;
  const std::string usage =
      flag + ": expected " + expected + " (" + std::to_string(n) + " numbers separated by commas)";
  while (std::getline(ss, part, ',')) {
    if (static_cast<int>(v.size()) == n) throw InputError(usage);
    // The one number syntax of tcal/number.hpp, no blanks: "1, 2,3",
    // "0x1,2,3" and "1,2,3," are refused.
    const ParsedNumber p = parse_number(part);
    if (p.status == NumberStatus::empty) throw InputError(usage);
    if (p.status != NumberStatus::ok)
      throw InputError(flag + ": '" + part + "' " + describe(p.status));
    v.push_back(p.value);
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
      ->check(finite_in(kMinWavelengthUm, kMaxWavelengthUm))
      ->capture_default_str();
}

void warn_dubious_time(std::size_t rows) {
  if (rows) std::cerr << "tcal: " << dubious_time_warning(rows) << "\n";
}

namespace {

/// What names one file: its device and inode when it exists, else its path
/// with the symbolic links and "."/".." resolved.
struct FileIdentity {
  bool exists = false;
  dev_t dev = 0;
  ino_t ino = 0;
  std::string path;
  bool operator==(const FileIdentity& o) const {
    return exists == o.exists && (exists ? dev == o.dev && ino == o.ino : path == o.path);
  }
};

FileIdentity identity_of(const std::string& path) {
  namespace fs = std::filesystem;
  FileIdentity id;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    id.exists = true;
    id.dev = st.st_dev;
    id.ino = st.st_ino;
    return id;
  }
  // A new file, maybe behind a dangling link (OutputFile creates the link's
  // target): follow the links by hand, then resolve the folders.
  std::error_code ec;
  fs::path p = fs::absolute(path, ec);
  for (int hops = 0; hops < 40 && fs::is_symlink(p, ec); ++hops) {
    const fs::path link = fs::read_symlink(p, ec);
    if (ec) break;
    p = link.is_absolute() ? link : p.parent_path() / link;
  }
  const fs::path canonical = fs::weakly_canonical(p, ec);
  id.path = (ec ? p.lexically_normal() : canonical).string();
  return id;
}

bool is_dev_null(const std::string& path) {
  struct stat st {};
  struct stat null {};
  return ::stat(path.c_str(), &st) == 0 && S_ISCHR(st.st_mode) && ::stat("/dev/null", &null) == 0 &&
         st.st_rdev == null.st_rdev;
}

}  // namespace

bool writes_to_standard_output(const std::string& path) {
  if (path == "-") return true;
  struct stat out {};
  struct stat st {};
  // The descriptor aliases (/dev/stdout, /dev/fd/1) and a path to the file
  // or pipe standard output is open on; /dev/null is nobody's reader.
  return ::fstat(STDOUT_FILENO, &out) == 0 && ::stat(path.c_str(), &st) == 0 &&
         st.st_dev == out.st_dev && st.st_ino == out.st_ino && !is_dev_null(path);
}

void check_distinct_outputs(const std::vector<NamedOutput>& outputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      const NamedOutput &a = outputs[j], &b = outputs[i];
      const bool out_a = writes_to_standard_output(a.path),
                 out_b = writes_to_standard_output(b.path);
      if (out_a && out_b)
        throw InputError(fmt::format(
            "{} '{}' and {} '{}' both write to standard output: give one of them a file", a.flag,
            a.path, b.flag, b.path));
      if (out_a || out_b || is_dev_null(a.path)) continue;
      if (identity_of(a.path) == identity_of(b.path))
        throw InputError(
            fmt::format("{} '{}' and {} '{}' are the same file: the second would replace the first",
                        a.flag, a.path, b.flag, b.path));
    }
}

std::ostream& human_stream(const std::vector<NamedOutput>& outputs) {
  for (const auto& o : outputs)
    if (writes_to_standard_output(o.path)) return std::cerr;
  return std::cout;
}

std::ostream& report_stream(const std::optional<std::string>& output) {
  return human_stream({{"-o", output.value_or("-")}});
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
  cmd.add_option("-o,--output", o.output,
                 "output CSV (default: standard output, where the rows stream as they are "
                 "computed: a bad row stops the output after the rows before it, and the error "
                 "says how many; a file appears whole or not at all)");
  add_refraction_option(cmd, o.refraction_k);
  add_lever_arm_option(cmd, o.lever_arm, "the calibration's lever_arm_i_m");
  add_wavelength_option(cmd, o.wavelength_um);
}

}  // namespace tcal::cli
