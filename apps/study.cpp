// tcal study: many simulated campaigns in parallel, comparing the methods by
// their verification error and its ratio to the true calibration's.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <mutex>
#include <thread>

#include "cli_common.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/campaign.hpp"
#include "tcal/coarse.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/pointing.hpp"

namespace tcal::cli {
namespace {

constexpr const char* kMethods[] = {"truth", "coarse", "paper", "svd", "ml-none", "ml-auto"};
constexpr int kMethodCount = 6;

struct Outcome {
  bool ok = false;
  std::string status = "ok";
  double rms_deg = 0, max_deg = 0;
  std::size_t excluded = 0;
};

Outcome verify(const Calibration& cal, const SimulatedDrive& d) {
  Outcome o;
  o.ok = true;
  double s2 = 0;
  for (std::size_t k = 0; k < d.sightings.size(); ++k) {
    const Sighting& s = d.sightings[k];
    const double e =
        pointing_error(display(cal, s.attitude, *s.encoder), d.true_targets[k]).total_deg;
    s2 += e * e;
    o.max_deg = std::max(o.max_deg, e);
  }
  o.rms_deg = std::sqrt(s2 / static_cast<double>(d.sightings.size()));
  return o;
}

std::array<Outcome, kMethodCount> run_campaign(const CampaignConfig& cfg, unsigned seed) {
  const Campaign c = simulate_campaign(cfg, seed);
  std::array<Outcome, kMethodCount> out;
  out[0] = verify(cfg.truth, c.verification);
  out[1] = verify(coarse_calibration(coarse_calibrate(coarse_input(cfg, c))), c.verification);
  const auto& s = c.calibration.sightings;
  auto fine = [&](int slot, FineOptions o, const std::vector<Sighting>& data) {
    try {
      const FineResult r = fine_calibrate(data, o);
      out[slot] = verify(r.calibration, c.verification);
      out[slot].excluded = r.excluded;
    } catch (const Error&) {  // eq. 11 refuses coplanar triples, fits refuse degenerate data
      out[slot].status = "refused";
    }
  };
  FineOptions paper;
  paper.method = FineMethod::paper;
  const std::size_t n = s.size();
  if (n >= 3)
    fine(2, paper, {s[0], s[n / 3], s[2 * n / 3]});
  else
    out[2].status = "refused";
  FineOptions svd;
  svd.method = FineMethod::svd;
  fine(3, svd, s);
  fine(4, FineOptions{}, s);
  FineOptions automatic;
  automatic.terms = TermSelection::automatic;
  fine(5, automatic, s);
  return out;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

}  // namespace

void register_study(CLI::App& app, Action& action) {
  struct Opts {
    std::optional<std::string> config, output;
    int campaigns = 100;
    unsigned threads = std::max(1u, std::thread::hardware_concurrency());
    std::optional<unsigned> seed;
    double fov = 1.0;
    bool no_progress = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "study", "run many simulated campaigns in parallel and compare the calibration methods");
  cmd->add_option("--config", o->config, "campaign description (as for simulate)");
  cmd->add_option("--campaigns,-n", o->campaigns, "number of campaigns")
      ->check(whole_in(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--threads,-j", o->threads, "worker threads (default: all cores)")
      ->check(whole_in(1, 256));
  cmd->add_option("--seed", o->seed, "seed of the first campaign (campaign k uses seed + k)")
      ->check(whole_in(0, std::numeric_limits<std::uint32_t>::max()));
  cmd->add_option("--fov", o->fov, "field of view for the pass share, deg")
      ->check(positive_up_to(180))
      ->capture_default_str();
  cmd->add_option("-o,--output", o->output, "per-campaign CSV");
  cmd->add_flag("--no-progress", o->no_progress, "no progress bar on a terminal");
  cmd->callback([o, &action] {
    action = [o] {
      const CampaignConfig cfg = read_campaign_config(o->config);
      const unsigned seed0 = o->seed.value_or(cfg.seed);
      const auto n = static_cast<std::size_t>(o->campaigns);
      // Campaign k uses seed + k: the last seed must still be a 32-bit seed.
      if (std::uint64_t{seed0} + n - 1 > std::numeric_limits<std::uint32_t>::max())
        throw InputError(fmt::format("--seed: {} + {} campaigns passes the largest seed {}", seed0,
                                     n, std::numeric_limits<std::uint32_t>::max()));
      std::vector<std::array<Outcome, kMethodCount>> results(n);
      std::atomic<std::size_t> next{0}, done{0};
      std::exception_ptr failure;
      std::mutex failure_mutex;
      auto worker = [&] {
        for (std::size_t k; (k = next++) < n;) {
          try {
            results[k] = run_campaign(cfg, seed0 + static_cast<unsigned>(k));
          } catch (...) {
            const std::lock_guard<std::mutex> lock(failure_mutex);
            if (!failure) failure = std::current_exception();
            next = n;
          }
          ++done;
        }
      };
      std::vector<std::thread> pool;
      for (unsigned t = 0; t < std::min<std::size_t>(o->threads, n); ++t) pool.emplace_back(worker);
      const bool bar = !o->no_progress && ::isatty(STDERR_FILENO);
      while (bar && done < n && !failure) {
        const std::size_t d = done;
        const int width = 40, fill = static_cast<int>(width * d / n);
        std::cerr << fmt::format("\r[{}{}] {}/{} campaigns", std::string(fill, '#'),
                                 std::string(width - fill, '.'), d, n)
                  << std::flush;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      for (auto& t : pool) t.join();
      if (bar) std::cerr << fmt::format("\r[{}] {}/{} campaigns\n", std::string(40, '#'), n, n);
      if (failure) std::rethrow_exception(failure);

      if (o->output) {
        Output out(o->output);
        CsvWriter w(out.stream());
        w.write_row({"campaign", "seed", "method", "status", "rms_deg", "max_deg", "ratio_to_truth",
                     "excluded"});
        for (std::size_t k = 0; k < n; ++k)
          for (int m = 0; m < kMethodCount; ++m) {
            const Outcome& r = results[k][m];
            w.write_row({std::to_string(k + 1), std::to_string(seed0 + k), kMethods[m], r.status,
                         r.ok ? format_fixed(r.rms_deg) : "", r.ok ? format_fixed(r.max_deg) : "",
                         r.ok ? format_fixed(r.rms_deg / results[k][0].rms_deg, 6) : "",
                         std::to_string(r.excluded)});
          }
        out.commit();
      }
      // The table is for people: with the CSV on standard output it goes to
      // standard error, so that the CSV reaches its reader alone.
      std::vector<NamedOutput> outputs;
      if (o->output) outputs.push_back({"-o", *o->output});
      std::ostream& table = human_stream(outputs);
      table << fmt::format(
          "{} campaigns ({} calibration + {} verification sightings each), seeds {}..{}\n", n,
          cfg.sightings, cfg.verification, seed0, seed0 + n - 1);
      table << fmt::format("{:<8} {:>6} {:>12} {:>12} {:>12} {:>12} {:>10}\n", "method", "ok",
                           "mean RMS°", "ratio p50", "ratio p95", "max° p95",
                           fmt::format("≤{:g}° max", o->fov / 2));
      for (int m = 0; m < kMethodCount; ++m) {
        std::vector<double> ratio, worst;
        double rms = 0;
        std::size_t pass = 0;
        for (const auto& r : results) {
          if (!r[m].ok) continue;
          ratio.push_back(r[m].rms_deg / r[0].rms_deg);
          worst.push_back(r[m].max_deg);
          rms += r[m].rms_deg;
          pass += r[m].max_deg <= o->fov / 2;
        }
        const double k = static_cast<double>(ratio.size());
        table << fmt::format("{:<8} {:>6} {:>12.5f} {:>12.3f} {:>12.3f} {:>12.5f} {:>9.1f}%\n",
                             kMethods[m], ratio.size(), k ? rms / k : NAN, percentile(ratio, 0.5),
                             percentile(ratio, 0.95), percentile(worst, 0.95),
                             k ? 100.0 * pass / k : NAN);
      }
      return 0;
    };
  });
}

}  // namespace tcal::cli
