#include "quadsmc/calibration/vehicle_identification_windows.h"

#include <algorithm>
#include <cmath>

#include "quadsmc/calibration/robust_stats.h"
#include "quadsmc/io/input_error.h"

namespace quadsmc::calibration {
namespace {

// Every sample interval of [i, j + 1] shorter than 3 IMU periods, and the
// commands cover the window with the end-point means' margins.
bool WindowUsable(const std::vector<io::ImuSample>& imu, std::size_t i, std::size_t j, const HeldCommands& cmd,
                  const WindowSampling& s) {
  bool ok = true;
  for (std::size_t k = i; k <= j; ++k) ok = ok && (imu[k + 1].t_s - imu[k].t_s) < 3.0 * s.dt_imu_s;
  const double m1 = 0.5 * (imu[j].t_s + imu[j + 1].t_s);
  return ok && cmd.Covers(imu[i].t_s - s.smooth_s, m1 + s.smooth_s);
}

// The force window over samples [i, j); nullopt where the pose is missing.
std::optional<ForceWindow> ForceWindowOver(const std::vector<io::ImuSample>& imu, std::size_t i, std::size_t j,
                                           const TruthInterpolator& pose, const WindowSampling& s,
                                           bool drag_in_body_frame) {
  ForceWindow f;
  f.a_mean.setZero();
  f.v_mean.setZero();
  f.A.setZero();
  const int n = s.n;
  for (std::size_t k = i; k < j; ++k) {
    const auto p = pose.At(imu[k].t_s);
    const auto v = PoseVelocity(pose, 0.5 * (imu[k].t_s + imu[k + 1].t_s), s.h_s);
    if (!p || !v) return std::nullopt;
    f.a_mean += imu[k].a_m_B / n;
    if (drag_in_body_frame) {
      // Rotor drag: the specific force in B is -D v_B / m, v_B = R_WB^T v_WB_W.
      const Eigen::Vector3d v_B = p->R_WB.transpose() * *v;
      f.A += Eigen::Matrix3d(v_B.asDiagonal()) / n;
      f.v_mean += v_B / n;
    } else {
      // Eq. (3): the world-frame -K v_WB_W / m seen in B.
      f.A += p->R_WB.transpose() * v->asDiagonal() / n;
      f.v_mean += *v / n;
    }
  }
  f.t0 = imu[i].t_s;
  f.t1 = imu[j].t_s;
  return f;
}

// The moment window over samples [i, j]. Gyro samples are rates averaged over
// their interval: placed at its middle.
MomentWindow MomentWindowOver(const std::vector<io::ImuSample>& imu, std::size_t i, std::size_t j) {
  const double m0 = 0.5 * (imu[i].t_s + imu[i + 1].t_s), m1 = 0.5 * (imu[j].t_s + imu[j + 1].t_s);
  MomentWindow m;
  m.dw_rate = (imu[j].w_m_B - imu[i].w_m_B) / (m1 - m0);
  m.P.setZero();
  m.w_mean.setZero();
  double wsum = 0.0;
  for (std::size_t k = i; k <= j; ++k) {
    const double mk_prev = k == i ? m0 : 0.5 * (imu[k - 1].t_s + imu[k].t_s);
    const double mk = 0.5 * (imu[k].t_s + imu[k + 1].t_s);
    const double mk_next = k == j ? m1 : 0.5 * (imu[k + 1].t_s + imu[k + 2].t_s);
    const double wk = 0.5 * ((k == i ? 0.0 : mk - mk_prev) + (k == j ? 0.0 : mk_next - mk));  // trapezoid
    m.P += wk * imu[k].w_m_B * imu[k].w_m_B.transpose();
    m.w_mean += wk * imu[k].w_m_B;
    wsum += wk;
  }
  m.P /= wsum;
  m.w_mean /= wsum;
  m.m0 = m0;
  m.m1 = m1;
  return m;
}

// At tau0 = 0: the first-order form of the lag, int T_app = int T - tau
// (T_app(end) - T_app(start)), with the end values taken as means of the
// commands over +-smooth.
void LineariseFirstOrder(const HeldCommands& cmd, double smooth, IdentificationWindows& w) {
  for (auto& f : w.force) {
    f.u_mean = cmd.Mean(f.t0, f.t1).sum();
    f.u_rate =
        (cmd.Mean(f.t1 - smooth, f.t1 + smooth).sum() - cmd.Mean(f.t0 - smooth, f.t0 + smooth).sum()) / (f.t1 - f.t0);
  }
  for (auto& m : w.moment) {
    m.T_mean = cmd.Mean(m.m0, m.m1);
    m.T_rate = (cmd.Mean(m.m1 - smooth, m.m1 + smooth) - cmd.Mean(m.m0 - smooth, m.m0 + smooth)) / (m.m1 - m.m0);
  }
}

// The window means of the exactly lagged commands and their derivative in tau
// (central difference), T_app(tau) ~ T_app(tau0) + (tau - tau0) dT_app/dtau:
// relinearised as tau moves, this is Gauss-Newton on the exact lag.
void LineariseLagged(const std::vector<io::MotorCommand>& motors, double period, double tau0,
                     IdentificationWindows& w) {
  const double dtau = 0.5 * std::min(tau0, kMotorLagStepS);
  const std::vector<io::MotorCommand> c0 = LaggedCommands(motors, period, tau0);
  const std::vector<io::MotorCommand> cp = LaggedCommands(motors, period, tau0 + dtau);
  const std::vector<io::MotorCommand> cm = LaggedCommands(motors, period, tau0 - dtau);
  const HeldCommands h0(c0), hp(cp), hm(cm);
  for (auto& f : w.force) {
    const double slope = (hp.Mean(f.t0, f.t1).sum() - hm.Mean(f.t0, f.t1).sum()) / (2.0 * dtau);
    f.u_mean = h0.Mean(f.t0, f.t1).sum() - tau0 * slope;
    f.u_rate = -slope;
  }
  for (auto& m : w.moment) {
    const Eigen::Vector4d slope = (hp.Mean(m.m0, m.m1) - hm.Mean(m.m0, m.m1)) / (2.0 * dtau);
    m.T_mean = h0.Mean(m.m0, m.m1) - tau0 * slope;
    m.T_rate = -slope;
  }
}

}  // namespace

HeldCommands::HeldCommands(const std::vector<io::MotorCommand>& c)
    : c_(c), cum_(c.size() + 1, Eigen::Vector4d::Zero()) {
  for (std::size_t k = 0; k + 1 < c.size(); ++k) cum_[k + 1] = cum_[k] + c[k].thrust_N * (c[k + 1].t_s - c[k].t_s);
  std::vector<double> dt;
  for (std::size_t k = 0; k + 1 < c.size(); ++k) dt.push_back(c[k + 1].t_s - c[k].t_s);
  period_ = dt.empty() ? 0.0 : Median(dt);
}

Eigen::Vector4d HeldCommands::Cumulative(double t) const {
  const auto it =
      std::upper_bound(c_.begin(), c_.end(), t, [](double x, const io::MotorCommand& m) { return x < m.t_s; });
  const std::size_t k = static_cast<std::size_t>(it - c_.begin()) - 1;
  return cum_[k] + c_[k].thrust_N * (t - c_[k].t_s);
}

// The ZOH solution T_app(t_k + s) = T_k + (T_app(t_k) - T_k) exp(-s / tau);
// integrals over whole hold intervals are exact.
std::vector<io::MotorCommand> LaggedCommands(const std::vector<io::MotorCommand>& c, double period_s, double tau_s) {
  std::vector<io::MotorCommand> out = c;
  Eigen::Vector4d x = c.front().thrust_N;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double dt = k + 1 < c.size() ? c[k + 1].t_s - c[k].t_s : period_s;
    const Eigen::Vector4d& target = c[k].thrust_N;
    if (dt <= 0.0) continue;
    const double a = std::exp(-dt / tau_s);
    out[k].thrust_N = target + (x - target) * (tau_s * (1.0 - a) / dt);
    x = target + (x - target) * a;
  }
  return out;
}

