#include "quadsmc/calibration/flight_calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <sstream>

#include <ceres/ceres.h>

#include <Eigen/SVD>

#include "quadsmc/calibration/flight_residuals.h"
#include "quadsmc/calibration/jacobian_covariance.h"
#include "quadsmc/calibration/range_residuals.h"
#include "quadsmc/core/estimation/multilateration.h"
#include "quadsmc/core/so3.h"

namespace quadsmc::calibration {
namespace {

struct RangeObs {
  int keyframe{};
  int anchor{};  // index into log.anchors
  double range{};
  // The IMU from the keyframe to the range time, as indices into log.imu (a
  // long log holds millions of ranges; the steps are made again when needed):
  // full steps over samples [imu_from, imu_to), then a step of tail_dt_s [s]
  // on sample imu_to when the range falls after it (tail_dt_s > 0).
  int imu_from{};
  int imu_to{};
  double tail_dt_s{};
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

// Appends the full midpoint steps over samples [from, to) to `steps`.
void AppendSteps(const std::vector<io::ImuSample>& imu, int from, int to, std::vector<ImuStep>* steps) {
  for (int k = from; k < to; ++k) {
    steps->push_back({0.5 * (imu[k].w_m_B + imu[k + 1].w_m_B), 0.5 * (imu[k].a_m_B + imu[k + 1].a_m_B),
                      imu[k + 1].t_s - imu[k].t_s});
  }
}

// Full midpoint steps over samples [from, to).
std::vector<ImuStep> Steps(const std::vector<io::ImuSample>& imu, int from, int to) {
  std::vector<ImuStep> s;
  s.reserve(std::max(0, to - from));
  AppendSteps(imu, from, to, &s);
  return s;
}

// The steps of RangeObs `o`: full steps from its keyframe, then the partial
// step to the range time. Written into `steps` (reused across ranges).
void RangeSteps(const std::vector<io::ImuSample>& imu, const RangeObs& o, std::vector<ImuStep>* steps) {
  steps->clear();
  AppendSteps(imu, o.imu_from, o.imu_to, steps);
  if (o.tail_dt_s > 0.0) steps->push_back({imu[o.imu_to].w_m_B, imu[o.imu_to].a_m_B, o.tail_dt_s});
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
  mo.range_sigma_m = 0.3;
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

// White-noise density [unit/sqrt(Hz)] of one IMU channel from its second
// differences over the whole log: for white noise of per-sample sigma s,
// x[k+1] - 2 x[k] + x[k-1] has variance 6 s^2, while a smooth motion adds
// only its third derivative times dt^2 (the MAD keeps manoeuvres out).
// Vibration counts as noise here, which is what the IMU factors must allow.
double SecondDifferenceDensity(const std::vector<io::ImuSample>& imu, bool gyro, double dt) {
  std::vector<double> per_axis;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> d2;
    d2.reserve(imu.size());
    for (std::size_t k = 1; k + 1 < imu.size(); ++k) {
      const auto x = [&](std::size_t i) { return gyro ? imu[i].w_m_B[axis] : imu[i].a_m_B[axis]; };
      d2.push_back(x(k + 1) - 2.0 * x(k) + x(k - 1));
    }
    per_axis.push_back(Summarise(d2).robust_sigma / std::sqrt(6.0));
  }
  const double rms =
      std::sqrt((per_axis[0] * per_axis[0] + per_axis[1] * per_axis[1] + per_axis[2] * per_axis[2]) / 3.0);
  return rms * std::sqrt(dt);
}

// The IMU noise model the factors use, and the gyro bias to start from.
struct ImuNoise {
  double n_g{}, n_a{};  // [rad/s/sqrt(Hz)], [m/s^2/sqrt(Hz)]
  Eigen::Vector3d b_g0{Eigen::Vector3d::Zero()};
  bool rest_is_still{false};
};

// Densities not given: from the second differences of the whole log (sensor
// noise plus flight vibration), at least those of the initial rest when
// there is one; the gyro bias starts at the rest's mean rate.
ImuNoise EstimateImuNoise(const std::vector<io::ImuSample>& imu, double dt, const FlightOptions& opt) {
  const int n_imu = static_cast<int>(imu.size());
  int n_rest = 0;
  while (n_rest < n_imu && imu[n_rest].t_s - imu.front().t_s < opt.initial_static_duration_s) ++n_rest;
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
  ImuNoise noise;
  noise.rest_is_still = n_rest >= 20 && a_var.cwiseSqrt().maxCoeff() < 0.2;
  const auto density = [&](double given, bool gyro, const Eigen::Vector3d& rest_var, double fallback) {
    if (given > 0.0) return given;
    double n = SecondDifferenceDensity(imu, gyro, dt);
    if (noise.rest_is_still) n = std::max(n, std::sqrt(rest_var.mean() * dt));
    return n > 0.0 ? n : fallback;
  };
  noise.n_g =
      density(opt.gyro_noise_density_radps_per_sqrthz, true, w_var, opt.fallback_gyro_noise_density_radps_per_sqrthz);
  noise.n_a =
      density(opt.accel_noise_density_mps2_per_sqrthz, false, a_var, opt.fallback_accel_noise_density_mps2_per_sqrthz);
  if (noise.rest_is_still) noise.b_g0 = w_mean;
  return noise;
}

// Keyframes on every `stride`-th IMU sample over the span covered by ranges.
std::vector<Keyframe> PlaceKeyframes(const io::FlightLog& log, int stride, double keyframe_dt) {
  const auto& imu = log.imu;
  const double t_lo = std::max(imu.front().t_s, log.uwb.front().t_s);
  const double t_hi = std::min(imu.back().t_s, log.uwb.back().t_s);
  std::vector<Keyframe> kf;
  for (int i = 0; i < static_cast<int>(imu.size()); i += stride) {
    if (imu[i].t_s < t_lo - keyframe_dt) continue;
    if (imu[i].t_s > t_hi + keyframe_dt) break;
    Keyframe k;
    k.imu_index = i;
    k.t = imu[i].t_s;
    kf.push_back(k);
  }
  return kf;
}

// Each range attached to the keyframe before it, with the IMU steps from the
// keyframe to the range time; ranges outside the keyframes are counted.
std::vector<RangeObs> AttachRanges(const io::FlightLog& log, const std::vector<Keyframe>& kf, int& n_dropped) {
  const auto& imu = log.imu;
  const int n_imu = static_cast<int>(imu.size());
  const int n_kf = static_cast<int>(kf.size());
  std::vector<RangeObs> obs;
  int k = 0;
  for (const auto& u : log.uwb) {
    if (u.t_s < kf.front().t || u.t_s >= kf.back().t) {
      ++n_dropped;
      continue;
    }
    while (k + 1 < n_kf && kf[k + 1].t <= u.t_s) ++k;
    RangeObs o;
    o.keyframe = k;
    o.anchor = log.AnchorIndex(u.anchor);
    o.range = u.range_m;
    int m = kf[k].imu_index;
    while (m + 1 < n_imu && imu[m + 1].t_s <= u.t_s) ++m;
    o.imu_from = kf[k].imu_index;
    o.imu_to = m;
    if (u.t_s > imu[m].t_s) o.tail_dt_s = u.t_s - imu[m].t_s;
    obs.push_back(std::move(o));
  }
  return obs;
}

// Keyframe positions by multilateration of the ranges within 0.15 s (prior anchors).
void InitialPositions(const io::FlightLog& log, std::vector<Keyframe>& kf) {
  std::vector<Eigen::Vector3d> prior_p_WA;
  for (const auto& a : log.anchors) prior_p_WA.push_back(a.p_WA);
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (const auto& a : log.anchors) p += a.p_WA / static_cast<double>(log.anchors.size());
  std::size_t lo = 0;
  for (auto& k : kf) {
    std::vector<std::vector<double>> rs(log.anchors.size());
    while (lo < log.uwb.size() && log.uwb[lo].t_s < k.t - 0.15) ++lo;
    for (std::size_t i = lo; i < log.uwb.size() && log.uwb[i].t_s <= k.t + 0.15; ++i) {
      rs[log.AnchorIndex(log.uwb[i].anchor)].push_back(log.uwb[i].range_m);
    }
    p = MultilaterateNear(rs, prior_p_WA, p);
    k.p_WB = p;
  }
}

// Moving average of the keyframe positions over +-half keyframes.
std::vector<Eigen::Vector3d> SmoothedPositions(const std::vector<Keyframe>& kf, int half) {
  const int n_kf = static_cast<int>(kf.size());
  std::vector<Eigen::Vector3d> ps(n_kf);
  for (int k = 0; k < n_kf; ++k) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    int n = 0;
    for (int j = std::max(0, k - half); j <= std::min(n_kf - 1, k + half); ++j, ++n) s += kf[j].p_WB;
    ps[k] = s / n;
  }
  return ps;
}

// Velocities by central differences of the smoothed positions.
void InitialVelocities(const std::vector<Eigen::Vector3d>& ps, std::vector<Keyframe>& kf) {
  const int n_kf = static_cast<int>(kf.size());
  for (int k = 0; k < n_kf; ++k) {
    const int a = std::max(0, k - 1), b = std::min(n_kf - 1, k + 1);
    kf[k].v_WB_W = (ps[b] - ps[a]) / (kf[b].t - kf[a].t);
  }
}

// Attitudes: relative rotations from the gyro, then the initial attitude that
// best maps the body specific force onto a_W + g e3 (Kabsch), over <= 30 s.
// With `q_first` (a window after the first), the first keyframe's attitude is given instead.
void InitialAttitudes(const std::vector<io::ImuSample>& imu, const std::vector<Eigen::Vector3d>& ps, int half,
                      int stride, double g, const Eigen::Vector3d& b_g, const Eigen::Vector3d& b_a,
                      const Eigen::Quaterniond* q_first, std::vector<Keyframe>& kf) {
  const int n_kf = static_cast<int>(kf.size());
  const int n_imu = static_cast<int>(imu.size());
  std::vector<Eigen::Matrix3d> R_rel(n_kf, Eigen::Matrix3d::Identity());
  for (int k = 1; k < n_kf; ++k) {
    Eigen::Matrix3d R = R_rel[k - 1];
    for (const auto& s : Steps(imu, kf[k - 1].imu_index, kf[k].imu_index)) {
      R = R * ExpSO3(Eigen::Vector3d((s.w_m_B - b_g) * s.dt));
    }
    R_rel[k] = R;
  }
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
  if (q_first != nullptr) {
    kf[0].q_WB = *q_first;
    for (int k = 1; k < n_kf; ++k) kf[k].q_WB = Eigen::Quaterniond(q_first->toRotationMatrix() * R_rel[k]).normalized();
    return;
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d R0 = svd.matrixV() * D * svd.matrixU().transpose();
  for (int k = 0; k < n_kf; ++k) kf[k].q_WB = Eigen::Quaterniond(R0 * R_rel[k]).normalized();
}

// Every unknown of the problem, in memory whose addresses Ceres holds.
struct FlightState {
  std::vector<Keyframe> kf;
  std::vector<Eigen::Vector3d> p_WA;
  std::vector<double> bias;  // [0] when shared
  double b_aa{0.0};
  Eigen::Vector3d dtag_B{Eigen::Vector3d::Zero()};
  Eigen::Vector3d b_g{Eigen::Vector3d::Zero()}, b_a{Eigen::Vector3d::Zero()};
  double* BiasOf(BiasModel model, int a) { return model == BiasModel::kPerAnchor ? &bias[a] : &bias[0]; }
};

// How the marginal information of the flight problem is summed: a residual block here holds the
// ranges of one keyframe interval and anchor (about 20), so 1024 blocks per evaluation keep the
// Jacobian chunk near 3 MB (16,384, the general default, held about 55 MB of it on a 300 s window).
MarginalCovarianceOptions FlightInformationOptions() {
  MarginalCovarianceOptions o;
  o.residual_blocks_per_evaluation = 1024;
  return o;
}

// The calibration unknowns of `x` that the model estimates, in a fixed order: the anchors not held
// fixed, the range bias (one or per anchor), the gyro and accelerometer biases, the tag offset.
std::vector<double*> CalibrationBlocks(const io::FlightLog& log, const FlightOptions& opt, FlightState& x) {
  std::vector<double*> blocks;
  for (std::size_t a = 0; a < log.anchors.size(); ++a) {
    if (log.anchors[a].sigma_m > 0.0) blocks.push_back(x.p_WA[a].data());
  }
  if (opt.bias == BiasModel::kShared) blocks.push_back(&x.bias[0]);
  if (opt.bias == BiasModel::kPerAnchor) {
    for (auto& b : x.bias) blocks.push_back(&b);
  }
  blocks.push_back(x.b_g.data());
  blocks.push_back(x.b_a.data());
  if (opt.estimate_tag_offset) blocks.push_back(x.dtag_B.data());
  return blocks;
}

// The unknowns a window hands to the next: the calibration unknowns (CalibrationBlocks) and the
// keyframe on the boundary, the last of the window and the first of the next (position,
// velocity, attitude).
std::vector<double*> CarriedBlocks(const io::FlightLog& log, const FlightOptions& opt, FlightState& x,
                                   Keyframe& boundary) {
  std::vector<double*> blocks = CalibrationBlocks(log, opt, x);
  blocks.push_back(boundary.p_WB.data());
  blocks.push_back(boundary.v_WB_W.data());
  blocks.push_back(boundary.q_WB.coeffs().data());
  return blocks;
}

// What the windows solved so far say about the carried unknowns, as the prior of the next window:
// the cost 1/2 |U d|^2, d = x - x0 on the vectors and d = Minus(q, q0) of Ceres's
// EigenQuaternionManifold (the tangent the information is in) on the attitude, U^T U the marginal
// information of the last window (which held the prior of the windows before it). `index` picks
// the blocks of CarriedBlocks that were in that window's problem; the attitude is the last.
struct WindowPrior {
  std::vector<int> index, size;
  std::vector<double> x0;  // ambient values, block after block
  Eigen::MatrixXd U;
};

// The marginal information of the solved window's carried unknowns, as a prior; false when the
// window's information is singular.
bool MakeWindowPrior(ceres::Problem& problem, const io::FlightLog& log, const FlightOptions& opt, FlightState& x,
                     WindowPrior* prior) {
  const std::vector<double*> blocks = CarriedBlocks(log, opt, x, x.kf.back());
  const MarginalInformation info = MarginalInformationOf(problem, blocks, FlightInformationOptions());
  if (!info.ok) return false;
  WindowPrior p;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    if (info.offset.count(blocks[i]) == 0) continue;  // not in this window's problem (a bias without ranges)
    const int n = problem.ParameterBlockSize(blocks[i]);
    p.index.push_back(static_cast<int>(i));
    p.size.push_back(n);
    p.x0.insert(p.x0.end(), blocks[i], blocks[i] + n);
  }
  // U = sqrt(Lambda) V^T from S = V Lambda V^T (eigenvalues below zero by rounding clipped).
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(info.S);
  if (eig.info() != Eigen::Success) return false;
  p.U = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * eig.eigenvectors().transpose();
  *prior = std::move(p);
  return true;
}

// 1/2 |U d|^2 of a WindowPrior over its blocks, in their order (the last is the attitude).
struct WindowPriorResidual {
  const WindowPrior& prior;
  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    const std::size_t n_blocks = prior.size.size();
    std::vector<T> d;
    std::size_t at = 0;
    for (std::size_t b = 0; b + 1 < n_blocks; ++b) {
      for (int k = 0; k < prior.size[b]; ++k) d.push_back(parameters[b][k] - prior.x0[at + k]);
      at += prior.size[b];
    }
    // Minus(q, q0) = Log(q q0^-1), Log(w, v) = atan2(|v|, w) v / |v| (Ceres's quaternion tangent).
    const T* q = parameters[n_blocks - 1];  // x, y, z, w (Eigen's storage)
    const double* q0 = &prior.x0[at];
    const Eigen::Quaternion<T> dq = Eigen::Map<const Eigen::Quaternion<T>>(q) *
                                    Eigen::Quaterniond(q0[3], -q0[0], -q0[1], -q0[2]).cast<T>();
    const Eigen::Matrix<T, 3, 1> v = dq.vec();
    const T sin_half_sq = v.squaredNorm();
    // Near the identity, atan2(|v|, w) / |v| -> 1 / w (the derivative stays finite at v = 0).
    const T scale = sin_half_sq > T(1e-24) ? ceres::atan2(ceres::sqrt(sin_half_sq), dq.w()) / ceres::sqrt(sin_half_sq)
                                            : T(1.0) / dq.w();
    for (int k = 0; k < 3; ++k) d.push_back(scale * v[k]);
    for (Eigen::Index i = 0; i < prior.U.rows(); ++i) {
      T r(0.0);
      for (Eigen::Index j = 0; j < prior.U.cols(); ++j) r += prior.U(i, j) * d[j];
      residuals[i] = r;
    }
    return true;
  }
};

ceres::CostFunction* MakeWindowPriorCost(const WindowPrior& prior) {
  auto* cost = new ceres::DynamicAutoDiffCostFunction<WindowPriorResidual, 10>(new WindowPriorResidual{prior});
  for (int n : prior.size) cost->AddParameterBlock(n);
  cost->SetNumResiduals(static_cast<int>(prior.U.rows()));
  return cost;
}

// The range increments at the current IMU biases.
void UpdateIncrements(const io::FlightLog& log, const FlightState& x, std::vector<RangeObs>& obs) {
  std::vector<ImuStep> steps;
  for (auto& o : obs) {
    RangeSteps(log.imu, o, &steps);
    const Preintegrated<double> d = Preintegrate<double>(steps, x.b_g.data(), x.b_a.data());
    o.dq = d.dq;
    o.dp = d.dp;
    o.tau = d.dt;
  }
}

// Range residuals [m] (unwhitened) at the current state.
std::vector<double> RangeResiduals(const io::FlightLog& log, const FlightOptions& opt, const std::vector<RangeObs>& obs,
                                   FlightState& x) {
  std::vector<double> e(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const auto& o = obs[i];
    const Keyframe& k = x.kf[o.keyframe];
    FlightRangeFactor f(o.dq, o.dp, o.tau, log.meta.gravity_mps2, log.meta.tag_offset_B_m, o.range, 1.0);
    f(k.p_WB.data(), k.v_WB_W.data(), k.q_WB.coeffs().data(), x.p_WA[o.anchor].data(), x.BiasOf(opt.bias, o.anchor),
      x.dtag_B.data(), &e[i]);
  }
  return e;
}

// The range factors, one residual block per keyframe and anchor (each
// range through the robust loss inside it): the ranges of keyframe k are
// consecutive in `obs`, in time order, and stay in that order per anchor.
void AddRangeGroups(const io::FlightLog& log, const FlightOptions& opt, const std::vector<RangeObs>& obs,
                    const std::vector<double>& sigma_a, FlightState& x, ceres::Problem& problem) {
  std::vector<std::vector<GroupedRange>> per_anchor(log.anchors.size());
  for (std::size_t begin = 0; begin < obs.size();) {
    const int k = obs[begin].keyframe;
    std::size_t end = begin;
    for (; end < obs.size() && obs[end].keyframe == k; ++end) {
      const RangeObs& o = obs[end];
      per_anchor[o.anchor].push_back({o.dq, o.dp, o.tau, o.range});
    }
    Keyframe& kf = x.kf[k];
    for (std::size_t a = 0; a < per_anchor.size(); ++a) {
      if (per_anchor[a].empty()) continue;
      const int anchor = static_cast<int>(a);
      problem.AddResidualBlock(new FlightRangeGroupCost(std::move(per_anchor[a]), log.meta.gravity_mps2,
                                                        log.meta.tag_offset_B_m, sigma_a[a], opt.loss,
                                                        opt.loss_scale_sigmas),
                               nullptr, kf.p_WB.data(), kf.v_WB_W.data(), kf.q_WB.coeffs().data(),
                               x.p_WA[anchor].data(), x.BiasOf(opt.bias, anchor), x.dtag_B.data());
      per_anchor[a].clear();
    }
    begin = end;
  }
}

// The Ceres problem: IMU factors, range factors under the robust loss,
// anchor-to-anchor ranges, anchor priors, the gauge, and the fixed blocks.
// Anchor a's ranges are whitened by sigma_per_anchor[a], the anchor-to-anchor ranges by `sigma`.
// With `prior` (a window after the first), the posterior of the windows before replaces the
// anchor priors and the gauge (both are part of it).
std::unique_ptr<ceres::Problem> BuildProblem(const io::FlightLog& log, const FlightOptions& opt,
                                             const std::vector<RangeObs>& obs, const ImuNoise& noise, double sigma,
                                             const std::vector<double>& sigma_per_anchor, FlightState& x,
                                             const WindowPrior* prior) {
  const auto& imu = log.imu;
  const double g = log.meta.gravity_mps2;
  const int n_kf = static_cast<int>(x.kf.size());
  const int n_anchors = static_cast<int>(log.anchors.size());
  auto problem = std::make_unique<ceres::Problem>();
  for (int k = 0; k + 1 < n_kf; ++k) {
    Keyframe& a = x.kf[k];
    Keyframe& b = x.kf[k + 1];
    problem->AddResidualBlock(
        ImuFactor::Create(Linearise(Steps(imu, a.imu_index, b.imu_index), x.b_g, x.b_a), g, noise.n_g, noise.n_a),
        nullptr, a.p_WB.data(), a.v_WB_W.data(), a.q_WB.coeffs().data(), b.p_WB.data(), b.v_WB_W.data(),
        b.q_WB.coeffs().data(), x.b_g.data(), x.b_a.data());
  }
  for (auto& k : x.kf) problem->SetManifold(k.q_WB.coeffs().data(), new ceres::EigenQuaternionManifold);
  AddRangeGroups(log, opt, obs, sigma_per_anchor, x, *problem);
  if (log.anchor_ranges) {
    for (const auto& r : *log.anchor_ranges) {
      problem->AddResidualBlock(new AnchorAnchorRangeCost(r.range_m, sigma, opt.loss, opt.loss_scale_sigmas), nullptr,
                                x.p_WA[log.AnchorIndex(r.a)].data(), x.p_WA[log.AnchorIndex(r.b)].data(), &x.b_aa);
    }
  }
  std::vector<double*> anchor_blocks;
  std::vector<Eigen::Vector3d> p_prior;
  for (int a = 0; a < n_anchors; ++a) {
    double* p = x.p_WA[a].data();
    anchor_blocks.push_back(p);
    p_prior.push_back(log.anchors[a].p_WA);
    if (!problem->HasParameterBlock(p)) problem->AddParameterBlock(p, 3);
    if (log.anchors[a].sigma_m <= 0.0) {
      problem->SetParameterBlockConstant(p);
    } else if (opt.anchor_prior_sigma_scale > 0.0 && prior == nullptr) {
      problem->AddResidualBlock(
          VectorPriorResidual<3>::Create(log.anchors[a].p_WA, log.anchors[a].sigma_m * opt.anchor_prior_sigma_scale),
          nullptr, p);
    }
  }
  if (prior == nullptr) {
    // Gauge: origin and heading of W = those of the prior anchor set (0.1 mm stiff).
    problem->AddResidualBlock(AnchorGaugeResidual::Create(p_prior, 1e-4), nullptr, anchor_blocks);
  } else {
    const std::vector<double*> all = CarriedBlocks(log, opt, x, x.kf.front());
    std::vector<double*> blocks;
    for (int i : prior->index) blocks.push_back(all[i]);
    problem->AddResidualBlock(MakeWindowPriorCost(*prior), nullptr, blocks);
  }
  if (opt.bias == BiasModel::kNone) problem->SetParameterBlockConstant(&x.bias[0]);
  if (!opt.estimate_tag_offset) {
    problem->SetParameterBlockConstant(x.dtag_B.data());
  } else if (opt.tag_offset_prior_sigma_m > 0.0 && prior == nullptr) {
    problem->AddResidualBlock(VectorPriorResidual<3>::Create(Eigen::Vector3d::Zero(), opt.tag_offset_prior_sigma_m),
                              nullptr, x.dtag_B.data());
  }
  return problem;
}

// The range sigmas of one solver pass: the robust sigma (1.4826 MAD) of all
// range residuals, and per anchor that of its own residuals (the common one for
// an anchor with fewer than kMinRangesForOwnSigma, or for all when `per_anchor`
// is false). Anchors differ: on the real filtering2 log the four below the
// flight scatter 9.2-11.5 cm and the four above it 5.3-5.6 cm, and one common
// sigma weighs the noisier anchors as much as the cleaner ones.
struct RangeSigmas {
  double common{};
  std::vector<double> per_anchor;
};
constexpr int kMinRangesForOwnSigma = 50;  // the MAD of n Gaussian samples spreads by sqrt(1.36 / n): 16 % at 50

RangeSigmas EstimateRangeSigmas(const std::vector<RangeObs>& obs, const std::vector<double>& e, std::size_t n_anchors,
                                bool per_anchor) {
  RangeSigmas s;
  s.common = std::max(Summarise(e).robust_sigma, 1e-3);
  s.per_anchor.assign(n_anchors, s.common);
  if (!per_anchor) return s;
  std::vector<std::vector<double>> series(n_anchors);
  for (std::size_t i = 0; i < obs.size(); ++i) series[obs[i].anchor].push_back(e[i]);
  for (std::size_t a = 0; a < n_anchors; ++a) {
    if (static_cast<int>(series[a].size()) >= kMinRangesForOwnSigma)
      s.per_anchor[a] = std::max(Summarise(series[a]).robust_sigma, 1e-3);
  }
  return s;
}

// The largest relative change from (common, per_anchor) to `s`.
double RelativeChange(const RangeSigmas& s, double common, const std::vector<double>& per_anchor) {
  double change = std::abs(s.common - common) / common;
  for (std::size_t a = 0; a < per_anchor.size(); ++a)
    change = std::max(change, std::abs(s.per_anchor[a] - per_anchor[a]) / per_anchor[a]);
  return change;
}

// Two solver passes: a coarse one (a few iterations at a conservative sigma),
// then one with the re-estimated range sigma and the increments at the new
// IMU bias. Returns the final problem (for the covariance).
// `windowed`: a window of a long log, whose range sigma is re-estimated until it changes by
// less than 2 % (at most 4 passes): a short window's first pass lands less close than a whole
// log's, and the sigma weighs what the window hands to the next.
std::unique_ptr<ceres::Problem> SolveFlight(const io::FlightLog& log, const FlightOptions& opt, const ImuNoise& noise,
                                            const WindowPrior* prior, bool windowed, std::vector<RangeObs>& obs,
                                            FlightState& x, FlightDiagnostics& diag) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool auto_sigma = opt.range_sigma_m <= 0.0;
  double sigma = auto_sigma ? std::max(diag.before.robust_sigma, 0.05) : opt.range_sigma_m;
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Summary summary;
  const int max_passes = windowed && auto_sigma ? 4 : 2;
  std::vector<double> sigma_a(log.anchors.size(), sigma);
  for (int pass = 0; pass < max_passes; ++pass) {
    if (pass > 0) {
      UpdateIncrements(log, x, obs);
      if (auto_sigma) {
        const RangeSigmas s = EstimateRangeSigmas(obs, RangeResiduals(log, opt, obs, x), sigma_a.size(),
                                                  opt.per_anchor_range_sigma);
        if (pass >= 2 && RelativeChange(s, sigma, sigma_a) < 0.02) break;  // the last problem stands
        sigma = s.common;
        sigma_a = s.per_anchor;
      }
    }
    problem.reset();  // one problem in memory at a time
    problem = BuildProblem(log, opt, obs, noise, sigma, sigma_a, x, prior);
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
  diag.range_sigma_per_anchor = sigma_a;
  if (!summary.IsSolutionUsable())
    throw std::runtime_error("flight calibration: solver failed: " + diag.solver_summary);
  return problem;
}

// Marginal sigmas of the calibration unknowns (trajectory marginalised): the
// Schur complement of the information onto them, with H kept sparse, so a
// long log costs memory for its keyframes and not for its millions of ranges
// (a sparse QR of the whole Jacobian, Ceres' covariance, took about 0.3 kB per range).
class FlightCovariance {
 public:
  FlightCovariance(ceres::Problem& problem, const io::FlightLog& log, const FlightOptions& opt, FlightState& x)
      : problem_(problem), cov_(MarginalCovariance(problem, CalibrationBlocks(log, opt, x), FlightInformationOptions())) {}
  bool ok() const { return cov_.ok; }
  // NaN when the covariance failed, 0 for a fixed or absent block.
  Eigen::VectorXd Sigma(double* b, int n) const {
    Eigen::VectorXd s = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
    if (!cov_.ok) return s;
    if (!problem_.HasParameterBlock(b) || problem_.IsParameterBlockConstant(b)) return Eigen::VectorXd::Zero(n);
    for (int k = 0; k < n; ++k) s[k] = cov_.Sigma(b, k);
    return s;
  }

