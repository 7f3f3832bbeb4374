#include "quadsmc/io/calibration_file.h"

#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include <Eigen/LU>

#include "quadsmc/io/exact_number.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/text_file.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::io {
namespace {

std::optional<Eigen::Vector3d> OptionalNonNegativeVec3(YamlMap& m, const std::string& key) {
  if (!m.Has(key)) return std::nullopt;
  const Eigen::Vector3d v = m.GetVec3(key);
  if ((v.array() < 0.0).any()) m.Fail(key, "every entry must be >= 0 (a 1-sigma)");
  return v;
}

std::optional<Eigen::Vector3d> OptionalVec3(YamlMap& m, const std::string& key) {
  if (!m.Has(key)) return std::nullopt;
  return m.GetVec3(key);
}

std::optional<Eigen::Matrix3d> OptionalMatrix(YamlMap& m, const std::string& key) {
  if (!m.Has(key)) return std::nullopt;
  const Eigen::Matrix3d a = m.GetMat3(key);
  if (!(std::abs(a.determinant()) > 1e-6)) m.Fail(key, "matrix is singular (|det| <= 1e-6)");
  return a;
}

// A list of exactly 5 finite numbers (the degree-2 harmonic coefficients).
std::optional<TagAnisotropy> OptionalAnisotropy(YamlMap& m, const std::string& key, bool non_negative) {
  if (!m.Has(key)) return std::nullopt;
  const std::vector<double> v = m.GetDoubleList(key);
  if (v.size() != 5) {
    m.Fail(key, "expected 5 numbers (the degree-2 harmonic coefficients), got " + std::to_string(v.size()));
  }
  TagAnisotropy c;
  for (int k = 0; k < 5; ++k) c[k] = v[static_cast<std::size_t>(k)];
  if (non_negative && (c.array() < 0.0).any()) m.Fail(key, "every entry must be >= 0 (a 1-sigma)");
  return c;
}

// ostringstream rather than operator+: GCC 12 -O2 reports a false
// -Wrestrict on chained std::string concatenation.
std::string Vec(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << '[' << ExactNumber(v.x()) << ", " << ExactNumber(v.y()) << ", " << ExactNumber(v.z()) << ']';
  return s.str();
}

std::string List(const TagAnisotropy& c) {
  std::ostringstream s;
  s << '[';
  for (int k = 0; k < c.size(); ++k) s << (k ? ", " : "") << ExactNumber(c[k]);
  s << ']';
  return s.str();
}

// A sigma is written only when it is known: a covariance that the data leave rank-deficient gives NaN,
// which is "not estimated" (the file's rule for an absent value), not a number the reader would refuse.
bool Known(const std::optional<double>& sigma) { return sigma && std::isfinite(*sigma); }
template <typename Derived>
bool Known(const std::optional<Derived>& sigma) {
  return sigma && sigma->allFinite();
}

std::string Mat(const Eigen::Matrix3d& m) {
  std::ostringstream s;
  s << '[';
  for (int r = 0; r < 3; ++r) s << (r ? ", " : "") << Vec(m.row(r).transpose());
  s << ']';
  return s.str();
}

}  // namespace

std::string CalibrationYaml(const CalibrationFile& f) {
  std::ostringstream y;
  y << "# quadsmc calibration result, method: " << (f.method.empty() ? "unknown" : f.method) << "\n";
  y << "# sigmas are 1-sigma; a value or section that is absent was not estimated\n";
  if (!f.method.empty()) y << "method: " << f.method << "\n";
  if (!f.anchors.empty()) {
    y << "anchors:\n";
    for (const auto& a : f.anchors) {
      y << "  - id: " << a.id << "\n";
      y << "    position_m: " << Vec(a.p_WA_m) << "\n";
      if (a.range_bias_m) y << "    range_bias_m: " << ExactNumber(*a.range_bias_m) << "\n";
      if (Known(a.range_bias_sigma_m)) y << "    range_bias_sigma_m: " << ExactNumber(*a.range_bias_sigma_m) << "\n";
      if (Known(a.position_sigma_m)) y << "    position_sigma_m: " << Vec(*a.position_sigma_m) << "\n";
    }
  }
  if (f.range_model) {
    const auto& rm = *f.range_model;
    y << "range_model:   # rho = (1 + scale) * |p_WA - p_WT| + range_bias_m\n";
    if (rm.residual_sigma_m) {
      y << "  residual_sigma_m: " << ExactNumber(*rm.residual_sigma_m)
        << "   # robust 1-sigma of the range residuals after calibration: the range noise to assume\n";
    }
    if (rm.scale) y << "  scale: " << ExactNumber(*rm.scale) << "\n";
    if (Known(rm.scale_sigma)) y << "  scale_sigma: " << ExactNumber(*rm.scale_sigma) << "\n";
    if (rm.tag_offset_B_m) y << "  tag_offset_B_m: " << Vec(*rm.tag_offset_B_m) << "\n";
    if (Known(rm.tag_offset_sigma_m)) y << "  tag_offset_sigma_m: " << Vec(*rm.tag_offset_sigma_m) << "\n";
    if (rm.tag_anisotropy_B_m) {
      y << "  tag_anisotropy_B_m: " << List(*rm.tag_anisotropy_B_m)
        << "   # range += c . Y2(u_T), u_T unit tag -> anchor in B, Y2 = sqrt(15) xy, sqrt(15) yz, "
           "sqrt(5)/2 (3z^2 - 1), sqrt(15) xz, sqrt(15)/2 (x^2 - y^2)\n";
    }
    if (Known(rm.tag_anisotropy_sigma_m)) y << "  tag_anisotropy_sigma_m: " << List(*rm.tag_anisotropy_sigma_m) << "\n";
  }
  if (f.imu) {
    const auto& m = *f.imu;
    y << "imu:\n";
    if (m.gyro_bias_B_radps) y << "  gyro_bias_radps: " << Vec(*m.gyro_bias_B_radps) << "\n";
    if (Known(m.gyro_bias_sigma_radps)) y << "  gyro_bias_sigma_radps: " << Vec(*m.gyro_bias_sigma_radps) << "\n";
    if (m.accel_bias_B_mps2) y << "  accel_bias_mps2: " << Vec(*m.accel_bias_B_mps2) << "\n";
    if (Known(m.accel_bias_sigma_mps2)) y << "  accel_bias_sigma_mps2: " << Vec(*m.accel_bias_sigma_mps2) << "\n";
    if (m.accel_matrix) y << "  accel_matrix: " << Mat(*m.accel_matrix) << "\n";
    if (m.gyro_matrix) y << "  gyro_matrix: " << Mat(*m.gyro_matrix) << "\n";
  }
  return y.str();
}

