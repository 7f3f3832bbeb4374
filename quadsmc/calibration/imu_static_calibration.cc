#include "quadsmc/calibration/imu_static_calibration.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>

#include <ceres/ceres.h>

#include "quadsmc/calibration/imu_residuals.h"
#include "quadsmc/calibration/jacobian_covariance.h"
#include "quadsmc/calibration/robust_stats.h"

namespace quadsmc::calibration {
namespace {

struct AccelFit {
  double m[6] = {1, 1, 1, 0, 0, 0};
  Eigen::Vector3d b_a{Eigen::Vector3d::Zero()};
  double rms{std::numeric_limits<double>::infinity()};
  double max_abs{};
  Eigen::Matrix<double, 9, 9> cov{Eigen::Matrix<double, 9, 9>::Zero()};  // [m(6), b(3)]
  bool cov_ok{};
  std::string summary;
};

AccelFit FitAccel(const std::vector<StaticInterval>& poses, double gravity, const ImuStaticOptions& opt,
                  bool with_covariance) {
  AccelFit f;
  ceres::Problem problem;
  for (const auto& p : poses) {
    problem.AddResidualBlock(StaticGravityResidual::Create(p.a_mean_B, gravity), nullptr, f.m, f.b_a.data());
  }
  if (!opt.estimate_accel_matrix) problem.SetParameterBlockConstant(f.m);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 200;
  so.function_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.gradient_tolerance = 1e-16;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  f.summary = summary.BriefReport();
  double ss = 0.0;
  for (const auto& p : poses) {
    const double r = gravity - (AccelMatrix(f.m) * (p.a_mean_B - f.b_a)).norm();
    ss += r * r;
    f.max_abs = std::max(f.max_abs, std::abs(r));
  }
  const int n = static_cast<int>(poses.size());
  f.rms = std::sqrt(ss / n);
  if (with_covariance) {
    // Residuals are unweighted [m/s^2]; scale the covariance by the residual
    // variance per degree of freedom (the noise level of a pose's mean).
    const int n_par = opt.estimate_accel_matrix ? 9 : 3;
    const double s2 = ss / std::max(1, n - n_par);
    std::vector<double*> blocks = {f.b_a.data()};
    if (opt.estimate_accel_matrix) blocks.push_back(f.m);
    const JacobianCovariance jc = ComputeJacobianCovariance(problem, blocks);
    if (jc.ok) {
      f.cov_ok = true;
      f.cov.block<3, 3>(6, 6) = jc.C.block<3, 3>(0, 0) * s2;
      if (opt.estimate_accel_matrix) f.cov.block<6, 6>(0, 0) = jc.C.block<6, 6>(3, 3) * s2;
    }
  }
  return f;
}

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Grows the initial rest while the variance level stays below this multiple
// of its first seconds' median (a chi-square spread of a 1 s window is far
// below 3x; the start of a motion is far above).
constexpr double kRestExtendFactor = 3.0;

std::string FormatDefault(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

Eigen::Vector3d AccelStd(const std::vector<io::ImuSample>& imu, int begin, int end) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), var = Eigen::Vector3d::Zero();
  for (int i = begin; i < end; ++i) mean += imu[i].a_m_B;
  mean /= (end - begin);
  for (int i = begin; i < end; ++i) var += (imu[i].a_m_B - mean).cwiseAbs2();
  return (var / std::max(1, end - begin - 1)).cwiseSqrt();
}

// First sample of a run of >= min_samples whose windowed accelerometer spread
// is below kMaxRestAccelStd; -1 if none.
int FirstStillStretch(const std::vector<double>& level, int min_samples) {
  const double max_level = std::sqrt(3.0) * kMaxRestAccelStd * kMaxRestAccelStd;
  int run = 0;
  for (int i = 0; i < static_cast<int>(level.size()); ++i) {
    run = level[i] < max_level ? run + 1 : 0;
    if (run >= min_samples) return i - run + 1;
  }
  return -1;
}

struct GyroBias {
  Eigen::Vector3d mean{Eigen::Vector3d::Zero()};
  Eigen::Vector3d sigma{Eigen::Vector3d::Zero()};
  int samples{};
};

// At rest the gyro reads its bias whatever its scale matrix, so every static
// interval measures it. Each interval is trimmed by half a variance window at
// both ends (where the detector's window still overlapped the motion). The
// sigma is the larger of the white-noise standard error and the cluster
// (between-interval) standard error, which also holds bias drift and the
// Earth rate's changing projection.
GyroBias GyroBiasFromIntervals(const std::vector<io::ImuSample>& imu, const std::vector<StaticInterval>& intervals,
                               int trim) {
  GyroBias gb;
  std::vector<std::pair<int, int>> spans;
  for (const auto& s : intervals) {
    const int t = (s.end - s.begin) > 4 * trim ? trim : 0;
    spans.emplace_back(s.begin + t, s.end - t);
  }
  std::vector<Eigen::Vector3d> means;
  for (const auto& [b, e] : spans) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (int i = b; i < e; ++i) m += imu[i].w_m_B;
    gb.mean += m;
    gb.samples += e - b;
    means.push_back(m / (e - b));
  }
  gb.mean /= gb.samples;
  Eigen::Vector3d within = Eigen::Vector3d::Zero(), cluster = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < spans.size(); ++k) {
    for (int i = spans[k].first; i < spans[k].second; ++i) within += (imu[i].w_m_B - means[k]).cwiseAbs2();
    const double w = spans[k].second - spans[k].first;
    cluster += (w * (means[k] - gb.mean)).cwiseAbs2();
  }
  const double n_s = gb.samples, n_c = static_cast<double>(spans.size());
  const Eigen::Vector3d se_white = (within / std::max(1.0, n_s - n_c) / n_s).cwiseSqrt();
  const Eigen::Vector3d se_cluster =
      n_c > 1 ? Eigen::Vector3d((cluster * (n_c / (n_c - 1))).cwiseSqrt() / n_s) : Eigen::Vector3d::Zero();
  gb.sigma = se_white.cwiseMax(se_cluster);
  return gb;
}

