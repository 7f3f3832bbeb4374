// `simulate --scenario excitation` writes its log while it flies
// (calibration::StreamExcitationFlight): the same bytes as the log built whole
// in memory (FlyExcitationScenario + WriteFlightLog), and a memory that does
// not grow with the flight's rows (heap bytes counted, never the clock).
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadsmc/calibration/vehicle_excitation_log.h"
#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/results_io.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/sim_flight_log.h"
#include "tests/common/file_contents.h"
#include "tests/common/heap_peak.h"
#include "tests/common/temp_root.h"

namespace quadsmc::calibration {
namespace {

namespace fs = std::filesystem;

// log.csv keeps every 10th control step (1 kHz inner loop, 100 Hz log), as simulate's default.
constexpr long kLogEvery = 10;

ExcitationLogOptions Options(double duration_s, const Vec3d& com_offset_B_m) {
  ExcitationLogOptions o;
  o.duration_s = duration_s;
  o.seed = 3;
  o.com_offset_B_m = com_offset_B_m;
  return o;
}

// The files as simulate wrote them before it streamed.
void WriteWhole(const Scenario& sc, const ExcitationLogOptions& o, const fs::path& dir) {
  const ExcitationFlight f = FlyExcitationScenario(sc, o);
  std::vector<LogRow> thinned;
  for (std::size_t k = 0; k < f.result.log.size(); k += kLogEvery) thinned.push_back(f.result.log[k]);
  io::WriteFlightLog(f.log, (dir / "flight_log").string());
  io::WriteFileAtomic((dir / "log.csv").string(), io::LogToCsv(thinned));
}

struct Streamed {
  SimulationResult result;
  std::size_t max_buffered_bytes{0};
};

Streamed WriteStreamed(const Scenario& sc, const ExcitationLogOptions& o, const fs::path& dir) {
  io::SimulationLogWriter::Options wo;
  wo.log_csv_path = (dir / "log.csv").string();
  wo.log_csv_every = kLogEvery;
  wo.flight_log_dir = (dir / "flight_log").string();
  wo.com_offset_B_m = o.com_offset_B_m;
  wo.mixer.emplace(sc.vehicle.arm_length_m, sc.vehicle.yaw_moment_per_thrust_m);
  io::SimulationLogWriter writer(wo);
  Streamed s;
  s.result = StreamExcitationFlight(sc, o, writer);
  writer.Finish(sc.estimation, sc.vehicle, sc.name, ExcitationLogNotes(sc));
  s.max_buffered_bytes = writer.max_buffered_bytes();
  return s;
}

TEST(ExcitationStream, WritesTheBytesOfTheWholeLog) {
  // GIVEN the excitation flight, with the centre of mass at the motors' centre
  // and off it (motors.csv re-mixed), 6 s
  for (const Vec3d& com : {Vec3d(0, 0, 0), Vec3d(0.012, -0.007, 0)}) {
    const ExcitationLogOptions o = Options(6.0, com);
    const Scenario sc = ExcitationScenario(io::ReadVehicle("quad_2kg_realistic"), o);
    const fs::path whole = test::FreshTempDir("exc_whole"), streamed = test::FreshTempDir("exc_streamed");
    // WHEN it is written whole from memory and streamed
    WriteWhole(sc, o, whole);
    const Streamed s = WriteStreamed(sc, o, streamed);
    // THEN the same files hold the same bytes (pose noise drawn in the same
    // order, thrusts re-mixed the same way, the same log.yaml notes) ...
    ASSERT_EQ(test::FilesUnder(whole), test::FilesUnder(streamed)) << "offset " << com.transpose();
    EXPECT_EQ(test::FilesUnder(streamed).count("flight_log/motors.csv"), 1u);
    for (const std::string& f : test::FilesUnder(whole)) {
      EXPECT_TRUE(test::FileBytes(whole / f) == test::FileBytes(streamed / f))
          << f << " differs, offset " << com.transpose();
    }
    // ... and the streamed run kept none of its log rows.
    EXPECT_TRUE(s.result.log.empty());
  }
}

TEST(ExcitationStream, MemoryDoesNotGrowWithTheRows) {
  // GIVEN the flight for 10 s and for 20 s (10,000 more control steps); at
  // 10 s every file's write buffer has filled once (log.csv, imu.csv and
  // motors.csv pass 64 kB within 2 s, uwb.csv and truth.csv within 10 s), so
  // the buffers do not make the difference
  const fs::path a_dir = test::FreshTempDir("exc_10s"), b_dir = test::FreshTempDir("exc_20s");
  const auto peak_of = [](double duration_s, const fs::path& dir) {
    const ExcitationLogOptions o = Options(duration_s, Vec3d::Zero());
    const Scenario sc = ExcitationScenario(io::ReadVehicle("quad_2kg_realistic"), o);
    return test::PeakHeapBytesOf([&] { (void)WriteStreamed(sc, o, dir); });
  };
  const std::size_t a = peak_of(10.0, a_dir), b = peak_of(20.0, b_dir);
  // The heap the excitation trajectory itself holds (its spline has a knot
  // every 10 ms, so 1,000 more knots for 10 s more): the manoeuvre, which grows
  // with the duration by its definition, not the log.
  const auto held_by_trajectory = [](double duration_s) {
    const std::size_t before = test::Heap().live.load();
    const Trajectory t = ExcitationTrajectory(duration_s);
    return test::Heap().live.load() - before;
  };
  const std::size_t trajectory_growth = held_by_trajectory(20.0) - held_by_trajectory(10.0);
  // THEN the longer flight's peak grows by at most the trajectory's growth for
  // each copy the run holds (the scenario's and the simulator's: 2, with 1 more
  // of margin) and 64 kB (file buffers that are allocated when first written) ...
  EXPECT_LE(b, a + 3 * trajectory_growth + 64 * 1024)
      << "peak heap " << a << " -> " << b << " bytes; trajectory grows by " << trajectory_growth;
  // ... far below the log rows alone that the 10 s more would hold in memory
  // (10,000 LogRow; the in-memory log also holds IMU samples, poses, ranges).
  const std::size_t rows_bytes = 10000 * sizeof(LogRow);
  EXPECT_LT(b - a, rows_bytes / 4) << "peak heap " << a << " -> " << b << " bytes; 10,000 rows are " << rows_bytes;
}

}  // namespace
}  // namespace quadsmc::calibration
