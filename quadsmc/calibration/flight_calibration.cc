#include "quadsmc/calibration/flight_calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/covariance.h>

#include <Eigen/SVD>

#include "quadsmc/calibration/flight_residuals.h"
#include "quadsmc/calibration/range_residuals.h"
#include "quadsmc/core/estimation/multilateration.h"
#include "quadsmc/core/so3.h"

namespace quadsmc::calibration {
namespace {

struct RangeObs {
  int keyframe{};
  int anchor{};  // index into log.anchors
  double range{};
  std::vector<ImuStep> steps;                             // from the keyframe to the range time
  Eigen::Quaterniond dq{Eigen::Quaterniond::Identity()};  // increments at the current bias
  Eigen::Vector3d dp{Eigen::Vector3d::Zero()};
  double tau{};
};

struct Keyframe {
  int imu_index{};
  double t{};
  Eigen::Vector3d p_WB{Eigen::Vector3d::Zero()};
  Eigen::Vector3d v_WB_W{Eigen::Vector3d::Zero()};
  Eigen::Quaterniond q_WB{Eigen::Quaterniond::Identity()};  // storage x, y, z, w (Eigen)
};

// Full midpoint steps over samples [from, to).
std::vector<ImuStep> Steps(const std::vector<io::ImuSample>& imu, int from, int to) {
  std::vector<ImuStep> s;
  s.reserve(std::max(0, to - from));
  for (int k = from; k < to; ++k) {
    s.push_back(
        {0.5 * (imu[k].w_m_B + imu[k + 1].w_m_B), 0.5 * (imu[k].a_m_B + imu[k + 1].a_m_B), imu[k + 1].t - imu[k].t});
  }
  return s;
}

// Tag position from the ranges near one time: the median range per anchor
// (robust to single NLOS ranges, and one range per anchor as the solver
// expects), solved by the estimator's multilateration with the previous
// position as prior (it picks the side of coplanar anchors). Keeps `p` when
// the solve fails.
Eigen::Vector3d MultilaterateNear(const std::vector<std::vector<double>>& ranges_per_anchor,
                                  const std::vector<Eigen::Vector3d>& p_WA, const Eigen::Vector3d& p) {
  std::vector<Eigen::Vector3d> anchors;
  std::vector<double> ranges;
  for (std::size_t a = 0; a < ranges_per_anchor.size() && anchors.size() < estimation::kMaxAnchors; ++a) {
    if (ranges_per_anchor[a].empty()) continue;
    anchors.push_back(p_WA[a]);
    ranges.push_back(Median(ranges_per_anchor[a]));
  }
  estimation::MultilaterationOptions mo;
  // Prior anchors are off by up to ~0.3 m: a range "sigma" of that size keeps
  // the consistency test from rejecting every fit.
  mo.range_sigma = 0.3;
  mo.has_prior = true;
  mo.prior_p_W = p;
  const estimation::MultilaterationResult r = estimation::Multilaterate(anchors, ranges, mo);
  // Coplanar anchors and a prior on their plane (the first keyframe starts at
  // the anchors' centroid): either mirror is a start; later keyframes then
  // keep to the side this one took.
  const bool usable =
      estimation::Succeeded(r.status) || r.status == estimation::MultilaterationStatus::kCoplanarAmbiguous;
  return usable ? Eigen::Vector3d(r.p_W) : p;
}

}  // namespace

FlightOutput RunFlightCalibration(const io::FlightLog& log, const FlightOptions& opt) {
  const std::string dir = log.folder.empty() ? "" : log.folder + "/";
  if (log.imu.size() < 100) throw io::InputError(dir + "imu.csv", 0, "", "flight self-calibration needs imu.csv");
  if (log.uwb.empty()) throw io::InputError(dir + "uwb.csv", 0, "", "flight self-calibration needs uwb.csv");
  FlightOutput out;
  FlightDiagnostics& diag = out.diagnostics;
  CalibrationResult& res = out.result;
  res.method = "flight";
  const std::string coplanar = CheckAnchorGeometry(log);
  if (!coplanar.empty()) res.warnings.push_back(coplanar);

  const auto& imu = log.imu;
  const int n_imu = static_cast<int>(imu.size());
  const double g = log.meta.gravity;
  std::vector<double> dts;
  for (int i = 1; i < n_imu; ++i) dts.push_back(imu[i].t - imu[i - 1].t);
  const double dt = Median(dts);

  // Initial rest: noise densities and gyro bias.
  int n_rest = 0;
  while (n_rest < n_imu && imu[n_rest].t - imu.front().t < opt.initial_static_duration) ++n_rest;
  Eigen::Vector3d w_mean = Eigen::Vector3d::Zero(), a_mean = Eigen::Vector3d::Zero();
  for (int i = 0; i < n_rest; ++i) {
    w_mean += imu[i].w_m_B / n_rest;
    a_mean += imu[i].a_m_B / n_rest;
  }
  Eigen::Vector3d w_var = Eigen::Vector3d::Zero(), a_var = Eigen::Vector3d::Zero();
  for (int i = 0; i < n_rest; ++i) {
    w_var += (imu[i].w_m_B - w_mean).cwiseAbs2() / std::max(1, n_rest - 1);
    a_var += (imu[i].a_m_B - a_mean).cwiseAbs2() / std::max(1, n_rest - 1);
  }
  const bool rest_is_still = n_rest >= 20 && a_var.cwiseSqrt().maxCoeff() < 0.2;
  // Floors: in flight, vibration and the constant-bias model make the IMU
  // worse than its noise at rest.
  double n_g = opt.gyro_noise_density, n_a = opt.accel_noise_density;
  if (n_g <= 0.0) n_g = rest_is_still ? std::max(5e-4, std::sqrt(w_var.mean() * dt)) : opt.fallback_gyro_noise_density;
  if (n_a <= 0.0) n_a = rest_is_still ? std::max(5e-3, std::sqrt(a_var.mean() * dt)) : opt.fallback_accel_noise_density;
  if (!rest_is_still && (opt.gyro_noise_density <= 0.0 || opt.accel_noise_density <= 0.0)) {
    res.warnings.push_back(
        "the log does not start at rest: IMU noise densities are the fallback values and the gyro "
        "bias starts at 0");
  }
  diag.gyro_noise_density = n_g;
  diag.accel_noise_density = n_a;
  Eigen::Vector3d b_g = rest_is_still ? w_mean : Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();

  // Keyframes on IMU samples, over the span covered by ranges.
  const int stride = std::max(1, static_cast<int>(std::lround(opt.keyframe_dt / dt)));
  const double t_lo = std::max(imu.front().t, log.uwb.front().t);
  const double t_hi = std::min(imu.back().t, log.uwb.back().t);
  std::vector<Keyframe> kf;
  for (int i = 0; i < n_imu; i += stride) {
    if (imu[i].t < t_lo - opt.keyframe_dt) continue;
    if (imu[i].t > t_hi + opt.keyframe_dt) break;
    Keyframe k;
    k.imu_index = i;
    k.t = imu[i].t;
    kf.push_back(k);
  }
  const int n_kf = static_cast<int>(kf.size());
  if (n_kf < 20) throw io::InputError(dir + "uwb.csv", 0, "t", "uwb.csv and imu.csv overlap by less than 20 keyframes");
  diag.n_keyframes = n_kf;

  // Ranges attached to the keyframe before them.
  std::vector<RangeObs> obs;
  {
    int k = 0;
    for (const auto& u : log.uwb) {
      if (u.t < kf.front().t || u.t >= kf.back().t) {
        ++diag.n_ranges_dropped;
        continue;
      }
      while (k + 1 < n_kf && kf[k + 1].t <= u.t) ++k;
      RangeObs o;
      o.keyframe = k;
      o.anchor = log.AnchorIndex(u.anchor);
      o.range = u.range;
      int m = kf[k].imu_index;
      while (m + 1 < n_imu && imu[m + 1].t <= u.t) ++m;
      o.steps = Steps(imu, kf[k].imu_index, m);
      if (u.t > imu[m].t) o.steps.push_back({imu[m].w_m_B, imu[m].a_m_B, u.t - imu[m].t});
      obs.push_back(std::move(o));
    }
  }
  diag.n_ranges_used = static_cast<int>(obs.size());

  // --- Initial guess -------------------------------------------------------
  // Positions by multilateration of the ranges within 0.15 s of each keyframe.
  {
    std::vector<Eigen::Vector3d> prior_p_WA;
    for (const auto& a : log.anchors) prior_p_WA.push_back(a.p_WA);
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (const auto& a : log.anchors) p += a.p_WA / static_cast<double>(log.anchors.size());
    std::size_t lo = 0;
    for (int k = 0; k < n_kf; ++k) {
      std::vector<std::vector<double>> rs(log.anchors.size());
      while (lo < log.uwb.size() && log.uwb[lo].t < kf[k].t - 0.15) ++lo;
      for (std::size_t i = lo; i < log.uwb.size() && log.uwb[i].t <= kf[k].t + 0.15; ++i) {
        rs[log.AnchorIndex(log.uwb[i].anchor)].push_back(log.uwb[i].range);
      }
      p = MultilaterateNear(rs, prior_p_WA, p);
      kf[k].p_WB = p;
    }
  }
  // Smoothed positions (1 s moving average) for velocity and acceleration.
  const int half = std::max(1, static_cast<int>(std::lround(0.5 / (stride * dt))));
  std::vector<Eigen::Vector3d> ps(n_kf);
  for (int k = 0; k < n_kf; ++k) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    int n = 0;
    for (int j = std::max(0, k - half); j <= std::min(n_kf - 1, k + half); ++j, ++n) s += kf[j].p_WB;
    ps[k] = s / n;
  }
  for (int k = 0; k < n_kf; ++k) {
    const int a = std::max(0, k - 1), b = std::min(n_kf - 1, k + 1);
    kf[k].v_WB_W = (ps[b] - ps[a]) / (kf[b].t - kf[a].t);
  }
  // Attitude: relative rotations from the gyro, then the initial attitude that
  // best maps the body specific force onto a_W + g e3 (Kabsch), over <= 30 s.
  std::vector<Eigen::Matrix3d> R_rel(n_kf, Eigen::Matrix3d::Identity());
  for (int k = 1; k < n_kf; ++k) {
    Eigen::Matrix3d R = R_rel[k - 1];
    for (const auto& s : Steps(imu, kf[k - 1].imu_index, kf[k].imu_index)) {
      R = R * ExpSO3(Eigen::Vector3d((s.w_m_B - b_g) * s.dt));
    }
    R_rel[k] = R;
  }
  {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (int k = half; k < n_kf - half && kf[k].t - kf.front().t < 30.0; ++k) {
      const double h = kf[k + half].t - kf[k].t;
      const Eigen::Vector3d a_W = (ps[k + half] - 2.0 * ps[k] + ps[k - half]) / (h * h);
      Eigen::Vector3d f = Eigen::Vector3d::Zero();
      int n = 0;
      for (int i = std::max(0, kf[k].imu_index - stride / 2); i <= std::min(n_imu - 1, kf[k].imu_index + stride / 2);
           ++i, ++n) {
        f += imu[i].a_m_B;
      }
      f = f / n - b_a;
      const Eigen::Vector3d y = a_W + g * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d x = R_rel[k] * f;
      H += x * y.transpose();
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    const Eigen::Matrix3d R0 = svd.matrixV() * D * svd.matrixU().transpose();
    for (int k = 0; k < n_kf; ++k) kf[k].q_WB = Eigen::Quaterniond(R0 * R_rel[k]).normalized();
  }

  // --- Problem -------------------------------------------------------------
  const int n_anchors = static_cast<int>(log.anchors.size());
  std::vector<Eigen::Vector3d> p_WA(n_anchors);
  std::vector<Eigen::Vector3d> p_prior(n_anchors);
  for (int a = 0; a < n_anchors; ++a) p_prior[a] = p_WA[a] = log.anchors[a].p_WA;
  std::vector<double> bias(n_anchors, 0.0);
  double b_aa = 0.0;
  Eigen::Vector3d dtag_B = Eigen::Vector3d::Zero();
  const auto bias_of = [&](int a) { return opt.bias == BiasModel::kPerAnchor ? &bias[a] : &bias[0]; };

  const auto update_increments = [&]() {
    for (auto& o : obs) {
      const Preintegrated<double> d = Preintegrate<double>(o.steps, b_g.data(), b_a.data());
      o.dq = d.dq;
      o.dp = d.dp;
      o.tau = d.dt;
    }
  };
  update_increments();
  const auto range_residuals = [&]() {
    std::vector<double> e(obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const auto& o = obs[i];
      const Keyframe& k = kf[o.keyframe];
      double r = 0.0;
      FlightRangeFactor f(o.dq, o.dp, o.tau, g, log.meta.tag_offset_B, o.range, 1.0);
      f(k.p_WB.data(), k.v_WB_W.data(), k.q_WB.coeffs().data(), p_WA[o.anchor].data(), bias_of(o.anchor), dtag_B.data(),
        &r);
      e[i] = r;
    }
    return e;
  };
  diag.before = Summarise(range_residuals());

  const auto t0 = std::chrono::steady_clock::now();
  const bool auto_sigma = opt.range_sigma <= 0.0;
  double sigma = auto_sigma ? std::max(diag.before.robust_sigma, 0.05) : opt.range_sigma;
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Summary summary;
  // Pass 0 is coarse (a few iterations at a conservative sigma); pass 1 refines
  // with the re-estimated sigma and the increments at the new bias.
  for (int pass = 0; pass < 2; ++pass) {
    if (pass > 0) {
      update_increments();
      if (auto_sigma) sigma = std::max(Summarise(range_residuals()).robust_sigma, 1e-3);
    }
    problem = std::make_unique<ceres::Problem>();
    ceres::LossFunction* loss = nullptr;
    if (opt.loss == RobustLoss::kHuber) loss = new ceres::HuberLoss(opt.loss_scale_sigmas);
    if (opt.loss == RobustLoss::kCauchy) loss = new ceres::CauchyLoss(opt.loss_scale_sigmas);
    for (int k = 0; k + 1 < n_kf; ++k) {
      problem->AddResidualBlock(ImuFactor::Create(Steps(imu, kf[k].imu_index, kf[k + 1].imu_index), g, n_g, n_a),
                                nullptr, kf[k].p_WB.data(), kf[k].v_WB_W.data(), kf[k].q_WB.coeffs().data(),
                                kf[k + 1].p_WB.data(), kf[k + 1].v_WB_W.data(), kf[k + 1].q_WB.coeffs().data(),
                                b_g.data(), b_a.data());
    }
    for (int k = 0; k < n_kf; ++k) problem->SetManifold(kf[k].q_WB.coeffs().data(), new ceres::EigenQuaternionManifold);
    for (const auto& o : obs) {
      Keyframe& k = kf[o.keyframe];
      problem->AddResidualBlock(FlightRangeFactor::Create(o.dq, o.dp, o.tau, g, log.meta.tag_offset_B, o.range, sigma),
                                loss, k.p_WB.data(), k.v_WB_W.data(), k.q_WB.coeffs().data(), p_WA[o.anchor].data(),
                                bias_of(o.anchor), dtag_B.data());
    }
    if (log.anchor_ranges) {
      for (const auto& r : *log.anchor_ranges) {
        problem->AddResidualBlock(AnchorAnchorRangeResidual::Create(r.range, sigma), loss,
                                  p_WA[log.AnchorIndex(r.a)].data(), p_WA[log.AnchorIndex(r.b)].data(), &b_aa);
      }
    }
    std::vector<double*> anchor_blocks;
    for (int a = 0; a < n_anchors; ++a) {
      anchor_blocks.push_back(p_WA[a].data());
      if (!problem->HasParameterBlock(p_WA[a].data())) problem->AddParameterBlock(p_WA[a].data(), 3);
      if (log.anchors[a].sigma <= 0.0) {
        problem->SetParameterBlockConstant(p_WA[a].data());
      } else if (opt.anchor_prior_sigma_scale > 0.0) {
        problem->AddResidualBlock(
            VectorPriorResidual<3>::Create(log.anchors[a].p_WA, log.anchors[a].sigma * opt.anchor_prior_sigma_scale),
            nullptr, p_WA[a].data());
      }
    }
    // Gauge: origin and heading of W = those of the prior anchor set (0.1 mm stiff).
    problem->AddResidualBlock(AnchorGaugeResidual::Create(p_prior, 1e-4), nullptr, anchor_blocks);
    if (opt.bias == BiasModel::kNone) problem->SetParameterBlockConstant(&bias[0]);
    if (!opt.estimate_tag_offset) {
      problem->SetParameterBlockConstant(dtag_B.data());
    } else if (opt.tag_offset_prior_sigma > 0.0) {
      problem->AddResidualBlock(VectorPriorResidual<3>::Create(Eigen::Vector3d::Zero(), opt.tag_offset_prior_sigma),
                                nullptr, dtag_B.data());
    }

    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.max_num_iterations = pass == 0 ? std::min(opt.max_iterations, 8) : opt.max_iterations;
    so.num_threads = opt.num_threads;
    so.logging_type = ceres::SILENT;
    so.function_tolerance = 1e-8;
    ceres::Solve(so, problem.get(), &summary);
  }
  diag.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  diag.solver_summary = summary.BriefReport();
  diag.range_sigma_used = sigma;
  if (!summary.IsSolutionUsable())
    throw std::runtime_error("flight calibration: solver failed: " + diag.solver_summary);

  // Covariance of the calibration unknowns (trajectory marginalised).
  std::vector<const double*> blocks;
  for (int a = 0; a < n_anchors; ++a) {
    if (!problem->IsParameterBlockConstant(p_WA[a].data())) blocks.push_back(p_WA[a].data());
  }
  const double* b_block = opt.bias == BiasModel::kNone ? nullptr : &bias[0];
  std::vector<const double*> bias_blocks;
  if (opt.bias == BiasModel::kShared) bias_blocks.push_back(&bias[0]);
  if (opt.bias == BiasModel::kPerAnchor) {
    for (int a = 0; a < n_anchors; ++a) {
      if (problem->HasParameterBlock(&bias[a])) bias_blocks.push_back(&bias[a]);
    }
  }
  for (const double* b : bias_blocks) blocks.push_back(b);
  blocks.push_back(b_g.data());
  blocks.push_back(b_a.data());
  if (opt.estimate_tag_offset) blocks.push_back(dtag_B.data());
  std::vector<std::pair<const double*, const double*>> pairs;
  pairs.reserve(blocks.size());
  for (const double* b : blocks) pairs.emplace_back(b, b);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;
  co.num_threads = opt.num_threads;
  ceres::Covariance cov(co);
  const bool cov_ok = cov.Compute(pairs, problem.get());
  if (!cov_ok) res.warnings.push_back("covariance could not be computed (rank deficient); sigmas are NaN");
  const auto diag_sigma = [&](const double* b, int n) {
    Eigen::VectorXd s = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
    if (!cov_ok || !problem->HasParameterBlock(const_cast<double*>(b)) ||
        problem->IsParameterBlockConstant(const_cast<double*>(b))) {
      if (cov_ok) s.setZero();
      return s;
    }
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(n, n);
    cov.GetCovarianceBlock(b, b, C.data());
    return Eigen::VectorXd(C.diagonal().cwiseSqrt());
  };

  const std::vector<double> e_after = range_residuals();
  diag.after = Summarise(e_after);
  diag.outliers_per_anchor.assign(n_anchors, 0);
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (std::abs(e_after[i] - diag.after.median) > opt.outlier_sigmas * diag.after.robust_sigma) {
      ++diag.outliers_per_anchor[obs[i].anchor];
    }
  }
  for (int a = 0; a < n_anchors; ++a) {
    AnchorEstimate e;
    e.id = log.anchors[a].id;
    e.p_WA = p_WA[a];
    e.position_sigma = diag_sigma(p_WA[a].data(), 3);
    if (b_block) {
      e.range_bias = *bias_of(a);
      e.range_bias_sigma = diag_sigma(bias_of(a), 1)[0];
    }
    res.anchors.push_back(e);
  }
  ImuEstimate ie;
  ie.gyro_bias = b_g;
  ie.gyro_bias_sigma = diag_sigma(b_g.data(), 3);
  ie.accel_bias = b_a;
  ie.accel_bias_sigma = diag_sigma(b_a.data(), 3);
  res.imu = ie;
  res.range_model.residual_sigma_m = diag.after.robust_sigma;
  if (opt.estimate_tag_offset) {
    res.range_model.tag_offset_B = log.meta.tag_offset_B + dtag_B;
    res.range_model.tag_offset_sigma = diag_sigma(dtag_B.data(), 3);
  }
  for (const auto& k : kf) {
    diag.keyframe_t.push_back(k.t);
    diag.keyframe_p_WB.push_back(k.p_WB);
  }

