#include "quadsmc/tuning/calibrated_sensors.h"

#include <algorithm>

namespace quadsmc::tuning {

EstimationSpec WithCalibration(EstimationSpec e, const io::CalibrationFile& cal) {
  if (!cal.anchors.empty()) {
    e.anchors.clear();
    for (const io::CalibratedAnchor& a : cal.anchors) {
      estimation::UwbAnchor u;
      u.id = a.id;
      u.p_WA = a.p_WA_m;
      u.range_bias_m = a.range_bias_m.value_or(0.0);
      e.anchors.push_back(u);
    }
  }
  if (cal.range_model) {
    if (const auto& s = cal.range_model->residual_sigma_m) {
      const double variance_m2 = *s * *s;
      e.uwb.noise_variance_m2 = variance_m2;
      e.range_kf.measurement_variance_m2 = variance_m2;
      e.multilateration_range_sigma_m = *s;
    }
    if (const auto& o = cal.range_model->tag_offset_B_m) e.uwb.tag_offset_B_m = *o;
    if (const auto& c = cal.range_model->tag_anisotropy_B_m) e.uwb.tag_anisotropy_B_m = *c;
  }
  if (cal.imu) {
    if (const auto& s = cal.imu->gyro_bias_sigma_radps) e.imu.gyro.initial_bias_sigma = s->maxCoeff();
    if (const auto& s = cal.imu->accel_bias_sigma_mps2) e.imu.accel.initial_bias_sigma = s->maxCoeff();
  }
  return e;
}

std::string CalibrationFieldOf(const std::string& message) {
  if (message.find("anchors") != std::string::npos) return "anchors";
  if (message.find("uwb") != std::string::npos || message.find("range") != std::string::npos ||
      message.find("multilateration") != std::string::npos)
    return "range_model";
  if (message.find("imu") != std::string::npos) return "imu";
  return "";
}

}  // namespace quadsmc::tuning
