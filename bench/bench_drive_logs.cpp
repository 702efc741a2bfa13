// Writes the raw logs of a long simulated drive (drive_log.hpp) for timing
// `tcal sightings` on them (bench/bench_sightings.sh): N turntable rows at
// 50 Hz and the INS log at 100 Hz beside them, with the default faults, or
// without any (`clean`: no lost, corrupt or truncated line, no INS outage;
// the lock losses stay) for a bench that adds its own (bench_corrupt_lines.sh).
//
// Usage: bench_drive_logs DIR [turntable_rows=1000000] [nmea|novatel] [clean]
#include <fmt/format.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "tcal/angle.hpp"
#include "tcal/drive_log.hpp"

using namespace tcal;

int main(int argc, char** argv) {
  if (argc < 2) {
    fmt::print(stderr, "usage: bench_drive_logs DIR [turntable_rows] [nmea|novatel] [clean]\n");
    return 2;
  }
  const std::string dir = argv[1];
  const double rows = argc > 2 ? std::atof(argv[2]) : 1e6;
  DriveLogConfig c;
  c.format = argc > 3 && std::string(argv[3]) == "nmea" ? InsLogFormat::nmea : InsLogFormat::novatel;
  c.duration_s = rows / c.turntable_rate_hz;
  c.sensor_noise = true;
  if (argc > 4 && std::string(argv[4]) == "clean") {
    c.ins_drop_fraction = c.ins_corrupt_fraction = c.ins_truncate_fraction = 0.0;
    c.tt_corrupt_fraction = 0.0;
    c.ins_outage_s = 0.0;
  }
  std::ofstream ins(dir + (c.format == InsLogFormat::nmea ? "/drive_ins.nmea" : "/drive_ins.log"));
  std::ofstream tt(dir + "/drive_turntable.csv");
  const DriveLogCounts n = write_drive_logs(
      c, euler_to_matrix({deg_to_rad(-1.088), deg_to_rad(0.186), deg_to_rad(-0.051)}), ins, tt);
  fmt::print("{} INS lines, {} turntable rows, {:g} s of drive\n", n.ins_lines, n.tt_rows,
             c.duration_s);
  return ins && tt ? 0 : 1;
}
