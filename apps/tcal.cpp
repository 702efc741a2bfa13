// tcal — calibrate and point the tracking turntable of a vehicle-borne
// electro-optical tracking system. Each verb lives in apps/<verb>.cpp.
#include <CLI/CLI.hpp>
#include <csignal>
#include <iostream>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "cli_common.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/error.hpp"
#include "tcal/version.hpp"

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
        tcal::cli::register_report, tcal::cli::register_plan})
    reg(app, action);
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
