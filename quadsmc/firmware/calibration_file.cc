#include "quadsmc/firmware/calibration_file.h"

#include <cmath>
#include <filesystem>
#include <set>

#include <Eigen/LU>

#include "quadsmc/io/input_error.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::firmware {
namespace {

std::optional<Eigen::Vector3d> OptionalNonNegativeVec3(io::YamlMap& m, const std::string& key) {
  if (!m.Has(key)) return std::nullopt;
  const Eigen::Vector3d v = m.GetVec3(key);
  if ((v.array() < 0.0).any()) m.Fail(key, "every entry must be >= 0 (a 1-sigma)");
  return v;
}

std::optional<Eigen::Vector3d> OptionalVec3(io::YamlMap& m, const std::string& key) {
  if (!m.Has(key)) return std::nullopt;
  return m.GetVec3(key);
}

std::optional<Eigen::Matrix3d> OptionalMatrix(io::YamlMap& m, const std::string& key) {
  if (!m.Has(key)) return std::nullopt;
  const Eigen::Matrix3d a = m.GetMat3(key);
  if (!(std::abs(a.determinant()) > 1e-6)) m.Fail(key, "matrix is singular (|det| <= 1e-6)");
  return a;
}

}  // namespace

CalibrationFile ReadCalibrationFile(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw io::InputError(path, 0, "", "no such calibration file");
  io::YamlMap root(io::LoadYamlFile(path), path, "");
  CalibrationFile out;
  out.method = root.GetString("method", "");
  if (root.Has("anchors")) {
    const YAML::Node seq = root.GetSequence("anchors");
    if (!seq.IsSequence() || seq.size() == 0) root.Fail("anchors", "expected a non-empty list of anchors");
    std::set<int> ids;
    for (std::size_t i = 0; i < seq.size(); ++i) {
      io::YamlMap a(seq[i], path, "anchors[" + std::to_string(i) + "]");
      CalibratedAnchor an;
      an.id = a.GetInt("id");
      if (an.id < 0) a.Fail("id", "must be >= 0");
      if (!ids.insert(an.id).second) a.Fail("id", "duplicate anchor id " + std::to_string(an.id));
      an.p_WA_m = a.GetVec3("position");
      if (a.Has("range_bias")) an.range_bias_m = a.GetDouble("range_bias");
      if (a.Has("range_bias_sigma")) an.range_bias_sigma_m = a.GetNonNegative("range_bias_sigma", 0.0);
      an.position_sigma_m = OptionalNonNegativeVec3(a, "position_sigma");
      a.Finish();
      out.anchors.push_back(an);
    }
  }
  if (auto rm = root.GetOptionalMap("range_model")) {
    CalibratedRangeModel r;
    if (rm->Has("scale")) r.scale = rm->GetDouble("scale");
    if (rm->Has("scale_sigma")) r.scale_sigma = rm->GetNonNegative("scale_sigma", 0.0);
    r.tag_offset_B_m = OptionalVec3(*rm, "tag_offset_B");
    r.tag_offset_sigma_m = OptionalNonNegativeVec3(*rm, "tag_offset_sigma");
    if (rm->Has("residual_sigma_m")) r.residual_sigma_m = rm->GetPositive("residual_sigma_m");
    rm->Finish();
    out.range_model = r;
  }
  if (auto im = root.GetOptionalMap("imu")) {
    CalibratedImu m;
    m.gyro_bias_B_radps = OptionalVec3(*im, "gyro_bias");
    m.gyro_bias_sigma_radps = OptionalNonNegativeVec3(*im, "gyro_bias_sigma");
    m.accel_bias_B_mps2 = OptionalVec3(*im, "accel_bias");
    m.accel_bias_sigma_mps2 = OptionalNonNegativeVec3(*im, "accel_bias_sigma");
    m.accel_matrix = OptionalMatrix(*im, "accel_matrix");
    m.gyro_matrix = OptionalMatrix(*im, "gyro_matrix");
    im->Finish();
    out.imu = m;
  }
  root.Finish();
  if (out.anchors.empty() && !out.imu && !out.range_model) {
    throw io::InputError(path, 1, "", "no anchors, range_model or imu section: nothing to export");
  }
  return out;
}

}  // namespace quadsmc::firmware
