#include "quadsmc/io/scenario_io.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "quadsmc/io/csv_table.h"
#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/text_file.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::io {
namespace fs = std::filesystem;

namespace {

std::string Resolve(const std::string& base_dir, const std::string& p) {
  if (p.empty() || fs::path(p).is_absolute() || base_dir.empty()) return p;
  return (fs::path(base_dir) / p).string();
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

void ParseImuAxis(YamlMap* m, estimation::ImuAxisSpec* a) {
  a->full_scale = m->GetPositive("full_scale", a->full_scale);
  a->lsb = m->GetNonNegative("lsb", a->lsb);
  a->noise_density = m->GetNonNegative("noise_density", a->noise_density);
  a->bias_random_walk = m->GetNonNegative("bias_random_walk", a->bias_random_walk);
  a->initial_bias_sigma = m->GetNonNegative("initial_bias_sigma", a->initial_bias_sigma);
  m->Finish();
}

double GetProbability(YamlMap* m, const std::string& key, double fallback) {
  const double p = m->GetNonNegative(key, fallback);
  if (p > 1.0) m->Fail(key, "must be in [0, 1]");
  return p;
}

std::vector<estimation::UwbAnchor> ParseAnchors(YamlMap* uwb, const std::string& file) {
  const YAML::Node n = uwb->node()["anchors"];
  if (n.IsMap()) {
    YamlMap m = uwb->GetMap("anchors");
    YamlMap r = m.GetMap("rectangle");
    AnchorRectangle rect;
    rect.x0_m = r.GetPositive("x0_m", rect.x0_m);
    rect.y0_m = r.GetPositive("y0_m", rect.y0_m);
    rect.z0_m = r.GetDouble("z0_m", rect.z0_m);
    const std::vector<double> o =
        r.Has("origin_m") ? r.GetDoubleList("origin_m") : std::vector<double>{rect.origin_x_m, rect.origin_y_m};
    if (o.size() != 2) r.Fail("origin_m", "expected [x, y]");
    rect.origin_x_m = o[0];
    rect.origin_y_m = o[1];
    rect.range_bias_m = r.GetDouble("range_bias_m", rect.range_bias_m);
    r.Finish();
    m.Finish();
    return RectangleAnchors(rect);
  }
  const YAML::Node seq = uwb->GetSequence("anchors");
  std::vector<estimation::UwbAnchor> out;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    YamlMap a(seq[i], file, uwb->FieldPath("anchors") + "[" + std::to_string(i) + "]");
    estimation::UwbAnchor anchor;
    anchor.id = a.GetInt("id");
    for (const auto& prev : out) {
      if (prev.id == anchor.id) a.Fail("id", "duplicate anchor id " + std::to_string(anchor.id));
    }
    anchor.p_WA = a.GetVec3("position_m");
    anchor.range_bias_m = a.GetDouble("range_bias_m", 0.0);
    a.Finish();
    out.push_back(anchor);
  }
  if (out.size() < 4 || out.size() > static_cast<std::size_t>(estimation::kMaxAnchors)) {
    uwb->Fail("anchors", "need 4 to " + std::to_string(estimation::kMaxAnchors) + " anchors, got " +
                             std::to_string(out.size()));
  }
  return out;
}

EstimationSpec ParseEstimation(YamlMap m, const std::string& file) {
  EstimationSpec e;
  e.seed = m.GetUint64("seed", e.seed);
  e.estimator = m.GetChoice("estimator", {"ekf_position", "ekf_ranges"}, "ekf_position") == "ekf_position"
                    ? EstimatorKind::kEkfPosition
                    : EstimatorKind::kEkfRanges;
  e.attitude = m.GetChoice("attitude", {"complementary", "ekf"}, "complementary") == "complementary"
                   ? AttitudeSource::kComplementary
                   : AttitudeSource::kEkf;
  if (auto sensors = m.GetOptionalMap("sensors")) {
    if (auto imu = sensors->GetOptionalMap("imu")) {
      e.imu.rate_hz = imu->GetPositive("rate_hz", e.imu.rate_hz);
      e.random_turn_on_bias = imu->GetBool("random_turn_on_bias", e.random_turn_on_bias);
      if (auto g = imu->GetOptionalMap("gyro")) ParseImuAxis(&*g, &e.imu.gyro);
      if (auto a = imu->GetOptionalMap("accel")) ParseImuAxis(&*a, &e.imu.accel);
      imu->Finish();
    }
    if (auto uwb = sensors->GetOptionalMap("uwb")) {
      e.uwb.rate_hz = uwb->GetPositive("rate_hz", e.uwb.rate_hz);
      e.uwb.schedule = uwb->GetChoice("schedule", {"simultaneous", "round_robin"}, "simultaneous") == "simultaneous"
                           ? estimation::UwbSchedule::kSimultaneous
                           : estimation::UwbSchedule::kRoundRobin;
      e.uwb.noise_variance_m2 = uwb->GetNonNegative("noise_variance_m2", e.uwb.noise_variance_m2);
      e.uwb.dropout_probability = GetProbability(&*uwb, "dropout_probability", e.uwb.dropout_probability);
      e.uwb.nlos_probability = GetProbability(&*uwb, "nlos_probability", e.uwb.nlos_probability);
      e.uwb.nlos_scale_m = uwb->GetNonNegative("nlos_scale_m", e.uwb.nlos_scale_m);
      e.uwb.nlos_shape = uwb->GetPositive("nlos_shape", e.uwb.nlos_shape);
      e.uwb.tag_offset_B_m = uwb->GetVec3("tag_offset_m", e.uwb.tag_offset_B_m);
      if (uwb->Has("anchors")) e.anchors = ParseAnchors(&*uwb, file);
      uwb->Finish();
    }
    if (auto mag = sensors->GetOptionalMap("magnetometer")) {
      e.magnetometer.enabled = mag->GetBool("enabled", e.magnetometer.enabled);
      e.magnetometer.m_W = mag->GetVec3("field_direction_W", e.magnetometer.m_W);
      if (!(e.magnetometer.m_W.norm() > 0.0)) mag->Fail("field_direction_W", "must not be zero");
      e.magnetometer.noise_sigma = mag->GetNonNegative("noise_sigma", e.magnetometer.noise_sigma);
      mag->Finish();
    }
    sensors->Finish();
  }
  if (auto r = m.GetOptionalMap("range_kf")) {
    e.range_kf.process_variance_m2 = r->GetNonNegative("process_variance_m2", e.range_kf.process_variance_m2);
    e.range_kf.measurement_variance_m2 = r->GetPositive("measurement_variance_m2", e.range_kf.measurement_variance_m2);
    e.range_kf.gate_sigmas = r->GetPositive("gate_sigmas", e.range_kf.gate_sigmas);
    r->Finish();
  }
  if (auto c = m.GetOptionalMap("complementary")) {
    e.complementary.k_p = c->GetNonNegative("k_p", e.complementary.k_p);
    e.complementary.k_i = c->GetNonNegative("k_i", e.complementary.k_i);
    e.complementary.k_acc = c->GetNonNegative("k_acc", e.complementary.k_acc);
    e.complementary.k_mag = c->GetNonNegative("k_mag", e.complementary.k_mag);
    e.complementary.accel_gate = c->GetPositive("accel_gate", e.complementary.accel_gate);
    e.complementary.max_bias_radps = c->GetPositive("max_bias_radps", e.complementary.max_bias_radps);
    c->Finish();
  }
  if (auto s = m.GetOptionalMap("initial_sigmas")) {
    e.initial_sigmas.p_m = s->GetPositive("p_m", e.initial_sigmas.p_m);
    e.initial_sigmas.v_mps = s->GetPositive("v_mps", e.initial_sigmas.v_mps);
    e.initial_sigmas.theta_rad = s->GetPositive("theta_rad", e.initial_sigmas.theta_rad);
    e.initial_sigmas.b_a_mps2 = s->GetPositive("b_a_mps2", e.initial_sigmas.b_a_mps2);
    e.initial_sigmas.b_g_radps = s->GetPositive("b_g_radps", e.initial_sigmas.b_g_radps);
    s->Finish();
  }
  e.multilateration_range_sigma_m = m.GetPositive("multilateration_range_sigma_m", e.multilateration_range_sigma_m);
  e.gate_probability = m.GetPositive("gate_probability", e.gate_probability);
  if (!(e.gate_probability > 0.5 && e.gate_probability <= 1.0)) m.Fail("gate_probability", "must be in (0.5, 1]");
  if (auto fl = m.GetOptionalMap("flight_log")) {
    e.log_anchor_prior_sigma_m = fl->GetNonNegative("anchor_prior_sigma_m", e.log_anchor_prior_sigma_m);
    fl->Finish();
  }
  m.Finish();
  const std::string problem = ValidateEstimation(e);
  if (!problem.empty()) m.Fail(problem.substr(std::string("estimation.").size(), problem.find(':') - 11), problem.substr(problem.find(':') + 2));
  return e;
}

}  // namespace

