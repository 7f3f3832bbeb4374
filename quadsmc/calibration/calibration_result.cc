#include "quadsmc/calibration/calibration_result.h"

namespace quadsmc::calibration {

io::CalibrationFile ToCalibrationFile(const CalibrationResult& res) {
  io::CalibrationFile f;
  f.method = res.method;
  for (const auto& a : res.anchors) {
    io::CalibratedAnchor c;
    c.id = a.id;
    c.p_WA_m = a.p_WA;
    c.position_sigma_m = a.position_sigma_m;
    if (a.range_bias_m) {
      c.range_bias_m = *a.range_bias_m;
      c.range_bias_sigma_m = a.range_bias_sigma_m;
    }
    f.anchors.push_back(c);
  }
  const auto& rm = res.range_model;
  if (rm.scale || rm.tag_offset_B_m || rm.residual_sigma_m || rm.tag_anisotropy_B_m) {
    io::CalibratedRangeModel r;
    r.residual_sigma_m = rm.residual_sigma_m;
    if (rm.scale) {
      r.scale = *rm.scale;
      r.scale_sigma = rm.scale_sigma;
    }
    if (rm.tag_offset_B_m) {
      r.tag_offset_B_m = *rm.tag_offset_B_m;
      r.tag_offset_sigma_m = rm.tag_offset_sigma_m;
    }
    if (rm.tag_anisotropy_B_m) {
      r.tag_anisotropy_B_m = *rm.tag_anisotropy_B_m;
      // NaN sigmas (a rank-deficient covariance) are not a value: left out.
      if (rm.tag_anisotropy_sigma_m.allFinite()) r.tag_anisotropy_sigma_m = rm.tag_anisotropy_sigma_m;
    }
    f.range_model = r;
  }
  if (res.imu) {
    const auto& m = *res.imu;
    io::CalibratedImu c;
    if (m.gyro_bias_B_radps) {
      c.gyro_bias_B_radps = *m.gyro_bias_B_radps;
      c.gyro_bias_sigma_radps = m.gyro_bias_sigma_radps;
    }
    if (m.accel_bias_B_mps2) {
      c.accel_bias_B_mps2 = *m.accel_bias_B_mps2;
      c.accel_bias_sigma_mps2 = m.accel_bias_sigma_mps2;
    }
    c.accel_matrix = m.accel_matrix;
    c.gyro_matrix = m.gyro_matrix;
    f.imu = c;
  }
  return f;
}

std::string CalibrationYaml(const CalibrationResult& res) { return io::CalibrationYaml(ToCalibrationFile(res)); }

}  // namespace quadsmc::calibration