// The median IMU period [s].
double MedianPeriod(const std::vector<io::ImuSample>& imu, const std::string& file) {
  std::vector<double> dts;
  for (std::size_t i = 1; i < imu.size(); ++i) dts.push_back(imu[i].t_s - imu[i - 1].t_s);
  const double dt = Median(dts);
  if (!(dt > 0.0)) throw io::InputError(file, 0, "t", "IMU time stamps do not advance");
  return dt;
}

// The samples of the first min_initial_rest_s seconds (at least 20).
int MinimalRestSamples(const std::vector<io::ImuSample>& imu, const ImuStaticOptions& opt, const std::string& file) {
  const int n = static_cast<int>(imu.size());
  int n_min = 0;
  while (n_min < n && imu[n_min].t_s - imu.front().t_s < opt.min_initial_rest_s) ++n_min;
  if (n_min < 20) {
    throw io::InputError(
        file, 0, "t", "min_initial_rest_s " + FormatDefault(opt.min_initial_rest_s) + " s holds fewer than 20 samples");
  }
  return n_min;
}

// The first n_min samples must be still (an absolute test: the variance
// reference comes from them); otherwise the error says where a still stretch
// begins, if anywhere.
void CheckStillStart(const std::vector<io::ImuSample>& imu, const std::vector<double>& level, int n_min,
                     const ImuStaticOptions& opt, const std::string& file) {
  const double a_std_start = AccelStd(imu, 0, n_min).maxCoeff();
  if (a_std_start <= kMaxRestAccelStd) return;
  std::ostringstream s;
  s << std::setprecision(3) << "no initial rest: the first " << opt.min_initial_rest_s
    << " s have an accelerometer std of " << a_std_start << " m/s^2 (> " << kMaxRestAccelStd << ")";
  const int first = FirstStillStretch(level, n_min);
  if (first >= 0) {
    s << "; the first still stretch of >= " << opt.min_initial_rest_s << " s begins at t = " << imu[first].t_s << " s ("
      << imu[first].t_s - imu.front().t_s << " s in): trim the log to start there";
  } else {
    s << "; no still stretch of >= " << opt.min_initial_rest_s << " s anywhere in the session";
  }
  s << ". Start the session with the IMU still.";
  throw io::InputError(file, 0, "ax", s.str());
}

struct InitialRest {
  int n_init{};  // samples of the detected rest
  double ref{};  // the rest's median variance level [m^2/s^4]
};

// Extends the minimal rest while the variance level stays near its reference.
InitialRest ExtendInitialRest(const std::vector<double>& level, int n_min, int half) {
  const int n = static_cast<int>(level.size());
  const int n_ref = std::max(1, n_min - half);  // windows entirely inside the minimal rest
  const double ref0 = Median(std::vector<double>(level.begin(), level.begin() + n_ref));
  int n_still = n_ref;  // the level crosses half a window before the motion itself
  while (n_still < n && level[n_still] < kRestExtendFactor * ref0) ++n_still;
  InitialRest r;
  r.n_init = std::max(n_min, std::min(n, n_still + half));
  r.ref = Median(std::vector<double>(level.begin(), level.begin() + n_still));
  return r;
}

