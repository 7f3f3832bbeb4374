#include "quadsmc/io/yaml_reader.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <set>

#include "quadsmc/io/exact_number.h"
#include "quadsmc/io/text_file.h"

namespace quadsmc::io {

YAML::Node LoadYamlString(const std::string& text, const std::string& name) {
  try {
    YAML::Node n = YAML::Load(text);
    if (!n || n.IsNull()) throw InputError(name, 0, "", "empty YAML document");
    return n;
  } catch (const YAML::Exception& e) {
    throw InputError(name, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
}

YAML::Node LoadYamlFile(const std::string& path) { return LoadYamlString(ReadTextFile(path), path); }

YamlMap::YamlMap(const YAML::Node& node, std::string file, std::string path)
    : node_(node), file_(std::move(file)), path_(std::move(path)) {
  if (!node_.IsMap()) {
    throw InputError(file_, node_.Mark().line + 1, path_.empty() ? "<root>" : path_, "expected a mapping");
  }
  // yaml-cpp keeps every entry of a mapping, and node[key] finds the first: a key given twice would
  // silently lose the second value, which the user may have meant (a pasted block, an edit).
  std::set<std::string> keys;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const YAML::Node key = it->first;
    if (!key.IsScalar()) throw InputError(file_, key.Mark().line + 1, path_, "a key must be a plain name");
    const std::string& k = key.Scalar();
    if (!keys.insert(k).second) {
      throw InputError(file_, key.Mark().line + 1, FieldPath(k),
                       "given twice (first on line " + std::to_string(node_[k].Mark().line + 1) + ")");
    }
  }
}

bool YamlMap::Has(const std::string& key) const { return static_cast<bool>(node_[key]); }

void YamlMap::Fail(const std::string& key, const std::string& reason) const {
  const YAML::Node n = node_[key];
  const int line = n ? n.Mark().line + 1 : node_.Mark().line + 1;
  throw InputError(file_, line, FieldPath(key), reason);
}

void YamlMap::RefuseRenamed(const std::string& old_key, const std::string& new_key) const {
  if (Has(old_key)) Fail(old_key, "renamed to '" + new_key + "' (same value and unit)");
}

void YamlMap::RefuseRenamed(std::initializer_list<std::pair<const char*, const char*>> old_to_new) const {
  for (const auto& [old_key, new_key] : old_to_new) RefuseRenamed(old_key, new_key);
}

void YamlMap::FailAt(const YAML::Node& at, const std::string& field, const std::string& reason) const {
  throw InputError(file_, at.Mark().line + 1, field, reason);
}

YAML::Node YamlMap::Required(const std::string& key) {
  read_.insert(key);
  YAML::Node n = node_[key];
  if (!n) throw InputError(file_, node_.Mark().line + 1, FieldPath(key), "required field is missing");
  return n;
}

double YamlMap::ToDouble(const YAML::Node& n, const std::string& field) const {
  if (!n.IsScalar()) throw InputError(file_, n.Mark().line + 1, field, "expected a number");
  const std::string& s = n.Scalar();
  // Decimal only: strtod would also read hexadecimal ("0x10" as 16), which no
  // user means in a physical quantity and the CSV readers refuse.
  const char* b = s.c_str();
  if (*b == '+' || *b == '-') ++b;
  const bool hex = b[0] == '0' && (b[1] == 'x' || b[1] == 'X');
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || hex || end == s.c_str() || *end != '\0') {
    throw InputError(file_, n.Mark().line + 1, field, "expected a decimal number, got '" + Excerpt(s) + "'");
  }
  if (errno == ERANGE && std::isinf(v)) {
    throw InputError(file_, n.Mark().line + 1, field, "out of the range of a double, got '" + Excerpt(s) + "'");
  }
  if (!std::isfinite(v)) throw InputError(file_, n.Mark().line + 1, field, "must be finite, got '" + Excerpt(s) + "'");
  return v;
}

double YamlMap::GetDouble(const std::string& key) { return ToDouble(Required(key), FieldPath(key)); }

double YamlMap::GetDouble(const std::string& key, double fallback) {
  return Has(key) ? GetDouble(key) : (read_.insert(key), fallback);
}

double YamlMap::GetPositive(const std::string& key) {
  const double v = GetDouble(key);
  if (!(v > 0.0)) Fail(key, "must be > 0, got " + ExactNumber(v));
  return v;
}

double YamlMap::GetPositive(const std::string& key, double fallback) {
  return Has(key) ? GetPositive(key) : (read_.insert(key), fallback);
}

double YamlMap::GetNonNegative(const std::string& key, double fallback) {
  const double v = GetDouble(key, fallback);
  if (v < 0.0) Fail(key, "must be >= 0, got " + ExactNumber(v));
  return v;
}

int YamlMap::GetInt(const std::string& key) {
  const YAML::Node n = Required(key);
  const double v = ToDouble(n, FieldPath(key));
  if (v != std::floor(v) || std::abs(v) > 2e9) Fail(key, "expected an integer, got '" + n.Scalar() + "'");
  return static_cast<int>(v);
}

int YamlMap::GetInt(const std::string& key, int fallback) {
  return Has(key) ? GetInt(key) : (read_.insert(key), fallback);
}

std::uint64_t YamlMap::GetUint64(const std::string& key, std::uint64_t fallback) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  const YAML::Node n = Required(key);
  if (!n.IsScalar()) Fail(key, "expected a non-negative integer");
  const std::string& s = n.Scalar();
  std::uint64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec == std::errc() && r.ptr == s.data() + s.size()) return v;
  const double d = ToDouble(n, FieldPath(key));
  if (d < 0.0 || d != std::floor(d) || d > 9007199254740992.0) {
    Fail(key, "expected a non-negative integer, got '" + s + "'");
  }
  return static_cast<std::uint64_t>(d);
}