CalibrationFile ReadCalibrationFile(const std::string& path) {
  if (!IsRegularFile(path)) throw InputError(path, 0, "", NotAFileReason(path));
  YamlMap root(LoadYamlFile(path), path, "");
  CalibrationFile out;
  out.method = root.GetString("method", "");
  if (root.Has("anchors")) {
    const YAML::Node seq = root.GetSequence("anchors");
    if (!seq.IsSequence() || seq.size() == 0) root.Fail("anchors", "expected a non-empty list of anchors");
    std::set<int> ids;
    for (std::size_t i = 0; i < seq.size(); ++i) {
      YamlMap a(seq[i], path, "anchors[" + std::to_string(i) + "]");
      CalibratedAnchor an;
      an.id = a.GetInt("id");
      if (an.id < 0) a.Fail("id", "must be >= 0");
      if (!ids.insert(an.id).second) a.Fail("id", "duplicate anchor id " + std::to_string(an.id));
      a.RefuseRenamed({{"position", "position_m"},
                       {"range_bias", "range_bias_m"},
                       {"range_bias_sigma", "range_bias_sigma_m"},
                       {"position_sigma", "position_sigma_m"}});
      an.p_WA_m = a.GetVec3("position_m");
      if (a.Has("range_bias_m")) an.range_bias_m = a.GetDouble("range_bias_m");
      if (a.Has("range_bias_sigma_m")) an.range_bias_sigma_m = a.GetNonNegative("range_bias_sigma_m", 0.0);
      an.position_sigma_m = OptionalNonNegativeVec3(a, "position_sigma_m");
      a.Finish();
      out.anchors.push_back(an);
    }
  }
  if (auto rm = root.GetOptionalMap("range_model")) {
    CalibratedRangeModel r;
    if (rm->Has("scale")) r.scale = rm->GetDouble("scale");
    if (rm->Has("scale_sigma")) r.scale_sigma = rm->GetNonNegative("scale_sigma", 0.0);
    rm->RefuseRenamed({{"tag_offset_B", "tag_offset_B_m"}, {"tag_offset_sigma", "tag_offset_sigma_m"}});
    r.tag_offset_B_m = OptionalVec3(*rm, "tag_offset_B_m");
    r.tag_offset_sigma_m = OptionalNonNegativeVec3(*rm, "tag_offset_sigma_m");
    if (rm->Has("residual_sigma_m")) r.residual_sigma_m = rm->GetPositive("residual_sigma_m");
    r.tag_anisotropy_B_m = OptionalAnisotropy(*rm, "tag_anisotropy_B_m", false);
    r.tag_anisotropy_sigma_m = OptionalAnisotropy(*rm, "tag_anisotropy_sigma_m", true);
    if (r.tag_anisotropy_sigma_m && !r.tag_anisotropy_B_m) {
      rm->Fail("tag_anisotropy_sigma_m", "given without tag_anisotropy_B_m");
    }
    rm->Finish();
    out.range_model = r;
  }
  if (auto im = root.GetOptionalMap("imu")) {
    CalibratedImu m;
    im->RefuseRenamed({{"gyro_bias", "gyro_bias_radps"},
                       {"gyro_bias_sigma", "gyro_bias_sigma_radps"},
                       {"accel_bias", "accel_bias_mps2"},
                       {"accel_bias_sigma", "accel_bias_sigma_mps2"}});
    m.gyro_bias_B_radps = OptionalVec3(*im, "gyro_bias_radps");
    m.gyro_bias_sigma_radps = OptionalNonNegativeVec3(*im, "gyro_bias_sigma_radps");
    m.accel_bias_B_mps2 = OptionalVec3(*im, "accel_bias_mps2");
    m.accel_bias_sigma_mps2 = OptionalNonNegativeVec3(*im, "accel_bias_sigma_mps2");
    m.accel_matrix = OptionalMatrix(*im, "accel_matrix");
    m.gyro_matrix = OptionalMatrix(*im, "gyro_matrix");
    im->Finish();
    out.imu = m;
  }
  root.Finish();
  if (out.anchors.empty() && !out.imu && !out.range_model) {
    throw InputError(path, 1, "", "no anchors, range_model or imu section: nothing to export");
  }
  return out;
}

}  // namespace quadsmc::io
