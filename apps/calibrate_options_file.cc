#include "apps/calibrate_options_file.h"

#include <filesystem>
#include <string>

#include "quadsmc/io/input_error.h"
#include "quadsmc/io/text_file.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::apps {
namespace {

BiasModel ReadBias(io::YamlMap& m, BiasModel current) {
  if (!m.Has("bias")) return current;
  return ParseBiasModel(m.GetChoice("bias", {"none", "shared", "per-anchor"}, ""));
}

RobustLoss ReadLoss(io::YamlMap& m, RobustLoss current) {
  if (!m.Has("loss")) return current;
  return ParseRobustLoss(m.GetChoice("loss", {"none", "huber", "cauchy"}, ""));
}

int ReadCount(io::YamlMap& m, const std::string& key, int current, int min) {
  const int v = m.GetInt(key, current);
  if (v < min) m.Fail(key, "must be >= " + std::to_string(min));
  return v;
}

void ReadSurvey(io::YamlMap& m, calibration::SurveyOptions& o) {
  m.RefuseRenamed({{"bias_prior_sigma", "bias_prior_sigma_m"},
                   {"tag_offset_prior_sigma", "tag_offset_prior_sigma_m"},
                   {"anisotropy_prior_sigma", "anisotropy_prior_sigma_m"},
                   {"range_sigma", "range_sigma_m"},
                   {"max_truth_gap", "max_truth_gap_s"}});
  o.bias = ReadBias(m, o.bias);
  o.bias_prior_sigma_m = m.GetDouble("bias_prior_sigma_m", o.bias_prior_sigma_m);
  o.estimate_scale = m.GetBool("estimate_scale", o.estimate_scale);
  o.scale_prior_sigma = m.GetDouble("scale_prior_sigma", o.scale_prior_sigma);
  o.estimate_tag_offset = m.GetBool("estimate_tag_offset", o.estimate_tag_offset);
  o.tag_offset_prior_sigma_m = m.GetDouble("tag_offset_prior_sigma_m", o.tag_offset_prior_sigma_m);
  o.estimate_anisotropy = m.GetBool("estimate_anisotropy", o.estimate_anisotropy);
  o.anisotropy_prior_sigma_m = m.GetDouble("anisotropy_prior_sigma_m", o.anisotropy_prior_sigma_m);
  o.anisotropy_anchor_field = m.GetBool("anisotropy_anchor_field", o.anisotropy_anchor_field);
  o.anchor_prior_sigma_scale = m.GetNonNegative("anchor_prior_sigma_scale", o.anchor_prior_sigma_scale);
  o.loss = ReadLoss(m, o.loss);
  o.loss_scale_sigmas = m.GetPositive("loss_scale_sigmas", o.loss_scale_sigmas);
  o.range_sigma_m = m.GetDouble("range_sigma_m", o.range_sigma_m);
  o.outlier_sigmas = m.GetPositive("outlier_sigmas", o.outlier_sigmas);
  o.max_truth_gap_s = m.GetPositive("max_truth_gap_s", o.max_truth_gap_s);
  o.correlated_residuals = m.GetBool("correlated_residuals", o.correlated_residuals);
  o.max_iterations = ReadCount(m, "max_iterations", o.max_iterations, 1);
  o.num_threads = ReadCount(m, "num_threads", o.num_threads, 1);
  // A file that names the model forces it, unless it also asks for selection.
  if (m.Has("bias") || m.Has("estimate_tag_offset") || m.Has("estimate_anisotropy")) o.select_model = false;
  o.select_model = m.GetBool("select_model", o.select_model);
  o.cv_folds = ReadCount(m, "cv_folds", o.cv_folds, 2);
  m.Finish();
}

void ReadImuStatic(io::YamlMap& m, calibration::ImuStaticOptions& o) {
  m.RefuseRenamed({{"min_initial_rest", "min_initial_rest_s"},
                   {"window", "window_s"},
                   {"min_static_duration", "min_static_duration_s"}});
  o.min_initial_rest_s = m.GetPositive("min_initial_rest_s", o.min_initial_rest_s);
  o.window_s = m.GetPositive("window_s", o.window_s);
  if (m.Has("threshold_factors")) {
    const std::vector<double> k = m.GetDoubleList("threshold_factors");
    if (k.empty()) m.Fail("threshold_factors", "expected a non-empty list");
    for (double v : k) {
      if (!(v > 1.0)) m.Fail("threshold_factors", "every factor must be > 1 (a multiple of the rest's level)");
    }
    o.threshold_factors = k;
  }
  o.min_static_duration_s = m.GetPositive("min_static_duration_s", o.min_static_duration_s);
  // 9 unknowns in the full accelerometer model: fewer poses cannot determine it.
  o.min_poses = ReadCount(m, "min_poses", o.min_poses, 9);
  o.estimate_accel_matrix = m.GetBool("estimate_accel_matrix", o.estimate_accel_matrix);
  o.estimate_gyro_matrix = m.GetBool("estimate_gyro_matrix", o.estimate_gyro_matrix);
  o.num_threads = ReadCount(m, "num_threads", o.num_threads, 1);
  m.Finish();
}

void ReadFlight(io::YamlMap& m, calibration::FlightOptions& o) {
  m.RefuseRenamed({{"keyframe_dt", "keyframe_dt_s"},
                   {"gyro_noise_density", "gyro_noise_density_radps_per_sqrthz"},
                   {"fallback_gyro_noise_density", "fallback_gyro_noise_density_radps_per_sqrthz"},
                   {"accel_noise_density", "accel_noise_density_mps2_per_sqrthz"},
                   {"fallback_accel_noise_density", "fallback_accel_noise_density_mps2_per_sqrthz"},
                   {"initial_static_duration", "initial_static_duration_s"},
                   {"tag_offset_prior_sigma", "tag_offset_prior_sigma_m"},
                   {"range_sigma", "range_sigma_m"}});
  o.keyframe_dt_s = m.GetPositive("keyframe_dt_s", o.keyframe_dt_s);
  o.gyro_noise_density_radps_per_sqrthz =
      m.GetDouble("gyro_noise_density_radps_per_sqrthz", o.gyro_noise_density_radps_per_sqrthz);
  o.accel_noise_density_mps2_per_sqrthz =
      m.GetDouble("accel_noise_density_mps2_per_sqrthz", o.accel_noise_density_mps2_per_sqrthz);
  o.fallback_gyro_noise_density_radps_per_sqrthz =
      m.GetPositive("fallback_gyro_noise_density_radps_per_sqrthz", o.fallback_gyro_noise_density_radps_per_sqrthz);
  o.fallback_accel_noise_density_mps2_per_sqrthz =
      m.GetPositive("fallback_accel_noise_density_mps2_per_sqrthz", o.fallback_accel_noise_density_mps2_per_sqrthz);
  o.initial_static_duration_s = m.GetPositive("initial_static_duration_s", o.initial_static_duration_s);
  o.bias = ReadBias(m, o.bias);
  o.anchor_prior_sigma_scale = m.GetNonNegative("anchor_prior_sigma_scale", o.anchor_prior_sigma_scale);
  o.estimate_tag_offset = m.GetBool("estimate_tag_offset", o.estimate_tag_offset);
  o.tag_offset_prior_sigma_m = m.GetDouble("tag_offset_prior_sigma_m", o.tag_offset_prior_sigma_m);
  o.loss = ReadLoss(m, o.loss);
  o.loss_scale_sigmas = m.GetPositive("loss_scale_sigmas", o.loss_scale_sigmas);
  o.range_sigma_m = m.GetDouble("range_sigma_m", o.range_sigma_m);
  o.per_anchor_range_sigma = m.GetBool("per_anchor_range_sigma", o.per_anchor_range_sigma);
  o.correlated_residuals = m.GetBool("correlated_residuals", o.correlated_residuals);
  o.outlier_sigmas = m.GetPositive("outlier_sigmas", o.outlier_sigmas);
  o.max_iterations = ReadCount(m, "max_iterations", o.max_iterations, 1);
  o.num_threads = ReadCount(m, "num_threads", o.num_threads, 1);
  o.window_s = m.GetDouble("window_s", o.window_s);  // <= 0: the whole log as one problem
  // Naming the model in the file forces it, as for the survey.
  if (m.Has("bias") || m.Has("estimate_tag_offset")) o.select_model = false;
  o.select_model = m.GetBool("select_model", o.select_model);
  m.Finish();
}

void ReadVehicleId(io::YamlMap& m, calibration::VehicleIdOptions& o) {
  m.RefuseRenamed({{"accel_bias_prior_sigma", "accel_bias_prior_sigma_mps2"},
                   {"gyro_bias_prior_sigma", "gyro_bias_prior_sigma_radps"}});
  o.window_s = m.GetPositive("window_s", o.window_s);
  o.known_mass_kg = m.GetNonNegative("known_mass_kg", o.known_mass_kg);
  o.estimate_products = m.GetBool("estimate_products", o.estimate_products);
  o.estimate_motor_time_constant = m.GetBool("estimate_motor_time_constant", o.estimate_motor_time_constant);
  o.estimate_com_offset = m.GetBool("estimate_com_offset", o.estimate_com_offset);
  const std::string frame = m.GetString("drag_frame", o.drag_in_body_frame ? "body" : "world");
  if (frame != "body" && frame != "world") m.Fail("drag_frame", "must be body (rotor drag) or world (eq. 3)");
  o.drag_in_body_frame = frame == "body";
  for (auto [key, field] : {std::pair{"thrust_gain_prior_rel_sigma", &o.thrust_gain_prior_rel_sigma},
                            std::pair{"drag_prior_sigma_per_s", &o.drag_prior_sigma_per_s},
                            std::pair{"inertia_prior_rel_sigma", &o.inertia_prior_rel_sigma},
                            std::pair{"product_prior_rel_sigma", &o.product_prior_rel_sigma},
                            std::pair{"yaw_moment_prior_rel_sigma", &o.yaw_moment_prior_rel_sigma},
                            std::pair{"com_prior_sigma_m", &o.com_prior_sigma_m},
                            std::pair{"motor_time_constant_prior_sigma_s", &o.motor_time_constant_prior_sigma_s},
                            std::pair{"accel_bias_prior_sigma_mps2", &o.accel_bias_prior_sigma_mps2},
                            std::pair{"gyro_bias_prior_sigma_radps", &o.gyro_bias_prior_sigma_radps},
                            std::pair{"max_pose_gap_s", &o.max_pose_gap_s}}) {
    *field = m.GetPositive(key, *field);
  }
  o.excited_ratio = m.GetPositive("excited_ratio", o.excited_ratio);
  o.at_prior_ratio = m.GetPositive("at_prior_ratio", o.at_prior_ratio);
  if (!(o.excited_ratio < o.at_prior_ratio) || o.at_prior_ratio > 1.0) {
    m.Fail("at_prior_ratio", "need excited_ratio < at_prior_ratio <= 1");
  }
  o.max_iterations = ReadCount(m, "max_iterations", o.max_iterations, 1);
  o.num_threads = ReadCount(m, "num_threads", o.num_threads, 1);
  m.Finish();
}

}  // namespace

void ApplyOptionsFile(const std::string& path, CalibrateOptions& o) {
  if (!io::IsRegularFile(path)) throw io::InputError(path, 0, "", io::NotAFileReason(path));
  io::YamlMap root(io::LoadYamlFile(path), path, "");
  if (root.Has("method"))
    o.method = root.GetChoice("method", {"auto", "survey", "imu-static", "flight", "vehicle"}, "");
  if (auto m = root.GetOptionalMap("survey")) ReadSurvey(*m, o.survey);
  if (auto m = root.GetOptionalMap("imu_static")) ReadImuStatic(*m, o.imu_static);
  if (auto m = root.GetOptionalMap("flight")) ReadFlight(*m, o.flight);
  if (auto m = root.GetOptionalMap("vehicle")) ReadVehicleId(*m, o.vehicle);
  root.Finish();
}

}  // namespace quadsmc::apps
