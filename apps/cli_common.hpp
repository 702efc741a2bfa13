#pragma once
// Shared plumbing of the tcal verbs: input files, CSV row filters, exit codes.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tcal/calibration.hpp"
#include "tcal/check.hpp"
#include "tcal/csv.hpp"

namespace tcal::cli {

/// What a verb's callback leaves to run after parsing succeeds; returns the
/// exit status.
using Action = std::function<int()>;

/// Each registers a verb: builds its options on `app` and, when the verb is
/// chosen, sets `action`.
void register_coarse(CLI::App& app, Action& action);
void register_fine(CLI::App& app, Action& action);
void register_guide(CLI::App& app, Action& action);
void register_display(CLI::App& app, Action& action);
void register_target(CLI::App& app, Action& action);
void register_verify(CLI::App& app, Action& action);
void register_simulate(CLI::App& app, Action& action);
void register_study(CLI::App& app, Action& action);
void register_sightings(CLI::App& app, Action& action);
void register_report(CLI::App& app, Action& action);
void register_plan(CLI::App& app, Action& action);
void register_check(CLI::App& app, Action& action);
void register_compare(CLI::App& app, Action& action);
void register_monitor(CLI::App& app, Action& action);

/// A fine calibration and the uncertainty its file states (check, compare,
/// monitor).
struct ReadCalibration {
  Calibration cal;
  StoredUncertainty u;
};
/// Reads `path` as a fine calibration with its uncertainty; throws
/// tcal::InputError naming the file (and the key's line and column).
ReadCalibration read_with_uncertainty(const std::string& path);

/// Opens a file for reading; throws InputError.
std::unique_ptr<std::istream> open_input(const std::string& path);

/// `error` with what a streaming verb already wrote to standard output
/// before it: its reader has the header and `written` rows, and must know
/// the stream ended early (issue 25).
std::string streamed_note(const std::string& error, std::size_t written);

/// Streams a CSV from `input` to `output` (or standard output), keeping each
/// row and its columns and setting the columns named `added` (appended, or
/// overwritten where the input already has them) to what `compute` returns
/// for the row. Nothing is left at `output` if anything fails.
void filter_csv(const std::string& input, const std::optional<std::string>& output,
                const std::vector<std::string>& added, const std::function<void(CsvReader&)>& bind,
                const std::function<void(const CsvRow&, std::vector<std::string>&)>& compute);

/// One output of a verb: the flag that names it ("-o", "--residuals") and
/// the path it writes ("-" for standard output; a verb whose output defaults
/// to standard output passes "-" when the flag is absent).
struct NamedOutput {
  std::string flag, path;
};
/// Refuses (InputError naming both flags) two outputs of one command that
/// would land in the same file, where the later would silently replace the
/// earlier or interleave with it: "-" twice, or two paths that resolve to
/// one file (the same device and inode when it exists, else the same path
/// once symbolic links and "."/".." are resolved). /dev/null may be named
/// twice: discarding twice loses nothing.
void check_distinct_outputs(const std::vector<NamedOutput>& outputs);
/// True when `path` writes to standard output: "-", or a path naming the
/// file standard output is open on (/dev/stdout, /dev/fd/1, ...).
bool writes_to_standard_output(const std::string& path);
/// Where a verb prints its human-readable text (tables, summaries, "wrote
/// X"): standard error when one of its data `outputs` goes to standard
/// output, else standard output, so that a data stream is never mixed with
/// prose.
std::ostream& human_stream(const std::vector<NamedOutput>& outputs);

/// Where a calibrating verb (coarse, fine) prints its report: standard
/// output when the calibration goes to a file, else standard error, since
/// standard output then carries the JSON.
std::ostream& report_stream(const std::optional<std::string>& output);
/// Writes `cal` atomically to `output` (and says so on `report`), or as JSON
/// to standard output when no file is given.
void emit_calibration(const Calibration& cal, const std::optional<std::string>& output,
                      std::ostream& report);

/// CLI11 checks for every numeric flag. The text must be a decimal number
/// (tcal/number.hpp: no hex, no "1e", no trailing junk), finite (NaN and
/// inf refused, which CLI::Range lets through) and in range; CLI11 prefixes
/// the message with the flag ("--fov: ..."), and the command line exits 2.
/// A number in [lo, hi].
CLI::Validator finite_in(double lo, double hi);
/// A number in (0, hi].
CLI::Validator positive_up_to(double hi);
/// A decimal integer in [lo, hi] ("2.5", "1e3", "0x10" refused).
CLI::Validator whole_in(std::int64_t lo, std::int64_t hi);

/// Adds `--refraction-k` to a verb.
void add_refraction_option(CLI::App& cmd, double& k);

/// Parses `n` comma-separated finite numbers ("X,Y,Z", each in the syntax of
/// tcal/number.hpp, no blanks); throws InputError naming
/// `flag` and `expected` (e.g. "LAT,LON,H").
std::vector<double> parse_numbers(const std::string& text, const std::string& flag, int n,
                                  const std::string& expected);

/// Adds `--lever-arm X,Y,Z` (the turntable centre relative to the vehicle
/// position point, frame i, metres; SPEC 5.2) to a verb. `what_default`
/// says in the help what applies without it.
void add_lever_arm_option(CLI::App& cmd, std::optional<std::string>& text,
                          const std::string& what_default);
/// The lever arm of `--lever-arm` when given, else `fallback`; throws
/// InputError naming the flag for bad values.
Eigen::Vector3d lever_arm_from(const std::optional<std::string>& text,
                               const Eigen::Vector3d& fallback);

/// Adds `--wavelength-um` (refraction of stars and bodies, SPEC 5.3) to a verb.
void add_wavelength_option(CLI::App& cmd, double& wavelength_um);

/// Prints the dubious-UTC warning of sightings.hpp on standard error, if any.
void warn_dubious_time(std::size_t rows);

/// The options of the verbs that run a calibration over a CSV (guide,
/// display): `--calibration`, the input CSV, `-o`, `--refraction-k`,
/// `--lever-arm`, `--wavelength-um`.
struct CalibratedFilterOptions {
  std::string calibration, input;
  std::optional<std::string> output, lever_arm;
  double refraction_k = 0.0;
  double wavelength_um = 4.0;
};
void add_calibrated_filter_options(CLI::App& cmd, CalibratedFilterOptions& o,
                                   const std::string& input_name, const std::string& input_help);

}  // namespace tcal::cli