 private:
  ceres::Problem& problem_;
  JacobianCovariance cov_;
};

// Ranges further than outlier_sigmas robust sigmas from the median, per anchor.
std::vector<int> OutliersPerAnchor(const std::vector<RangeObs>& obs, const std::vector<double>& e,
                                   const ResidualStats& stats, double outlier_sigmas, int n_anchors) {
  std::vector<int> n(n_anchors, 0);
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (std::abs(e[i] - stats.median) > outlier_sigmas * stats.robust_sigma) ++n[obs[i].anchor];
  }
  return n;
}

// Per anchor, the integrated autocorrelation time of its range residuals in
// time order (all 1 when `correlated` is false).
std::vector<double> AutocorrelationTimes(const std::vector<RangeObs>& obs, const std::vector<double>& e, int n_anchors,
                                         bool correlated) {
  std::vector<double> tau(n_anchors, 1.0);
  if (!correlated) return tau;
  std::vector<std::vector<double>> series(n_anchors);
  for (std::size_t i = 0; i < obs.size(); ++i) series[obs[i].anchor].push_back(e[i]);
  for (int a = 0; a < n_anchors; ++a) {
    if (series[a].size() > 2) tau[a] = IntegratedAutocorrelationTime(series[a]);
  }
  return tau;
}

