// tcal sightings: sightings CSV from an INS log and a turntable log (SPEC 5.1).
#include <fmt/format.h>

#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <string>

#include "cli_common.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/error.hpp"
#include "tcal/ins_log.hpp"
#include "tcal/turntable_log.hpp"
#include "tcal/utc_time.hpp"

namespace tcal::cli {

namespace {

struct SightingsOptions {
  std::string ins, turntable;
  std::optional<std::string> targets, output;
  double max_gap_s = 0.1, max_position_gap_s = 1.0, rate_window_s = 0.0;
  InsLogOptions ins_options;
};

std::string kinds(const std::map<std::string, std::size_t>& m) {
  std::string s;
  for (const auto& [k, v] : m) s += fmt::format("{}{} {}", s.empty() ? "" : ", ", v, k);
  return s.empty() ? "none" : s;
}

int run(const SightingsOptions& o) {
  // Both logs are streamed (constant memory for any length): the INS log
  // through a window of the samples the next turntable rows can need.
  std::ifstream ins_file(o.ins, std::ios::binary);
  if (!ins_file) throw InputError(o.ins, 0, 0, "cannot open file");
  InsLogReader ins_reader(ins_file, o.ins, /*background=*/true, o.ins_options);
  std::optional<std::map<std::string, TargetEntry>> targets;
  if (o.targets) targets = read_target_table(*o.targets);
  const auto in_file = open_input(o.turntable);
  TurntableLogReader tt(*in_file, o.turntable);
  const CsvReader& csv = tt.csv();
  const bool ins_positions = ins_reader.has_positions();

  if (tt.target_column() && !targets)
    csv.fail_header(*tt.target_column(), "the log names its targets ('target'): give --targets");
  if (targets && !tt.target_column())
    csv.fail_header(CsvReader::kNoColumn, "--targets given but the log has no 'target' column");
  bool table_azel = false, table_pos = false;
  if (targets)
    for (const auto& [name, e] : *targets) {
      table_azel |= e.azel.has_value();
      table_pos |= e.position.has_value();
    }
  const bool log_pos_targets = csv.find("target_lat_deg").has_value();
  if ((log_pos_targets || (table_pos && !table_azel)) && !ins_positions &&
      !csv.find("vehicle_lat_deg"))
    throw InputError(o.ins, 0, 0,
                     "the targets are given by position but the INS log has no position "
                     "(add $GPGGA, INSPVA or vehicle_* columns)");

  std::vector<std::string> added{
      "encoder_az_deg",       "encoder_el_deg",     "raw_encoder_az_deg", "raw_encoder_el_deg",
      "ins_heading_deg",      "ins_pitch_deg",      "ins_roll_deg",       "ins_heading_rate_deg_s",
      "ins_pitch_rate_deg_s", "ins_roll_rate_deg_s"};
  const std::size_t kPos = added.size();
  if (ins_positions)
    for (const char* c : {"vehicle_lat_deg", "vehicle_lon_deg", "vehicle_h_m"}) added.push_back(c);
  const std::size_t kTgt = added.size();
  if (table_azel)
    for (const char* c : {"target_az_deg", "target_el_deg"}) added.push_back(c);
  const std::size_t kTgtPos = added.size();
  if (table_pos)
    for (const char* c : {"target_lat_deg", "target_lon_deg", "target_h_m"}) added.push_back(c);

  std::vector<std::string> header = tt.header();
  std::vector<std::size_t> slot;
  for (const auto& name : added) {
    if (const auto at = csv.find(name)) {
      slot.push_back(*at);
    } else {
      slot.push_back(header.size());
      header.push_back(name);
    }
  }
  static_assert(TurntableLogReader::kOrderToleranceS == InsStreamInterpolator::kRetentionS,
                "rows the turntable reader passes on as in order must be queryable");
  InsStreamInterpolator interp(ins_reader, o.max_gap_s, o.max_position_gap_s, o.rate_window_s);
  Output out(o.output);
  CsvWriter writer(out.stream());
  writer.write_row(header);

  std::size_t locked = 0, written = 0, outside = 0, att_gap = 0, pos_gap = 0, unordered = 0;
  std::int64_t t_first = 0, t_last = 0, s_first = 0, s_last = 0;
  bool any_row = false;
  // The summary, printed on success and before an error alike (the counts
  // so far explain the error).
  auto summary = [&](const InsLog& ins) {
    auto& err = std::cerr;
    const std::size_t good = tt.rows_read() - tt.corrupt_total();
    const double att_span = ns_to_s(interp.last_attitude_ns() - interp.first_attitude_ns());
    err << fmt::format("INS log {} ({}): {} lines, {} attitude samples", o.ins,
                       to_string(ins.format), ins.lines, interp.attitude_samples());
    if (att_span > 0)
      err << fmt::format(" ({:.1f} Hz)",
                         static_cast<double>(interp.attitude_samples() - 1) / att_span);
    err << fmt::format(", {} position fixes", interp.position_samples());
    if (interp.attitude_samples() > 0)
      err << fmt::format(", {} to {}", format_iso8601_utc(interp.first_attitude_ns(), 3),
                         format_iso8601_utc(interp.last_attitude_ns(), 3));
    err << "\n";
    err << fmt::format("  corrupt lines: {}\n", kinds(ins.corrupt));
    err << fmt::format("  not used: {}\n", kinds(ins.ignored));
    err << fmt::format("turntable log {}: {} rows read, {} locked, {} written", o.turntable,
                       tt.rows_read(), locked, written);
    err << fmt::format(
        "; dropped by gaps: {} (attitude gap > {} s: {}, position gap > {} s: {}, "
        "outside the INS log: {}{})\n",
        att_gap + pos_gap + outside + unordered, o.max_gap_s, att_gap, o.max_position_gap_s,
        pos_gap, outside,
        unordered ? fmt::format(", more than {:g} s back in time: {}",
                                InsStreamInterpolator::kRetentionS, unordered)
                  : "");
    err << fmt::format("  corrupt rows: {}{}\n", kinds(tt.corrupt()),
                       tt.first_problem().empty() ? "" : " (first at " + tt.first_problem() + ")");
    if (!any_row) return;
    err << fmt::format("  time span {} to {} ({:.3f} s", format_iso8601_utc(t_first, 3),
                       format_iso8601_utc(t_last, 3), ns_to_s(t_last - t_first));
    if (t_last > t_first && good > 1)
      err << fmt::format(", {:.1f} Hz", static_cast<double>(good - 1) / ns_to_s(t_last - t_first));
    err << ")";
    if (written > 1 && s_last > s_first)
      err << fmt::format("; sightings {:.1f} per s",
                         static_cast<double>(written - 1) / ns_to_s(s_last - s_first));
    err << "\n";
  };
  // An error names its file and line on the first line of standard error,
  // as for every verb; the summary of what was read follows it, since the
  // counts so far explain the error (so run() prints the error itself).
  const InsLog* ins = nullptr;
  std::optional<std::string> error;
  try {
    CsvRow row;
    TurntableSample s;
    std::vector<std::string> fields;
    while (tt.next(row, s)) {
      if (!any_row) t_first = t_last = s.t_utc_ns;
      any_row = true;
      t_first = std::min(t_first, s.t_utc_ns);
      t_last = std::max(t_last, s.t_utc_ns);
      if (!s.locked) continue;
      ++locked;
      if (!interp.can_query(s.t_utc_ns)) {  // the INS stream has moved on
        ++unordered;
        continue;
      }
      const InsQuery q = interp.at(s.t_utc_ns);
      if (q.status == InsLookup::outside) {
        ++outside;
        continue;
      }
      if (q.status == InsLookup::attitude_gap) {
        ++att_gap;
        continue;
      }
      if (q.status == InsLookup::position_gap) {
        ++pos_gap;
        continue;
      }
      const AzElDeg los = s.tracker_x_deg
                              ? correct_for_tracker(s.encoder, *s.tracker_x_deg, *s.tracker_y_deg)
                              : s.encoder;
      std::swap(fields, row.fields);  // the buffers go back to the reader
      fields.resize(header.size());
      auto put = [&](std::size_t k, std::string v) { fields[slot[k]] = std::move(v); };
      put(0, format_fixed(los.az_deg));
      put(1, format_fixed(los.el_deg));
      put(2, format_fixed(s.encoder.az_deg));
      put(3, format_fixed(s.encoder.el_deg));
      put(4, format_fixed(q.state.attitude.heading_deg));
      put(5, format_fixed(q.state.attitude.pitch_deg));
      put(6, format_fixed(q.state.attitude.roll_deg));
      for (int k = 0; k < 3; ++k)
        put(7 + static_cast<std::size_t>(k),
            q.state.rates_known ? format_fixed(q.state.rate_deg_s[k]) : std::string());
      if (ins_positions) {
        put(kPos, format_fixed(q.state.position->lat_deg, 10));
        put(kPos + 1, format_fixed(q.state.position->lon_deg, 10));
        // A fix without a height (NMEA GGA with null altitude or separation)
        // leaves the cell empty: `fine` then refuses it for targets that need it.
        put(kPos + 2,
            q.state.height_known ? format_fixed(q.state.position->h_m, 4) : std::string());
      }
      if (targets) {
        const std::size_t col = *tt.target_column();
        const auto it = targets->find(s.target);
        if (it == targets->end())
          csv.fail(row, col,
                   "target '" + s.target + "' is not in " + *o.targets + " (column 'target')");
        if (it->second.azel) {
          put(kTgt, format_fixed(it->second.azel->az_deg));
          put(kTgt + 1, format_fixed(it->second.azel->el_deg));
        }
        if (it->second.position) {
          put(kTgtPos, format_fixed(it->second.position->lat_deg, 10));
          put(kTgtPos + 1, format_fixed(it->second.position->lon_deg, 10));
          put(kTgtPos + 2, format_fixed(it->second.position->h_m, 4));
        }
      }
      writer.write_row(fields);
      if (written == 0) s_first = s.t_utc_ns;
      s_last = s.t_utc_ns;
      ++written;
    }
    ins = &interp.finish();
  } catch (const InputError& e) {
    error = e.what();
    try {
      ins = &interp.finish();  // the rest of the INS log, for complete counts
    } catch (const InputError&) {
      ins = &interp.summary();  // the counts up to the INS log's error
    }
  }
  const std::size_t good = tt.rows_read() - tt.corrupt_total();
  if (!error && good == 0)
    error =
        InputError(o.turntable, 0, 0,
                   "no usable row in the turntable log (" + std::to_string(tt.rows_read()) +
                       " rows, all corrupt" +
                       (tt.first_problem().empty() ? "" : "; first: " + tt.first_problem()) + ")")
            .what();
  if (!error && written == 0)
    error = InputError(
                o.turntable, 0, 0,
                fmt::format("no sighting written: of {} locked rows, {} fall outside the "
                            "INS log, {} in attitude gaps > {} s, {} in position gaps > {} "
                            "s{}",
                            locked, outside, att_gap, o.max_gap_s, pos_gap, o.max_position_gap_s,
                            unordered ? fmt::format(", {} more than {:g} s back in time", unordered,
                                                    InsStreamInterpolator::kRetentionS)
                                      : ""))
                .what();
  if (error) {
    // To standard output the rows streamed as they were made: the reader
    // must learn how many it has before the stream ended.
    const bool streamed = !o.output || writes_to_standard_output(*o.output);
    std::cerr << "tcal: error: " << (streamed ? streamed_note(*error, written) : *error) << "\n";
    summary(*ins);
    return 2;  // nothing committed: no output file
  }
  summary(*ins);
  out.commit();
  if (o.output) std::cerr << "wrote " << *o.output << "\n";
  return 0;
}

}  // namespace

void register_sightings(CLI::App& app, Action& action) {
  auto o = std::make_shared<SightingsOptions>();
  auto* cmd = app.add_subcommand(
      "sightings",
      "sightings CSV from an INS log (NMEA 0183, NovAtel OEM ASCII or CSV) and a turntable log "
      "(SPEC 5.1)");
  cmd->add_option("--ins", o->ins, "INS log: NMEA ($PASHR, $..GGA, $..ZDA or $..RMC), NovAtel #INSPVAA/%INSPVASA or CSV")
      ->required();
  cmd->add_option("--turntable", o->turntable,
                  "turntable log CSV: time_utc, encoder_az_deg, encoder_el_deg, [tracker_x_deg, "
                  "tracker_y_deg, locked, target]")
      ->required();
  cmd->add_option("--targets", o->targets,
                  "targets CSV: target, target_az_deg/_el_deg or "
                  "target_lat_deg/_lon_deg/_h_m");
  cmd->add_option("--max-gap", o->max_gap_s,
                  "longest INS attitude gap to interpolate across, s (default 0.1)")
      ->check(positive_up_to(86400.0));
  cmd->add_option("--max-position-gap", o->max_position_gap_s,
                  "longest INS position gap to interpolate across, s (default 1)")
      ->check(positive_up_to(86400.0));
  cmd->add_option("--rate-window", o->rate_window_s,
                  "time span for the INS rates, s (default 0: the two bracketing samples; 0.1 "
                  "suits NMEA angles written to 0.01 deg)")
      ->check(finite_in(0.0, 10.0));
  cmd->add_option_function<std::string>(
         "--pashr-status",
         [o](const std::string& v) {
           try {
             o->ins_options.pashr_status = nmea::PashrStatusFilter::parse(v);
           } catch (const std::invalid_argument& e) {
             throw CLI::ValidationError("--pashr-status", e.what());
           }
         },
         "which $PASHR INS status values mean aligned: novatel (default: 1), trimble (1-4), any, "
         "or a list such as 0,1 (docs/logs.md)")
      ->type_name("VALUES");
  cmd->add_option("-o,--output", o->output, "output sightings CSV (default: standard output)");
  cmd->callback([o, &action] { action = [o] { return run(*o); }; });
}

}  // namespace tcal::cli
