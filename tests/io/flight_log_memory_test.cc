// Reading a long flight log in bounded memory: the reader streams each file row
// by row (no copy of the file's text, no table of rows before the typed rows),
// and the files a method does not need are checked but not held. Judged by the
// heap bytes held at the peak (tests/common/heap_peak.h), never by the clock.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "quadsmc/io/flight_log.h"
#include "tests/common/heap_peak.h"
#include "tests/common/temp_root.h"

namespace quadsmc::io {
namespace {

namespace fs = std::filesystem;

// A survey-style log: 4 anchors, `ranges` ranges (4 per time stamp at 100 Hz),
// `poses` truth poses at 100 Hz, `imu_rows` IMU rows at 200 Hz.
FlightLog MakeLog(int ranges, int poses, int imu_rows) {
  FlightLog log;
  for (int a = 0; a < 4; ++a) {
    log.anchors.push_back({a, Eigen::Vector3d(a % 2 == 0 ? -4 : 4, a < 2 ? -4 : 4, 0.5 * a), 0.1});
  }
  for (int k = 0; k < imu_rows; ++k) {
    log.imu.push_back({0.005 * k, Eigen::Vector3d(0.01, -0.02, 0.03 * std::sin(0.01 * k)),
                       Eigen::Vector3d(0.1, 0.2, 9.81 + 0.01 * std::cos(0.01 * k))});
  }
  for (int k = 0; k < ranges; ++k) log.uwb.push_back({0.01 * (k / 4), k % 4, 5.0 + 0.001 * (k % 997), 0});
  std::vector<TruthPose> truth;
  for (int k = 0; k < poses; ++k) {
    truth.push_back({0.01 * k, Eigen::Vector3d(std::cos(0.01 * k), std::sin(0.01 * k), 1.0),
                     Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * k, Eigen::Vector3d::UnitZ()))});
  }
  log.truth = std::move(truth);
  return log;
}

fs::path Written(const std::string& name, const FlightLog& log) {
  const fs::path dir = test::FreshTempDir(name);
  WriteFlightLog(log, dir.string());
  return dir;
}

// What a survey calibration reads.
FlightLogParts SurveyParts() {
  FlightLogParts keep;
  keep.imu = false;
  keep.motors = false;
  keep.anchor_ranges = false;
  return keep;
}

std::size_t PeakOfReading(const fs::path& dir, const FlightLogParts& keep) {
  return test::PeakHeapBytesOf([&] { (void)ReadFlightLog(dir.string(), keep); });
}

// The reader's memory that does not grow with any file: a file stream's buffer,
// one line and its cells, the YAML of anchors.yaml and log.yaml, the message
// strings. A generous constant (measured: well under it), far below the
// per-row costs the tests below tell apart (tens of bytes x 10^4..10^5 rows).
constexpr std::size_t kConstantBytes = 256 * 1024;

TEST(FlightLogMemory, ImuRowsNotKeptCostNothing) {
  // GIVEN the same ranges and truth with 20,000 and 80,000 IMU rows
  const fs::path small = Written("mem_imu_small", MakeLog(8000, 2000, 20000));
  const fs::path large = Written("mem_imu_large", MakeLog(8000, 2000, 80000));
  // WHEN both are read as a survey reads them (IMU checked, not kept)
  const std::size_t a = PeakOfReading(small, SurveyParts());
  const std::size_t b = PeakOfReading(large, SurveyParts());
  // THEN the 60,000 more IMU rows (3.9 MB of text, 3.4 MB as ImuSample) add no
  // memory: each row is parsed into the same buffers. 4 kB: a line or cell
  // buffer that grew for one longer number.
  EXPECT_LE(b, a + 4096) << "peak heap " << a << " -> " << b << " bytes";
  // ... and the rows were still read and checked.
  const std::string bad_row = "not,a,row\n";
  { std::ofstream(large / "imu.csv", std::ios::app) << bad_row; }
  try {
    (void)ReadFlightLog(large.string(), SurveyParts());
    ADD_FAILURE() << "a broken imu.csv must be refused also when its rows are not kept";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("imu.csv:80002"), std::string::npos) << e.what();
  }
}

TEST(FlightLogMemory, PeakIsTheKeptRowsPlusAConstant) {
  // GIVEN a log of 40,000 ranges, 10,000 poses, 20,000 IMU rows (2.9 MB of text)
  const FlightLog made = MakeLog(40000, 10000, 20000);
  const fs::path dir = Written("mem_peak", made);
  // WHEN it is read whole, and as a survey reads it
  const std::size_t whole = PeakOfReading(dir, FlightLogParts{});
  const std::size_t survey = PeakOfReading(dir, SurveyParts());
  // THEN each peak is the rows it keeps (reserved once from a count of the
  // file's lines, the header line included) plus the constant: no copy of any
  // file's text and no untyped table of rows (a reader that held either needs
  // over 2.9 MB more).
  const std::size_t ranges_bytes = (made.uwb.size() + 1) * sizeof(UwbRange);
  const std::size_t truth_bytes = (made.truth->size() + 1) * sizeof(TruthPose);
  const std::size_t imu_bytes = (made.imu.size() + 1) * sizeof(ImuSample);
  EXPECT_LE(survey, ranges_bytes + truth_bytes + kConstantBytes) << survey;
  EXPECT_LE(whole, ranges_bytes + truth_bytes + imu_bytes + kConstantBytes) << whole;
  // ... and the survey's parts hold the same rows as the whole read.
  const FlightLog all = ReadFlightLog(dir.string()), part = ReadFlightLog(dir.string(), SurveyParts());
  EXPECT_TRUE(part.imu.empty());
  ASSERT_EQ(part.uwb.size(), all.uwb.size());
  for (std::size_t i = 0; i < all.uwb.size(); ++i) {
    EXPECT_EQ(part.uwb[i].t_s, all.uwb[i].t_s);
    EXPECT_EQ(part.uwb[i].range_m, all.uwb[i].range_m);
    EXPECT_EQ(part.uwb[i].line, all.uwb[i].line);
  }
  ASSERT_EQ(part.truth->size(), all.truth->size());
  EXPECT_EQ(part.truth->back().p_WB, all.truth->back().p_WB);
  EXPECT_EQ(all.imu.size(), made.imu.size());
}

TEST(FlightLogMemory, RangesInMillimetresAreRefusedWhetherKeptOrNot) {
  // GIVEN ranges in millimetres (median 5000 "m")
  FlightLog made = MakeLog(400, 100, 200);
  for (auto& u : made.uwb) u.range_m *= 1000.0;
  const fs::path dir = Written("mem_mm", made);
  // THEN the median check (decided by counting as the rows stream past) refuses
  // them with the median in the message, kept or not.
  FlightLogParts imu_only;
  imu_only.uwb = imu_only.truth = false;
  for (const FlightLogParts& keep : {FlightLogParts{}, imu_only}) {
    try {
      (void)ReadFlightLog(dir.string(), keep);
      ADD_FAILURE() << "ranges in millimetres accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("uwb.csv:2: field 'range': median range is 5"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace quadsmc::io
