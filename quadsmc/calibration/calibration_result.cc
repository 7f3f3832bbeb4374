#include "quadsmc/calibration/calibration_result.h"

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace quadsmc::calibration {
namespace {

std::string Num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// ostringstream rather than operator+: GCC 12 -O2 reports a false
// -Wrestrict on chained std::string concatenation.
std::string Vec(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << '[' << Num(v.x()) << ", " << Num(v.y()) << ", " << Num(v.z()) << ']';
  return s.str();
}

std::string Mat(const Eigen::Matrix3d& m) {
  std::ostringstream s;
  s << '[';
  for (int r = 0; r < 3; ++r) s << (r ? ", " : "") << Vec(m.row(r).transpose());
  s << ']';
  return s.str();
}

}  // namespace

std::string CalibrationYaml(const CalibrationResult& res) {
  std::ostringstream y;
  y << "# quadsmc calibration result (INTERFACES.md section 2), method: " << res.method << "\n";
  y << "# sigmas are 1-sigma from the solver's covariance (ceres::Covariance)\n";
  y << "method: " << res.method << "\n";
  if (!res.anchors.empty()) {
    y << "anchors:\n";
    for (const auto& a : res.anchors) {
      y << "  - id: " << a.id << "\n";
      y << "    position: " << Vec(a.p_WA) << "\n";
      if (a.range_bias) {
        y << "    range_bias: " << Num(*a.range_bias) << "\n";
        y << "    range_bias_sigma: " << Num(a.range_bias_sigma) << "\n";
      }
      y << "    position_sigma: " << Vec(a.position_sigma) << "\n";
    }
  }
  const auto& rm = res.range_model;
  if (rm.scale || rm.tag_offset_B || rm.residual_sigma_m) {
    y << "range_model:   # rho = (1 + scale) * |p_WA - p_WT| + range_bias\n";
    if (rm.residual_sigma_m) {
      y << "  residual_sigma_m: " << Num(*rm.residual_sigma_m)
        << "   # 1.4826 MAD of the range residuals after calibration: the range noise to assume\n";
    }
    if (rm.scale) y << "  scale: " << Num(*rm.scale) << "\n  scale_sigma: " << Num(rm.scale_sigma) << "\n";
    if (rm.tag_offset_B) {
      y << "  tag_offset_B: " << Vec(*rm.tag_offset_B) << "\n";
      y << "  tag_offset_sigma: " << Vec(rm.tag_offset_sigma) << "\n";
    }
  }
  if (res.imu) {
    const auto& m = *res.imu;
    y << "imu:\n";
    if (m.gyro_bias)
      y << "  gyro_bias: " << Vec(*m.gyro_bias) << "\n  gyro_bias_sigma: " << Vec(m.gyro_bias_sigma) << "\n";
    if (m.accel_bias) {
      y << "  accel_bias: " << Vec(*m.accel_bias) << "\n  accel_bias_sigma: " << Vec(m.accel_bias_sigma) << "\n";
    }
    if (m.accel_matrix) y << "  accel_matrix: " << Mat(*m.accel_matrix) << "\n";
    if (m.gyro_matrix) y << "  gyro_matrix: " << Mat(*m.gyro_matrix) << "\n";
  }
  return y.str();
}

}  // namespace quadsmc::calibration
