#include "quadsmc/core/estimation/ekf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "quadsmc/core/so3.h"

namespace quadsmc::estimation {

namespace {
/// 1-sigma of a clipped axis's unknown excess, as a fraction of the full scale.
constexpr double kClippedSigmaFraction = 0.1;
}  // namespace

EkfParams EkfParams::FromImuSpec(const ImuSpec& spec) {
  EkfParams p;
  p.gyro_noise_density = spec.gyro.noise_density;
  p.accel_noise_density = spec.accel.noise_density;
  p.gyro_bias_random_walk = spec.gyro.bias_random_walk;
  p.accel_bias_random_walk = spec.accel.bias_random_walk;
  p.imu_rate_hz = spec.rate_hz;
  p.gravity_mps2 = spec.gravity_mps2;
  // The largest value the sensor can output (ImuModel::QuantiseAndClip). A
  // clipped axis's true value is past the limit by an unknown amount that
  // starts at zero when the signal crosses the limit: 1-sigma = 10 % of the
  // full scale (100 deg/s for the MPU6000 gyro). This keeps the filter
  // honest; it does not rescue a controller that drives the gyro past its
  // range: on the 12-seed SMC/ekf_ranges case of docs/estimation.md the
  // flights lost are 8 of 12 with no inflation, 1 with 0.1, 2 with 0.3, 4
  // with 1.0, and which seeds fail changes with it (the loop is chaotic there).
  const auto limit = [](const ImuAxisSpec& a) {
    if (!(a.full_scale > 0.0)) return std::numeric_limits<double>::infinity();
    return a.lsb > 0.0 ? std::floor(a.full_scale / a.lsb) * a.lsb : a.full_scale;
  };
  p.gyro_clip_radps = limit(spec.gyro);
  p.accel_clip_mps2 = limit(spec.accel);
  p.gyro_clipped_sigma_radps = kClippedSigmaFraction * std::max(spec.gyro.full_scale, 0.0);
  p.accel_clipped_sigma_mps2 = kClippedSigmaFraction * std::max(spec.accel.full_scale, 0.0);
  return p;
}

Ekf::Ekf(const EkfParams& params) : params_(params) {
  if (params_.gyro_noise_density < 0.0 || params_.accel_noise_density < 0.0 || params_.gyro_bias_random_walk < 0.0 ||
      params_.accel_bias_random_walk < 0.0 || !(params_.imu_rate_hz > 0.0) || !(params_.nis_gate > 0.0)) {
    throw std::invalid_argument("EkfParams: densities >= 0, imu_rate_hz > 0, nis_gate > 0");
  }
}

EkfState Ekf::InitialState(double t_s, const Vec3d& p_WB, const Vec3d& v_WB_W, const Eigen::Quaterniond& q_WB,
                           const EkfInitialSigmas& s) const {
  EkfState x;
  x.t_s = t_s;
  x.p_WB = p_WB;
  x.v_WB_W = v_WB_W;
  x.q_WB = q_WB.normalized();
  x.P.setZero();
  x.P.diagonal().segment<3>(kIdxP).setConstant(s.p_m * s.p_m);
  x.P.diagonal().segment<3>(kIdxV).setConstant(s.v_mps * s.v_mps);
  x.P.diagonal().segment<3>(kIdxTheta).setConstant(s.theta_rad * s.theta_rad);
  x.P.diagonal().segment<3>(kIdxBa).setConstant(s.b_a_mps2 * s.b_a_mps2);
  x.P.diagonal().segment<3>(kIdxBg).setConstant(s.b_g_radps * s.b_g_radps);
  return x;
}

void Ekf::PropagateNominal(EkfState* x, const ImuSample& imu, double dt) const {
  const Mat3d R = x->R_WB();
  const Vec3d f_B = imu.accel_B - x->b_a;
  const Vec3d w_B = imu.gyro_B - x->b_g;
  const Vec3d a_W = R * f_B - params_.gravity_mps2 * Vec3d::UnitZ();  // eq. (42): a_k
  x->p_WB += x->v_WB_W * dt + 0.5 * dt * dt * a_W;               // eq. (46), first row
  x->v_WB_W += a_W * dt;                                         // eq. (46), second row
  // eq. (44) is the first-order truncation of this exponential; the exact
  // map keeps |q| = 1 to round-off for any w T.
  x->q_WB = (x->q_WB * QuaternionExp(w_B * dt)).normalized();
  x->t_s += dt;
}

ErrorCov Ekf::TransitionJacobian(const EkfState& x, const ImuSample& imu, double dt) const {
  const Mat3d R = x.R_WB();
  const Vec3d f_B = imu.accel_B - x.b_a;
  const Vec3d phi = (imu.gyro_B - x.b_g) * dt;
  // With R = R^ Exp(dtheta): R f = R^ f + R^ dtheta x f = R^ f - R^ hat(f) dtheta, so
  // J_aW_dtheta = -R hat(f) and J_aW_dba = -R. The attitude error obeys
  // Exp(dtheta+) = Exp(phi)^T Exp(dtheta) Exp(phi - db_g T), whence
  // J_dtheta+_dtheta = Exp(phi)^T and J_dtheta+_dbg = -J_r(phi) T.
  const Mat3d J_aW_theta = -R * Hat(f_B);
  ErrorCov F = ErrorCov::Identity();
  F.block<3, 3>(kIdxP, kIdxV).diagonal().setConstant(dt);
  F.block<3, 3>(kIdxP, kIdxTheta) = 0.5 * dt * dt * J_aW_theta;
  F.block<3, 3>(kIdxP, kIdxBa) = -0.5 * dt * dt * R;
  F.block<3, 3>(kIdxV, kIdxTheta) = dt * J_aW_theta;
  F.block<3, 3>(kIdxV, kIdxBa) = -dt * R;
  F.block<3, 3>(kIdxTheta, kIdxTheta) = ExpSO3(phi).transpose();
  F.block<3, 3>(kIdxTheta, kIdxBg) = -dt * RightJacobianSO3(phi);
  return F;
}

NoiseJacobian Ekf::NoiseInputJacobian(const EkfState& x, const ImuSample& imu, double dt) const {
  // The sample noises enter like the biases with opposite sign: a_m - b_a - n_a.
  const Mat3d R = x.R_WB();
  const Vec3d phi = (imu.gyro_B - x.b_g) * dt;
  NoiseJacobian G = NoiseJacobian::Zero();
  G.block<3, 3>(kIdxP, 0) = -0.5 * dt * dt * R;
  G.block<3, 3>(kIdxV, 0) = -dt * R;
  G.block<3, 3>(kIdxTheta, 3) = -dt * RightJacobianSO3(phi);
  G.block<3, 3>(kIdxBa, 6).setIdentity();  // bias increments over dt
  G.block<3, 3>(kIdxBg, 9).setIdentity();
  return G;
}

std::pair<Vec3d, Vec3d> Ekf::SampleNoiseVariance(const ImuSample& imu) const {
  Vec3d var_g = Vec3d::Constant(params_.gyro_noise_density * params_.gyro_noise_density * params_.imu_rate_hz);
  Vec3d var_a = Vec3d::Constant(params_.accel_noise_density * params_.accel_noise_density * params_.imu_rate_hz);
  const double extra_g = params_.gyro_clipped_sigma_radps * params_.gyro_clipped_sigma_radps;
  const double extra_a = params_.accel_clipped_sigma_mps2 * params_.accel_clipped_sigma_mps2;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(imu.gyro_B(i)) >= params_.gyro_clip_radps) var_g(i) += extra_g;
    if (std::abs(imu.accel_B(i)) >= params_.accel_clip_mps2) var_a(i) += extra_a;
  }
  return {var_g, var_a};
}