EstimationSpec ParseEstimationSection(const YAML::Node& node, const std::string& file, const std::string& path) {
  return ParseEstimation(YamlMap(node, file, path), file);
}

VehicleParams ParseVehicle(const YAML::Node& node, const std::string& file, const std::string& path) {
  YamlMap m(node, file, path);
  VehicleParams v;
  v.name = m.GetString("name", "vehicle");
  v.mass_kg = m.GetPositive("mass_kg");
  v.arm_length_m = m.GetPositive("arm_length_m");
  const YAML::Node J = m.node()["inertia_kgm2"];
  if (!J) m.Fail("inertia_kgm2", "required field is missing");
  if (J.IsSequence() && J.size() == 3 && J[0].IsScalar()) {
    v.inertia_B_kgm2 = m.GetPositiveVec3OrScalar("inertia_kgm2", Vec3d::Ones()).asDiagonal();
  } else {
    v.inertia_B_kgm2 = m.GetMat3("inertia_kgm2");
  }
  const YAML::Node K = m.node()["drag_Ns_per_m"];
  if (K && K.IsScalar()) {
    v.drag_Ns_per_m.setConstant(m.GetNonNegative("drag_Ns_per_m", 0.0));
  } else {
    v.drag_Ns_per_m = m.GetVec3("drag_Ns_per_m", Vec3d::Zero());
  }
  const YAML::Node D = m.node()["rotor_drag_Ns_per_m"];
  if (D && D.IsScalar()) {
    v.rotor_drag_B_Ns_per_m.setConstant(m.GetNonNegative("rotor_drag_Ns_per_m", 0.0));
  } else {
    v.rotor_drag_B_Ns_per_m = m.GetVec3("rotor_drag_Ns_per_m", Vec3d::Zero());
  }
  v.yaw_moment_per_thrust_m = m.GetPositive("yaw_moment_per_thrust_m", v.yaw_moment_per_thrust_m);
  v.gravity_mps2 = m.GetPositive("gravity_mps2", v.gravity_mps2);
  if (auto motors = m.GetOptionalMap("motors")) {
    v.motor_limits_enabled = motors->GetBool("limits", false);
    v.motor_thrust_min_N = motors->GetNonNegative("thrust_min_N", 0.0);
    if (v.motor_limits_enabled) {
      v.motor_thrust_max_N = motors->GetPositive("thrust_max_N");
    } else {
      v.motor_thrust_max_N = motors->GetPositive("thrust_max_N", v.motor_thrust_max_N);
    }
    MotorDynamics& md = v.motor_dynamics;
    md.time_constant_s = motors->GetNonNegative("time_constant_s", 0.0);
    md.thrust_coefficient_N_per_radps2 = motors->GetNonNegative("thrust_coefficient_N_per_radps2", 0.0);
    md.max_speed_radps = motors->GetPositive("max_speed_radps", md.max_speed_radps);
    motors->Finish();
  }
  v.computation_delay_periods = m.GetInt("computation_delay_periods", 0);
  if (auto lat = m.GetOptionalMap("sensor_latency")) {
    v.sensor_latency.imu_s = lat->GetNonNegative("imu_s", 0.0);
    v.sensor_latency.uwb_s = lat->GetNonNegative("uwb_s", 0.0);
    lat->Finish();
  }
  // Sigmas and the observability report of an identified vehicle (docs/calibration.md):
  // read by people, not by the simulator.
  m.Ignore("identification");
  m.Finish();
  const std::string problem = ValidateVehicle(v);
  if (!problem.empty()) {
    const std::string field = problem.substr(0, problem.find(':'));
    if (const auto dot = field.find('.'); dot != std::string::npos) {
      // "motors.time_constant_s: ..." -> at the line of that key in its section.
      const std::string section = field.substr(0, dot);
      const YAML::Node sub = m.node()[section][field.substr(dot + 1)];
      m.FailAt(sub ? sub : m.node()[section], m.FieldPath(field), problem.substr(problem.find(':') + 2));
    }
    const std::string key = field == "motor_thrust_min_N" ? "motors" : field == "motor_thrust_max_N" ? "motors" : field;
    m.Fail(key, problem.substr(problem.find(':') + 2));
  }
  return v;
}

