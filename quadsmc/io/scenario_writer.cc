#include "quadsmc/io/scenario_writer.h"

#include <cmath>
#include <stdexcept>

#include "quadsmc/io/gains_io.h"

namespace quadsmc::io {

namespace {

// Key/value writing with the dotted field path for error messages.
class MapWriter {
 public:
  MapWriter(YAML::Emitter& y, std::string path) : y_(y), path_(std::move(path)) { y_ << YAML::BeginMap; }
  MapWriter(const MapWriter&) = delete;
  MapWriter& operator=(const MapWriter&) = delete;
  ~MapWriter() { y_ << YAML::EndMap; }

  std::string Field(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  YAML::Emitter& Key(const std::string& key) {
    y_ << YAML::Key << key << YAML::Value;
    return y_;
  }
  void Num(const std::string& key, double v) {
    Check(key, v);
    Key(key) << ExactNumber(v);
  }
  /// Writes v only when finite (the reader's default for the key is infinity).
  void NumIfFinite(const std::string& key, double v) {
    if (std::isfinite(v)) Num(key, v);
  }
  void Vec(const std::string& key, const Vec3d& v) {
    for (int i = 0; i < 3; ++i) Check(key, v[i]);
    Key(key) << YAML::Flow << YAML::BeginSeq << ExactNumber(v[0]) << ExactNumber(v[1]) << ExactNumber(v[2])
             << YAML::EndSeq;
  }
  void Mat(const std::string& key, const Mat3d& m) {
    Key(key) << YAML::Flow << YAML::BeginSeq;
    for (int r = 0; r < 3; ++r) {
      y_ << YAML::Flow << YAML::BeginSeq;
      for (int c = 0; c < 3; ++c) {
        Check(key, m(r, c));
        y_ << ExactNumber(m(r, c));
      }
      y_ << YAML::EndSeq;
    }
    y_ << YAML::EndSeq;
  }
  void Str(const std::string& key, const std::string& v) { Key(key) << YAML::DoubleQuoted << v; }
  void Word(const std::string& key, const std::string& v) { Key(key) << v; }
  void Bool(const std::string& key, bool v) { Key(key) << (v ? "true" : "false"); }
  void Uint(const std::string& key, std::uint64_t v) { Key(key) << std::to_string(v); }
  void Int(const std::string& key, int v) { Key(key) << std::to_string(v); }

 private:
  void Check(const std::string& key, double v) const {
    if (!std::isfinite(v)) {
      throw std::invalid_argument(Field(key) + ": cannot write a non-finite value (" + ExactNumber(v) +
                                  "): the scenario reader accepts finite numbers only");
    }
  }
  YAML::Emitter& y_;
  const std::string path_;
};

void EmitTrajectory(YAML::Emitter& y, const Trajectory& tr, const std::string& path) {
  MapWriter m(y, path);
  std::visit(
      [&](const auto& t) {
        using T = std::decay_t<decltype(t)>;
        if constexpr (std::is_same_v<T, HelixTrajectory>) {
          m.Word("type", "helix");
          m.Num("radius_m", t.radius_m);
          m.Num("omega_radps", t.omega_radps);
          m.Num("z0_m", t.z0_m);
          m.Num("climb_mps", t.climb_mps);
          m.Num("yaw_rate_radps", t.yaw_rate_radps);
        } else if constexpr (std::is_same_v<T, VerticalCircleTrajectory>) {
          m.Word("type", "circle");
          m.Vec("center_m", t.center_W);
          m.Num("radius_m", t.radius_m);
          m.Num("omega_radps", t.omega_radps);
          m.Num("plane_azimuth_rad", t.plane_azimuth_rad);
          m.Num("yaw_rad", t.yaw_rad);
        } else if constexpr (std::is_same_v<T, PolylineTrajectory>) {
          m.Word("type", "polyline");
          m.Key("points") << YAML::BeginSeq;
          for (std::size_t i = 0; i < t.t_s.size(); ++i) {
            y << YAML::Flow << YAML::BeginSeq << ExactNumber(t.t_s[i]) << ExactNumber(t.corners_W[i].x())
              << ExactNumber(t.corners_W[i].y()) << ExactNumber(t.corners_W[i].z()) << YAML::EndSeq;
          }
          y << YAML::EndSeq;
          m.Num("yaw_rate_radps", t.yaw_rate_radps);
        } else if constexpr (std::is_same_v<T, HoverStepTrajectory>) {
          // `hover` sets p0 = p1, yaw0 = yaw1 and leaves t_step at its default 0.
          if (t.p0_W == t.p1_W && t.yaw0_rad == t.yaw1_rad && t.t_step_s == HoverStepTrajectory{}.t_step_s) {
            m.Word("type", "hover");
            m.Vec("position_m", t.p0_W);
            m.Num("yaw_rad", t.yaw0_rad);
          } else {
            m.Word("type", "step");
            m.Vec("from_m", t.p0_W);
            m.Vec("to_m", t.p1_W);
            m.Num("t_step_s", t.t_step_s);
            m.Num("yaw_from_rad", t.yaw0_rad);
            m.Num("yaw_to_rad", t.yaw1_rad);
          }
        } else if constexpr (std::is_same_v<T, WaypointTrajectory>) {
          m.Word("type", "waypoints");
          m.Word("smoothness", t.minimum_snap ? "min_snap" : "min_jerk");
          m.Key("points") << YAML::BeginSeq;
          for (std::size_t i = 0; i < t.t_s.size(); ++i) {
            MapWriter p(y, m.Field("points") + "[" + std::to_string(i) + "]");
            p.Num("t_s", t.t_s[i]);
            p.Vec("position_m", t.p_WD[i]);
            p.Num("yaw_rad", t.yaw_rad[i]);
          }
          y << YAML::EndSeq;
        } else if constexpr (std::is_same_v<T, SampledTrajectory>) {
          // A CSV trajectory, inline: the knots the splines are fitted to.
          m.Word("type", "spline");
          m.Key("knots") << YAML::BeginSeq;
          for (std::size_t i = 0; i < t.knot_times_s().size(); ++i) {
            const Vec3d p = t.knot_p_WD(i);
            y << YAML::Flow << YAML::BeginSeq << ExactNumber(t.knot_times_s()[i]) << ExactNumber(p.x())
              << ExactNumber(p.y()) << ExactNumber(p.z()) << ExactNumber(t.knot_yaw_rad(i)) << YAML::EndSeq;
          }
          y << YAML::EndSeq;
        } else {
          static_assert(std::is_same_v<T, AttitudeOnlyTrajectory>);
          m.Word("type", "attitude");
          m.Bool("printed_improper", t.printed_improper);
        }
      },
      tr.impl());
  m.Str("name", tr.name());
}

void EmitProfile(YAML::Emitter& y, const TimeProfile& p, const char* type, const char* amplitude_key,
                 const std::string& path) {
  MapWriter m(y, path);
  m.Word("type", type);
  m.Word("shape", p.shape == TimeProfile::Shape::kSin   ? "sin"
                  : p.shape == TimeProfile::Shape::kCos ? "cos"
                                                        : "constant");
  m.Vec(amplitude_key, p.amplitude);
  m.Num("omega_radps", p.omega_radps);
  m.Num("phase_rad", p.phase_rad);
  m.Num("t_start_s", p.t_start_s);
  m.NumIfFinite("t_end_s", p.t_end_s);
}

void EmitDisturbances(YAML::Emitter& y, const DisturbanceSpec& d, const std::string& path) {
  // The reader keeps each kind's entries in list order in its own vector, so
  // kind by kind reproduces the spec.
  y << YAML::BeginSeq;
  int i = 0;
  const auto at = [&]() { return path + "[" + std::to_string(i++) + "]"; };
  for (const ModelStep& s : d.model_steps) {
    MapWriter m(y, at());
    if (s.kind == ModelStep::Kind::kMass) {
      m.Word("type", "mass_step");
      m.Num("t_s", s.t_s);
      m.Num("delta_kg", s.mass_delta_kg);
    } else {
      m.Word("type", "inertia_step");
      m.Num("t_s", s.t_s);
      m.Num("delta_fraction", s.inertia_delta_fraction);
    }
  }
  for (const TimeProfile& p : d.forces_W) EmitProfile(y, p, "force_W", "amplitude_N", at());
  for (const TimeProfile& p : d.torques_B) EmitProfile(y, p, "torque_B", "amplitude_Nm", at());
  for (const GustSpec& g : d.gusts_W) {
    MapWriter m(y, at());
    m.Word("type", "gust_W");
    m.Vec("sigma_N", g.sigma_N);
    m.Num("correlation_time_s", g.correlation_time_s);
    m.Num("t_start_s", g.t_start_s);
    m.NumIfFinite("t_end_s", g.t_end_s);
    m.Uint("seed", g.seed);
  }
  y << YAML::EndSeq;
}

void EmitImuAxis(MapWriter& parent, YAML::Emitter& y, const std::string& key, const estimation::ImuAxisSpec& a) {
  parent.Key(key);
  MapWriter m(y, parent.Field(key));
  m.Num("full_scale", a.full_scale);
  m.Num("lsb", a.lsb);
  m.Num("noise_density", a.noise_density);
  m.Num("bias_random_walk", a.bias_random_walk);
  m.Num("initial_bias_sigma", a.initial_bias_sigma);
}

void EmitEstimation(YAML::Emitter& y, const EstimationSpec& e, const std::string& path) {
  MapWriter m(y, path);
  m.Uint("seed", e.seed);
  m.Word("estimator", e.estimator == EstimatorKind::kEkfPosition ? "ekf_position" : "ekf_ranges");
  m.Word("attitude", e.attitude == AttitudeSource::kComplementary ? "complementary" : "ekf");
  m.Key("sensors");
  {
    MapWriter sensors(y, m.Field("sensors"));
    sensors.Key("imu");
    {
      MapWriter imu(y, sensors.Field("imu"));
      imu.Num("rate_hz", e.imu.rate_hz);
      imu.Bool("random_turn_on_bias", e.random_turn_on_bias);
      EmitImuAxis(imu, y, "gyro", e.imu.gyro);
      EmitImuAxis(imu, y, "accel", e.imu.accel);
    }
    sensors.Key("uwb");
    {
      MapWriter uwb(y, sensors.Field("uwb"));
      uwb.Num("rate_hz", e.uwb.rate_hz);
      uwb.Word("schedule", e.uwb.schedule == estimation::UwbSchedule::kSimultaneous ? "simultaneous" : "round_robin");
      uwb.Num("noise_variance_m2", e.uwb.noise_variance_m2);
      uwb.Num("dropout_probability", e.uwb.dropout_probability);
      uwb.Num("nlos_probability", e.uwb.nlos_probability);
      uwb.Num("nlos_scale_m", e.uwb.nlos_scale_m);
      uwb.Num("nlos_shape", e.uwb.nlos_shape);
      uwb.Vec("tag_offset_m", e.uwb.tag_offset_B_m);
      uwb.Key("anchors") << YAML::BeginSeq;
      for (std::size_t i = 0; i < e.anchors.size(); ++i) {
        MapWriter a(y, uwb.Field("anchors") + "[" + std::to_string(i) + "]");
        a.Int("id", e.anchors[i].id);
        a.Vec("position_m", e.anchors[i].p_WA);
        a.Num("range_bias_m", e.anchors[i].range_bias_m);
      }
      y << YAML::EndSeq;
    }
    sensors.Key("magnetometer");
    {
      MapWriter mag(y, sensors.Field("magnetometer"));
      mag.Bool("enabled", e.magnetometer.enabled);
      mag.Vec("field_direction_W", e.magnetometer.m_W);
      mag.Num("noise_sigma", e.magnetometer.noise_sigma);
    }
  }
  m.Key("range_kf");
  {
    MapWriter r(y, m.Field("range_kf"));
    r.Num("process_variance_m2", e.range_kf.process_variance_m2);
    r.Num("measurement_variance_m2", e.range_kf.measurement_variance_m2);
    r.NumIfFinite("gate_sigmas", e.range_kf.gate_sigmas);
  }
  m.Key("complementary");
  {
    MapWriter c(y, m.Field("complementary"));
    c.Num("k_p", e.complementary.k_p);
    c.Num("k_i", e.complementary.k_i);
    c.Num("k_acc", e.complementary.k_acc);
    c.Num("k_mag", e.complementary.k_mag);
    c.Num("accel_gate", e.complementary.accel_gate);
    c.Num("max_bias_radps", e.complementary.max_bias_radps);
  }
  m.Key("initial_sigmas");
  {
    MapWriter s(y, m.Field("initial_sigmas"));
    s.Num("p_m", e.initial_sigmas.p_m);
    s.Num("v_mps", e.initial_sigmas.v_mps);
    s.Num("theta_rad", e.initial_sigmas.theta_rad);
    s.Num("b_a_mps2", e.initial_sigmas.b_a_mps2);
    s.Num("b_g_radps", e.initial_sigmas.b_g_radps);
  }
  m.Num("multilateration_range_sigma_m", e.multilateration_range_sigma_m);
  m.Num("gate_probability", e.gate_probability);
  m.Key("flight_log");
  {
    MapWriter f(y, m.Field("flight_log"));
    f.Num("anchor_prior_sigma_m", e.log_anchor_prior_sigma_m);
  }
}

std::string EstimationText(const EstimationSpec& e) {
  YAML::Emitter y;
  EmitEstimation(y, e, "estimation");
  return y.c_str();
}

}  // namespace

void EmitVehicle(YAML::Emitter& y, const VehicleParams& v) {
  MapWriter m(y, "vehicle");
  m.Str("name", v.name);
  m.Num("mass_kg", v.mass_kg);
  m.Num("arm_length_m", v.arm_length_m);
  m.Mat("inertia_kgm2", v.inertia_B_kgm2);
  m.Vec("drag_Ns_per_m", v.drag_Ns_per_m);
  if (!v.rotor_drag_B_Ns_per_m.isZero(0.0)) m.Vec("rotor_drag_Ns_per_m", v.rotor_drag_B_Ns_per_m);
  m.Num("yaw_moment_per_thrust_m", v.yaw_moment_per_thrust_m);
  m.Num("gravity_mps2", v.gravity_mps2);
  {
    m.Key("motors");
    MapWriter motors(y, m.Field("motors"));
    motors.Bool("limits", v.motor_limits_enabled);
    motors.Num("thrust_min_N", v.motor_thrust_min_N);
    motors.NumIfFinite("thrust_max_N", v.motor_thrust_max_N);
    // The actuation keys only when on, so an ideal vehicle reads as before.
    const MotorDynamics& md = v.motor_dynamics;
    if (md.time_constant_s != 0.0) motors.Num("time_constant_s", md.time_constant_s);
    if (md.thrust_coefficient_N_per_radps2 != 0.0) {
      motors.Num("thrust_coefficient_N_per_radps2", md.thrust_coefficient_N_per_radps2);
    }
    motors.NumIfFinite("max_speed_radps", md.max_speed_radps);
  }
  if (v.computation_delay_periods != 0) m.Key("computation_delay_periods") << v.computation_delay_periods;
  if (v.sensor_latency.imu_s != 0.0 || v.sensor_latency.uwb_s != 0.0) {
    m.Key("sensor_latency");
    MapWriter lat(y, m.Field("sensor_latency"));
    lat.Num("imu_s", v.sensor_latency.imu_s);
    lat.Num("uwb_s", v.sensor_latency.uwb_s);
  }
}

void EmitScenario(YAML::Emitter& y, const Scenario& s, const ScenarioWriteOptions& opt) {
  y.SetDoublePrecision(17);  // EmitGains writes doubles through the emitter
  MapWriter m(y, "");
  m.Str("name", s.name);
  m.Key("vehicle");
  EmitVehicle(y, s.vehicle);
  m.Word("controller", ControllerName(s.gains));
  if (opt.gains) {
    m.Key("gains") << YAML::BeginMap;
    EmitGains(y, s.gains);
    y << YAML::EndMap;
  }
  m.Num("duration_s", s.duration_s);
  m.Key("rates");
  {
    MapWriter r(y, "rates");
    r.Num("outer_hz", s.rates.outer_hz);
    r.Num("inner_hz", s.rates.inner_hz);
    r.Int("substeps", s.rates.substeps);
  }
  m.Key("integrator");
  {
    MapWriter in(y, "integrator");
    in.Word("type", s.integrator == IntegratorKind::kRk4 ? "rk4" : "dopri5");
    in.Num("abs_tol", s.dopri5_abs_tol);
    in.Num("rel_tol", s.dopri5_rel_tol);
  }
  m.Key("attitude_reference");
  {
    MapWriter a(y, "attitude_reference");
    a.Word("rates", s.rate_source == AttitudeRateSource::kNumerical ? "numerical" : "feedforward");
    a.Num("filter_time_constant_s", s.rate_filter_time_constant_s);
    a.Word("between_updates", s.propagate_attitude_reference ? "propagate" : "hold");
  }
  m.Key("trajectory");
  EmitTrajectory(y, s.trajectory, "trajectory");
  m.Key("initial_state");
  {
    MapWriter x0(y, "initial_state");
    x0.Vec("position_m", s.initial_state.p_WB);
    x0.Vec("velocity_mps", s.initial_state.v_WB_W);
    x0.Mat("R_WB", s.initial_state.R_WB);
    x0.Vec("angular_velocity_radps", s.initial_state.w_WB_B);
  }
  const DisturbanceSpec& d = s.disturbances;
  if (!d.model_steps.empty() || !d.forces_W.empty() || !d.torques_B.empty() || !d.gusts_W.empty()) {
    m.Key("disturbances");
    EmitDisturbances(y, d, "disturbances");
  }
  m.Key("divergence");
  {
    MapWriter dv(y, "divergence");
    dv.Num("max_tilt_rad", s.divergence.max_tilt_rad);
    dv.Num("max_position_error_m", s.divergence.max_position_error_m);
    dv.Num("max_angular_rate_radps", s.divergence.max_angular_rate_radps);
  }
  m.Key("metrics");
  {
    MapWriter mt(y, "metrics");
    mt.Num("settle_band_m", s.metrics.settle_band_m);
    mt.Num("within_band_m", s.metrics.within_band_m);
  }
  m.Bool("allow_improper_reference", s.allow_improper_reference);
  m.Word("state", s.state == StateSource::kTrue ? "true" : "estimated");
  const bool skip = !opt.default_estimation && s.state == StateSource::kTrue &&
                    EstimationText(s.estimation) == EstimationText(EstimationSpec{});
  if (!skip) {
    m.Key("estimation");
    EmitEstimation(y, s.estimation, "estimation");
  }
}

std::string ScenarioToYaml(const Scenario& s, const ScenarioWriteOptions& options) {
  YAML::Emitter y;
  EmitScenario(y, s, options);
  if (!y.good()) throw std::logic_error("ScenarioToYaml: " + y.GetLastError());
  return std::string(y.c_str()) + "\n";
}

}  // namespace quadsmc::io
