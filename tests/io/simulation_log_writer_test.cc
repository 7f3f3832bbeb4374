// The streaming writer of a simulation's log.csv and flight-log folder
// (quadsmc/io/sim_flight_log.h): the same bytes as the writers that take the
// whole run in memory, and a memory use that does not grow with the duration.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadsmc/core/estimated_simulation.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/flight_log.h"
#include "quadsmc/io/results_io.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/sim_flight_log.h"
#include "tests/common/file_contents.h"
#include "tests/common/temp_root.h"

namespace quadsmc {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) { return test::FreshTempDir(name); }

io::SimulationLogWriter::Options WriterOptions(const std::string& log_csv, long every, const std::string& flight_log) {
  io::SimulationLogWriter::Options o;
  o.log_csv_path = log_csv;
  o.log_csv_every = every;
  o.flight_log_dir = flight_log;
  return o;
}

::testing::AssertionResult SameFiles(const fs::path& a, const fs::path& b) {
  if (test::FilesUnder(a) != test::FilesUnder(b)) return ::testing::AssertionFailure() << "different file sets";
  for (const std::string& f : test::FilesUnder(a)) {
    if (test::FileBytes(a / f) != test::FileBytes(b / f)) return ::testing::AssertionFailure() << f << " differs";
  }
  return ::testing::AssertionSuccess();
}

// What `simulate` wrote before it streamed: the whole run in memory, each
// control step logged for motors.csv, every log_every-th row in log.csv.
void WriteFromMemory(const Scenario& sc, long log_every, bool with_sensors, const fs::path& dir) {
  SimulationOptions so;
  so.record_log = true;
  so.log_rate_hz = with_sensors ? sc.rates.inner_hz : sc.rates.inner_hz / static_cast<double>(log_every);
  SensorRecord record;
  SimulationResult r =
      with_sensors ? SimulateEstimated(sc, so, &record, sc.state == StateSource::kEstimated) : Simulate(sc, so);
  std::vector<LogRow> thinned;
  if (with_sensors) {
    for (std::size_t k = 0; k < r.log.size(); k += static_cast<std::size_t>(log_every)) thinned.push_back(r.log[k]);
    io::FlightLog log = io::MakeFlightLog(record, sc.estimation, sc.vehicle.gravity_mps2, sc.name);
    io::AddMotorCommands(log, r.log, sc.vehicle);
    io::WriteFlightLog(log, (dir / "flight_log").string());
  } else {
    thinned = r.log;
  }
  io::WriteFileAtomic((dir / "log.csv").string(), io::LogToCsv(thinned));
}

struct Streamed {
  std::size_t max_buffered_bytes{0};
  long rows{0};
  std::size_t in_memory_rows{0};     // SimulationResult::log
  std::size_t in_memory_samples{0};  // SensorRecord vectors
};

Streamed WriteStreaming(const Scenario& sc, long log_every, bool with_sensors, const fs::path& dir) {
  SimulationOptions so;
  so.record_log = true;
  so.log_rate_hz = with_sensors ? sc.rates.inner_hz : sc.rates.inner_hz / static_cast<double>(log_every);
  io::SimulationLogWriter writer(WriterOptions((dir / "log.csv").string(), with_sensors ? log_every : 1L,
                                               with_sensors ? (dir / "flight_log").string() : std::string()));
  so.log_sink = &writer;
  SensorRecord record;
  record.sink = &writer;
  const SimulationResult r =
      with_sensors ? SimulateEstimated(sc, so, &record, sc.state == StateSource::kEstimated) : Simulate(sc, so);
  writer.Finish(sc.estimation, sc.vehicle, sc.name);
  return Streamed{writer.max_buffered_bytes(), writer.rows(), r.log.size(),
                  record.imu.size() + record.uwb.size() + record.truth.size() + record.nees.size()};
}

Scenario ShortEstimatedFlight(double duration_s) {
  Scenario sc = io::ReadScenario("experiment_helix_smc");
  sc.duration_s = duration_s;
  return sc;
}