VehicleParams ReadVehicle(const std::string& path_or_name) {
  if (IsRegularFile(path_or_name)) return ParseVehicle(LoadYamlFile(path_or_name), path_or_name, "");
  if (auto text = EmbeddedFile("vehicles", path_or_name)) {
    const std::string name = "<built-in vehicle " + path_or_name + ">";
    return ParseVehicle(LoadYamlString(*text, name), name, "");
  }
  throw InputError(
      path_or_name, 0, "",
      NotAFileReason(path_or_name) + ", and not a built-in vehicle (" + JoinNames(EmbeddedNames("vehicles")) + ")");
}

Trajectory ReadTrajectoryCsv(const std::string& path) {
  const CsvTable table = ReadCsv(path, {"t", "x", "y", "z", "yaw"});
  CheckTimeOrder(table, TimeOrder::kStrictlyIncreasing);
  if (table.rows.size() < 2) throw InputError(path, table.lines.back(), "", "need at least 2 rows");
  std::vector<double> t, yaw;
  std::vector<Vec3d> p;
  t.reserve(table.rows.size());
  yaw.reserve(table.rows.size());
  p.reserve(table.rows.size());
  for (const auto& r : table.rows) {
    t.push_back(r[0]);
    p.emplace_back(r[1], r[2], r[3]);
    yaw.push_back(r[4]);
  }
  return Trajectory(SampledTrajectory(t, p, yaw), fs::path(path).stem().string());
}

