// A simulated flight written as a flight-log folder (quadsmc/io/sim_flight_log.h):
// it reads back to the same numbers, and `calibrate` recovers the simulated
// anchors from it.
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "apps/calibrate_run.h"
#include "quadsmc/core/estimated_simulation.h"
#include "quadsmc/io/flight_log.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/sim_flight_log.h"
#include "tests/common/temp_root.h"

namespace quadsmc {
namespace {

namespace fs = std::filesystem;

struct Flight {
  Scenario scenario;
  SensorRecord record;
  io::FlightLog log;
  std::string folder;
};

Flight Fly(const std::string& name) {
  Flight f;
  f.scenario = io::ReadScenario("experiment_helix_smc");
  SimulateEstimated(f.scenario, {}, &f.record);
  f.log = io::MakeFlightLog(f.record, f.scenario.estimation, f.scenario.vehicle.gravity_mps2, f.scenario.name);
  f.folder = quadsmc::test::FreshTempDir(name).string();
  fs::remove_all(f.folder);
  io::WriteFlightLog(f.log, f.folder);
  return f;
}

TEST(SimulatedFlightLog, ReadsBackToTheSameNumbers) {
  const Flight f = Fly("quadsmc_sim_log_roundtrip");
  for (const char* file : {"imu.csv", "uwb.csv", "anchors.yaml", "truth.csv", "log.yaml"}) {
    EXPECT_TRUE(fs::exists(fs::path(f.folder) / file)) << file;
  }
  const io::FlightLog back = io::ReadFlightLog(f.folder);
  ASSERT_EQ(back.imu.size(), f.record.imu.size());
  for (std::size_t i = 0; i < back.imu.size(); ++i) {
    ASSERT_EQ(back.imu[i].t_s, f.record.imu[i].t_s);
    ASSERT_EQ(back.imu[i].w_m_B, f.record.imu[i].gyro_B);
    ASSERT_EQ(back.imu[i].a_m_B, f.record.imu[i].accel_B);
  }
  ASSERT_EQ(back.uwb.size(), f.record.uwb.size());
  for (std::size_t i = 0; i < back.uwb.size(); ++i) {
    ASSERT_EQ(back.uwb[i].t_s, f.record.uwb[i].t_s);
    ASSERT_EQ(back.uwb[i].anchor, f.record.uwb[i].anchor_id);
    ASSERT_EQ(back.uwb[i].range_m, f.record.uwb[i].range_m);
  }
  ASSERT_TRUE(back.truth.has_value());
  ASSERT_EQ(back.truth->size(), f.record.truth.size());
  for (std::size_t i = 0; i < back.truth->size(); ++i) {
    ASSERT_EQ((*back.truth)[i].p_WB, f.record.truth[i].p_WB);
    // The reader renormalises q (quadsmc/io/flight_log.cc); on a quaternion that is
    // unit to round-off that moves each coefficient by at most a few ulps.
    ASSERT_LT(((*back.truth)[i].q_WB.coeffs() - f.record.truth[i].q_WB.coeffs()).cwiseAbs().maxCoeff(),
              4 * std::numeric_limits<double>::epsilon());
  }
  ASSERT_EQ(back.anchors.size(), f.scenario.estimation.anchors.size());
  for (std::size_t i = 0; i < back.anchors.size(); ++i) {
    EXPECT_EQ(back.anchors[i].p_WA, f.log.anchors[i].p_WA);
    EXPECT_EQ(back.anchors[i].sigma_m, f.scenario.estimation.log_anchor_prior_sigma_m);
    // The prior is the truth moved by a draw of the documented sigma (0.1 m):
    // within 5 sigma per axis, and really moved.
    const Eigen::Vector3d off = back.anchors[i].p_WA - f.scenario.estimation.anchors[i].p_WA;
    EXPECT_LT(off.cwiseAbs().maxCoeff(), 5 * 0.1);
    EXPECT_GT(off.norm(), 1e-6);
  }
  EXPECT_EQ(back.meta.gravity_mps2, f.scenario.vehicle.gravity_mps2);
  EXPECT_EQ(back.meta.tag_offset_B_m, f.scenario.estimation.uwb.tag_offset_B_m);
}

TEST(SimulatedFlightLog, CalibrationRecoversTheSimulatedAnchors) {
  // GIVEN the log of a 20 s helix with known truth (survey calibration)
  const Flight f = Fly("quadsmc_sim_log_calibrate");
  apps::CalibrateOptions o;
  o.log_dir = f.folder;
  o.out_path = (fs::path(f.folder).parent_path() / "quadsmc_sim_log_calibration.yaml").string();
  // WHEN quadsmc calibrate runs on it
  const apps::CalibrateSummary s = apps::RunCalibrate(o);
  EXPECT_EQ(s.method, "survey");
  const YAML::Node out = YAML::LoadFile(o.out_path);
  ASSERT_EQ(out["anchors"].size(), f.scenario.estimation.anchors.size());
  // THEN every anchor is within 3 of its reported sigmas of the truth, per
  // axis, and closer than the tape-measured prior's sigma (0.1 m). The sigmas
  // are ~3 cm, not ~3 mm as 8000 ranges of 0.134 m would give: the anchors
  // are seen from one side only (the helix stays inside the rectangle), so a
  // range bias and the distance along the line of sight trade (correlation
  // -0.96, the calibration's warning), and the shared bias is estimated.
  for (std::size_t i = 0; i < f.scenario.estimation.anchors.size(); ++i) {
    const YAML::Node a = out["anchors"][i];
    const int id = a["id"].as<int>();
    const auto& truth = f.scenario.estimation.anchors[static_cast<std::size_t>(id)];
    ASSERT_EQ(truth.id, id);
    const Eigen::Vector3d p(a["position_m"][0].as<double>(), a["position_m"][1].as<double>(),
                            a["position_m"][2].as<double>());
    const Eigen::Vector3d sig(a["position_sigma_m"][0].as<double>(), a["position_sigma_m"][1].as<double>(),
                              a["position_sigma_m"][2].as<double>());
    const Eigen::Vector3d err = p - truth.p_WA;
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(err(k)), 3.0 * sig(k)) << "anchor " << id << " axis " << k;
    EXPECT_LT(err.norm(), 0.1) << "anchor " << id;
    const Eigen::Vector3d prior_err = f.log.anchors[i].p_WA - truth.p_WA;
    RecordProperty("anchor" + std::to_string(id),
                   std::to_string(err.norm()) + " (prior " + std::to_string(prior_err.norm()) + ")");
  }
}

}  // namespace
}  // namespace quadsmc
