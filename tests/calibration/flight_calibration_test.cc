#include "quadsmc/calibration/flight_calibration.h"
#include "quadsmc/calibration/flight_residuals.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <gtest/gtest.h>

#include "quadsmc/core/so3.h"
#include "tests/common/random_states.h"
#include "tests/common/synthetic_log.h"

namespace quadsmc::calibration {
namespace {

// 4 sigma by the estimate's own covariance: < 1e-4 false failures per entry.
constexpr double kFlightSigmas = 4.0;

// The flight problem's gauge (docs/calibration.md): the estimated anchors keep
// the centroid and mean heading of the priors. The truth expressed in that
// frame is what the estimate should match: p -> c_prior + Rz(psi) (p - c_true).
struct Gauge {
  Eigen::Vector3d c_true, c_prior;
  Eigen::Matrix3d Rz;
  Eigen::Vector3d Apply(const Eigen::Vector3d& p) const { return c_prior + Rz * (p - c_true); }
};

Gauge GaugeOf(const std::vector<Eigen::Vector3d>& p_true, const std::vector<io::AnchorPrior>& priors) {
  Gauge g;
  g.c_true.setZero();
  g.c_prior.setZero();
  const double n = static_cast<double>(p_true.size());
  for (std::size_t i = 0; i < p_true.size(); ++i) {
    g.c_true += p_true[i] / n;
    g.c_prior += priors[i].p_WA / n;
  }
  double s = 0.0, c = 0.0;  // yaw that zeroes sum_i cross_z(Rz d_true_i, d_prior_i)
  for (std::size_t i = 0; i < p_true.size(); ++i) {
    const Eigen::Vector3d a = p_true[i] - g.c_true, b = priors[i].p_WA - g.c_prior;
    s += a.x() * b.y() - a.y() * b.x();
    c += a.x() * b.x() + a.y() * b.y();
  }
  g.Rz = RotZ(std::atan2(s, c));
  return g;
}

// A 30 s synthetic flight with IMU biases, 3 % NLOS and anchor priors 20 cm off, truth removed
// from the log, and the flight options with the generator's per-sample noise at 200 Hz as densities.
struct ThirtySecondFlight {
  SyntheticSurveyOptions o;
  SyntheticSurveyLog syn;
  io::FlightLog log;
  FlightOptions fo;
};

ThirtySecondFlight MakeThirtySecondFlight() {
  ThirtySecondFlight f;
  f.o.seed = 3;
  f.o.duration = 30.0;
  f.o.bias_sigma = 0.0;
  f.syn = MakeSurveyLog(f.o);
  f.log = f.syn.log;
  f.log.truth.reset();
  f.fo.gyro_noise_density_radps_per_sqrthz = f.o.gyro_noise_radps / std::sqrt(f.o.imu_rate_hz);
  f.fo.accel_noise_density_mps2_per_sqrthz = f.o.accel_noise_mps2 / std::sqrt(f.o.imu_rate_hz);
  return f;
}

TEST(FlightCalibration, RecoversAnchorsBiasesAndTrajectoryWithoutTruth) {
  // GIVEN the 30 s flight with a common range bias of 0.1 m
  ThirtySecondFlight f = MakeThirtySecondFlight();
  const SyntheticSurveyOptions& o = f.o;
  const SyntheticSurveyLog& syn = f.syn;
  io::FlightLog& log = f.log;
  const FlightOptions& fo = f.fo;
  for (auto& u : log.uwb) u.range_m += 0.1;
  // WHEN self-calibrated
  const FlightOutput out = RunFlightCalibration(log, fo);
  const Gauge gauge = GaugeOf(syn.truth.p_WA, syn.log.anchors);
  // THEN anchors match the truth in the gauge frame within 4 sigma (+ the
  // Huber shift bound p_nlos k sigma / (1 - p_nlos) of the one-sided NLOS tail)
  const double shift = o.nlos_probability * fo.loss_scale_sigmas * o.range_sigma_m / (1.0 - o.nlos_probability);
  double mean_err = 0.0;
  for (std::size_t a = 0; a < syn.truth.p_WA.size(); ++a) {
    const AnchorEstimate& e = out.result.anchors[a];
    const Eigen::Vector3d expected = gauge.Apply(syn.truth.p_WA[a]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(e.p_WA[k], expected[k], kFlightSigmas * e.position_sigma_m[k] + shift)
          << "anchor " << e.id << " axis " << k;
      EXPECT_LT(e.position_sigma_m[k], 0.5 * o.prior_sigma);  // the flight adds information to the prior
    }
    mean_err += (e.p_WA - expected).norm() / static_cast<double>(syn.truth.p_WA.size());
  }
  // The anchor error must be well below the prior error (E|U(-0.2,0.2)^3| ~ 0.19 m).
  EXPECT_LT(mean_err, 0.1);
  ASSERT_TRUE(out.result.anchors[0].range_bias_m.has_value());
  EXPECT_NEAR(*out.result.anchors[0].range_bias_m, 0.1,
              kFlightSigmas * out.result.anchors[0].range_bias_sigma_m + shift);
  const ImuEstimate& imu = *out.result.imu;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR((*imu.gyro_bias_B_radps)[k], o.gyro_bias_radps[k], kFlightSigmas * imu.gyro_bias_sigma_radps[k]) << k;
    EXPECT_NEAR((*imu.accel_bias_B_mps2)[k], o.accel_bias_mps2[k], kFlightSigmas * imu.accel_bias_sigma_mps2[k]) << k;
  }
  // AND the keyframe trajectory follows the truth: RMS below 2x the range noise
  // (it is pinned by ~10 ranges per keyframe and the IMU in between).
  double ss = 0.0;
  const auto& tr = *syn.log.truth;
  std::size_t j = 0;
  int n = 0;
  for (std::size_t k = 0; k < out.diagnostics.keyframe_t.size(); ++k) {
    const double t = out.diagnostics.keyframe_t[k];
    while (j + 1 < tr.size() && tr[j].t_s < t - 1e-9) ++j;
    if (std::abs(tr[j].t_s - t) > 1e-9) continue;  // keyframe inside a truth dropout
    ss += (out.diagnostics.keyframe_p_WB[k] - gauge.Apply(tr[j].p_WB)).squaredNorm();
    ++n;
  }
  ASSERT_GT(n, 100);
  EXPECT_LT(std::sqrt(ss / n), 2.0 * o.range_sigma_m);
  // AND no warning says that an anchor left its prior (priors at most 0.2 m off per axis at a
  // 0.3 m sigma: under 1 sigma, far from the 5 sigmas the warning needs).
  for (const std::string& w : out.result.warnings) EXPECT_EQ(w.find("prior sigmas"), std::string::npos) << w;
}

TEST(FlightCalibration, WarnsWhenAnAnchorEndsFarFromItsPrior) {
  // GIVEN the 30 s flight above with the prior of anchor 3 put 3 m off along x at the same 0.3 m sigma:
  // its ranges place it near the truth, about 3 m - 3/8 m (the gauge keeps the priors' centroid) from
  // the prior, some 9 prior sigmas
  ThirtySecondFlight f = MakeThirtySecondFlight();
  f.log.anchors[2].p_WA.x() += 3.0;
  // WHEN self-calibrated
  const FlightOutput out = RunFlightCalibration(f.log, f.fo);
  // THEN one warning names that anchor, and only that one
  int n = 0;
  for (const std::string& w : out.result.warnings) {
    if (w.find("prior sigmas") == std::string::npos) continue;
    ++n;
    EXPECT_NE(w.find("anchor " + std::to_string(f.log.anchors[2].id) + " moved"), std::string::npos) << w;
  }
  EXPECT_EQ(n, 1);
}

TEST(FlightCalibration, WeighsEachAnchorByTheNoiseOfItsOwnRanges) {
  // GIVEN a 60 s flight whose four lower anchors range with 12 cm of noise and the
  // four upper ones with 3 cm (no NLOS, so the noise is the only spread)
  SyntheticSurveyOptions o;
  o.seed = 4;
  o.duration = 60.0;
  o.nlos_probability = 0.0;
  o.bias_sigma = 0.0;
  o.range_sigma_per_anchor_m = {0.12, 0.12, 0.12, 0.12, 0.03, 0.03, 0.03, 0.03};
  const SyntheticSurveyLog syn = MakeSurveyLog(o);
  io::FlightLog log = syn.log;
  log.truth.reset();
  FlightOptions common;
  common.per_anchor_range_sigma = false;
  // WHEN self-calibrated with each anchor's own range sigma (the default), and with one for all
  const FlightOutput w = RunFlightCalibration(log, FlightOptions{});
  const FlightOutput c = RunFlightCalibration(log, common);
  // THEN each anchor's ranges were weighted with its own noise: 750 ranges per anchor give
  // the 1.4826 MAD a relative spread of sqrt(1.36 / 750) = 4.3 %, so 15 % is 3.5 of it
  ASSERT_EQ(w.diagnostics.range_sigma_per_anchor.size(), 8u);
  for (int a = 0; a < 8; ++a) {
    EXPECT_NEAR(w.diagnostics.range_sigma_per_anchor[a], o.range_sigma_per_anchor_m[a],
                0.15 * o.range_sigma_per_anchor_m[a])
        << "anchor " << a;
  }
  // AND the anchors are within their (now smaller) sigmas of the truth in the gauge frame
  const Gauge gauge = GaugeOf(syn.truth.p_WA, syn.log.anchors);
  for (int a = 0; a < 8; ++a) {
    const AnchorEstimate& e = w.result.anchors[a];
    const Eigen::Vector3d expected = gauge.Apply(syn.truth.p_WA[a]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(e.p_WA[k], expected[k], kFlightSigmas * e.position_sigma_m[k]) << "anchor " << e.id << " axis " << k;
    }
    // AND a clean anchor is better determined than under the common sigma, which is the
    // spread of all anchors' ranges together (the 1.4826 MAD of 12 and 3 cm noise mixed half
    // and half is 5.3 cm) and so discounts its 3 cm ranges.
    if (a >= 4) {
      EXPECT_LT(e.position_sigma_m.norm(), c.result.anchors[a].position_sigma_m.norm()) << "anchor " << e.id;
    }
  }
  // AND one sigma for all is the common one
  for (double s : c.diagnostics.range_sigma_per_anchor) EXPECT_EQ(s, c.diagnostics.range_sigma_used);
}

TEST(FlightCalibration, AnchorToAnchorRangesAddInformation) {
  // GIVEN a short flight, with and without 2 Hz anchor-to-anchor ranges (5 cm noise, 0.05 m common delay)
  SyntheticSurveyOptions o;
  o.seed = 8;
  o.duration = 15.0;
  o.nlos_probability = 0.0;
  const SyntheticSurveyLog syn = MakeSurveyLog(o);
  io::FlightLog plain = syn.log;
  plain.truth.reset();
  io::FlightLog with_aa = plain;
  with_aa.anchor_ranges.emplace();
  estimation::Rng rng(17);
  const int n = static_cast<int>(syn.truth.p_WA.size());
  for (int step = 0; step < 30; ++step) {
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        const double d = (syn.truth.p_WA[a] - syn.truth.p_WA[b]).norm() + 0.05 + test::NormalWith(rng, 0.05);
        with_aa.anchor_ranges->push_back({0.5 * step, plain.anchors[a].id, plain.anchors[b].id, d});
      }
    }
  }
  FlightOptions fo;
  fo.gyro_noise_density_radps_per_sqrthz = o.gyro_noise_radps / std::sqrt(o.imu_rate_hz);
  fo.accel_noise_density_mps2_per_sqrthz = o.accel_noise_mps2 / std::sqrt(o.imu_rate_hz);
  const FlightOutput a = RunFlightCalibration(plain, fo);
  const FlightOutput b = RunFlightCalibration(with_aa, fo);
  // THEN every anchor's position is better determined with them, and still consistent with the truth
  const Gauge gauge = GaugeOf(syn.truth.p_WA, syn.log.anchors);
  for (int i = 0; i < n; ++i) {
    EXPECT_LT(b.result.anchors[i].position_sigma_m.norm(), a.result.anchors[i].position_sigma_m.norm()) << i;
    const Eigen::Vector3d expected = gauge.Apply(syn.truth.p_WA[i]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(b.result.anchors[i].p_WA[k], expected[k], kFlightSigmas * b.result.anchors[i].position_sigma_m[k]);
    }
  }
}