// The threshold factor whose static poses fit the accelerometer best; writes
// them and the factor into diag. Too few poses at every factor: an InputError.
void ChooseStaticPoses(const std::vector<io::ImuSample>& imu, const std::vector<double>& level, double ref,
                       int min_samples, double g, const ImuStaticOptions& opt, const std::string& file,
                       ImuStaticDiagnostics& diag) {
  AccelFit best;
  for (double k : opt.threshold_factors) {
    auto poses = DetectStaticIntervals(imu, level, k * ref, min_samples);
    if (static_cast<int>(poses.size()) < opt.min_poses) continue;
    AccelFit f = FitAccel(poses, g, opt, false);
    if (f.rms < best.rms) {
      best = f;
      diag.intervals = std::move(poses);
      diag.threshold_factor = k;
    }
  }
  if (!diag.intervals.empty()) return;
  int most = 0;
  for (double k : opt.threshold_factors) {
    most = std::max(most, static_cast<int>(DetectStaticIntervals(imu, level, k * ref, min_samples).size()));
  }
  throw io::InputError(file, 0, "",
                       "found at most " + std::to_string(most) + " static poses, need " +
                           std::to_string(opt.min_poses) +
                           " (hold the IMU still for a few seconds in many orientations)");
}

// The gyro integrated from the end of pose k to the start of pose k + 1 with
// the matrix G (row-major) and the bias w_mean: the rotation of B over the motion.
Eigen::Matrix3d IntegrateMotion(const std::vector<io::ImuSample>& imu, const std::vector<StaticInterval>& poses,
                                const Eigen::Vector3d& w_mean, const double* G, int k) {
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> M_g(G);
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (int i = poses[k].end - 1; i < poses[k + 1].begin; ++i) {
    const Eigen::Vector3d w = M_g * (0.5 * (imu[i].w_m_B + imu[i + 1].w_m_B) - w_mean);
    R = R * ExpSO3(Eigen::Vector3d(w * (imu[i + 1].t_s - imu[i].t_s)));
  }
  return R;
}

// RMS angle between each pose's gravity direction u[k + 1] and u[k] carried
// across the motion by the gyro with matrix G [rad].
double GravityCarryAngleRms(const std::vector<io::ImuSample>& imu, const std::vector<StaticInterval>& poses,
                            const std::vector<Eigen::Vector3d>& u, const Eigen::Vector3d& w_mean, const double* G) {
  double ss = 0.0;
  for (std::size_t k = 0; k + 1 < u.size(); ++k) {
    ss += std::pow(
        AngleBetween(u[k + 1], IntegrateMotion(imu, poses, w_mean, G, static_cast<int>(k)).transpose() * u[k]), 2);
  }
  return std::sqrt(ss / (u.size() - 1));
}

// Fits the gyro matrix gm (row-major, starting at its value) to carry every
// pose's gravity direction to the next one's; returns the solver's report.
std::string FitGyroMatrix(const std::vector<io::ImuSample>& imu, const std::vector<StaticInterval>& poses,
                          const std::vector<Eigen::Vector3d>& u, const Eigen::Vector3d& w_mean,
                          const ImuStaticOptions& opt, double* gm) {
  ceres::Problem problem;
  for (std::size_t k = 0; k + 1 < u.size(); ++k) {
    std::vector<Eigen::Vector3d> w;
    std::vector<double> dts_k;
    for (int i = poses[k].end - 1; i <= poses[k + 1].begin; ++i) {
      w.push_back(imu[i].w_m_B);
      if (i < poses[k + 1].begin) dts_k.push_back(imu[i + 1].t_s - imu[i].t_s);
    }
    problem.AddResidualBlock(GyroGravityResidual::Create(std::move(w), std::move(dts_k), w_mean, u[k], u[k + 1]),
                             nullptr, gm);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  so.num_threads = opt.num_threads;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return summary.BriefReport();
}

// Observability: the accelerometer model needs poses spread over the sphere.
std::optional<std::string> SpanWarning(const std::vector<Eigen::Vector3d>& u) {
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (const auto& d : u) S += d * d.transpose();
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S / u.size()).eigenvalues();
  if (ev.minCoeff() >= 0.05) return std::nullopt;
  std::ostringstream w;
  w << std::setprecision(3) << "static poses do not span all axes (smallest eigenvalue of mean u u^T " << ev.minCoeff()
    << " < 0.05): the bias and scale along that axis are weak";
  return w.str();
}