  std::ostringstream m;
  m << std::setprecision(4);
  m << "# quadsmc calibration report: flight (self-calibration, no truth)\n\nLog: `" << log.folder << "`\n\n";
  m << "Unknowns: " << n_kf << " keyframes (every " << stride * dt << " s: position, velocity, attitude), anchor "
    << "positions, range bias ("
    << (opt.bias == BiasModel::kNone     ? "none"
        : opt.bias == BiasModel::kShared ? "shared"
                                         : "per anchor")
    << "), constant gyro and accel biases. Gauge: the centroid and mean heading of the estimated anchors equal those "
       "of anchors.yaml; gravity fixes tilt.\n\n";
  m << "- IMU noise densities used: gyro " << n_g << " rad/s/sqrt(Hz), accel " << n_a << " m/s^2/sqrt(Hz)"
    << (rest_is_still ? " (from the initial rest, floored)" : " (fallback)") << "\n";
  m << "- ranges used " << diag.n_ranges_used << ", outside the IMU span " << diag.n_ranges_dropped << "\n";
  m << "- range sigma used " << sigma << " m; residual 1.4826 MAD before (initial guess) " << diag.before.robust_sigma
    << " m, after " << diag.after.robust_sigma << " m\n";
  m << "\n## Warnings\n\n";
  if (res.warnings.empty()) m << "none\n";
  for (const auto& w : res.warnings) m << "- " << w << "\n";
  m << "\n## Anchors: prior vs estimate\n\n| id | prior [m] | estimate [m] | sigma [cm] | moved [cm] | outliers |\n"
       "|---|---|---|---|---|---|\n";
  m << std::fixed;
  for (int a = 0; a < n_anchors; ++a) {
    const auto& e = res.anchors[a];
    const auto& p = log.anchors[a].p_WA;
    m << std::setprecision(3) << "| " << e.id << " | " << p.x() << ", " << p.y() << ", " << p.z() << " | " << e.p_WA.x()
      << ", " << e.p_WA.y() << ", " << e.p_WA.z() << " | " << std::setprecision(1) << 100 * e.position_sigma.x() << ", "
      << 100 * e.position_sigma.y() << ", " << 100 * e.position_sigma.z() << " | " << 100 * (e.p_WA - p).norm() << " | "
      << diag.outliers_per_anchor[a] << " |\n";
  }
  m.unsetf(std::ios::floatfield);
  m << std::setprecision(5);
  if (b_block)
    m << "\nRange bias (anchor " << res.anchors[0].id << "): " << *res.anchors[0].range_bias << " +- "
      << res.anchors[0].range_bias_sigma << " m\n";
  m << "\nGyro bias " << b_g.transpose() << " +- " << ie.gyro_bias_sigma.transpose() << " rad/s\n\nAccel bias "
    << b_a.transpose() << " +- " << ie.accel_bias_sigma.transpose() << " m/s^2\n";
  m << "\n## Solver\n\n" << diag.solver_summary << "\n\nSolve time " << diag.solve_seconds << " s.\n";
  if (res.range_model.tag_offset_B) {
    m << "\nTag offset (log.yaml + correction) " << res.range_model.tag_offset_B->transpose() << " +- "
      << res.range_model.tag_offset_sigma.transpose() << " m\n";
  }
  m << "\nNot estimated in this run: IMU scale/misalignment (identity assumed), range scale"
    << (opt.estimate_tag_offset ? "" : ", tag offset (log.yaml value used)") << ".\n";
  res.report_markdown = m.str();
  return out;
}

}  // namespace quadsmc::calibration