// The analytic range-factor Jacobians equal Ceres' automatic differentiation
// of the same residual, on the quaternion's tangent space (the manifold's
// PlusJacobian), at poses drawn at random: both are exact derivatives, so only
// rounding separates them (1e-9 relative to entries of order 1 / sigma).
TEST(FlightResiduals, AnalyticRangeJacobiansMatchAutomaticDifferentiation) {
  estimation::Rng rng(5);
  const auto u = [&rng] { return test::UniformIn(rng, -1.0, 1.0); };
  const auto vec = [&](double scale) { return Eigen::Vector3d(scale * test::UniformVec3(rng, -1.0, 1.0)); };
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Quaterniond dq = QuaternionExp(vec(0.2));
    const Eigen::Vector3d dp = vec(0.05), tag = vec(0.1), p_i = vec(2.0), v_i = vec(1.0), p_WA = vec(4.0),
                          dtag = vec(0.02);
    Eigen::Quaterniond q_i = QuaternionExp(vec(3.0));
    const double tau = 0.1 * (0.5 + 0.5 * u()), b = 0.1 * u(), range = 3.0 + u(), sigma = 0.05;
    const std::unique_ptr<ceres::CostFunction> analytic(
        FlightRangeFactor::Create(dq, dp, tau, 9.81, tag, range, sigma));
    const std::unique_ptr<ceres::CostFunction> autodiff(
        FlightRangeFactor::CreateAutoDiff(dq, dp, tau, 9.81, tag, range, sigma));
    const double* x[] = {p_i.data(), v_i.data(), q_i.coeffs().data(), p_WA.data(), &b, dtag.data()};
    const int sizes[] = {3, 3, 4, 3, 1, 3};
    double r_an = 0.0, r_ad = 0.0;
    std::vector<std::vector<double>> j_an(6), j_ad(6);
    double* jp_an[6];
    double* jp_ad[6];
    for (int k = 0; k < 6; ++k) {
      j_an[k].assign(sizes[k], 0.0);
      j_ad[k].assign(sizes[k], 0.0);
      jp_an[k] = j_an[k].data();
      jp_ad[k] = j_ad[k].data();
    }
    ASSERT_TRUE(analytic->Evaluate(x, &r_an, jp_an));
    ASSERT_TRUE(autodiff->Evaluate(x, &r_ad, jp_ad));
    EXPECT_NEAR(r_an, r_ad, 1e-9);
    for (int k : {0, 1, 3, 4, 5}) {
      for (int c = 0; c < sizes[k]; ++c) EXPECT_NEAR(j_an[k][c], j_ad[k][c], 1e-9 / sigma) << "block " << k << " " << c;
    }
    const ceres::EigenQuaternionManifold manifold;
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus;
    ASSERT_TRUE(manifold.PlusJacobian(q_i.coeffs().data(), plus.data()));
    const Eigen::RowVector3d t_an = Eigen::Map<const Eigen::Matrix<double, 1, 4>>(j_an[2].data()) * plus;
    const Eigen::RowVector3d t_ad = Eigen::Map<const Eigen::Matrix<double, 1, 4>>(j_ad[2].data()) * plus;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(t_an[c], t_ad[c], 1e-9 / sigma) << "attitude " << c;
  }
}