namespace {

// One row of numbers of an inline list (`points`, `knots`): `n` finite numbers, else `expected` at the row's line.
std::vector<double> FiniteRow(YamlMap& m, const YAML::Node& row, const std::string& field, std::size_t n,
                              const std::string& expected) {
  if (!row.IsSequence() || row.size() != n) m.FailAt(row, field, expected);
  std::vector<double> values;
  for (std::size_t k = 0; k < n; ++k) {
    char* end = nullptr;
    const std::string text = row[k].IsScalar() ? row[k].Scalar() : "";
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !std::isfinite(v)) m.FailAt(row[k], field, "expected a finite number");
    values.push_back(v);
  }
  return values;
}

Trajectory ParseHelix(YamlMap& m, const std::string& name) {
  HelixTrajectory h;
  h.radius_m = m.GetPositive("radius_m", h.radius_m);
  h.omega_radps = m.GetDouble("omega_radps", h.omega_radps);
  h.z0_m = m.GetDouble("z0_m", h.z0_m);
  h.climb_mps = m.GetDouble("climb_mps", h.climb_mps);
  h.yaw_rate_radps = m.GetDouble("yaw_rate_radps", h.yaw_rate_radps);
  return Trajectory(h, name);
}

Trajectory ParseVerticalCircle(YamlMap& m, const std::string& name) {
  VerticalCircleTrajectory c;
  c.center_W = m.GetVec3("center_m", c.center_W);
  c.radius_m = m.GetPositive("radius_m", c.radius_m);
  c.omega_radps = m.GetDouble("omega_radps", c.omega_radps);
  c.plane_azimuth_rad = m.GetDouble("plane_azimuth_rad", c.plane_azimuth_rad);
  c.yaw_rad = m.GetDouble("yaw_rad", c.yaw_rad);
  return Trajectory(c, name);
}

// `points`: [t, x, y, z] rows, times strictly increasing.
Trajectory ParsePolyline(YamlMap& m, const std::string& name) {
  PolylineTrajectory p;
  const YAML::Node pts = m.GetSequence("points");
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const std::string f = m.FieldPath("points") + "[" + std::to_string(i) + "]";
    const std::vector<double> row = FiniteRow(m, pts[i], f, 4, "expected [t, x, y, z]");
    if (!p.t_s.empty() && !(row[0] > p.t_s.back())) m.FailAt(pts[i], f, "times must increase strictly");
    p.t_s.push_back(row[0]);
    p.corners_W.emplace_back(row[1], row[2], row[3]);
  }
  if (p.t_s.size() < 2) m.Fail("points", "need at least 2 points");
  p.yaw_rate_radps = m.GetDouble("yaw_rate_radps", 0.0);
  return Trajectory(p, name);
}

