#include "quadsmc/io/flight_log.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <gtest/gtest.h>

#include "tests/common/random_states.h"

namespace quadsmc::io {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test under the system temp dir.
class FlightLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("quadsmc_flight_log_test_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  void Write(const std::string& name, const std::string& text) {
    std::ofstream out(dir_ / name);
    out << text;
  }
  // A small valid log: 2 anchors, ranges sharing time stamps, truth, IMU.
  void WriteValid() {
    Write("anchors.yaml",
          "anchors:\n"
          "  - {id: 0, position: [0.0, 0.0, 2.0], sigma: 0.3}\n"
          "  - {id: 1, position: [0.0, 4.0, 2.0], sigma: 0.3}\n");
    Write("uwb.csv", "t,anchor,range\n0.0,0,2.5\n0.0,1,3.1\n0.1,0,2.6\n0.2,1,3.0\n");
    Write("imu.csv", "t,gx,gy,gz,ax,ay,az\n0.0,0,0,0,0,0,9.81\n0.01,0,0,0,0,0,9.81\n");
    Write("truth.csv", "t,x,y,z,qw,qx,qy,qz\n0.0,1,2,1,1,0,0,0\n0.1,1,2,1,0.7071068,0,0,0.7071068\n");
    Write("log.yaml", "tag_offset_B: [0.0, 0.0, 0.01]\ngravity: 9.80\nnotes: hand-made test log\n");
  }
  // Reads the folder and returns the error message ("" when it reads fine).
  std::string ErrorOf() {
    try {
      ReadFlightLog(dir_.string());
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(FlightLogTest, ReadsValidFolder) {
  WriteValid();
  const FlightLog log = ReadFlightLog(dir_.string());
  ASSERT_EQ(log.uwb.size(), 4u);
  EXPECT_EQ(log.uwb[1].anchor, 1);
  EXPECT_EQ(log.uwb[1].line, 3);
  EXPECT_DOUBLE_EQ(log.uwb[1].range_m, 3.1);
  ASSERT_EQ(log.anchors.size(), 2u);
  EXPECT_DOUBLE_EQ(log.anchors[1].p_WA.y(), 4.0);
  ASSERT_TRUE(log.truth.has_value());
  EXPECT_NEAR(log.truth->at(1).q_WB.norm(), 1.0, 1e-15);  // normalised on read
  EXPECT_DOUBLE_EQ(log.meta.gravity_mps2, 9.80);
  EXPECT_DOUBLE_EQ(log.meta.tag_offset_B_m.z(), 0.01);
  EXPECT_EQ(log.meta.notes.at("notes"), "hand-made test log");
  EXPECT_FALSE(log.anchor_ranges.has_value());
}

TEST_F(FlightLogTest, GravityDefaultsTo981WithoutLogYaml) {
  WriteValid();
  fs::remove(dir_ / "log.yaml");
  EXPECT_DOUBLE_EQ(ReadFlightLog(dir_.string()).meta.gravity_mps2, 9.81);
}

TEST_F(FlightLogTest, ExtraColumnsAndColumnOrderAreAccepted) {
  WriteValid();
  Write("uwb.csv", "range,rssi,anchor,t\n2.5,-80,0,0.0\n3.1,-81,1,0.0\n");
  const FlightLog log = ReadFlightLog(dir_.string());
  ASSERT_EQ(log.uwb.size(), 2u);
  EXPECT_DOUBLE_EQ(log.uwb[1].range_m, 3.1);
  EXPECT_EQ(log.uwb[1].anchor, 1);
}

TEST_F(FlightLogTest, RoundTripIsExact) {
  // GIVEN a log with random full-precision doubles (seeded)
  estimation::Rng rng(12345);
  // Braced lists take their draws left to right; the quaternion's are drawn before its constructor.
  const auto u = [&rng] { return test::UniformIn(rng, -10.0, 10.0); };
  FlightLog log;
  for (int i = 0; i < 3; ++i) log.anchors.push_back({i, {u(), u(), u()}, 0.1 + 0.01 * i});
  double t = 1.7e9;  // a Unix-epoch origin: 9 significant digits would lose the sub-second part
  log.truth.emplace();
  log.anchor_ranges.emplace();
  for (int i = 0; i < 200; ++i) {
    t += 0.004 * (i % 3);  // steps of 0 keep shared time stamps (of ranges to different anchors)
    // IMU and pose: one sample per time stamp, sub-millisecond steps on the epoch origin.
    const double t_sample = 1.7e9 + 0.0013 * i;
    log.imu.push_back({t_sample, {u(), u(), u()}, {u(), u(), u()}});
    log.uwb.push_back({t, i % 3, std::abs(u()), 0});
    const Eigen::Vector3d p_WB = test::UniformVec3(rng, -10.0, 10.0);
    const Eigen::Vector4d q = test::UniformMatrix<Eigen::Vector4d>(rng, -10.0, 10.0);
    log.truth->push_back({t_sample, p_WB, Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized()});
    log.anchor_ranges->push_back({t, i % 3, (i + 1) % 3, std::abs(u())});
  }
  log.meta.tag_offset_B_m = {u(), u(), u()};
  log.meta.gravity_mps2 = 9.80665;
  log.meta.notes["site"] = "lab: hall 3";
  // WHEN written and read back
  WriteFlightLog(log, (dir_ / "a").string());
  const FlightLog back = ReadFlightLog((dir_ / "a").string());
  // THEN every number is bit-identical (shortest round-trip decimal)
  ASSERT_EQ(back.imu.size(), log.imu.size());
  ASSERT_EQ(back.uwb.size(), log.uwb.size());
  for (std::size_t i = 0; i < log.imu.size(); ++i) {
    EXPECT_EQ(back.imu[i].t_s, log.imu[i].t_s);
    EXPECT_EQ(back.imu[i].w_m_B, log.imu[i].w_m_B);
    EXPECT_EQ(back.imu[i].a_m_B, log.imu[i].a_m_B);
    EXPECT_EQ(back.uwb[i].t_s, log.uwb[i].t_s);
    EXPECT_EQ(back.uwb[i].anchor, log.uwb[i].anchor);
    EXPECT_EQ(back.uwb[i].range_m, log.uwb[i].range_m);
    EXPECT_EQ(back.truth->at(i).p_WB, log.truth->at(i).p_WB);
    // the reader renormalises: equal to within a few ulp
    EXPECT_NEAR(back.truth->at(i).q_WB.w(), log.truth->at(i).q_WB.w(), 4e-16);
    EXPECT_NEAR(back.truth->at(i).q_WB.z(), log.truth->at(i).q_WB.z(), 4e-16);
    EXPECT_EQ(back.anchor_ranges->at(i).range_m, log.anchor_ranges->at(i).range_m);
    EXPECT_EQ(back.anchor_ranges->at(i).b, log.anchor_ranges->at(i).b);
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(back.anchors[i].p_WA, log.anchors[i].p_WA);
    EXPECT_EQ(back.anchors[i].sigma_m, log.anchors[i].sigma_m);
  }
  EXPECT_EQ(back.meta.tag_offset_B_m, log.meta.tag_offset_B_m);
  EXPECT_EQ(back.meta.gravity_mps2, log.meta.gravity_mps2);
  EXPECT_EQ(back.meta.notes.at("site"), "lab: hall 3");
  // AND writing what was read gives the same files byte for byte
  WriteFlightLog(back, (dir_ / "b").string());
  for (const char* f : {"imu.csv", "uwb.csv", "truth.csv", "anchors.yaml", "anchor_ranges.csv", "log.yaml"}) {
    std::ifstream a(dir_ / "a" / f), b(dir_ / "b" / f);
    std::stringstream sa, sb;
    sa << a.rdbuf();
    sb << b.rdbuf();
    // truth.csv is left out: the reader renormalises q, which may move its last ulp.
    if (std::string(f) != "truth.csv") {
      EXPECT_EQ(sa.str(), sb.str()) << f;
    }
  }
}

// One test per bad input: the error names the file, the line and the field,
// and its message is one line.
void ExpectError(const fs::path& dir, const std::string& file, int line, const std::string& field,
                 const std::string& reason_part) {
  try {
    ReadFlightLog(dir.string());
    ADD_FAILURE() << "no error for bad " << file;
  } catch (const InputError& e) {
    EXPECT_EQ(fs::path(e.file()).filename().string(), file) << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(reason_part), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

TEST_F(FlightLogTest, MissingColumn) {
  WriteValid();
  Write("uwb.csv", "t,anchor\n0.0,0\n");
  ExpectError(dir_, "uwb.csv", 1, "range", "missing");
}

TEST_F(FlightLogTest, MissingHeader) {
  WriteValid();
  Write("truth.csv", "0.0,1,2,1,1,0,0,0\n");
  ExpectError(dir_, "truth.csv", 1, "t", "missing");
}

TEST_F(FlightLogTest, NanRange) {
  WriteValid();
  Write("uwb.csv", "t,anchor,range\n0.0,0,2.5\n0.1,1,nan\n");
  ExpectError(dir_, "uwb.csv", 3, "range", "finite");
}

TEST_F(FlightLogTest, NegativeRange) {
  WriteValid();
  Write("uwb.csv", "t,anchor,range\n0.0,0,2.5\n0.1,1,3.0\n0.2,1,-0.4\n");
  ExpectError(dir_, "uwb.csv", 4, "range", "negative");
}

TEST_F(FlightLogTest, TimeGoingBackwards) {
  WriteValid();
  Write("imu.csv", "t,gx,gy,gz,ax,ay,az\n0.0,0,0,0,0,0,9.81\n0.02,0,0,0,0,0,9.81\n0.01,0,0,0,0,0,9.81\n");
  ExpectError(dir_, "imu.csv", 4, "t", "backwards");
}

TEST_F(FlightLogTest, SharedTimeStampsAreFine) {
  WriteValid();
  Write("uwb.csv", "t,anchor,range\n0.5,0,2.5\n0.5,1,3.0\n0.6,0,2.6\n");
  EXPECT_EQ(ErrorOf(), "");
}

TEST_F(FlightLogTest, RepeatedSamplesAreRefused) {
  // GIVEN one anchor ranged twice at one time, then an IMU sample repeated: logger faults
  WriteValid();
  Write("uwb.csv", "t,anchor,range\n0.5,0,2.5\n0.5,1,3.0\n0.5,0,2.6\n");
  ExpectError(dir_, "uwb.csv", 4, "anchor", "ranged twice");
  WriteValid();
  Write("imu.csv", "t,gx,gy,gz,ax,ay,az\n0.0,0,0,0,0,0,9.81\n0.01,0,0,0,0,0,9.81\n0.01,0,0,0,0,0,9.81\n");
  ExpectError(dir_, "imu.csv", 4, "t", "does not advance");
}

TEST_F(FlightLogTest, UnknownAnchorId) {
  WriteValid();
  Write("uwb.csv", "t,anchor,range\n0.0,0,2.5\n0.1,7,3.0\n");
  ExpectError(dir_, "uwb.csv", 3, "anchor", "not in anchors.yaml");
}

TEST_F(FlightLogTest, EmptyFile) {
  WriteValid();
  Write("uwb.csv", "");
  ExpectError(dir_, "uwb.csv", 0, "", "empty");
}

TEST_F(FlightLogTest, HeaderOnly) {
  WriteValid();
  Write("imu.csv", "t,gx,gy,gz,ax,ay,az\n");
  ExpectError(dir_, "imu.csv", 1, "", "no data rows");
}

TEST_F(FlightLogTest, RangesInMillimetres) {
  WriteValid();
  // 2.5 m written as 2500 mm; line 2 is the first implausible row.
  Write("uwb.csv", "t,anchor,range\n0.0,0,2500\n0.0,1,3100\n0.1,0,2600\n");
  ExpectError(dir_, "uwb.csv", 2, "range", "millimetres");
}

TEST_F(FlightLogTest, StrayTextLineMidFile) {
  WriteValid();
  Write("uwb.csv", "t,anchor,range\n0.0,0,2.5\nrestarting logger...\n0.1,1,3.0\n");
  ExpectError(dir_, "uwb.csv", 3, "", "cells");
  Write("uwb.csv", "t,anchor,range\n0.0,0,2.5\nt,anchor,range\n0.1,1,3.0\n");
  ExpectError(dir_, "uwb.csv", 3, "t", "expected a number");
}

TEST_F(FlightLogTest, NonUnitQuaternion) {
  WriteValid();
  Write("truth.csv", "t,x,y,z,qw,qx,qy,qz\n0.0,1,2,1,1,0,0,0\n0.1,1,2,1,0.9,0,0,0.1\n");
  ExpectError(dir_, "truth.csv", 3, "qw", "unit quaternion");
}

TEST_F(FlightLogTest, NonIntegerAnchorId) {
  WriteValid();
  Write("uwb.csv", "t,anchor,range\n0.0,0.5,2.5\n");
  ExpectError(dir_, "uwb.csv", 2, "anchor", "integer");
}

TEST_F(FlightLogTest, DuplicateAnchorInYaml) {
  WriteValid();
  Write("anchors.yaml",
        "anchors:\n  - {id: 0, position: [0, 0, 2], sigma: 0.3}\n  - {id: 0, position: [0, 4, 2], sigma: 0.3}\n");
  ExpectError(dir_, "anchors.yaml", 3, "anchors[1].id", "duplicate");
}

TEST_F(FlightLogTest, UnknownKeyInAnchorsYaml) {
  WriteValid();
  Write("anchors.yaml",
        "anchors:\n  - {id: 0, position: [0, 0, 2], sigma: 0.3, sigam: 1}\n  - {id: 1, position: [0, 4, 2]}\n");
  ExpectError(dir_, "anchors.yaml", 2, "anchors[0].sigam", "unknown field");
}

TEST_F(FlightLogTest, UwbWithoutAnchorsYaml) {
  WriteValid();
  fs::remove(dir_ / "anchors.yaml");
  ExpectError(dir_, "anchors.yaml", 0, "", "uwb.csv needs anchors.yaml");
}

TEST_F(FlightLogTest, FolderWithoutSensorFiles) {
  Write("log.yaml", "gravity: 9.81\n");
  EXPECT_NE(ErrorOf().find("neither imu.csv nor uwb.csv"), std::string::npos);
}

// motors.csv: per-motor thrust commands T1..T4 [N], or u1..u4 = (T [N], M_B [N m])
// mapped to per-motor thrusts with the mixer that log.yaml names.
class MotorsCsvTest : public FlightLogTest {
 protected:
  void WriteWithMotors(const std::string& motors_csv) {
    WriteValid();
    Write("log.yaml", "gravity: 9.81\narm_length_m: 0.2\nyaw_moment_per_thrust_m: 0.016\n");
    Write("motors.csv", motors_csv);
  }
};

TEST_F(MotorsCsvTest, ReadsPerMotorThrustsAndRoundTrips) {
  WriteWithMotors("t,T1,T2,T3,T4\n0.0,4.9,4.9,4.9,4.9\n0.001,5.0,4.8,5.1,4.7\n");
  const FlightLog log = ReadFlightLog(dir_.string());
  ASSERT_TRUE(log.motors.has_value());
  ASSERT_EQ(log.motors->size(), 2u);
  EXPECT_EQ((*log.motors)[1].thrust_N, Eigen::Vector4d(5.0, 4.8, 5.1, 4.7));
  EXPECT_EQ((*log.motors)[1].line, 3);
  EXPECT_EQ(*log.meta.arm_length_m, 0.2);
  EXPECT_EQ(*log.meta.yaw_moment_per_thrust_m, 0.016);
  const fs::path copy = dir_ / "copy";
  WriteFlightLog(log, copy.string());
  const FlightLog back = ReadFlightLog(copy.string());
  ASSERT_TRUE(back.motors.has_value());
  EXPECT_EQ((*back.motors)[1].thrust_N, (*log.motors)[1].thrust_N);
  EXPECT_EQ(*back.meta.arm_length_m, 0.2);
}

TEST_F(MotorsCsvTest, InputsAreMixedToMotorThrusts) {
  WriteWithMotors("t,u1,u2,u3,u4\n0.0,19.6,0.1,-0.05,0.002\n");
  const FlightLog log = ReadFlightLog(dir_.string());
  ASSERT_TRUE(log.motors.has_value());
  const Eigen::Vector4d T = (*log.motors)[0].thrust_N;
  // Mixed back with eq. (5): the inputs again, to round-off of a few ulps of 20 N.
  const Eigen::Vector4d u(T.sum(), 0.2 * (T[1] - T[3]), 0.2 * (T[2] - T[0]), 0.016 * (T[0] - T[1] + T[2] - T[3]));
  EXPECT_LT((u - Eigen::Vector4d(19.6, 0.1, -0.05, 0.002)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(MotorsCsvTest, MissingMotorColumn) {
  WriteWithMotors("t,T1,T2,T3\n0.0,1,1,1\n");
  ExpectError(dir_, "motors.csv", 1, "T4", "missing");
}

TEST_F(MotorsCsvTest, IncompleteInputColumns) {
  WriteWithMotors("t,u1,u2,u4\n0.0,1,1,1\n");
  ExpectError(dir_, "motors.csv", 1, "u3", "missing");
}

TEST_F(MotorsCsvTest, BothColumnSets) {
  WriteWithMotors("t,T1,T2,T3,T4,u1,u2,u3,u4\n0.0,1,1,1,1,4,0,0,0\n");
  ExpectError(dir_, "motors.csv", 1, "T1", "one way only");
}

TEST_F(MotorsCsvTest, NegativeThrust) {
  WriteWithMotors("t,T1,T2,T3,T4\n0.0,1,1,1,1\n0.1,1,-0.5,1,1\n");
  ExpectError(dir_, "motors.csv", 3, "T2", "negative");
}

TEST_F(MotorsCsvTest, NegativeTotalThrust) {
  WriteWithMotors("t,u1,u2,u3,u4\n0.0,-1,0,0,0\n");
  ExpectError(dir_, "motors.csv", 2, "u1", "negative");
}

TEST_F(MotorsCsvTest, TextCell) {
  WriteWithMotors("t,T1,T2,T3,T4\n0.0,1,1,1,1\n0.1,1,1,nan,1\n");
  ExpectError(dir_, "motors.csv", 3, "T3", "finite");
}

TEST_F(MotorsCsvTest, TimeGoingBackwards) {
  WriteWithMotors("t,T1,T2,T3,T4\n0.2,1,1,1,1\n0.1,1,1,1,1\n");
  ExpectError(dir_, "motors.csv", 3, "t", "backwards");
}

TEST_F(MotorsCsvTest, PwmMicrosecondsAreRefused) {
  WriteWithMotors("t,T1,T2,T3,T4\n0.0,1500,1510,1490,1500\n0.1,1520,1500,1500,1480\n");
  ExpectError(dir_, "motors.csv", 2, "T1", "newtons");
}

TEST_F(MotorsCsvTest, MixerGeometryIsRequired) {
  WriteWithMotors("t,T1,T2,T3,T4\n0.0,1,1,1,1\n");
  Write("log.yaml", "gravity: 9.81\nyaw_moment_per_thrust_m: 0.016\n");
  ExpectError(dir_, "log.yaml", 0, "arm_length_m", "required with motors.csv");
  Write("log.yaml", "gravity: 9.81\narm_length_m: 0.2\n");
  ExpectError(dir_, "log.yaml", 0, "yaw_moment_per_thrust_m", "required with motors.csv");
  Write("log.yaml", "gravity: 9.81\narm_length_m: -0.2\nyaw_moment_per_thrust_m: 0.016\n");
  ExpectError(dir_, "log.yaml", 2, "arm_length_m", "");
}

}  // namespace
}  // namespace quadsmc::io