// A group of ranges as one block (each through the loss in square-root form)
// against the same ranges as single blocks under Ceres's own loss: the same
// robust cost and the same gradient J^T r at random states, so the solver
// minimises the same function (only its Gauss-Newton weights of ranges beyond
// the Huber threshold differ). Residuals of 0.1-10 sigmas cross the threshold
// of 1.5 sigmas both ways. Only rounding separates them: 1e-12 relative.
TEST(FlightResiduals, ARangeGroupHasTheCostAndGradientOfItsRangesUnderTheLoss) {
  estimation::Rng rng(8);
  const auto vec = [&](double scale) { return Eigen::Vector3d(scale * test::UniformVec3(rng, -1.0, 1.0)); };
  const double sigma = 0.05, g = 9.81;
  for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    Eigen::Vector3d p_i = vec(2.0), v_i = vec(1.0), p_WA = vec(4.0), dtag = vec(0.02), tag = vec(0.1);
    Eigen::Quaterniond q_i = QuaternionExp(vec(3.0));
    double b = 0.05;
    double* x[] = {p_i.data(), v_i.data(), q_i.coeffs().data(), p_WA.data(), &b, dtag.data()};
    std::vector<GroupedRange> ranges;
    ceres::Problem singles;
    for (int i = 0; i < 12; ++i) {
      GroupedRange r{QuaternionExp(vec(0.2)), vec(0.05), 0.01 * (i + 1), 0.0};
      // The range that gives a residual of about +-(0.1 .. 10) sigma at this state.
      const double pred = (p_WA - (p_i + v_i * r.tau + 0.5 * Eigen::Vector3d(0, 0, -g) * r.tau * r.tau +
                                   q_i * (r.dp + r.dq * (tag + dtag))))
                              .norm() +
                          b;
      r.range = pred + (i % 2 == 0 ? 1.0 : -1.0) * sigma * std::pow(10.0, -1.0 + 2.0 * i / 11.0);
      ranges.push_back(r);
      ceres::LossFunction* l = loss == RobustLoss::kHuber    ? static_cast<ceres::LossFunction*>(new ceres::HuberLoss(1.5))
                               : loss == RobustLoss::kCauchy ? new ceres::CauchyLoss(1.5)
                                                             : nullptr;
      singles.AddResidualBlock(FlightRangeFactor::Create(r.dq, r.dp, r.tau, g, tag, r.range, sigma), l, x[0], x[1],
                               x[2], x[3], x[4], x[5]);
    }
    ceres::Problem grouped;
    grouped.AddResidualBlock(new FlightRangeGroupCost(ranges, g, tag, sigma, loss, 1.5), nullptr, x[0], x[1], x[2], x[3],
                             x[4], x[5]);
    double cost_s = 0.0, cost_g = 0.0;
    std::vector<double> grad_s, grad_g;
    singles.Evaluate(ceres::Problem::EvaluateOptions(), &cost_s, nullptr, &grad_s, nullptr);
    grouped.Evaluate(ceres::Problem::EvaluateOptions(), &cost_g, nullptr, &grad_g, nullptr);
    EXPECT_NEAR(cost_g, cost_s, 1e-12 * cost_s) << static_cast<int>(loss);
    ASSERT_EQ(grad_g.size(), grad_s.size());
    double scale = 0.0;
    for (double v : grad_s) scale = std::max(scale, std::abs(v));
    for (std::size_t k = 0; k < grad_s.size(); ++k) EXPECT_NEAR(grad_g[k], grad_s[k], 1e-12 * scale) << k;
  }
}