// One solve of candidate c, warm-started from the state x of the given
// model's fit, at that fit's range sigma (one sigma for every candidate, so
// that their costs compare), and its score.
void ScoreCandidate(const io::FlightLog& log, const FlightOptions& opt, const ImuNoise& noise,
                    const std::vector<RangeObs>& obs, double sigma, double tau, FlightState x, FlightModelScore& c) {
  FlightOptions oc = opt;
  oc.bias = c.bias;
  oc.estimate_tag_offset = c.tag_offset;
  if (c.bias == BiasModel::kNone) std::fill(x.bias.begin(), x.bias.end(), 0.0);
  if (c.bias == BiasModel::kPerAnchor) std::fill(x.bias.begin(), x.bias.end(), x.bias[0]);
  if (!c.tag_offset) x.dtag_B.setZero();
  const std::unique_ptr<ceres::Problem> problem =
      BuildProblem(log, oc, obs, noise, sigma, std::vector<double>(log.anchors.size(), sigma), x, nullptr);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = opt.max_iterations;
  so.num_threads = opt.num_threads;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-8;
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem.get(), &summary);
  const std::vector<double> e = RangeResiduals(log, oc, obs, x);
  c.range_cost = 0.0;
  for (double ei : e) c.range_cost += RobustCost(opt.loss, opt.loss_scale_sigmas, ei / sigma);
  c.other_cost = summary.final_cost - c.range_cost;
  const double n_eff = static_cast<double>(e.size()) / tau;
  c.score = 2.0 * (c.range_cost / tau + c.other_cost) + c.n_parameters * std::log(n_eff);
  c.range_sigma_m = Summarise(e).robust_sigma;
}