std::string ImuStaticReport(const io::FlightLog& log, const ImuStaticOptions& opt, int n_init, const AccelFit& best,
                            const ImuStaticOutput& out) {
  const ImuStaticDiagnostics& diag = out.diagnostics;
  const CalibrationResult& res = out.result;
  const ImuEstimate& est = *res.imu;
  std::ostringstream m;
  m << std::setprecision(6);
  m << "# quadsmc calibration report: imu-static\n\nLog: `" << log.folder << "`\n\n";
  m << "Model: calibrated = M (measured - b); accel M upper triangular (scale + non-orthogonality), gyro M general "
       "3x3 (scale + misalignment to the accel frame). Gravity g = "
    << log.meta.gravity_mps2 << " m/s^2.\n\n";
  m << "- initial rest: detected " << diag.initial_rest_s << " s (" << n_init << " samples; at least "
    << opt.min_initial_rest_s << " s required)\n";
  m << "- static poses: " << diag.intervals.size() << " (threshold " << diag.threshold_factor
    << " x the rest's variance level, window " << opt.window_s << " s, min " << opt.min_static_duration_s << " s)\n";
  m << "- accel residual g - |M (a - b)| RMS: before (raw) " << diag.accel_rms_before << " m/s^2, after "
    << diag.accel_rms_after << " m/s^2 (max " << diag.accel_max_after << ")\n";
  m << "- gyro: gravity direction carried across the motions, RMS angle error: before (M_g = I) "
    << diag.gyro_angle_rms_before * 180.0 / M_PI << " deg, after " << diag.gyro_angle_rms_after * 180.0 / M_PI
    << " deg\n\n";
  m << "## Estimates (1-sigma)\n\n";
  m << "- gyro bias [rad/s]: " << est.gyro_bias_B_radps->transpose() << " +- " << est.gyro_bias_sigma_radps.transpose()
    << " (mean over the " << diag.intervals.size() << " static intervals, " << diag.gyro_bias_samples
    << " samples; sigma = the larger of the white-noise and the between-interval standard errors)\n";
  m << "- accel bias [m/s^2]: " << est.accel_bias_B_mps2->transpose() << " +- " << est.accel_bias_sigma_mps2.transpose()
    << " (Jacobian covariance scaled by the residual variance)\n";
  if (est.accel_matrix) {
    m << "- accel matrix:\n\n```\n" << *est.accel_matrix << "\n```\n";
    m << "  sigma of [sx sy sz mxy mxz myz]: " << best.cov.block<6, 6>(0, 0).diagonal().cwiseSqrt().transpose() << "\n";
  } else {
    m << "- accel matrix: not estimated (identity assumed)\n";
  }
  if (est.gyro_matrix) {
    m << "- gyro matrix:\n\n```\n" << *est.gyro_matrix << "\n```\n";
  } else {
    m << "- gyro matrix: not estimated (identity assumed)\n";
  }
  m << "\n## Warnings\n\n";
  if (res.warnings.empty()) m << "none\n";
  for (const auto& w : res.warnings) m << "- " << w << "\n";
  m << "\n## Solver\n\n- accel: " << diag.accel_summary << "\n- gyro: " << diag.gyro_summary << "\n";
  m << "\nNot estimated in this run: anchors (no UWB in this problem).\n";
  return m.str();
}

}  // namespace

std::vector<double> AccelVarianceLevel(const std::vector<io::ImuSample>& imu, int half_window) {
  const int n = static_cast<int>(imu.size());
  // Prefix sums of a and a^2 per axis, around the first sample to keep the
  // cancellation in E[a^2] - E[a]^2 small.
  const Eigen::Vector3d a0 = imu.front().a_m_B;
  std::vector<Eigen::Vector3d> s1(n + 1, Eigen::Vector3d::Zero()), s2(n + 1, Eigen::Vector3d::Zero());
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = imu[i].a_m_B - a0;
    s1[i + 1] = s1[i] + d;
    s2[i + 1] = s2[i] + d.cwiseProduct(d);
  }
  std::vector<double> level(n);
  for (int i = 0; i < n; ++i) {
    const int lo = std::max(0, i - half_window);
    const int hi = std::min(n, i + half_window + 1);
    const double m = hi - lo;
    const Eigen::Vector3d mean = (s1[hi] - s1[lo]) / m;
    const Eigen::Vector3d var = ((s2[hi] - s2[lo]) / m - mean.cwiseProduct(mean)).cwiseMax(0.0);
    level[i] = var.norm();
  }
  return level;
}