// The square-root form of each loss: u^2 / 2 is the robust cost, du/dr its
// derivative (central differences, step h = 1e-6: rounding ~eps |u| / h < 1e-8
// at r = 25, and an error of order h where a step straddles the Huber kink at
// |r| = a = 1.5, where du/dr is continuous but its slope jumps: 1e-6), 1 at
// r = 0 and inside the Huber threshold.
TEST(RobustRoot, SquaresToTheRobustCostAndDifferentiatesIt) {
  for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    for (double r : {-7.0, -2.0, -1.5000001, -0.3, 0.0, 1e-9, 0.3, 1.4, 1.6, 3.0, 25.0}) {
      const RootResidual u = RobustRoot(loss, 1.5, r);
      EXPECT_NEAR(0.5 * u.value * u.value, RobustCost(loss, 1.5, r), 1e-12 * (1.0 + r * r)) << r;
      EXPECT_GE(u.value * r, 0.0) << "keeps the sign of r";
      const double h = 1e-6;
      const double fd = (RobustRoot(loss, 1.5, r + h).value - RobustRoot(loss, 1.5, r - h).value) / (2.0 * h);
      EXPECT_NEAR(u.derivative, fd, 1e-6) << static_cast<int>(loss) << " r " << r;
    }
    EXPECT_EQ(RobustRoot(loss, 1.5, 0.0).derivative, 1.0);
  }
  EXPECT_EQ(RobustRoot(RobustLoss::kHuber, 1.5, 1.2).derivative, 1.0);
  EXPECT_NEAR(RobustRoot(RobustLoss::kHuber, 1.5, 4.5).derivative * RobustRoot(RobustLoss::kHuber, 1.5, 4.5).derivative,
              1.0 / (2.0 * 4.5 / 1.5 - 1.0), 1e-12);
}