ErrorCov Ekf::DiscreteProcessNoise(const EkfState& x, const ImuSample& imu, double dt) const {
  // cov(n) = diag(var) per sample: density^2 * rate (one sample's white
  // noise), more on a clipped axis; cov of the bias increments = sigma_wb^2 dt
  // (eq. 41 integrated over dt). Written out block by block instead of
  // forming G diag G^T: same result, cheaper. Unclipped, the accelerometer
  // noise is isotropic and R diag R^T = var I.
  const auto [var_g, var_a] = SampleNoiseVariance(imu);
  const double var_ba = params_.accel_bias_random_walk * params_.accel_bias_random_walk * dt;
  const double var_bg = params_.gyro_bias_random_walk * params_.gyro_bias_random_walk * dt;
  const Mat3d Jr = RightJacobianSO3((imu.gyro_B - x.b_g) * dt);
  const double dt2 = dt * dt;
  Mat3d cov_a_W;
  if (var_a.maxCoeff() == var_a.minCoeff()) {
    cov_a_W = var_a(0) * Mat3d::Identity();
  } else {
    const Mat3d R = x.R_WB();
    cov_a_W = R * var_a.asDiagonal() * R.transpose();
  }
  ErrorCov Q = ErrorCov::Zero();
  Q.block<3, 3>(kIdxP, kIdxP) = 0.25 * dt2 * dt2 * cov_a_W;
  Q.block<3, 3>(kIdxP, kIdxV) = 0.5 * dt2 * dt * cov_a_W;
  Q.block<3, 3>(kIdxV, kIdxP) = 0.5 * dt2 * dt * cov_a_W;
  Q.block<3, 3>(kIdxV, kIdxV) = dt2 * cov_a_W;
  Q.block<3, 3>(kIdxTheta, kIdxTheta) = dt2 * Jr * var_g.asDiagonal() * Jr.transpose();
  Q.block<3, 3>(kIdxBa, kIdxBa).diagonal().setConstant(var_ba);
  Q.block<3, 3>(kIdxBg, kIdxBg).diagonal().setConstant(var_bg);
  return Q;
}