// `hover` holds one pose; `step` jumps from one to the other at t_step_s.
Trajectory ParseHoverStep(YamlMap& m, const std::string& type, const std::string& name) {
  HoverStepTrajectory h;
  if (type == "hover") {
    h.p0_W = h.p1_W = m.GetVec3("position_m", h.p0_W);
    h.yaw0_rad = h.yaw1_rad = m.GetDouble("yaw_rad", 0.0);
  } else {
    h.p0_W = m.GetVec3("from_m");
    h.p1_W = m.GetVec3("to_m");
    h.t_step_s = m.GetNonNegative("t_step_s", 1.0);
    h.yaw0_rad = m.GetDouble("yaw_from_rad", 0.0);
    h.yaw1_rad = m.GetDouble("yaw_to_rad", h.yaw0_rad);
  }
  return Trajectory(h, name);
}

Trajectory ParseWaypoints(YamlMap& m, const std::string& file, const std::string& name) {
  WaypointTrajectory w;
  w.minimum_snap = m.GetChoice("smoothness", {"min_jerk", "min_snap"}, "min_snap") == "min_snap";
  const YAML::Node pts = m.GetSequence("points");
  for (std::size_t i = 0; i < pts.size(); ++i) {
    YamlMap pm(pts[i], file, m.FieldPath("points") + "[" + std::to_string(i) + "]");
    const double t = pm.GetDouble("t_s");
    if (!w.t_s.empty() && !(t > w.t_s.back())) pm.Fail("t_s", "times must increase strictly");
    w.t_s.push_back(t);
    w.p_WD.push_back(pm.GetVec3("position_m"));
    w.yaw_rad.push_back(pm.GetDouble("yaw_rad", 0.0));
    pm.Finish();
  }
  if (w.t_s.size() < 2) m.Fail("points", "need at least 2 waypoints");
  return Trajectory(w, name);
}

// The knots of a `csv` trajectory inline: [t, x, y, z, yaw] rows.
Trajectory ParseSplineKnots(YamlMap& m, const std::string& name) {
  const YAML::Node rows = m.GetSequence("knots");
  std::vector<double> t, yaw;
  std::vector<Vec3d> p;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string f = m.FieldPath("knots") + "[" + std::to_string(i) + "]";
    const std::vector<double> v = FiniteRow(m, rows[i], f, 5, "expected [t, x, y, z, yaw]");
    if (!t.empty() && !(v[0] > t.back())) m.FailAt(rows[i], f, "times must increase strictly");
    t.push_back(v[0]);
    p.emplace_back(v[1], v[2], v[3]);
    yaw.push_back(v[4]);
  }
  if (t.size() < 2) m.Fail("knots", "need at least 2 knots");
  return Trajectory(SampledTrajectory(t, p, yaw), name);
}

}  // namespace

Trajectory ParseTrajectory(const YAML::Node& node, const std::string& file, const std::string& path,
                           const std::string& base_dir) {
  YamlMap m(node, file, path);
  const std::string type = m.GetChoice(
      "type", {"helix", "circle", "rectangle", "polyline", "hover", "step", "waypoints", "csv", "spline", "attitude"},
      "");
  const std::string name = m.GetString("name", type);
  Trajectory out;
  if (type == "helix") {
    out = ParseHelix(m, name);
  } else if (type == "circle") {
    out = ParseVerticalCircle(m, name);
  } else if (type == "rectangle") {
    out = PaperRectangle();
    out = Trajectory(out.impl(), name);
  } else if (type == "polyline") {
    out = ParsePolyline(m, name);
  } else if (type == "hover" || type == "step") {
    out = ParseHoverStep(m, type, name);
  } else if (type == "waypoints") {
    out = ParseWaypoints(m, file, name);
  } else if (type == "csv") {
    const std::string csv = Resolve(base_dir, m.GetString("file"));
    out = ReadTrajectoryCsv(csv);
    if (m.Has("name")) out = Trajectory(out.impl(), name);
  } else if (type == "spline") {
    out = ParseSplineKnots(m, name);
  } else {  // attitude
    AttitudeOnlyTrajectory a;
    a.printed_improper = m.GetBool("printed_improper", false);
    out = Trajectory(a, name);
  }
  m.Finish();
  return out;
}

