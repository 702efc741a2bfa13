// tcal plan: before driving out, the calibration error a campaign will give
// (SPEC 5.4, docs/plan.md), and which stops to drive.
#include "tcal/plan.hpp"

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "cli_common.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/campaign.hpp"
#include "tcal/csv.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/pointing.hpp"

namespace tcal::cli {
namespace {

using json = nlohmann::json;

// The figure of predicted error against stops (matplotlib, as
// scripts/plot-verify): the JSON of --json in argv[1], the PNG to stdout so
// that the caller writes it all or nothing.
constexpr const char* kPlotScript = R"PY(
import io, json, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
d = json.loads(sys.argv[1])
y = d["predicted_after_each_stop"]
x = [k + 1 for k, v in enumerate(y) if v is not None]
y = [v * 3600.0 for v in y if v is not None]
fig, ax = plt.subplots(figsize=(7, 4.2))
ax.plot(x, y, "o-", color="tab:blue", label="chosen stops, in driving order")
if d.get("predicted_pointing_sigma_deg_all") is not None:
    ax.axhline(d["predicted_pointing_sigma_deg_all"] * 3600.0, ls="--", color="grey",
               label="all %d candidates" % d["candidates"])
ax.set_xlabel("stops driven")
ax.set_ylabel("predicted pointing error, 1σ RMS (arcsec)")
ax.set_yscale("log")
ax.set_title("tcal plan: predicted calibration error (%s)" % ", ".join(d["parameters"]))
ax.grid(True, which="both", alpha=0.3)
ax.legend()
fig.tight_layout()
b = io.BytesIO()
fig.savefig(b, format="png", dpi=110)
sys.stdout.buffer.write(b.getvalue())
)PY";

/// Runs /usr/bin/python3 on the plot script; the PNG bytes it prints.
std::string render_png(const json& data) {
  int out[2];
  if (pipe(out) != 0) throw Error("--png: pipe failed");
  const std::string arg = data.dump();
  const pid_t pid = fork();
  if (pid < 0) throw Error("--png: fork failed");
  if (pid == 0) {
    dup2(out[1], 1);
    close(out[0]);
    close(out[1]);
    execl("/usr/bin/python3", "python3", "-c", kPlotScript, arg.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out[1]);
  std::string png;
  char buf[65536];
  for (ssize_t n; (n = read(out[0], buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    png.append(buf, static_cast<std::size_t>(n));
  }
  close(out[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || png.size() < 8 ||
      png.compare(1, 3, "PNG") != 0)
    throw Error(
        "--png: /usr/bin/python3 with python3-matplotlib (scripts/setup) did not draw "
        "the figure");
  return png;
}

/// Which mount terms the prediction assumes (`--terms`).
std::array<bool, kMountTermCount> terms_from(const std::string& text, const CampaignConfig& cfg,
                                             const std::vector<Sighting>& planned) {
  std::array<bool, kMountTermCount> t{};
  if (text == "truth") {
    for (int k = 0; k < kMountTermCount; ++k)
      t[static_cast<std::size_t>(k)] = cfg.truth.mount.term_rad[static_cast<std::size_t>(k)] != 0.0;
    return t;
  }
  if (text == "physical") return physical_terms_supported(planned, cfg.noise);
  TermSelection sel = TermSelection::none;
  parse_term_selection(text, sel, t, "--terms");
  if (sel == TermSelection::automatic)
    throw InputError(
        "--terms: 'auto' is chosen by the data, which a plan does not have; give "
        "truth, physical, none, all or a list");
  if (sel == TermSelection::all) t.fill(true);
  if (sel == TermSelection::none) t.fill(false);
  return t;
}

/// Noise-free sightings of a candidates CSV: its attitudes and targets, the
/// encoders as the truth would read them. Rows whose `role` is
/// `verification` go to `verification`.
void read_candidates(const std::string& path, const CampaignConfig& cfg,
                     std::vector<Sighting>& cand, std::vector<Sighting>& verification) {
  SightingRequirements req;
  req.target = true;
  req.lever_arm_i_m = cfg.truth.lever_arm_i_m;
  const auto in = open_input(path);
  CsvReader reader(*in, path);
  const SightingParser parser(reader, req);
  const std::optional<std::size_t> role = reader.find("role");
  CsvRow row;
  while (reader.next(row)) {
    Sighting s = parser.parse(row);
    const AzElDeg enc = guide(cfg.truth, attitude_at(s, cfg.truth.latency_s), *s.target_n);
    s.encoder = enc;
    std::string r = role ? row.fields[*role] : "";
    if (r == "verification")
      verification.push_back(std::move(s));
    else if (r.empty() || r == "calibration" || r == "candidate")
      cand.push_back(std::move(s));
    else
      reader.fail(row, *role, "role '" + r + "' is not calibration, candidate or verification");
  }
  if (cand.empty())
    throw InputError(path, 0, 0, "no candidate rows (role empty, calibration or candidate)");
}

void write_plan(std::ostream& os, const std::vector<Sighting>& cal,
                const std::vector<Sighting>& ver, const std::vector<std::size_t>* order) {
  std::vector<std::size_t> rank(cal.size(), 0);
  if (order)
    for (std::size_t k = 0; k < order->size(); ++k) rank[(*order)[k]] = k + 1;
  CsvWriter w(os);
  std::vector<std::string> header{"id", "role"};
  if (order) header.push_back("order");
  header.insert(header.end(),
                {"ins_heading_deg", "ins_pitch_deg", "ins_roll_deg", "vehicle_lat_deg",
                 "vehicle_lon_deg", "vehicle_h_m", "target_lat_deg", "target_lon_deg", "target_h_m",
                 "target_az_deg", "target_el_deg"});
  w.write_row(header);
  auto row = [&](const Sighting& s, const char* role, std::size_t r) {
    std::vector<std::string> f{s.id, role};
    if (order) f.push_back(r ? std::to_string(r) : "");
    f.insert(f.end(),
             {format_fixed(s.attitude.heading_deg, 6), format_fixed(s.attitude.pitch_deg, 6),
              format_fixed(s.attitude.roll_deg, 6)});
    const auto pos = [&](const std::optional<GeodeticPosition>& p) {
      if (!p) return std::vector<std::string>{"", "", ""};
      return std::vector<std::string>{format_fixed(p->lat_deg, 9), format_fixed(p->lon_deg, 9),
                                      format_fixed(p->h_m, 3)};
    };
    for (const auto& v : pos(s.vehicle_position)) f.push_back(v);
    // Positions when known (the sightings parser then takes them); a star's
    // observed angles otherwise.
    for (const auto& v : pos(s.target_position)) f.push_back(v);
    if (s.target_position)
      f.insert(f.end(), {"", ""});
    else
      f.insert(f.end(), {format_fixed(s.target_n->az_deg), format_fixed(s.target_n->el_deg)});
    w.write_row(f);
  };
  for (std::size_t k = 0; k < cal.size(); ++k) row(cal[k], "calibration", rank[k]);
  for (const auto& s : ver) row(s, "verification", 0);
}

json sigma_json(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

}  // namespace

void register_plan(CLI::App& app, Action& action) {
  struct Opts {
    std::string config;
    std::optional<std::string> output, candidates, png;
    std::optional<int> choose;
    int candidate_count = 72;
    std::string terms = "truth";
    bool json_out = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "plan",
      "predict a campaign's calibration error before driving out, and choose its stops "
      "(SPEC 5.4, docs/plan.md)");
  cmd->add_option("--config", o->config, "campaign description (as for simulate)")->required();
  cmd->add_option("-o,--output", o->output, "PLAN.csv: the stops and verification directions");
  cmd->add_option("--choose", o->choose, "choose N stops from the candidates (greedy V-optimal)")
      ->check(whole_in(1, 100000));
  cmd->add_option("--candidates", o->candidates,
                  "with --choose: CSV of reachable stops (sightings format without encoders; "
                  "rows with role 'verification' are the verification directions)");
  cmd->add_option("--candidate-count", o->candidate_count,
                  "with --choose and no --candidates: stops drawn from the config's ranges")
      ->check(whole_in(1, 100000))
      ->capture_default_str();
  cmd->add_option("--terms", o->terms,
                  "mount terms the fit will estimate: truth (those non-zero in the config's "
                  "truth), physical (those the plan supports), none, all, or a list")
      ->capture_default_str();
  cmd->add_flag("--json", o->json_out, "print the prediction as JSON");
  cmd->add_option("--png", o->png, "with --choose: figure of predicted error against stops");
  cmd->callback([o, &action] {
    action = [o] {
      if (o->candidates && !o->choose) throw InputError("--candidates needs --choose");
      if (o->png && !o->choose) throw InputError("--png needs --choose");
      // Refused before any work: the later of two files renamed onto one
      // path would silently replace the earlier, and two streams on standard
      // output would interleave.
      std::vector<NamedOutput> outputs;
      if (o->output) outputs.push_back({"-o", *o->output});
      if (o->png) outputs.push_back({"--png", *o->png});
      if (o->json_out) outputs.push_back({"--json", "-"});  // printed on standard output
      check_distinct_outputs(outputs);
      const CampaignConfig cfg = read_campaign_config(o->config);
      // The geometry of the campaign simulate would write: the same stops,
      // measured without noise.
      CampaignConfig quiet = cfg;
      quiet.noise = NoiseModel{0, 0, 0, 0, 0, 0, 0};
      const Campaign c = simulate_campaign(quiet, cfg.seed);
      std::vector<Sighting> cal = c.calibration.sightings;
      std::vector<Sighting> ver = c.verification.sightings;
      if (o->choose) {
        if (o->candidates) {
          std::vector<Sighting> given_ver;
          cal.clear();
          read_candidates(*o->candidates, cfg, cal, given_ver);
          if (!given_ver.empty()) ver = std::move(given_ver);
        } else {
          CampaignConfig wide = quiet;
          wide.sightings = o->candidate_count;
          cal = simulate_campaign(wide, cfg.seed).calibration.sightings;
          for (std::size_t k = 0; k < cal.size(); ++k) cal[k].id = "c" + std::to_string(k + 1);
        }
        if (static_cast<std::size_t>(*o->choose) > cal.size())
          throw InputError(
              fmt::format("--choose: {} stops from {} candidates", *o->choose, cal.size()));
      }
      PlanOptions po;
      po.terms = terms_from(o->terms, cfg, cal);
      po.lever_arm_i_m = cfg.truth.lever_arm_i_m;
      std::optional<PlanChoice> choice;
      std::vector<Sighting> chosen = cal;
      if (o->choose) {
        choice =
            choose_stops(cal, ver, cfg.truth, cfg.noise, po, static_cast<std::size_t>(*o->choose));
        chosen.clear();
        for (std::size_t k : choice->order) chosen.push_back(cal[k]);
      }
      const PlanPrediction pred = predict_calibration(chosen, ver, cfg.truth, cfg.noise, po);

      json j;
      j["predicted_pointing_sigma_deg"] = sigma_json(pred.predicted_pointing_sigma_deg);
      j["determined"] = pred.determined;
      j["parameters"] = pred.parameters.fitted_names();
      json sig = json::array(), units = json::array();
      for (const Parameter* p : pred.parameters.fitted()) {
        sig.push_back(pred.determined ? json(p->sigma) : json(nullptr));
        units.push_back(p->unit);
      }
      j["sigma"] = sig;
      j["units"] = units;
      json corr = json::array();
      for (int r = 0; r < pred.correlation.rows(); ++r) {
        json row = json::array();
        for (int s = 0; s < pred.correlation.cols(); ++s) row.push_back(pred.correlation(r, s));
        corr.push_back(row);
      }
      j["correlation"] = corr;
      j["warnings"] = pred.warnings;
      j["calibration_stops"] = chosen.size();
      j["verification_directions"] = ver.size();
      if (choice) {
        json after = json::array(), ids = json::array();
        for (double v : choice->predicted_after_each_stop_deg) after.push_back(sigma_json(v));
        for (const auto& s : chosen) ids.push_back(s.id);
        j["predicted_after_each_stop"] = after;
        j["chosen"] = ids;
        j["candidates"] = cal.size();
        j["predicted_pointing_sigma_deg_all"] = sigma_json(
            predict_calibration(cal, ver, cfg.truth, cfg.noise, po).predicted_pointing_sigma_deg);
      }

      // Everything computed: now the files, all or nothing.
      std::optional<OutputFile> plan_file, png_file;
      std::vector<OutputFile*> files;
      if (o->png) {
        const std::string png = render_png(j);
        png_file.emplace(*o->png);
        png_file->stream() << png;
        files.push_back(&*png_file);
      }
      if (o->output) {
        plan_file.emplace(*o->output);
        write_plan(plan_file->stream(), cal, ver, choice ? &choice->order : nullptr);
        files.push_back(&*plan_file);
      }
      commit_all(files);

      if (o->json_out) {
        std::cout << j.dump(2) << "\n";
        return 0;
      }
      // The summary is for people: with the plan or the figure on standard
      // output it goes to standard error, so that the data reach their
      // reader alone.
      std::ostream& out = human_stream(outputs);
      out << fmt::format("plan: {} calibration stops, {} verification directions ({})\n",
                         chosen.size(), ver.size(), o->config);
      out << "fitted: " << fmt::format("{}", fmt::join(pred.parameters.fitted_names(), ", "))
          << "\n";
      if (pred.determined)
        out << fmt::format(
            "predicted pointing error (1σ RMS over the verification directions, calibration "
            "only): {:.6f}° ({:.2f}″)\n",
            pred.predicted_pointing_sigma_deg, pred.predicted_pointing_sigma_deg * 3600.0);
      else
        out << "predicted pointing error: undetermined (the plan does not determine the fit)\n";
      if (pred.determined) {
        out << "parameter  sigma\n";
        for (const Parameter* p : pred.parameters.fitted())
          out << fmt::format("{:<9}  {:.6g} {}\n", p->name, p->sigma, p->unit);
      }
      for (const auto& w : pred.warnings) out << "warning: " << w << "\n";
      if (choice) {
        out << "order  id  heading_deg  pitch_deg  roll_deg  target_az_deg  predicted_deg\n";
        for (std::size_t k = 0; k < chosen.size(); ++k) {
          const double v = choice->predicted_after_each_stop_deg[k];
          out << fmt::format("{:>5}  {}  {:.1f}  {:.2f}  {:.2f}  {:.2f}  {}\n", k + 1, chosen[k].id,
                             chosen[k].attitude.heading_deg, chosen[k].attitude.pitch_deg,
                             chosen[k].attitude.roll_deg, chosen[k].target_n->az_deg,
                             std::isfinite(v) ? fmt::format("{:.6f}", v) : "undetermined");
        }
      }
      return 0;
    };
  });
}

}  // namespace tcal::cli