void Ekf::Predict(EkfState* x, const ImuSample& imu, double dt) const {
  const ErrorCov F = TransitionJacobian(*x, imu, dt);
  const ErrorCov Q = DiscreteProcessNoise(*x, imu, dt);
  PropagateNominal(x, imu, dt);
  // Algorithm 1: P = F P F^T + G Q G^T. F is the identity plus 7 blocks; the
  // dense product is still cheaper than bookkeeping at 15x15.
  ErrorCov FP;
  FP.noalias() = F * x->P;
  x->P.noalias() = FP * F.transpose();
  x->P += Q;
  x->P = 0.5 * (x->P + x->P.transpose()).eval();
}

Vec3d Ekf::PredictTagPosition(const EkfState& x, PositionJacobian* H) const {
  const Mat3d R = x.R_WB();
  const Vec3d& o = params_.tag_offset_B_m;
  if (H != nullptr) {
    H->setZero();
    H->block<3, 3>(0, kIdxP).setIdentity();
    // R Exp(dtheta) o = R o + R (dtheta x o) = R o - R hat(o) dtheta.
    H->block<3, 3>(0, kIdxTheta) = -R * Hat(o);
  }
  return x.p_WB + R * o;
}

double Ekf::PredictRange(const EkfState& x, const Vec3d& p_WA, double range_bias_m, RangeJacobian* H) const {
  PositionJacobian J_tag_dx;
  const Vec3d p_WT = PredictTagPosition(x, &J_tag_dx);
  const Vec3d diff = p_WT - p_WA;
  const double rho = diff.norm();
  if (H != nullptr) {
    // J_r_dx = u^T J_tag_dx with u the unit line of sight (undefined at rho = 0).
    const Vec3d u = rho > 1e-9 ? Vec3d(diff / rho) : Vec3d::Zero();
    H->noalias() = u.transpose() * J_tag_dx;
  }
  // The anisotropy's own derivative is left out of H: the field is a few cm
  // over the whole sphere, so its gradient over the direction is ~|c| per
  // radian, i.e. |c| / rho per metre of tag motion, against 1 for the
  // distance term (under 1 % for a 2 cm field at 3 m).
  const double anisotropy_m =
      params_.tag_anisotropy_B_m.isZero(0.0) || !(rho > 1e-9)
          ? 0.0
          : TagAnisotropyBias(params_.tag_anisotropy_B_m, x.R_WB().transpose() * Vec3d(-diff / rho));
  return rho + range_bias_m + anisotropy_m;
}

