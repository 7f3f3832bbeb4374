#include "quadsmc/calibration/vehicle_excitation_log.h"

#include <cmath>
#include <numbers>
#include <variant>

#include "quadsmc/core/estimated_simulation.h"
#include "quadsmc/core/estimation/random.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/sim_flight_log.h"

namespace quadsmc::calibration {
namespace {

// Smooth fade-in 0 -> 1 over [0, t_fade] with zero slope and curvature at both ends.
double Fade(double t, double t_fade) {
  if (t >= t_fade) return 1.0;
  const double s = t / t_fade;
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

}  // namespace

Trajectory ExcitationTrajectory(double duration_s, bool hover_only) {
  constexpr double kKnotDt = 0.01;  // [s] fine knots: the feedforward sees the jerk steps between spline pieces
  constexpr double kFade = 3.0;     // [s]
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  std::vector<double> t;
  std::vector<Vec3d> p;
  std::vector<double> yaw;
  const int n = static_cast<int>(std::ceil(duration_s / kKnotDt)) + 2;
  for (int k = 0; k <= n; ++k) {
    const double tk = k * kKnotDt;
    const double a = hover_only ? 0.0 : Fade(tk, kFade);
    // Incommensurate frequencies so that no axis stays in phase with another.
    const double x = 0.8 * std::sin(kTwoPi * 0.13 * tk) + 0.25 * std::sin(kTwoPi * 0.41 * tk + 0.5);
    const double y = 0.8 * std::sin(kTwoPi * 0.17 * tk + 1.0) + 0.2 * std::sin(kTwoPi * 0.53 * tk + 2.0);
    const double z = 0.3 * std::sin(kTwoPi * 0.21 * tk + 0.3) + 0.2 * std::sin(kTwoPi * 0.43 * tk + 1.2);
    const double psi = 1.2 * std::sin(kTwoPi * 0.11 * tk) + 0.08 * std::sin(kTwoPi * 0.37 * tk + 0.7);
    t.push_back(tk);
    p.emplace_back(a * x, a * y, 1.5 + a * z);
    yaw.push_back(a * psi);
  }
  return Trajectory(SampledTrajectory(t, p, yaw), hover_only ? "identification_hover" : "identification_excitation");
}

Scenario ExcitationScenario(const VehicleParams& vehicle, const ExcitationLogOptions& o) {
  // The paper's experiment settings (1 kHz IMU, 100 Hz outer loop, sensor models), with
  // the outer SMC gains tuned for flight on estimated state (wide boundary layers:
  // smooth commands) and a softer inner loop (beta 20, lambda 10 1/s), so that the
  // manoeuvre also flies vehicles whose motors lag by tens of milliseconds: the
  // inner loop's poles -beta, -lambda with a lag tau stay stable only while
  // 1/beta + 1/lambda > tau with margin. Measured: lags up to 40 ms fly, 60 ms
  // diverges; the paper's gains diverge at 20 ms, experiment_smc's at 40 ms.
  Scenario s = io::ReadScenario("experiment_helix_smc");
  SmcGains gains = std::get<SmcGains>(io::ReadGainsFile("experiment_smc").gains);
  gains.inner.beta = Vec3d::Constant(20.0);
  gains.inner.lambda = Vec3d::Constant(10.0);
  s.gains = gains;
  s.name = o.hover_only ? "identification_hover" : "identification_excitation";
  s.vehicle = vehicle;
  s.duration_s = o.duration_s;
  s.trajectory = ExcitationTrajectory(o.duration_s, o.hover_only);
  s.initial_state = RigidBodyState{};
  s.initial_state.p_WB = s.trajectory.EvaluatePosition(0.0);
  s.estimation.seed = o.seed;
  return s;
}

ExcitationFlight FlyExcitationScenario(const Scenario& scenario, const ExcitationLogOptions& o) {
  ExcitationFlight f;
  f.scenario = scenario;
  const VehicleParams& vehicle = f.scenario.vehicle;
  SimulationOptions so;
  so.record_log = true;
  so.log_rate_hz = f.scenario.rates.inner_hz;  // every applied command
  f.result = SimulateEstimated(f.scenario, so, &f.record, /*feed_estimate=*/false);
  f.diverged = f.result.diverged;
  f.log = io::MakeFlightLog(f.record, f.scenario.estimation, vehicle.gravity_mps2, f.scenario.name);
  io::AddMotorCommands(f.log, f.result.log, vehicle, o.com_offset_B_m);

  MotionCaptureNoise noise(o);
  for (auto& pose : *f.log.truth) {
    const TruthRow noisy = noise.Apply(TruthRow{pose.t_s, pose.p_WB, pose.q_WB});
    pose.p_WB = noisy.p_WB;
    pose.q_WB = noisy.q_WB;
  }
  for (const auto& [key, text] : ExcitationLogNotes(f.scenario)) f.log.meta.notes[key] = text;
  return f;
}

MotionCaptureNoise::MotionCaptureNoise(const ExcitationLogOptions& o)
    : sigma_m_(o.pose_noise_m),
      sigma_rad_(o.pose_noise_rad),
      rng_(~(4 * o.seed + 3)) {}  // not the anchors' stream (4 seed + 3)

TruthRow MotionCaptureNoise::Apply(const TruthRow& pose) {
  TruthRow out = pose;
  out.p_WB += sigma_m_ * Vec3d(rng_.Normal(), rng_.Normal(), rng_.Normal());
  const Vec3d dtheta = sigma_rad_ * Vec3d(rng_.Normal(), rng_.Normal(), rng_.Normal());
  out.q_WB = (pose.q_WB * Eigen::Quaterniond(ExpSO3(dtheta))).normalized();
  return out;
}

namespace {

// Hands the samples on to `next`, the truth poses with the motion-capture noise.
class NoisyTruthSink final : public SensorSink {
 public:
  NoisyTruthSink(SensorSink& next, const ExcitationLogOptions& o) : next_(next), noise_(o) {}
  void Imu(const estimation::ImuSample& s) override { next_.Imu(s); }
  void Uwb(const estimation::UwbRange& r) override { next_.Uwb(r); }
  void Truth(const TruthRow& x) override { next_.Truth(noise_.Apply(x)); }

 private:
  SensorSink& next_;
  MotionCaptureNoise noise_;
};

}  // namespace

SimulationResult StreamExcitationFlight(const Scenario& scenario, const ExcitationLogOptions& o,
                                        io::SimulationLogWriter& writer) {
  SimulationOptions so;
  so.record_log = true;
  so.log_rate_hz = scenario.rates.inner_hz;  // every applied command
  so.log_sink = &writer;
  NoisyTruthSink truth(writer, o);
  SensorRecord record;
  record.sink = &truth;
  return SimulateEstimated(scenario, so, &record, /*feed_estimate=*/false);
}

std::map<std::string, std::string> ExcitationLogNotes(const Scenario& scenario) {
  return {{"vehicle", scenario.vehicle.name}};
}

ExcitationFlight SimulateExcitationFlight(const VehicleParams& vehicle, const ExcitationLogOptions& o) {
  return FlyExcitationScenario(ExcitationScenario(vehicle, o), o);
}

}  // namespace quadsmc::calibration