// Every candidate scored from the given model's fit x; the first with the
// lowest score is marked chosen. The range residuals of n ranges with a mean
// autocorrelation time tau carry about n / tau independent values: their
// cost is divided by tau (the log-likelihood of n / tau independent
// residuals) and the Bayesian penalty is ln(n / tau) per parameter. The
// anchors' priors stay in the cost, so a model that fits the ranges by
// moving anchors away from the tape measure pays for it.
std::vector<FlightModelScore> SelectFlightModel(const io::FlightLog& log, const FlightOptions& opt,
                                                const ImuNoise& noise, const std::vector<RangeObs>& obs, FlightState& x,
                                                double sigma) {
  const int n_anchors = static_cast<int>(log.anchors.size());
  const std::vector<double> e = RangeResiduals(log, opt, obs, x);
  double tau = 0.0;
  for (double t : AutocorrelationTimes(obs, e, n_anchors, opt.correlated_residuals)) tau += t / n_anchors;
  tau = std::max(tau, 1.0);
  std::vector<FlightModelScore> scores = FlightModelCandidates(n_anchors);
  for (auto& c : scores) ScoreCandidate(log, opt, noise, obs, sigma, tau, x, c);
  // A later candidate replaces the current choice only when its score is
  // lower by more than kMargin: a BIC difference above 10 is "very strong"
  // evidence (Kass and Raftery 1995). A smaller margin is not enough here:
  // a common bias trades with all anchors moving along their lines of sight,
  // so "no bias" fits almost as well and wins by its one-parameter penalty
  // ln(n / tau) alone (measured on simulated flights with a 10 cm bias).
  constexpr double kMargin = 10.0;
  std::size_t best = 0;
  for (std::size_t i = 1; i < scores.size(); ++i) {
    if (scores[i].score < scores[best].score - kMargin) best = i;
  }
  scores[best].chosen = true;
  return scores;
}