bool YamlMap::GetBool(const std::string& key, bool fallback) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  const YAML::Node n = Required(key);
  if (n.IsScalar()) {
    const std::string& s = n.Scalar();
    if (s == "true" || s == "True" || s == "yes" || s == "on") return true;
    if (s == "false" || s == "False" || s == "no" || s == "off") return false;
  }
  Fail(key, "expected true or false");
}

std::string YamlMap::GetString(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsScalar()) Fail(key, "expected a string");
  return n.Scalar();
}

std::string YamlMap::GetString(const std::string& key, const std::string& fallback) {
  return Has(key) ? GetString(key) : (read_.insert(key), fallback);
}

std::string YamlMap::GetChoice(const std::string& key, const std::vector<std::string>& choices,
                               const std::string& fallback) {
  std::string v = GetString(key, fallback);
  for (const auto& c : choices) {
    if (c == v) return v;
  }
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  Fail(key, "unknown value '" + v + "' (expected one of: " + list + ")");
}

Eigen::Vector3d YamlMap::GetVec3(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsSequence() || n.size() != 3) Fail(key, "expected a list of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = ToDouble(n[i], FieldPath(key) + "[" + std::to_string(i) + "]");
  return v;
}

Eigen::Vector3d YamlMap::GetVec3(const std::string& key, const Eigen::Vector3d& fallback) {
  return Has(key) ? GetVec3(key) : (read_.insert(key), fallback);
}

Eigen::Vector3d YamlMap::GetPositiveVec3OrScalar(const std::string& key, const Eigen::Vector3d& fallback) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  const YAML::Node n = node_[key];
  Eigen::Vector3d v;
  if (n.IsScalar()) {
    v.setConstant(GetDouble(key));
  } else {
    v = GetVec3(key);
  }
  for (int i = 0; i < 3; ++i) {
    if (!(v[i] > 0.0)) Fail(key, "every entry must be > 0");
  }
  return v;
}

Eigen::Vector3d YamlMap::GetNonNegativeVec3OrScalar(const std::string& key, const Eigen::Vector3d& fallback) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  Eigen::Vector3d v = node_[key].IsScalar() ? Eigen::Vector3d::Constant(GetDouble(key)) : GetVec3(key);
  for (int i = 0; i < 3; ++i) {
    if (!(v[i] >= 0.0) || !std::isfinite(v[i])) Fail(key, "every entry must be finite and >= 0");
  }
  return v;
}

Eigen::Matrix3d YamlMap::GetMat3(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsSequence() || n.size() != 3) Fail(key, "expected a 3x3 matrix as a list of 3 rows");
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    const YAML::Node row = n[r];
    const std::string f = FieldPath(key) + "[" + std::to_string(r) + "]";
    if (!row.IsSequence() || row.size() != 3) FailAt(row, f, "expected a row of 3 numbers");
    for (int c = 0; c < 3; ++c) m(r, c) = ToDouble(row[c], f + "[" + std::to_string(c) + "]");
  }
  return m;
}

std::vector<double> YamlMap::GetDoubleList(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsSequence()) Fail(key, "expected a list of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) out.push_back(ToDouble(n[i], FieldPath(key) + "[" + std::to_string(i) + "]"));
  return out;
}

YamlMap YamlMap::GetMap(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsMap()) Fail(key, "expected a mapping");
  return YamlMap(n, file_, FieldPath(key));
}

std::optional<YamlMap> YamlMap::GetOptionalMap(const std::string& key) {
  if (!Has(key)) {
    read_.insert(key);
    return std::nullopt;
  }
  return GetMap(key);
}

YAML::Node YamlMap::GetSequence(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsSequence()) Fail(key, "expected a list");
  return n;
}

void YamlMap::Finish() const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string k = it->first.Scalar();
    if (!read_.count(k)) {
      throw InputError(file_, it->first.Mark().line + 1, FieldPath(k), "unknown field");
    }
  }
}

}  // namespace quadsmc::io