// The anchor-to-anchor range through each loss: u^2 / 2 is the robust cost of
// its whitened residual, and the analytic rows equal central differences
// (step h = 1e-6 m; entries of order 1 / sigma = 20: rounding ~eps |u| / h <
// 1e-8, and an error of order h / sigma where a step straddles the Huber kink,
// hence 1e-6 / sigma).
TEST(FlightResiduals, AnchorToAnchorRangeCostAndJacobian) {
  estimation::Rng rng(9);
  const double sigma = 0.05;
  for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    for (int trial = 0; trial < 5; ++trial) {
      Eigen::Vector3d a = test::UniformVec3(rng, -4.0, 4.0), b = test::UniformVec3(rng, -4.0, 4.0);
      double b_aa = 0.02;
      const double range = (a - b).norm() + b_aa + sigma * test::UniformIn(rng, -5.0, 5.0);
      const AnchorAnchorRangeCost cost(range, sigma, loss, 1.5);
      double* x[] = {a.data(), b.data(), &b_aa};
      double u = 0.0, ja[3], jb[3], jc[1];
      double* jac[] = {ja, jb, jc};
      ASSERT_TRUE(cost.Evaluate(x, &u, jac));
      const double r = (range - ((a - b).norm() + b_aa)) / sigma;
      EXPECT_NEAR(0.5 * u * u, RobustCost(loss, 1.5, r), 1e-12 * (1.0 + r * r));
      const auto value = [&] {
        double v = 0.0;
        EXPECT_TRUE(cost.Evaluate(x, &v, nullptr));
        return v;
      };
      const double h = 1e-6;
      for (int block = 0; block < 3; ++block) {
        for (int c = 0; c < (block < 2 ? 3 : 1); ++c) {
          double& p = x[block][c];
          const double p0 = p;
          p = p0 + h;
          const double up = value();
          p = p0 - h;
          const double um = value();
          p = p0;
          EXPECT_NEAR(jac[block][c], (up - um) / (2.0 * h), 1e-6 / sigma) << "block " << block << " " << c;
        }
      }
    }
  }
}