// A warning when some anchor ends farther from anchors.yaml than its prior
// allows: more than kPriorSigmas prior sigmas on an axis. With a Gaussian prior
// of the stated sigma that has a probability of about 6e-7 per axis, so the
// data and the prior disagree: either the prior's sigmas are too small, or the
// flight leaves the problem nearly unobservable (measured: flights that never
// change their yaw gave metres-wrong anchors and accelerometer biases of a few
// m/s^2, presumably a constant tilt trading with the horizontal accelerometer
// bias; docs/calibration.md, "Not done"). Empty when every anchor is within it.
std::string PriorDisagreement(const io::FlightLog& log, const FlightState& x) {
  constexpr double kPriorSigmas = 5.0;
  std::ostringstream w;
  int n = 0;
  double worst = 0.0;
  for (std::size_t a = 0; a < log.anchors.size(); ++a) {
    const io::AnchorPrior& prior = log.anchors[a];
    if (prior.sigma_m <= 0.0) continue;  // held fixed
    const double sigmas = (x.p_WA[a] - prior.p_WA).cwiseAbs().maxCoeff() / prior.sigma_m;
    if (sigmas <= kPriorSigmas) continue;
    w << (n++ == 0 ? "" : ", ") << prior.id;
    worst = std::max(worst, sigmas);
  }
  if (n == 0) return "";
  std::ostringstream msg;
  msg << "anchor" << (n > 1 ? "s " : " ") << w.str() << " moved more than " << kPriorSigmas
      << " prior sigmas from anchors.yaml (up to " << std::setprecision(3) << worst
      << "): either the prior sigmas are too small, or the flight does not determine the anchors (a flight "
         "without yaw changes lets tilt trade with the accelerometer bias); do not use this result without a check";
  return msg.str();
}

// Anchors, range bias, IMU biases and the range model, with their sigmas. An
// anchor's position is determined by its own ranges (the prior is ~20x
// weaker), so n / tau_a independent ranges widen its sigma by sqrt(tau_a);
// a shared bias sees every anchor's ranges: sqrt of the mean tau. The IMU
// biases and the tag offset keep the white-residual sigmas.
void FillResult(const io::FlightLog& log, const FlightOptions& opt, const FlightCovariance& cov,
                const FlightDiagnostics& diag, FlightState& x, CalibrationResult& res) {
  if (!cov.ok()) res.warnings.push_back("covariance could not be computed (rank deficient); sigmas are NaN");
  const std::vector<double>& tau = diag.autocorrelation_time;
  double tau_mean = 0.0;
  for (double t : tau) tau_mean += t / static_cast<double>(tau.size());
  for (std::size_t a = 0; a < log.anchors.size(); ++a) {
    AnchorEstimate e;
    e.id = log.anchors[a].id;
    e.p_WA = x.p_WA[a];
    e.position_sigma_m = cov.Sigma(x.p_WA[a].data(), 3) * std::sqrt(tau[a]);
    if (opt.bias != BiasModel::kNone) {
      double* b = x.BiasOf(opt.bias, static_cast<int>(a));
      e.range_bias_m = *b;
      e.range_bias_sigma_m = cov.Sigma(b, 1)[0] * std::sqrt(opt.bias == BiasModel::kPerAnchor ? tau[a] : tau_mean);
    }
    res.anchors.push_back(e);
  }
  ImuEstimate ie;
  ie.gyro_bias_B_radps = x.b_g;
  ie.gyro_bias_sigma_radps = cov.Sigma(x.b_g.data(), 3);
  ie.accel_bias_B_mps2 = x.b_a;
  ie.accel_bias_sigma_mps2 = cov.Sigma(x.b_a.data(), 3);
  res.imu = ie;
  res.range_model.residual_sigma_m = diag.after.robust_sigma;
  if (opt.estimate_tag_offset) {
    res.range_model.tag_offset_B_m = log.meta.tag_offset_B_m + x.dtag_B;
    res.range_model.tag_offset_sigma_m = cov.Sigma(x.dtag_B.data(), 3);
  }
}