std::vector<StaticInterval> DetectStaticIntervals(const std::vector<io::ImuSample>& imu,
                                                  const std::vector<double>& level, double threshold, int min_samples) {
  std::vector<StaticInterval> out;
  const int n = static_cast<int>(imu.size());
  int i = 0;
  while (i < n) {
    if (level[i] >= threshold) {
      ++i;
      continue;
    }
    int j = i;
    while (j < n && level[j] < threshold) ++j;
    if (j - i >= min_samples) {
      StaticInterval s;
      s.begin = i;
      s.end = j;
      for (int k = i; k < j; ++k) s.a_mean_B += imu[k].a_m_B;
      s.a_mean_B /= (j - i);
      out.push_back(s);
    }
    i = j;
  }
  return out;
}

ImuStaticOutput RunImuStaticCalibration(const io::FlightLog& log, const ImuStaticOptions& opt) {
  const std::string file = log.folder.empty() ? "imu.csv" : log.folder + "/imu.csv";
  const auto& imu = log.imu;
  if (imu.size() < 100) throw io::InputError(file, 0, "", "IMU static calibration needs imu.csv (>= 100 samples)");
  const double g = log.meta.gravity_mps2;
  ImuStaticOutput out;
  ImuStaticDiagnostics& diag = out.diagnostics;
  CalibrationResult& res = out.result;
  res.method = "imu-static";
  const double dt = MedianPeriod(imu, file);

  // Initial rest: its first min_initial_rest_s seconds must be still; it then
  // extends while the variance level stays near their reference.
  const int n_min = MinimalRestSamples(imu, opt, file);
  const int half = std::max(1, static_cast<int>(std::lround(0.5 * opt.window_s / dt)));
  const std::vector<double> level = AccelVarianceLevel(imu, half);
  CheckStillStart(imu, level, n_min, opt, file);
  const InitialRest rest = ExtendInitialRest(level, n_min, half);
  diag.initial_rest_s = imu[rest.n_init - 1].t_s - imu.front().t_s + dt;
  const int min_samples = std::max(2, static_cast<int>(std::lround(opt.min_static_duration_s / dt)));
  ChooseStaticPoses(imu, level, rest.ref, min_samples, g, opt, file, diag);

  ImuEstimate est;
  const GyroBias gb = GyroBiasFromIntervals(imu, diag.intervals, half);
  const Eigen::Vector3d w_mean = gb.mean;
  est.gyro_bias_B_radps = gb.mean;
  est.gyro_bias_sigma_radps = gb.sigma;
  diag.gyro_bias_samples = gb.samples;
  const AccelFit best = FitAccel(diag.intervals, g, opt, true);
  diag.accel_summary = best.summary;
  double ss0 = 0.0;
  for (const auto& p : diag.intervals) ss0 += std::pow(g - p.a_mean_B.norm(), 2);
  diag.accel_rms_before = std::sqrt(ss0 / diag.intervals.size());
  diag.accel_rms_after = best.rms;
  diag.accel_max_after = best.max_abs;
  const Eigen::Matrix3d M_a = AccelMatrix(best.m);
  est.accel_bias_B_mps2 = best.b_a;
  est.accel_bias_sigma_mps2 = best.cov.block<3, 3>(6, 6).diagonal().cwiseSqrt();
  if (opt.estimate_accel_matrix) est.accel_matrix = M_a;
  if (!best.cov_ok) res.warnings.push_back("accelerometer covariance could not be computed (rank deficient poses)");

  // Gravity directions of the poses in the calibrated accelerometer frame.
  std::vector<Eigen::Vector3d> u;
  for (const auto& p : diag.intervals) u.push_back((M_a * (p.a_mean_B - best.b_a)).normalized());
  double gm[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  diag.gyro_angle_rms_before = GravityCarryAngleRms(imu, diag.intervals, u, w_mean, gm);
  if (opt.estimate_gyro_matrix) {
    diag.gyro_summary = FitGyroMatrix(imu, diag.intervals, u, w_mean, opt, gm);
    est.gyro_matrix = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(gm);
    const int n_res = 3 * (static_cast<int>(u.size()) - 1);
    if (n_res < 3 * 9) res.warnings.push_back("few motions between poses: gyro matrix weakly determined");
  }
  diag.gyro_angle_rms_after = GravityCarryAngleRms(imu, diag.intervals, u, w_mean, gm);
  res.imu = est;
  if (const auto w = SpanWarning(u)) res.warnings.push_back(*w);
  res.report_markdown = ImuStaticReport(log, opt, rest.n_init, best, out);
  return out;
}

}  // namespace quadsmc::calibration