// A 30 s synthetic flight, truth withheld, every range carrying `common_bias_m`.
io::FlightLog FlightWithCommonBias(std::uint32_t seed, double common_bias_m) {
  SyntheticSurveyOptions o;
  o.seed = seed;
  o.duration = 30.0;
  o.bias_sigma = 0.0;
  io::FlightLog log = MakeSurveyLog(o).log;
  log.truth.reset();
  for (auto& u : log.uwb) u.range_m += common_bias_m;
  return log;
}

const FlightModelScore& Chosen(const FlightOutput& out) {
  for (const auto& c : out.diagnostics.model_scores) {
    if (c.chosen) return c;
  }
  throw std::logic_error("no chosen model");
}

TEST(FlightModelSelection, ScoresEveryCandidateAndFindsTheCommonBias) {
  // GIVEN a flight whose ranges all carry the tag's 10 cm antenna delay
  const io::FlightLog log = FlightWithCommonBias(3, 0.1);
  // WHEN self-calibrated with model selection on
  FlightOptions select;
  select.select_model = true;
  const FlightOutput out = RunFlightCalibration(log, select);
  // THEN the four candidates (no bias per anchor among them) are scored, one
  // is chosen, and it is the shared bias: 10 cm on ~3000 ranges is ~20
  // standard errors, and nothing in the data asks for a tag offset
  ASSERT_EQ(out.diagnostics.model_scores.size(), 4u);
  for (const auto& c : out.diagnostics.model_scores) EXPECT_NE(c.bias, BiasModel::kPerAnchor);
  int n_chosen = 0;
  for (const auto& c : out.diagnostics.model_scores) n_chosen += c.chosen ? 1 : 0;
  EXPECT_EQ(n_chosen, 1);
  EXPECT_EQ(Chosen(out).bias, BiasModel::kShared);
  EXPECT_FALSE(Chosen(out).tag_offset);
  EXPECT_NE(out.result.report_markdown.find("## Model selection"), std::string::npos);
  // AND the result is the forced run of the chosen model, to the last bit
  FlightOptions forced;
  forced.select_model = false;
  forced.bias = Chosen(out).bias;
  forced.estimate_tag_offset = Chosen(out).tag_offset;
  const FlightOutput f = RunFlightCalibration(log, forced);
  EXPECT_TRUE(f.diagnostics.model_scores.empty());
  for (std::size_t a = 0; a < out.result.anchors.size(); ++a) {
    EXPECT_EQ(out.result.anchors[a].p_WA, f.result.anchors[a].p_WA);
  }
}