// The Markdown report of a flight self-calibration.
std::string FlightReport(const io::FlightLog& log, const FlightOptions& opt, const ImuNoise& noise, double keyframe_dt,
                         const FlightDiagnostics& diag, const CalibrationResult& res) {
  const int n_anchors = static_cast<int>(log.anchors.size());
  std::ostringstream m;
  m << std::setprecision(4);
  m << "# quadsmc calibration report: flight (self-calibration, no truth)\n\nLog: `" << log.folder << "`\n\n";
  m << "Unknowns: " << diag.n_keyframes << " keyframes (every " << keyframe_dt
    << " s: position, velocity, attitude), anchor positions, range bias ("
    << (opt.bias == BiasModel::kNone     ? "none"
        : opt.bias == BiasModel::kShared ? "shared"
                                         : "per anchor")
    << "), constant gyro and accel biases. Gauge: the centroid and mean heading of the estimated anchors equal those "
       "of anchors.yaml; gravity fixes tilt.\n\n";
  const bool given = opt.gyro_noise_density_radps_per_sqrthz > 0.0 && opt.accel_noise_density_mps2_per_sqrthz > 0.0;
  m << "- IMU noise densities used: gyro " << noise.n_g << " rad/s/sqrt(Hz), accel " << noise.n_a << " m/s^2/sqrt(Hz)"
    << (given ? " (given)" : " (second differences of the log, at least the initial rest's)") << "\n";
  m << "- ranges used " << diag.n_ranges_used << ", outside the IMU span " << diag.n_ranges_dropped << "\n";
  m << "- range sigma used " << diag.range_sigma_used << " m; residual 1.4826 MAD before (initial guess) "
    << diag.before.robust_sigma << " m, after " << diag.after.robust_sigma << " m\n";
  if (opt.per_anchor_range_sigma && opt.range_sigma_m <= 0.0 && !diag.range_sigma_per_anchor.empty()) {
    m << "- ranges weighted per anchor by the robust sigma of its own residuals [cm]:";
    for (std::size_t a = 0; a < diag.range_sigma_per_anchor.size(); ++a)
      m << " " << log.anchors[a].id << ": " << std::setprecision(3) << 100.0 * diag.range_sigma_per_anchor[a];
    m << std::setprecision(4) << "\n";
  }
  if (diag.windows.size() > 1) {
    m << "\n## Windows\n\nThe log is longer than `window_s`: solved in " << diag.windows.size()
      << " windows in time order, each with the calibration posterior of the windows before it as its prior "
         "(the model chosen on the first).\n\n| window | ranges from [s] | to [s] | keyframes | ranges | range sigma "
         "used [cm] | residual 1.4826 MAD [cm] | solver |\n|---|---|---|---|---|---|---|---|\n";
    for (std::size_t w = 0; w < diag.windows.size(); ++w) {
      const FlightWindow& fw = diag.windows[w];
      m << "| " << w + 1 << " | " << fw.t0_s << " | " << fw.t1_s << " | " << fw.n_keyframes << " | " << fw.n_ranges
        << " | " << 100.0 * fw.range_sigma_used_m << " | " << 100.0 * fw.residual_sigma_m << " | " << fw.solver_summary
        << " |\n";
    }
  }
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
      << ", " << e.p_WA.y() << ", " << e.p_WA.z() << " | " << std::setprecision(1) << 100 * e.position_sigma_m.x()
      << ", " << 100 * e.position_sigma_m.y() << ", " << 100 * e.position_sigma_m.z() << " | "
      << 100 * (e.p_WA - p).norm() << " | " << diag.outliers_per_anchor[a] << " |\n";
  }
  m.unsetf(std::ios::floatfield);
  m << std::setprecision(5);
  m << "\nSigmas widened by sqrt(tau), tau the autocorrelation time of each anchor's range residuals"
    << (opt.correlated_residuals ? ":" : " (off: white residuals assumed):");
  for (int a = 0; a < n_anchors; ++a) m << " " << res.anchors[a].id << ": " << diag.autocorrelation_time[a];
  m << "\n";
  if (res.anchors[0].range_bias_m)
    m << "\nRange bias (anchor " << res.anchors[0].id << "): " << *res.anchors[0].range_bias_m << " +- "
      << res.anchors[0].range_bias_sigma_m << " m\n";
  const ImuEstimate& ie = *res.imu;
  m << "\nGyro bias " << ie.gyro_bias_B_radps->transpose() << " +- " << ie.gyro_bias_sigma_radps.transpose()
    << " rad/s\n\nAccel bias " << ie.accel_bias_B_mps2->transpose() << " +- " << ie.accel_bias_sigma_mps2.transpose()
    << " m/s^2\n";
  m << "\n## Solver\n\n" << diag.solver_summary << "\n\nSolve time " << diag.solve_seconds << " s.\n";
  if (res.range_model.tag_offset_B_m) {
    m << "\nTag offset (log.yaml + correction) " << res.range_model.tag_offset_B_m->transpose() << " +- "
      << res.range_model.tag_offset_sigma_m.transpose() << " m\n";
  }
  m << "\n## Model selection\n\n";
  if (diag.model_scores.empty()) {
    m << "The range model was given by the user (selection off).\n";
  } else {
    m << "Score = 2 (range cost / tau + other cost) + parameters ln(ranges / tau), tau the mean autocorrelation time "
         "of the range residuals; the first lowest is chosen.\n\n| model | parameters | range cost | other cost | "
         "score | range sigma [cm] | chosen |\n|---|---|---|---|---|---|---|\n";
    for (const auto& c : diag.model_scores) {
      m << "| " << SurveyModelName(c.bias, c.tag_offset) << " | " << c.n_parameters << " | " << c.range_cost << " | "
        << c.other_cost << " | " << c.score << " | " << 100.0 * c.range_sigma_m << " | " << (c.chosen ? "**yes**" : "")
        << " |\n";
    }
  }
  m << "\nNot estimated in this run: IMU scale/misalignment (identity assumed), range scale"
    << (opt.estimate_tag_offset ? "" : ", tag offset (log.yaml value used)") << ".\n";
  return m.str();
}

// Windows shorter than this many keyframe intervals are not made (30 s at the default 0.2 s).
constexpr int kMinWindowKeyframes = 150;

