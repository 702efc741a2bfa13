// tcal — calibrate and point the tracking turntable of a vehicle-borne
// electro-optical tracking system. Each verb lives in apps/<verb>.cpp.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <iostream>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "cli_common.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/error.hpp"
#include "tcal/json_file.hpp"
#include "tcal/version.hpp"

namespace tcal::cli {
namespace {

/// What is wrong with the verb of the command line ("" when nothing is):
/// none given, or one tcal does not have. CLI11 says "A subcommand is
/// required" for both, naming no verb.
std::string verb_error(CLI::App& app, int argc, char** argv) {
  std::vector<std::string> verbs;
  for (const CLI::App* v : app.get_subcommands({})) verbs.push_back(v->get_name());
  const std::string list = fmt::format("{}", fmt::join(verbs, ", "));
  if (argc < 2) return "a verb is required (" + list + ")";
  const std::string word = argv[1];
  if (word.empty() || word[0] == '-' || std::find(verbs.begin(), verbs.end(), word) != verbs.end())
    return "";
  std::string msg = "unknown verb '" + word + "' (the verbs: " + list + ")";
  // The near miss, by the edit distance config keys are suggested by.
  if (const std::string guess = closest_key(word, verbs); !guess.empty())
    msg += "; did you mean '" + guess + "'?";
  return msg;
}

}  // namespace
}  // namespace tcal::cli

int main(int argc, char** argv) {
#ifdef __GLIBC__
  // The fine calibration frees its prepared sightings block by block (about
  // 540 kB each) while the residual table fills. glibc raises its mmap
  // threshold past such blocks after the first is freed, and then keeps
  // their memory in the heap instead of returning it: at 10⁶ sightings that
  // was 45 MB of peak. A fixed threshold keeps every block mapped alone.
  mallopt(M_MMAP_THRESHOLD, 256 * 1024);
#endif
  // A reader that closes the pipe early (`tcal display ... | head`) must
  // not kill tcal silently (SIGPIPE, exit 141): the write fails with EPIPE
  // instead, and the write-failure path reports it (exit 1).
  std::signal(SIGPIPE, SIG_IGN);
  CLI::App app{"tcal: calibrate and point the tracking turntable of a vehicle-borne EO system"};
  app.set_version_flag("--version", std::string("tcal ") + tcal::kVersion);
  app.require_subcommand(1);
  tcal::cli::Action action;
  for (auto reg :
       {tcal::cli::register_coarse, tcal::cli::register_fine, tcal::cli::register_guide,
        tcal::cli::register_display, tcal::cli::register_target, tcal::cli::register_verify,
        tcal::cli::register_simulate, tcal::cli::register_study, tcal::cli::register_sightings,
        tcal::cli::register_report, tcal::cli::register_plan, tcal::cli::register_check,
        tcal::cli::register_compare, tcal::cli::register_monitor})
    reg(app, action);
  // An empty value is no file name and no number: refused at its flag
  // ("--calibration: ..."), where a file error would name neither.
  for (CLI::App* verb : app.get_subcommands({}))
    for (CLI::Option* opt : verb->get_options())
      if (opt->get_type_size_max() > 0)
        opt->check(CLI::Validator(
            [](std::string& v) {
              return v.empty() ? std::string("an empty value") : std::string();
            },
            ""));
  if (const std::string verb_error = tcal::cli::verb_error(app, argc, argv); !verb_error.empty()) {
    std::cerr << "tcal: error: " << verb_error << "\nRun with --help for more information.\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // A bad flag is bad input like a bad file: the same "tcal: error:" form.
    std::cerr << "tcal: error: " << e.what() << "\nRun with --help for more information.\n";
    return 2;
  }
  try {
    if (!action) return 2;
    const int rc = action();
    // Whatever a verb printed must have reached standard output: a full disk
    // or a closed pipe is a failure (exit 1), not a success.
    tcal::flush_standard_output();
    return rc;
  } catch (const tcal::InputError& e) {
    std::cerr << "tcal: error: " << e.what() << "\n";
    return 2;
  } catch (const tcal::ModelError& e) {
    std::cerr << "tcal: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "tcal: failure: " << e.what() << "\n";
    return 1;
  }
}