WindowSampling MeasureSampling(const io::FlightLog& log, const HeldCommands& cmd, const VehicleIdOptions& o,
                               const std::string& dir) {
  std::vector<double> imu_dt, pose_dt;
  for (std::size_t k = 0; k + 1 < log.imu.size(); ++k) imu_dt.push_back(log.imu[k + 1].t_s - log.imu[k].t_s);
  for (std::size_t k = 0; k + 1 < log.truth->size(); ++k)
    pose_dt.push_back((*log.truth)[k + 1].t_s - (*log.truth)[k].t_s);
  WindowSampling s;
  s.dt_imu_s = Median(imu_dt);
  s.dt_pose_s = Median(pose_dt);
  if (!(s.dt_imu_s > 0.0)) throw io::InputError(dir + "/imu.csv", 0, "t", "samples have no time spacing");
  // Velocity by central difference over +-2 pose periods: the noise of a
  // motion-capture position (~1 mm) divided by 2h stays well below the speeds
  // that excite the drag, and the truncation error h^2 jerk / 6 is sub-mm/s.
  s.h_s = 2.0 * s.dt_pose_s;
  s.n = std::max(2, static_cast<int>(std::lround(o.window_s / s.dt_imu_s)));
  s.smooth_s = std::max(0.5 * o.window_s, cmd.period());
  return s;
}