// The keyframes [first, last] of each window: the keyframes of the whole log cut into windows of
// equal counts, each at most window_s [s] long and of at least kMinWindowKeyframes intervals,
// neighbours sharing their boundary keyframe; one window when window_s <= 0 or the log fits in one.
std::vector<std::pair<int, int>> KeyframeWindows(const std::vector<Keyframe>& kf, double window_s) {
  const int n_intervals = static_cast<int>(kf.size()) - 1;
  const double span = kf.back().t - kf.front().t;
  if (window_s <= 0.0 || !(span > window_s)) return {{0, n_intervals}};
  const int by_length = static_cast<int>(std::ceil(span / window_s));
  const int n = std::max(1, std::min(by_length, n_intervals / kMinWindowKeyframes));
  std::vector<std::pair<int, int>> windows;
  windows.reserve(n);
  for (int i = 0; i < n; ++i) {
    windows.emplace_back(static_cast<int>(static_cast<long>(n_intervals) * i / n),
                         static_cast<int>(static_cast<long>(n_intervals) * (i + 1) / n));
  }
  return windows;
}

// The part of the log one window solves: the IMU samples from its first to its last keyframe,
// the ranges between them (at or after the first, before the last), the anchors (at the
// estimates so far after the first window, for the initial trajectory), and the anchor-to-anchor
// ranges in the first window only (they are counted once).
io::FlightLog WindowLog(const io::FlightLog& log, const Keyframe& first_kf, const Keyframe& last_kf, bool first,
                        const std::vector<Eigen::Vector3d>& p_WA_so_far) {
  io::FlightLog w;
  w.meta = log.meta;
  w.folder = log.folder;
  w.anchors = log.anchors;
  if (!first) {
    for (std::size_t a = 0; a < w.anchors.size(); ++a) w.anchors[a].p_WA = p_WA_so_far[a];
  }
  if (first) w.anchor_ranges = log.anchor_ranges;
  w.imu.assign(log.imu.begin() + first_kf.imu_index, log.imu.begin() + last_kf.imu_index + 1);
  for (const io::UwbRange& u : log.uwb) {
    if (u.t_s >= first_kf.t && u.t_s < last_kf.t) w.uwb.push_back(u);
  }
  return w;
}

// Keyframes on every `stride`-th IMU sample of a window's log, its first and last sample included.
std::vector<Keyframe> WindowKeyframes(const io::FlightLog& log, int stride) {
  std::vector<Keyframe> kf;
  for (int i = 0; i < static_cast<int>(log.imu.size()); i += stride) {
    Keyframe k;
    k.imu_index = i;
    k.t = log.imu[i].t_s;
    kf.push_back(k);
  }
  return kf;
}

// One solved window (or the whole log): its unknowns, its problem (for the covariance, or the
// next window's prior), the options of the model it used, its ranges and their residuals at the
// initial guess.
struct SolvedWindow {
  FlightState x;
  std::unique_ptr<ceres::Problem> problem;
  FlightOptions opt_used;
  std::vector<RangeObs> obs;
  std::vector<double> e_before;
};

// Keyframes, ranges, the initial guess and the solve of the whole log or of one window. `start`
// holds what the previous window hands on (null for the first window and the whole log:
// anchors.yaml, zero biases, the rest's gyro bias): its calibration unknowns and its last
// keyframe, which is this window's first; `prior` what the windows before say about them. Model
// selection (when on) runs on the first window only.
// `kf`: the keyframes of the whole log, or of the window (WindowKeyframes).
SolvedWindow SolveWindow(const io::FlightLog& log, const FlightOptions& opt, const ImuNoise& noise, double dt,
                         bool windowed, std::vector<Keyframe> kf, const FlightState* start, const WindowPrior* prior,
                         FlightDiagnostics& diag) {
  SolvedWindow sw;
  FlightState& x = sw.x;
  const int stride = std::max(1, static_cast<int>(std::lround(opt.keyframe_dt_s / dt)));
  x.kf = std::move(kf);
  diag.n_keyframes = static_cast<int>(x.kf.size());
  sw.obs = AttachRanges(log, x.kf, diag.n_ranges_dropped);
  diag.n_ranges_used = static_cast<int>(sw.obs.size());

  x.b_g = start != nullptr ? start->b_g : noise.b_g0;
  if (start != nullptr) x.b_a = start->b_a;
  InitialPositions(log, x.kf);
  if (start != nullptr) x.kf[0].p_WB = start->kf.back().p_WB;
  const int half = std::max(1, static_cast<int>(std::lround(0.5 / (stride * dt))));  // 1 s smoothing window
  const std::vector<Eigen::Vector3d> ps = SmoothedPositions(x.kf, half);
  InitialVelocities(ps, x.kf);
  if (start != nullptr) x.kf[0].v_WB_W = start->kf.back().v_WB_W;
  InitialAttitudes(log.imu, ps, half, stride, log.meta.gravity_mps2, x.b_g, x.b_a,
                   start != nullptr ? &start->kf.back().q_WB : nullptr, x.kf);

  const int n_anchors = static_cast<int>(log.anchors.size());
  for (const auto& a : log.anchors) x.p_WA.push_back(a.p_WA);
  x.bias.assign(n_anchors, 0.0);
  if (start != nullptr) {
    x.bias = start->bias;
    x.dtag_B = start->dtag_B;
  }
  const FlightState x0 = x;  // the initial guess, for a refit of the chosen model
  UpdateIncrements(log, x, sw.obs);
  sw.e_before = RangeResiduals(log, opt, sw.obs, x);
  diag.before = Summarise(sw.e_before);

  sw.problem = SolveFlight(log, opt, noise, prior, windowed, sw.obs, x, diag);
  sw.opt_used = opt;
  if (opt.select_model && prior == nullptr) {
    diag.model_scores = SelectFlightModel(log, opt, noise, sw.obs, x, diag.range_sigma_used);
    const auto chosen = std::find_if(diag.model_scores.begin(), diag.model_scores.end(),
                                     [](const FlightModelScore& c) { return c.chosen; });
    sw.opt_used.bias = chosen->bias;
    sw.opt_used.estimate_tag_offset = chosen->tag_offset;
    if (sw.opt_used.bias != opt.bias || sw.opt_used.estimate_tag_offset != opt.estimate_tag_offset) {
      // Refit from the initial guess, so the result equals a forced run of that model.
      x = x0;
      sw.problem.reset();  // one problem in memory at a time
      UpdateIncrements(log, x, sw.obs);
      sw.problem = SolveFlight(log, sw.opt_used, noise, prior, windowed, sw.obs, x, diag);
    }
  }
  return sw;
}

}  // namespace

