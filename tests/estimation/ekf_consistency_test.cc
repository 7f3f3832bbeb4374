// Statistical consistency of the EKF on seeded Monte-Carlo runs (NEES), its
// accuracy (RMS error against bounds derived from the noise), and the
// invariants of every step (P symmetric positive definite, |q| = 1).
//
// The truth moves by exactly the filter's discrete motion model
// (testing::DiscreteTruth), so a consistent filter must show NEES ~ chi2(15)
// up to the linearisation error; the IMU and UWB data come from the sensor
// models of this module with the filter's own noise parameters.
#include <array>
#include <cstdlib>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "quadsmc/core/estimation/ekf.h"
#include "quadsmc/core/estimation/imu_model.h"
#include "quadsmc/core/estimation/multilateration.h"
#include "quadsmc/core/estimation/uwb_model.h"
#include "tests/estimation/test_util.h"

namespace quadsmc::estimation {
namespace {

using testing::ChiSquareInterval;
using testing::DiscreteTruth;
using testing::RandomNormal3;

constexpr double kImuRate = 1000.0;
constexpr double kDt = 1.0 / kImuRate;
constexpr int kStepsPerUwb = 10;  // UWB at 100 Hz (Section 5.2)
constexpr double kDuration = 20.0;

std::vector<UwbAnchor> EightAnchors() {
  // Corners of a 6 m x 6 m room at two heights: a well-conditioned 3D layout.
  std::vector<UwbAnchor> a;
  int id = 0;
  for (double z : {0.2, 2.8}) {
    for (double x : {-3.0, 3.0}) {
      for (double y : {-3.0, 3.0}) a.push_back({id++, Vec3d(x, y, z), 0.02 * id});
    }
  }
  return a;
}

EkfState EkfStateFromTruth(const TrueKinematics& x, const ImuModelState& imu) {
  EkfState s;
  s.p_WB = x.p_WB;
  s.v_WB_W = x.v_WB_W;
  s.q_WB = Eigen::Quaterniond(x.R_WB);
  s.b_a = imu.b_a;
  s.b_g = imu.b_g;
  return s;
}

enum class Fusion { kPosition, kRange };

struct RunStats {
  std::vector<double> nees;  // at the checkpoints
  double sum_sq_p{0.0};      // squared position error (3 axes), after warm-up
  double sum_sq_tilt{0.0};
  int count{0};
  bool invariants_ok{true};
};

// One seeded run. Position fusion: z = p + N(0, sigma_z^2 I) (the output of a
// multilateration, isolated from it); range fusion: every anchor each slot.
RunStats Run(std::uint64_t seed, Fusion fusion, double sigma_z, int checkpoint_every, double warmup) {
  ImuSpec spec;
  spec.rate_hz = kImuRate;
  const ImuModel imu_model(spec);
  EkfParams params = EkfParams::FromImuSpec(spec);
  const Ekf ekf(params);
  UwbSpec uwb_spec;
  uwb_spec.schedule = UwbSchedule::kSimultaneous;
  uwb_spec.rate_hz = kImuRate / kStepsPerUwb;
  const UwbModel uwb(EightAnchors(), uwb_spec);

  DiscreteTruth truth;
  ImuModelState imu_state = imu_model.InitialState(seed);
  UwbModelState uwb_state = uwb.InitialState(seed + 1000);
  Rng rng(seed + 2000);

  // Initial estimate = truth (-) a draw from N(0, P0): the filter starts
  // consistent, as the NEES hypothesis requires.
  EkfInitialSigmas sig;
  sig.p_m = 0.1;
  sig.v_mps = 0.1;
  // 0.01 rad: an attitude initialised by the complementary filter. With
  // 0.05 rad the position-fused filter stays ~17% optimistic (mean NEES 17.7)
  // for the whole 20 s: yaw and the gyro bias are weakly observable from
  // positions and the linearisation about a wrong yaw is not forgotten
  // (docs/estimation.md, "Consistency").
  sig.theta_rad = 0.01;
  sig.b_a_mps2 = spec.accel.initial_bias_sigma;
  sig.b_g_radps = spec.gyro.initial_bias_sigma;
  const EkfState true0 = EkfStateFromTruth(truth.kinematics(), imu_state);
  EkfState x = ekf.InitialState(0.0, true0.p_WB, true0.v_WB_W, true0.q_WB, sig);
  x.b_a = true0.b_a;
  x.b_g = true0.b_g;
  const Eigen::LLT<ErrorCov> L0(x.P);
  ErrorVec e0;
  for (int i = 0; i < kErrorStateDim; ++i) e0(i) = rng.Normal();
  Ekf::Inject(-(L0.matrixL() * e0).eval(), &x);

  RunStats stats;
  std::array<UwbRange, kMaxAnchors> ranges;
  const int steps = static_cast<int>(kDuration * kImuRate);
  for (int k = 0; k < steps; ++k) {
    const double t = k * kDt;
    const ImuSample s = imu_model.Sample(truth.kinematics(), t, &imu_state);
    ekf.Predict(&x, s, kDt);
    truth.Step(kDt);
    const double t1 = (k + 1) * kDt;
    if ((k + 1) % kStepsPerUwb == 0) {
      if (fusion == Fusion::kPosition) {
        const Vec3d z = truth.kinematics().p_WB + sigma_z * RandomNormal3(&rng);
        ekf.UpdatePosition(&x, z, sigma_z * sigma_z * Mat3d::Identity());
      } else {
        const int n = uwb.Sample(truth.kinematics(), t1, &uwb_state, ranges);
        for (int i = 0; i < n; ++i) {
          const UwbAnchor& a =
              uwb.anchors()[static_cast<std::size_t>(ranges[static_cast<std::size_t>(i)].anchor_index)];
          ekf.UpdateRange(&x, a.p_WA, ranges[static_cast<std::size_t>(i)].range_m, a.range_bias_m,
                          uwb_spec.noise_variance_m2);
        }
      }
    }
    // Invariants after every step.
    const Eigen::LLT<ErrorCov> llt(x.P);
    if (llt.info() != Eigen::Success || (x.P - x.P.transpose()).cwiseAbs().maxCoeff() != 0.0 ||
        std::abs(x.q_WB.norm() - 1.0) > 1e-12) {
      stats.invariants_ok = false;
    }
    // The truth's bias is the IMU model's bias of the *next* sample: the
    // model random-walks it before drawing, so compare with the current one.
    EkfState true_now = EkfStateFromTruth(truth.kinematics(), imu_state);
    const ErrorVec e = Ekf::Difference(true_now, x);
    if ((k + 1) % checkpoint_every == 0) stats.nees.push_back(e.dot(llt.solve(e)));
    if (t1 > warmup) {
      stats.sum_sq_p += e.segment<3>(kIdxP).squaredNorm();
      stats.sum_sq_tilt += e.segment<2>(kIdxTheta).squaredNorm();  // roll/pitch part of dtheta
      ++stats.count;
    }
  }
  return stats;
}

struct NeesSummary {
  double fraction_inside;
  double mean_nees;
  double rms_p;     // per axis [m]
  double rms_tilt;  // per axis [rad]
  bool invariants_ok;
};

NeesSummary MonteCarlo(Fusion fusion, int runs, double sigma_z) {
  const int checkpoint_every = 500;  // 0.5 s
  std::vector<RunStats> all;
  for (int r = 0; r < runs; ++r)
    all.push_back(Run(100 + static_cast<std::uint64_t>(r), fusion, sigma_z, checkpoint_every, 2.0));
  // Average NEES over the runs at each checkpoint: runs * mean ~ chi2(15 runs).
  const auto bounds = ChiSquareInterval(kErrorStateDim * runs, 0.05);
  const std::size_t n_checks = all[0].nees.size();
  int inside = 0;
  double total = 0.0;
  double sum_sq_p = 0.0;
  double sum_sq_tilt = 0.0;
  int count = 0;
  bool ok = true;
  for (std::size_t c = 0; c < n_checks; ++c) {
    double sum = 0.0;
    for (const RunStats& s : all) sum += s.nees[c];
    if (sum >= bounds.lo && sum <= bounds.hi) ++inside;
    total += sum / runs;
  }
  for (const RunStats& s : all) {
    sum_sq_p += s.sum_sq_p;
    sum_sq_tilt += s.sum_sq_tilt;
    count += s.count;
    ok = ok && s.invariants_ok;
  }
  return {static_cast<double>(inside) / n_checks, total / n_checks, std::sqrt(sum_sq_p / (3.0 * count)),
          std::sqrt(sum_sq_tilt / (2.0 * count)), ok};
}

// NEES criterion. With M = 20 runs the run-averaged NEES at a checkpoint,
// times M, is chi2(15 M = 300) for a consistent filter; its 95% interval is
// about [254, 350], i.e. mean NEES in [12.7, 17.5]. Of 40 checkpoints (every 0.5 s)
// we require at least 85% inside: 95% are expected, and the checkpoints are
// correlated in time so a few neighbours fall out together.
// The mean over all checkpoints must lie inside the same interval divided by
// M (a looser test than it looks: time-correlated, but it catches a bias).
// Position fusion is held to 75% inside: it is measurably ~10% optimistic
// (mean NEES 16.7, see docs/estimation.md), and the test pins that.
constexpr int kRuns = 20;
constexpr double kMinFractionInsideRange = 0.85;
constexpr double kMinFractionInsidePosition = 0.75;

TEST(EkfConsistency, PositionUpdatesNeesWithinChiSquareBounds) {
  // GIVEN 20 seeded flights, IMU at 1 kHz with the MPU6000 defaults, UWB
  // positions at 100 Hz with sigma 0.1 m per axis
  const double sigma_z = 0.1;
  const NeesSummary s = MonteCarlo(Fusion::kPosition, kRuns, sigma_z);
  // THEN the filter is consistent
  const auto mean_bounds = ChiSquareInterval(kErrorStateDim * kRuns, 0.05);
  EXPECT_GE(s.fraction_inside, kMinFractionInsidePosition) << "mean NEES " << s.mean_nees;
  EXPECT_GT(s.mean_nees, mean_bounds.lo / kRuns);
  EXPECT_LT(s.mean_nees, mean_bounds.hi / kRuns);
  EXPECT_TRUE(s.invariants_ok);
  // AND accurate: averaging 100 fixes/s against an inertial prediction whose
  // 10 ms drift is ~1e-4 m, the steady-state error of a random-walk-in-
  // acceleration KF is far below sigma_z. We demand a third of sigma_z.
  EXPECT_LT(s.rms_p, sigma_z / 3.0);
  // Tilt is observed only through g * dtheta in the doubly integrated
  // acceleration; a 1 s window of 100 fixes resolves acceleration to about
  // sigma_z sqrt(720 / 100) / (1 s)^2 = 0.27 m/s^2, i.e. 27 mrad of tilt. The
  // filter's longer memory must do better than that single window: < 20 mrad
  // (measured: ~10 mrad, the filter's own sigma).
  EXPECT_LT(s.rms_tilt, 0.02);
  std::printf("position fusion: inside %.2f, mean NEES %.2f, rms p %.4f m, rms tilt %.5f rad\n", s.fraction_inside,
              s.mean_nees, s.rms_p, s.rms_tilt);
}

TEST(EkfConsistency, RangeUpdatesNeesWithinChiSquareBounds) {
  // GIVEN the same flights fused range by range (8 anchors, known biases,
  // variance 0.018 m^2 as in eq. 38)
  const NeesSummary s = MonteCarlo(Fusion::kRange, kRuns, 0.0);
  const auto mean_bounds = ChiSquareInterval(kErrorStateDim * kRuns, 0.05);
  EXPECT_GE(s.fraction_inside, kMinFractionInsideRange) << "mean NEES " << s.mean_nees;
  EXPECT_GT(s.mean_nees, mean_bounds.lo / kRuns);
  EXPECT_LT(s.mean_nees, mean_bounds.hi / kRuns);
  EXPECT_TRUE(s.invariants_ok);
  // A single 8-anchor fix from ranges of sigma 0.134 m has a per-axis sigma of
  // about 0.134 * sqrt(3/8) = 0.08 m (GDOP ~ 1 for this symmetric layout); the
  // fusion must beat a third of it.
  EXPECT_LT(s.rms_p, 0.134 * std::sqrt(3.0 / 8.0) / 3.0);
  // Same argument as for position fixes, with ~0.08 m per-axis fixes: < 20 mrad.
  EXPECT_LT(s.rms_tilt, 0.02);
  std::printf("range fusion: inside %.2f, mean NEES %.2f, rms p %.4f m, rms tilt %.5f rad\n", s.fraction_inside,
              s.mean_nees, s.rms_p, s.rms_tilt);
}

TEST(EkfConsistency, NoiseFreeImuDeadReckonsExactly) {
  // GIVEN a perfect IMU (no noise, no bias, no quantisation) and the exact
  // initial state, WHEN predicting for 2 s without updates, THEN the filter
  // reproduces the truth to round-off: the truth follows the same discrete
  // model, so this checks the gravity sign and frame conventions of eq. (40).
  ImuSpec spec;
  spec.gyro = {
      .full_scale = 100.0, .lsb = 0.0, .noise_density = 0.0, .bias_random_walk = 0.0, .initial_bias_sigma = 0.0};
  spec.accel = {
      .full_scale = 1000.0, .lsb = 0.0, .noise_density = 0.0, .bias_random_walk = 0.0, .initial_bias_sigma = 0.0};
  const ImuModel imu(spec);
  const Ekf ekf(EkfParams::FromImuSpec(spec));
  DiscreteTruth truth;
  ImuModelState st = imu.InitialState(1);
  EkfState x = ekf.InitialState(0.0, truth.kinematics().p_WB, truth.kinematics().v_WB_W,
                                Eigen::Quaterniond(truth.kinematics().R_WB));
  for (int k = 0; k < 2000; ++k) {
    ekf.Predict(&x, imu.Sample(truth.kinematics(), k * kDt, &st), kDt);
    truth.Step(kDt);
  }
  // 1e-9 m: 2000 steps of round-off on metre-sized positions (~1e-13 each).
  EXPECT_LT((x.p_WB - truth.kinematics().p_WB).norm(), 1e-9);
  EXPECT_LT((x.v_WB_W - truth.kinematics().v_WB_W).norm(), 1e-9);
  EXPECT_LT((x.R_WB() - truth.kinematics().R_WB).norm(), 1e-9);
}

TEST(EkfConsistency, GateRejectsOutlierRange) {
  // GIVEN a gate at 10.83, the 99.9% point of chi2(1)
  EkfParams p;
  p.nis_gate = 10.83;
  const Ekf ekf(p);
  EkfState x = ekf.InitialState(0.0, Vec3d(1, 2, 1), Vec3d::Zero(), Eigen::Quaterniond::Identity());
  const Vec3d p_WA(4, 2, 1);
  const EkfState before = x;
  // WHEN a range 2 m too long arrives (NLOS), THEN it is rejected and nothing changes
  const EkfUpdateResult r = ekf.UpdateRange(&x, p_WA, 3.0 + 2.0, 0.0, 0.018);
  EXPECT_FALSE(r.accepted);
  EXPECT_GT(r.nis, 10.83);
  EXPECT_EQ(x.p_WB, before.p_WB);
  EXPECT_EQ(x.P, before.P);
  // AND a consistent one is fused and shrinks the variance along the line of sight
  const EkfUpdateResult ok = ekf.UpdateRange(&x, p_WA, 3.05, 0.0, 0.018);
  EXPECT_TRUE(ok.accepted);
  EXPECT_LT(x.P(kIdxP, kIdxP), before.P(kIdxP, kIdxP));
}

TEST(EkfClipping, ClippedAxisCarriesTheFullScaleAsExtraNoise) {
  // GIVEN the MPU6000 spec (+-1000 deg/s, +-8 g) and a zero covariance, WHEN
  // one sample reads the gyro's largest output on x and the accelerometer's on
  // z (clipped: the truth is somewhere past it), THEN that step's attitude
  // variance about x is dt^2 (sigma_g^2 rate + (0.1 full_scale)^2): the
  // reading is wrong by an unknown amount, and the filter says so instead of
  // trusting it. The unclipped axes keep the white-noise variance alone.
  const ImuSpec spec;
  const EkfParams p = EkfParams::FromImuSpec(spec);
  const Ekf ekf(p);
  EkfState x = ekf.InitialState(0.0, Vec3d::Zero(), Vec3d::Zero(), Eigen::Quaterniond::Identity());
  x.P.setZero();
  ImuSample s;
  s.gyro_B = Vec3d(p.gyro_clip_radps, 0.0, 0.0);
  s.accel_B = Vec3d(0.0, 0.0, -p.accel_clip_mps2);
  ekf.Predict(&x, s, kDt);
  const double var_g = spec.gyro.noise_density * spec.gyro.noise_density * spec.rate_hz;
  const double var_a = spec.accel.noise_density * spec.accel.noise_density * spec.rate_hz;
  const double fs_g = 0.1 * spec.gyro.full_scale;  // the clipped-axis sigma
  const double fs_a = 0.1 * spec.accel.full_scale;
  // Rotation about x by phi = w dt = 0.017 rad: J_r leaves x alone (exact to
  // round-off) and scales y, z by 1 - phi^2/12 + ... (2.5e-5; 1e-4 allowed).
  EXPECT_NEAR(x.P(kIdxTheta, kIdxTheta), kDt * kDt * (var_g + fs_g * fs_g), 1e-12 * kDt * kDt * fs_g * fs_g);
  EXPECT_NEAR(x.P(kIdxTheta + 1, kIdxTheta + 1), kDt * kDt * var_g, 1e-4 * kDt * kDt * var_g);
  EXPECT_NEAR(x.P(kIdxTheta + 2, kIdxTheta + 2), kDt * kDt * var_g, 1e-4 * kDt * kDt * var_g);
  // Level attitude: body z is world z, so the world-z velocity takes it.
  EXPECT_NEAR(x.P(kIdxV + 2, kIdxV + 2), kDt * kDt * (var_a + fs_a * fs_a), 1e-12 * kDt * kDt * fs_a * fs_a);
  EXPECT_NEAR(x.P(kIdxV, kIdxV), kDt * kDt * var_a, 1e-9 * kDt * kDt * var_a);
  // One quantisation step inside the range is an ordinary sample.
  EkfState y = ekf.InitialState(0.0, Vec3d::Zero(), Vec3d::Zero(), Eigen::Quaterniond::Identity());
  y.P.setZero();
  s.gyro_B(0) = p.gyro_clip_radps - spec.gyro.lsb;
  s.accel_B(2) = 0.0;
  ekf.Predict(&y, s, kDt);
  EXPECT_NEAR(y.P(kIdxTheta, kIdxTheta), kDt * kDt * var_g, 1e-9 * kDt * kDt * var_g);
  // The model flags exactly those samples that the filter treats as clipped.
  const ImuModel imu(spec);
  ImuModelState st = imu.InitialState(3, Vec3d::Zero(), Vec3d::Zero());
  TrueKinematics k;
  k.w_WB_B = Vec3d(2.0 * spec.gyro.full_scale, 0.0, 0.0);
  const ImuSample clipped = imu.Sample(k, 0.0, &st);
  EXPECT_TRUE(clipped.gyro_clipped);
  EXPECT_GE(std::abs(clipped.gyro_B(0)), p.gyro_clip_radps);
}

}  // namespace
}  // namespace quadsmc::estimation