std::optional<Eigen::Vector3d> PoseVelocity(const TruthInterpolator& pose, double t, double h_s) {
  const auto a = pose.At(t - h_s), b = pose.At(t + h_s);
  if (!a || !b) return std::nullopt;
  return Eigen::Vector3d((b->p_WB - a->p_WB) / (2.0 * h_s));
}

IdentificationWindows BuildWindows(const std::vector<io::ImuSample>& imu, const HeldCommands& cmd,
                                   const TruthInterpolator& pose, const WindowSampling& s, const VehicleIdOptions& o) {
  IdentificationWindows w;
  const std::size_t n = static_cast<std::size_t>(s.n);
  for (std::size_t i = 0; i + n + 1 < imu.size(); i += n) {
    const std::size_t j = i + n;
    const std::optional<ForceWindow> f =
        WindowUsable(imu, i, j, cmd, s) ? ForceWindowOver(imu, i, j, pose, s, o.drag_in_body_frame) : std::nullopt;
    if (!f) {
      ++w.dropped;
      continue;
    }
    w.force.push_back(*f);
    w.moment.push_back(MomentWindowOver(imu, i, j));
  }
  return w;
}

void LineariseCommands(const HeldCommands& cmd, const std::vector<io::MotorCommand>& motors, double smooth_s,
                       double tau0_s, IdentificationWindows& w) {
  if (tau0_s <= 0.0) {
    LineariseFirstOrder(cmd, smooth_s, w);
  } else {
    LineariseLagged(motors, cmd.period(), tau0_s, w);
  }
}

// Where the motion itself (snap dt^4) is negligible: var(d4 p) = 70 sigma^2.
Eigen::Vector3d PositionNoiseSigma(const std::vector<io::TruthPose>& truth) {
  Eigen::Vector3d out;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> d4;
    for (std::size_t k = 2; k + 2 < truth.size(); ++k) {
      d4.push_back(truth[k - 2].p_WB[c] - 4 * truth[k - 1].p_WB[c] + 6 * truth[k].p_WB[c] - 4 * truth[k + 1].p_WB[c] +
                   truth[k + 2].p_WB[c]);
    }
    const ResidualStats st = Summarise(d4);
    out[c] = st.robust_sigma / std::sqrt(70.0);
  }
  return out;
}

}  // namespace quadsmc::calibration