TEST(SimulationLogWriter, WritesTheSameBytesAsTheWholeLogWriters) {
  // GIVEN a short estimated-state flight (IMU 1 kHz, UWB 100 Hz, 4 anchors) of a vehicle with motor
  // limits (so motors.csv is written) and log.csv at 100 Hz
  Scenario sc = ShortEstimatedFlight(3.0);
  sc.vehicle = io::ReadVehicle("quad_2kg_realistic");
  const fs::path whole = FreshDir("whole"), streamed = FreshDir("streamed");
  // WHEN written from memory and while the run makes it
  WriteFromMemory(sc, 10, true, whole);
  WriteStreaming(sc, 10, true, streamed);
  // THEN the same files with the same bytes (log.csv, imu, uwb, truth, motors, anchors, log.yaml)
  EXPECT_EQ(test::FilesUnder(whole).size(), 7u);
  EXPECT_TRUE(fs::exists(whole / "flight_log" / "motors.csv"));
  EXPECT_TRUE(SameFiles(whole, streamed));
}

TEST(SimulationLogWriter, TrueStateRunWithoutSensorsWritesTheSameLogCsv) {
  Scenario sc = io::ReadScenario("helix");
  sc.duration_s = 3.0;
  const fs::path whole = FreshDir("whole_true"), streamed = FreshDir("streamed_true");
  WriteFromMemory(sc, 10, false, whole);
  WriteStreaming(sc, 10, false, streamed);
  EXPECT_EQ(test::FilesUnder(streamed), std::set<std::string>{"log.csv"});
  EXPECT_TRUE(SameFiles(whole, streamed));
}

TEST(SimulationLogWriter, APullingRotorVoidsMotorsCsvAsInMemory) {
  // GIVEN control steps whose commands pull on a rotor once (a vehicle without motor limits)
  std::vector<LogRow> rows(300);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    rows[k].t_s = 0.001 * static_cast<double>(k);
    rows[k].motor_commands_N = Vec4d(1.0, 2.0, 3.0, 4.0);
  }
  rows[150].motor_commands_N[2] = -0.5;
  const Scenario sc = ShortEstimatedFlight(1.0);
  const fs::path whole = FreshDir("pull_whole"), streamed = FreshDir("pull_streamed");
  io::FlightLog log = io::MakeFlightLog(SensorRecord{}, sc.estimation, sc.vehicle.gravity_mps2, sc.name);
  io::AddMotorCommands(log, rows, sc.vehicle);
  io::WriteFlightLog(log, (whole / "flight_log").string());
  io::WriteFileAtomic((whole / "log.csv").string(), io::LogToCsv(rows));
  io::SimulationLogWriter writer(WriterOptions((streamed / "log.csv").string(), 1, (streamed / "flight_log").string()));
  for (const LogRow& row : rows) writer.Add(row);
  writer.Finish(sc.estimation, sc.vehicle, sc.name);
  // THEN no motors.csv, the same note in log.yaml, the same bytes
  EXPECT_FALSE(fs::exists(streamed / "flight_log" / "motors.csv"));
  EXPECT_NE(test::FileBytes(streamed / "flight_log" / "log.yaml").find("motors.csv not written"), std::string::npos);
  EXPECT_TRUE(SameFiles(whole, streamed));
}

TEST(SimulationLogWriter, BufferedBytesDoNotGrowWithTheDuration) {
  // GIVEN the same flight for 2 s and for 10 times as long
  const fs::path shorter = FreshDir("dur_short"), longer = FreshDir("dur_long");
  const Streamed a = WriteStreaming(ShortEstimatedFlight(2.0), 10, true, shorter);
  const Streamed b = WriteStreaming(ShortEstimatedFlight(20.0), 10, true, longer);
  // THEN nothing of the run is kept in memory (no log rows, no sensor samples) ...
  EXPECT_EQ(a.in_memory_rows + a.in_memory_samples, 0u);
  EXPECT_EQ(b.in_memory_rows + b.in_memory_samples, 0u);
  EXPECT_EQ(b.rows, 10 * a.rows);
  // ... and the writer never holds more than its five files' buffers, each
  // at most StreamedFile::kBufferBytes plus one row (a log.csv row is under
  // 1 kB: 39 numbers of at most 16 characters), for either duration.
  constexpr std::size_t kBound = 5 * (io::StreamedFile::kBufferBytes + 1024);
  EXPECT_LE(a.max_buffered_bytes, kBound);
  EXPECT_LE(b.max_buffered_bytes, kBound);
  // The bound is far below what the long run wrote: it did stream.
  std::uintmax_t written = 0;
  for (const auto& e : fs::recursive_directory_iterator(longer)) written += e.is_regular_file() ? e.file_size() : 0;
  EXPECT_GT(written, 10 * kBound);
}

}  // namespace
}  // namespace quadsmc