void Ekf::Inject(const ErrorVec& dx, EkfState* x) {
  x->p_WB += dx.segment<3>(kIdxP);
  x->v_WB_W += dx.segment<3>(kIdxV);
  x->q_WB = (x->q_WB * QuaternionExp(dx.segment<3>(kIdxTheta))).normalized();
  x->b_a += dx.segment<3>(kIdxBa);
  x->b_g += dx.segment<3>(kIdxBg);
}

ErrorVec Ekf::Difference(const EkfState& a, const EkfState& b) {
  ErrorVec dx;
  dx.segment<3>(kIdxP) = a.p_WB - b.p_WB;
  dx.segment<3>(kIdxV) = a.v_WB_W - b.v_WB_W;
  dx.segment<3>(kIdxTheta) = LogSO3(b.R_WB().transpose() * a.R_WB());
  dx.segment<3>(kIdxBa) = a.b_a - b.b_a;
  dx.segment<3>(kIdxBg) = a.b_g - b.b_g;
  return dx;
}

template <int M>
EkfUpdateResult Ekf::JosephUpdate(EkfState* x, const Eigen::Matrix<double, M, 1>& y,
                                  const Eigen::Matrix<double, M, kErrorStateDim>& H,
                                  const Eigen::Matrix<double, M, M>& R) const {
  using MatM = Eigen::Matrix<double, M, M>;
  using Gain = Eigen::Matrix<double, kErrorStateDim, M>;
  EkfUpdateResult result;
  const Gain PHt = x->P * H.transpose();
  MatM S = H * PHt;
  S += R;
  const Eigen::LLT<MatM> llt(S);
  if (llt.info() != Eigen::Success) return result;
  result.nis = y.dot(llt.solve(y));
  if (!(result.nis <= params_.nis_gate)) return result;
  // K = P H^T S^-1, via the Cholesky factor (S symmetric).
  const Gain K = llt.solve(PHt.transpose()).transpose();
  const ErrorVec dx = K * y;
  // Joseph form: P = (I - K H) P (I - K H)^T + K R K^T, symmetric PSD for any K.
  ErrorCov A = -K * H;
  A.diagonal().array() += 1.0;
  ErrorCov AP;
  AP.noalias() = A * x->P;
  x->P.noalias() = AP * A.transpose();
  x->P.noalias() += K * R * K.transpose();
  Inject(dx, x);
  // Reset: the error is now taken about the corrected attitude,
  // dtheta' = Log(Exp(dtheta^)^T Exp(dtheta)) ~ dtheta - dtheta^ - hat(dtheta^)/2 dtheta,
  // so the attitude block is mapped by G = I - hat(dtheta^)/2 (Sola 2017, eq. 287).
  const Mat3d G = Mat3d::Identity() - 0.5 * Hat(Vec3d(dx.segment<3>(kIdxTheta)));
  x->P.middleRows<3>(kIdxTheta) = (G * x->P.middleRows<3>(kIdxTheta)).eval();
  x->P.middleCols<3>(kIdxTheta) = (x->P.middleCols<3>(kIdxTheta) * G.transpose()).eval();
  x->P = 0.5 * (x->P + x->P.transpose()).eval();
  result.accepted = true;
  return result;
}

EkfUpdateResult Ekf::UpdatePosition(EkfState* x, const Vec3d& z_W, const Mat3d& R_z) const {
  PositionJacobian H;
  const Vec3d y = z_W - PredictTagPosition(*x, &H);
  return JosephUpdate<3>(x, y, H, R_z);
}

EkfUpdateResult Ekf::UpdateRange(EkfState* x, const Vec3d& p_WA, double range_m, double range_bias_m,
                                 double variance_m2) const {
  RangeJacobian H;
  const double predicted = PredictRange(*x, p_WA, range_bias_m, &H);
  Eigen::Matrix<double, 1, 1> y;
  y(0) = range_m - predicted;
  Eigen::Matrix<double, 1, 1> R;
  R(0) = variance_m2;
  return JosephUpdate<1>(x, y, H, R);
}

}  // namespace quadsmc::estimation