DisturbanceSpec ParseDisturbances(const YAML::Node& seq, const std::string& file, const std::string& path) {
  DisturbanceSpec d;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    YamlMap m(seq[i], file, path + "[" + std::to_string(i) + "]");
    const std::string type =
        m.GetChoice("type", {"mass_step", "inertia_step", "force_W", "torque_B", "gust_W"}, "");
    if (type == "mass_step") {
      ModelStep s;
      s.kind = ModelStep::Kind::kMass;
      s.t_s = m.GetNonNegative("t_s", 0.0);
      s.mass_delta_kg = m.GetDouble("delta_kg");
      d.model_steps.push_back(s);
    } else if (type == "inertia_step") {
      ModelStep s;
      s.kind = ModelStep::Kind::kInertia;
      s.t_s = m.GetNonNegative("t_s", 0.0);
      s.inertia_delta_fraction = m.GetDouble("delta_fraction");
      if (!(s.inertia_delta_fraction > -1.0)) m.Fail("delta_fraction", "must be > -1");
      d.model_steps.push_back(s);
    } else if (type == "force_W" || type == "torque_B") {
      TimeProfile p;
      const std::string shape = m.GetChoice("shape", {"constant", "step", "sin", "cos"}, "constant");
      p.shape = shape == "sin" ? TimeProfile::Shape::kSin
                : shape == "cos" ? TimeProfile::Shape::kCos
                                 : TimeProfile::Shape::kConstant;
      p.amplitude = m.GetVec3(type == "force_W" ? "amplitude_N" : "amplitude_Nm");
      p.omega_radps = m.GetDouble("omega_radps", 1.0);
      p.phase_rad = m.GetDouble("phase_rad", 0.0);
      p.t_start_s = m.GetNonNegative("t_start_s", 0.0);
      p.t_end_s = m.GetDouble("t_end_s", p.t_end_s);
      if (!(p.t_end_s > p.t_start_s)) m.Fail("t_end_s", "must be after t_start_s");
      (type == "force_W" ? d.forces_W : d.torques_B).push_back(p);
    } else {
      GustSpec g;
      g.sigma_N = m.GetVec3("sigma_N");
      if ((g.sigma_N.array() < 0.0).any()) m.Fail("sigma_N", "must be >= 0");
      g.correlation_time_s = m.GetPositive("correlation_time_s", 1.0);
      g.t_start_s = m.GetNonNegative("t_start_s", 0.0);
      g.t_end_s = m.GetDouble("t_end_s", g.t_end_s);
      g.seed = m.GetUint64("seed", g.seed);
      d.gusts_W.push_back(g);
    }
    m.Finish();
  }
  return d;
}

