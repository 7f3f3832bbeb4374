#include "apps/calibrate_options_file.h"

#include <filesystem>

#include "quadsmc/io/input_error.h"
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
  o.bias = ReadBias(m, o.bias);
  o.bias_prior_sigma = m.GetDouble("bias_prior_sigma", o.bias_prior_sigma);
  o.estimate_scale = m.GetBool("estimate_scale", o.estimate_scale);
  o.scale_prior_sigma = m.GetDouble("scale_prior_sigma", o.scale_prior_sigma);
  o.estimate_tag_offset = m.GetBool("estimate_tag_offset", o.estimate_tag_offset);
  o.tag_offset_prior_sigma = m.GetDouble("tag_offset_prior_sigma", o.tag_offset_prior_sigma);
  o.anchor_prior_sigma_scale = m.GetNonNegative("anchor_prior_sigma_scale", o.anchor_prior_sigma_scale);
  o.loss = ReadLoss(m, o.loss);
  o.loss_scale_sigmas = m.GetPositive("loss_scale_sigmas", o.loss_scale_sigmas);
  o.range_sigma = m.GetDouble("range_sigma", o.range_sigma);
  o.outlier_sigmas = m.GetPositive("outlier_sigmas", o.outlier_sigmas);
  o.max_truth_gap = m.GetPositive("max_truth_gap", o.max_truth_gap);
  o.correlated_residuals = m.GetBool("correlated_residuals", o.correlated_residuals);
  o.max_iterations = ReadCount(m, "max_iterations", o.max_iterations, 1);
  o.num_threads = ReadCount(m, "num_threads", o.num_threads, 1);
  // A file that names the model forces it, unless it also asks for selection.
  if (m.Has("bias") || m.Has("estimate_tag_offset")) o.select_model = false;
  o.select_model = m.GetBool("select_model", o.select_model);
  o.cv_folds = ReadCount(m, "cv_folds", o.cv_folds, 2);
  m.Finish();
}

void ReadImuStatic(io::YamlMap& m, calibration::ImuStaticOptions& o) {
  o.min_initial_rest = m.GetPositive("min_initial_rest", o.min_initial_rest);
  o.window = m.GetPositive("window", o.window);
  if (m.Has("threshold_factors")) {
    const std::vector<double> k = m.GetDoubleList("threshold_factors");
    if (k.empty()) m.Fail("threshold_factors", "expected a non-empty list");
    for (double v : k) {
      if (!(v > 1.0)) m.Fail("threshold_factors", "every factor must be > 1 (a multiple of the rest's level)");
    }
    o.threshold_factors = k;
  }
  o.min_static_duration = m.GetPositive("min_static_duration", o.min_static_duration);
  // 9 unknowns in the full accelerometer model: fewer poses cannot determine it.
  o.min_poses = ReadCount(m, "min_poses", o.min_poses, 9);
  o.estimate_accel_matrix = m.GetBool("estimate_accel_matrix", o.estimate_accel_matrix);
  o.estimate_gyro_matrix = m.GetBool("estimate_gyro_matrix", o.estimate_gyro_matrix);
  o.num_threads = ReadCount(m, "num_threads", o.num_threads, 1);
  m.Finish();
}

void ReadFlight(io::YamlMap& m, calibration::FlightOptions& o) {
  o.keyframe_dt = m.GetPositive("keyframe_dt", o.keyframe_dt);
  o.gyro_noise_density = m.GetDouble("gyro_noise_density", o.gyro_noise_density);
  o.accel_noise_density = m.GetDouble("accel_noise_density", o.accel_noise_density);
  o.fallback_gyro_noise_density = m.GetPositive("fallback_gyro_noise_density", o.fallback_gyro_noise_density);
  o.fallback_accel_noise_density = m.GetPositive("fallback_accel_noise_density", o.fallback_accel_noise_density);
  o.initial_static_duration = m.GetPositive("initial_static_duration", o.initial_static_duration);
  o.bias = ReadBias(m, o.bias);
  o.anchor_prior_sigma_scale = m.GetNonNegative("anchor_prior_sigma_scale", o.anchor_prior_sigma_scale);
  o.estimate_tag_offset = m.GetBool("estimate_tag_offset", o.estimate_tag_offset);
  o.tag_offset_prior_sigma = m.GetDouble("tag_offset_prior_sigma", o.tag_offset_prior_sigma);
  o.loss = ReadLoss(m, o.loss);
  o.loss_scale_sigmas = m.GetPositive("loss_scale_sigmas", o.loss_scale_sigmas);
  o.range_sigma = m.GetDouble("range_sigma", o.range_sigma);
  o.outlier_sigmas = m.GetPositive("outlier_sigmas", o.outlier_sigmas);
  o.max_iterations = ReadCount(m, "max_iterations", o.max_iterations, 1);
  o.num_threads = ReadCount(m, "num_threads", o.num_threads, 1);
  m.Finish();
}

}  // namespace

void ApplyOptionsFile(const std::string& path, CalibrateOptions& o) {
  if (!std::filesystem::is_regular_file(path)) throw io::InputError(path, 0, "", "no such options file");
  io::YamlMap root(io::LoadYamlFile(path), path, "");
  if (root.Has("method")) o.method = root.GetChoice("method", {"auto", "survey", "imu-static", "flight"}, "");
  if (auto m = root.GetOptionalMap("survey")) ReadSurvey(*m, o.survey);
  if (auto m = root.GetOptionalMap("imu_static")) ReadImuStatic(*m, o.imu_static);
  if (auto m = root.GetOptionalMap("flight")) ReadFlight(*m, o.flight);
  root.Finish();
}

}  // namespace quadsmc::apps