std::vector<FlightModelScore> FlightModelCandidates(int n_anchors) {
  // Order of preference as in the survey: the shared bias (the tag's antenna
  // delay) first, then its special case no bias, then the tag offset.
  // Per-anchor biases are not candidates of a flight (they can still be
  // forced): without truth, an anchor's bias and its distance along its mean
  // line of sight change the ranges alike up to the cone's curvature, so a
  // free bias per anchor improves the fit by moving anchors, and a criterion
  // on the fit alone cannot see that. On the real filtering2 log the
  // information criterion preferred them and the anchors moved 47 cm mean
  // from the survey (19 cm with the shared bias).
  const auto make = [&](BiasModel b, bool tag) {
    const int nb = b == BiasModel::kNone ? 0 : (b == BiasModel::kShared ? 1 : n_anchors);
    return FlightModelScore{.bias = b, .tag_offset = tag, .n_parameters = nb + (tag ? 3 : 0)};
  };
  return {make(BiasModel::kShared, false), make(BiasModel::kNone, false), make(BiasModel::kShared, true),
          make(BiasModel::kNone, true)};
}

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

  std::vector<double> dts;
  for (std::size_t i = 1; i < log.imu.size(); ++i) dts.push_back(log.imu[i].t_s - log.imu[i - 1].t_s);
  const double dt = Median(dts);
  dts = {};
  const ImuNoise noise = EstimateImuNoise(log.imu, dt, opt);
  if (!noise.rest_is_still) res.warnings.push_back("the log does not start at rest: the gyro bias starts at 0");
  diag.gyro_noise_density_radps_per_sqrthz = noise.n_g;
  diag.accel_noise_density_mps2_per_sqrthz = noise.n_a;
  const int stride = std::max(1, static_cast<int>(std::lround(opt.keyframe_dt_s / dt)));
  const std::vector<Keyframe> kf_all = PlaceKeyframes(log, stride, opt.keyframe_dt_s);
  if (kf_all.size() < 20)
    throw io::InputError(dir + "uwb.csv", 0, "t", "uwb.csv and imu.csv overlap by less than 20 keyframes");
  const std::vector<std::pair<int, int>> windows = KeyframeWindows(kf_all, opt.window_s);
  const int n_anchors = static_cast<int>(log.anchors.size());
  const auto t0 = std::chrono::steady_clock::now();

  if (windows.size() == 1) {  // the whole log as one problem
    SolvedWindow sw = SolveWindow(log, opt, noise, dt, false, kf_all, nullptr, nullptr, diag);
    diag.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const FlightCovariance cov(*sw.problem, log, sw.opt_used, sw.x);
    const std::vector<double> e_after = RangeResiduals(log, sw.opt_used, sw.obs, sw.x);
    diag.after = Summarise(e_after);
    diag.outliers_per_anchor = OutliersPerAnchor(sw.obs, e_after, diag.after, sw.opt_used.outlier_sigmas, n_anchors);
    diag.autocorrelation_time = AutocorrelationTimes(sw.obs, e_after, n_anchors, sw.opt_used.correlated_residuals);
    diag.windows.push_back({sw.x.kf.front().t, sw.x.kf.back().t, diag.n_keyframes, diag.n_ranges_used,
                            diag.range_sigma_used, diag.after.robust_sigma, diag.solver_summary});
    FillResult(log, sw.opt_used, cov, diag, sw.x, res);
    if (const std::string w = PriorDisagreement(log, sw.x); !w.empty()) res.warnings.push_back(w);
    for (const auto& k : sw.x.kf) {
      diag.keyframe_t.push_back(k.t);
      diag.keyframe_p_WB.push_back(k.p_WB);
    }
    res.report_markdown = FlightReport(log, sw.opt_used, noise, stride * dt, diag, res);
    return out;
  }

  // Window after window; each hands its calibration unknowns and its last keyframe, with their
  // marginal information, to the next. The range residuals are kept per anchor in time order
  // (8 bytes a range, and as many at the initial guesses) for the statistics of the whole log.
  FlightOptions opt_used = opt;
  std::vector<std::vector<double>> e_per_anchor(n_anchors);
  std::vector<double> sigma_per_anchor_sum(n_anchors, 0.0);  // over ranges, for the report
  {
    std::vector<std::size_t> count(n_anchors, 0);
    for (const io::UwbRange& u : log.uwb) ++count[log.AnchorIndex(u.anchor)];
    for (int a = 0; a < n_anchors; ++a) e_per_anchor[a].reserve(count[a]);  // no growth slack
  }
  std::vector<double> e_before;
  e_before.reserve(log.uwb.size());
  WindowPrior prior;
  FlightState carried;
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const Keyframe& first_kf = kf_all[windows[w].first];
    const Keyframe& last_kf = kf_all[windows[w].second];
    const io::FlightLog wlog = WindowLog(log, first_kf, last_kf, w == 0, carried.p_WA);
    FlightDiagnostics wd;
    SolvedWindow sw = SolveWindow(wlog, opt_used, noise, dt, true, WindowKeyframes(wlog, stride),
                                  w == 0 ? nullptr : &carried, w == 0 ? nullptr : &prior, wd);
    if (w == 0) {
      opt_used = sw.opt_used;  // the model chosen on the first window holds for the others
      diag.model_scores = wd.model_scores;
    }
    diag.n_keyframes += wd.n_keyframes - (w == 0 ? 0 : 1);  // the boundary keyframe once
    diag.n_ranges_used += wd.n_ranges_used;
    diag.solver_summary = wd.solver_summary;
    const std::vector<double> e = RangeResiduals(wlog, opt_used, sw.obs, sw.x);
    for (std::size_t i = 0; i < e.size(); ++i) {
      const int a = sw.obs[i].anchor;
      e_per_anchor[a].push_back(e[i]);
      sigma_per_anchor_sum[a] += wd.range_sigma_per_anchor[a];
    }
    e_before.insert(e_before.end(), sw.e_before.begin(), sw.e_before.end());
    for (std::size_t k = w == 0 ? 0 : 1; k < sw.x.kf.size(); ++k) {
      diag.keyframe_t.push_back(sw.x.kf[k].t);
      diag.keyframe_p_WB.push_back(sw.x.kf[k].p_WB);
    }
    diag.windows.push_back({first_kf.t, last_kf.t, wd.n_keyframes, wd.n_ranges_used, wd.range_sigma_used,
                            Summarise(e).robust_sigma, wd.solver_summary});
    if (w + 1 < windows.size()) {
      if (!MakeWindowPrior(*sw.problem, wlog, opt_used, sw.x, &prior)) {
        throw std::runtime_error("flight calibration: window " + std::to_string(w + 1) +
                                 " does not determine the calibration (its information is singular)");
      }
      carried = std::move(sw.x);
      continue;
    }
    // The last window's problem holds what every window says about the calibration.
    diag.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    diag.before = Summarise(e_before);
    e_before = {};
    std::vector<double> e_all;
    for (const auto& series : e_per_anchor) e_all.insert(e_all.end(), series.begin(), series.end());
    diag.after = Summarise(e_all);
    diag.outliers_per_anchor.assign(n_anchors, 0);
    diag.autocorrelation_time.assign(n_anchors, 1.0);
    for (int a = 0; a < n_anchors; ++a) {
      for (double ei : e_per_anchor[a]) {
        if (std::abs(ei - diag.after.median) > opt_used.outlier_sigmas * diag.after.robust_sigma)
          ++diag.outliers_per_anchor[a];
      }
      if (opt_used.correlated_residuals && e_per_anchor[a].size() > 2)
        diag.autocorrelation_time[a] = IntegratedAutocorrelationTime(e_per_anchor[a]);
    }
    double n_sum = 0.0, sigma_sum = 0.0;
    for (const FlightWindow& fw : diag.windows) {
      n_sum += fw.n_ranges;
      sigma_sum += fw.n_ranges * fw.range_sigma_used_m;
    }
    diag.range_sigma_used = sigma_sum / n_sum;
    diag.range_sigma_per_anchor.assign(n_anchors, diag.range_sigma_used);
    for (int a = 0; a < n_anchors; ++a) {  // the mean over the anchor's ranges
      if (!e_per_anchor[a].empty())
        diag.range_sigma_per_anchor[a] = sigma_per_anchor_sum[a] / static_cast<double>(e_per_anchor[a].size());
    }
    const FlightCovariance cov(*sw.problem, log, opt_used, sw.x);
    FillResult(log, opt_used, cov, diag, sw.x, res);
    if (const std::string warn = PriorDisagreement(log, sw.x); !warn.empty()) res.warnings.push_back(warn);
  }
  diag.n_ranges_dropped = static_cast<int>(log.uwb.size()) - diag.n_ranges_used;
  res.report_markdown = FlightReport(log, opt_used, noise, stride * dt, diag, res);
  return out;
}

}  // namespace quadsmc::calibration