namespace {

// `vehicle`: an inline map, or a file or built-in name (a missing file is reported at the key's line).
VehicleParams ParseScenarioVehicle(YamlMap& m, const std::string& file, const std::string& base_dir) {
  if (m.Has("vehicle") && m.node()["vehicle"].IsMap()) {
    VehicleParams vehicle = ParseVehicle(m.node()["vehicle"], file, m.FieldPath("vehicle"));
    m.Ignore("vehicle");
    return vehicle;
  }
  const std::string veh = m.GetString("vehicle", "paper_table1");
  try {
    return ReadVehicle(PathExists(Resolve(base_dir, veh)) ? Resolve(base_dir, veh) : veh);
  } catch (const InputError& e) {
    if (e.file() == veh) m.Fail("vehicle", e.what());
    throw;
  }
}

// `controller` and `gains` (an inline map or a gains file); without gains, the controller's defaults.
ControllerGains ParseScenarioGains(YamlMap& m, const std::string& file, const std::string& base_dir) {
  const std::string controller = m.GetChoice("controller", {"smc", "pd", "pid"}, "smc");
  if (!m.Has("gains")) {
    return controller == "smc"   ? ControllerGains{SmcGains{}}
           : controller == "pid" ? ControllerGains{PidGains{}}
                                 : ControllerGains{PdGains{}};
  }
  const YAML::Node g = m.node()["gains"];
  // Only the gains are kept: a whole GainsFile is not assigned (its YAML nodes' assignment writes
  // through to the node they referred to, and may throw).
  ControllerGains gains{SmcGains{}};
  if (g.IsMap()) {
    gains = ParseGains(g, file, m.FieldPath("gains")).gains;
  } else {
    const std::string ref = m.GetString("gains");
    try {
      gains = ReadGainsFile(PathExists(Resolve(base_dir, ref)) ? Resolve(base_dir, ref) : ref).gains;
    } catch (const InputError& e) {
      if (e.file() == ref) m.Fail("gains", e.what());
      throw;
    }
  }
  m.Ignore("gains");
  if (ControllerName(gains) != controller && m.Has("controller")) {
    m.Fail("controller", "is '" + controller + "' but the gains are for '" + ControllerName(gains) + "'");
  }
  return gains;
}

// `duration_s` and `rates`: a run must hold one controller update, and end: a typo such as 1e9 would
// otherwise keep the program busy for weeks before writing anything.
void ParseDurationAndRates(YamlMap& m, Scenario* s) {
  s->duration_s = m.GetPositive("duration_s", 20.0);
  if (auto r = m.GetOptionalMap("rates")) {
    s->rates.outer_hz = r->GetPositive("outer_hz", s->rates.outer_hz);
    s->rates.inner_hz = r->GetPositive("inner_hz", s->rates.inner_hz);
    s->rates.substeps = r->GetInt("substeps", 1);
    r->Finish();
  }
  if (s->duration_s < 1.0 / s->rates.outer_hz) {
    m.Fail("duration_s", "shorter than one outer-loop period (" + std::to_string(1.0 / s->rates.outer_hz) + " s)");
  }
  if (s->duration_s > kMaxScenarioDurationS) {
    m.Fail("duration_s", "longer than one day (" + std::to_string(static_cast<int>(kMaxScenarioDurationS)) + " s)");
  }
}

void ParseIntegrator(YamlMap& m, Scenario* s) {
  if (auto in = m.GetOptionalMap("integrator")) {
    s->integrator =
        in->GetChoice("type", {"rk4", "dopri5"}, "rk4") == "rk4" ? IntegratorKind::kRk4 : IntegratorKind::kDopri5;
    s->dopri5_abs_tol = in->GetPositive("abs_tol", s->dopri5_abs_tol);
    s->dopri5_rel_tol = in->GetPositive("rel_tol", s->dopri5_rel_tol);
    in->Finish();
  }
}

void ParseAttitudeReference(YamlMap& m, Scenario* s) {
  if (auto a = m.GetOptionalMap("attitude_reference")) {
    s->rate_source = a->GetChoice("rates", {"numerical", "feedforward"}, "numerical") == "numerical"
                         ? AttitudeRateSource::kNumerical
                         : AttitudeRateSource::kFeedforward;
    s->rate_filter_time_constant_s = a->GetNonNegative("filter_time_constant_s", s->rate_filter_time_constant_s);
    s->propagate_attitude_reference =
        a->GetChoice("between_updates", {"propagate", "hold"}, "propagate") == "propagate";
    a->Finish();
  }
}

// `initial_state`: the attitude as rpy_rad or as the exact R_WB (what the scenario writer emits), not both.
void ParseInitialState(YamlMap& m, RigidBodyState* x) {
  if (auto x0 = m.GetOptionalMap("initial_state")) {
    x->p_WB = x0->GetVec3("position_m", Vec3d::Zero());
    x->v_WB_W = x0->GetVec3("velocity_mps", Vec3d::Zero());
    if (x0->Has("R_WB")) {
      // ValidateScenario checks that the matrix is a rotation.
      if (x0->Has("rpy_rad")) x0->Fail("rpy_rad", "give either rpy_rad or R_WB, not both");
      x->R_WB = x0->GetMat3("R_WB");
      x0->Ignore("rpy_rad");
    } else {
      const Vec3d rpy = x0->GetVec3("rpy_rad", Vec3d::Zero());
      x->R_WB = RotZ(rpy.z()) * RotY(rpy.y()) * RotX(rpy.x());
      x0->Ignore("R_WB");
    }
    x->w_WB_B = x0->GetVec3("angular_velocity_radps", Vec3d::Zero());
    x0->Finish();
  }
}

void ParseDivergenceLimits(YamlMap& m, DivergenceLimits* d) {
  if (auto dv = m.GetOptionalMap("divergence")) {
    if (dv->Has("max_tilt_rad")) {
      // Radians as stored: the writer's exact form (deg -> rad would round).
      if (dv->Has("max_tilt_deg")) dv->Fail("max_tilt_deg", "give either max_tilt_deg or max_tilt_rad, not both");
      d->max_tilt_rad = dv->GetPositive("max_tilt_rad");
      dv->Ignore("max_tilt_deg");
    } else {
      d->max_tilt_rad = dv->GetPositive("max_tilt_deg", d->max_tilt_rad * 180.0 / M_PI) * M_PI / 180.0;
      dv->Ignore("max_tilt_rad");
    }
    d->max_position_error_m = dv->GetPositive("max_position_error_m", d->max_position_error_m);
    d->max_angular_rate_radps = dv->GetPositive("max_angular_rate_radps", d->max_angular_rate_radps);
    dv->Finish();
  }
}

// ValidateScenario's "a.b.c: reason", reported at the top-level key's line.
void ThrowIfInvalid(const Scenario& s, const YAML::Node& node, const YamlMap& m, const std::string& file) {
  const std::string problem = ValidateScenario(s);
  if (problem.empty()) return;
  const std::string field = problem.substr(0, problem.find(':'));
  const std::string top = field.substr(0, field.find('.'));
  const YAML::Node at = node[top] ? node[top] : node;
  throw InputError(file, at.Mark().line + 1, m.FieldPath(field), problem.substr(problem.find(':') + 2));
}

}  // namespace