TEST(FlightModelSelection, KeepsTheSharedBaselineWhenTheRangesHaveNoBias) {
  // GIVEN a flight without any range bias
  const io::FlightLog log = FlightWithCommonBias(4, 0.0);
  // WHEN self-calibrated with model selection on
  FlightOptions select;
  select.select_model = true;
  const FlightOutput out = RunFlightCalibration(log, select);
  // THEN the shared bias (the physical baseline, first in the order) is kept:
  // "no bias" saves one parameter, ln(n / tau) < 10 in score, not enough;
  // and its bias is within 4 sigma of zero (+ the NLOS tail's Huber shift,
  // 3 % x 1.5 x 5 cm)
  EXPECT_EQ(Chosen(out).bias, BiasModel::kShared);
  EXPECT_FALSE(Chosen(out).tag_offset);
  ASSERT_TRUE(out.result.anchors[0].range_bias_m.has_value());
  EXPECT_NEAR(*out.result.anchors[0].range_bias_m, 0.0, 4.0 * out.result.anchors[0].range_bias_sigma_m + 0.0025);
}

TEST(FlightCalibration, NeedsAnImu) {
  SyntheticSurveyOptions o;
  o.duration = 5.0;
  o.imu_rate_hz = 0.0;
  EXPECT_THROW(RunFlightCalibration(MakeSurveyLog(o).log, FlightOptions{}), io::InputError);
}

// The real filtering2 log is checked in flight_accuracy_test.cc.

}  // namespace
}  // namespace quadsmc::calibration