Scenario ParseScenario(const YAML::Node& node, const std::string& file, const std::string& base_dir,
                       const std::string& path) {
  YamlMap m(node, file, path);
  Scenario s;
  s.name = m.GetString("name", fs::path(file).stem().string());
  s.vehicle = ParseScenarioVehicle(m, file, base_dir);
  s.gains = ParseScenarioGains(m, file, base_dir);
  ParseDurationAndRates(m, &s);
  ParseIntegrator(m, &s);
  ParseAttitudeReference(m, &s);
  s.trajectory = ParseTrajectory(m.GetMap("trajectory").node(), file, m.FieldPath("trajectory"), base_dir);
  ParseInitialState(m, &s.initial_state);
  if (m.Has("disturbances")) {
    s.disturbances = ParseDisturbances(m.GetSequence("disturbances"), file, m.FieldPath("disturbances"));
  } else {
    m.Ignore("disturbances");
  }
  ParseDivergenceLimits(m, &s.divergence);
  if (auto mt = m.GetOptionalMap("metrics")) {
    s.metrics.settle_band_m = mt->GetPositive("settle_band_m", s.metrics.settle_band_m);
    s.metrics.within_band_m = mt->GetPositive("within_band_m", s.metrics.within_band_m);
    mt->Finish();
  }
  s.allow_improper_reference = m.GetBool("allow_improper_reference", false);
  s.state = m.GetChoice("state", {"true", "estimated"}, "true") == "true" ? StateSource::kTrue : StateSource::kEstimated;
  if (auto est = m.GetOptionalMap("estimation")) s.estimation = ParseEstimation(*est, file);
  m.Finish();
  ThrowIfInvalid(s, node, m, file);
  return s;
}

Scenario ReadScenario(const std::string& path_or_name) {
  if (IsRegularFile(path_or_name)) {
    return ParseScenario(LoadYamlFile(path_or_name), path_or_name, fs::path(path_or_name).parent_path().string());
  }
  if (auto text = EmbeddedFile("scenarios", path_or_name)) {
    const std::string name = "<built-in scenario " + path_or_name + ">";
    Scenario s = ParseScenario(LoadYamlString(*text, name), name, "");
    s.name = path_or_name;
    return s;
  }
  throw InputError(
      path_or_name, 0, "",
      NotAFileReason(path_or_name) + ", and not a built-in scenario (" + JoinNames(EmbeddedNames("scenarios")) + ")");
}

}  // namespace quadsmc::io
