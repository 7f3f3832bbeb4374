// Strict YAML reading: every value is checked for type and range, unknown keys
// are rejected, and every failure names file, line and the dotted field path.
#pragma once

#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "quadsmc/io/input_error.h"

namespace quadsmc::io {

/// Parses a YAML file; a syntax error becomes an InputError with its line.
YAML::Node LoadYamlFile(const std::string& path);
/// Parses YAML text (for embedded defaults); `name` is used in messages.
YAML::Node LoadYamlString(const std::string& text, const std::string& name);

/// A view on one YAML mapping that records which keys were read, so that
/// Finish() can reject unknown keys. Copyable and cheap (YAML::Node is a handle).
class YamlMap {
 public:
  /// @param node must be a map (else InputError). @param path dotted field
  /// path of this map ("" for the root).
  YamlMap(const YAML::Node& node, std::string file, std::string path);

  bool Has(const std::string& key) const;
  int line() const { return node_.Mark().line + 1; }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  std::string FieldPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  const YAML::Node& node() const { return node_; }

  double GetDouble(const std::string& key);
  double GetDouble(const std::string& key, double fallback);
  /// Finite and > 0.
  double GetPositive(const std::string& key);
  double GetPositive(const std::string& key, double fallback);
  /// Finite and >= 0.
  double GetNonNegative(const std::string& key, double fallback);
  int GetInt(const std::string& key);
  int GetInt(const std::string& key, int fallback);
  /// A non-negative integer of up to 64 bits (seeds); written as plain digits
  /// (an integer-valued number such as 1e3 is accepted too, up to 2^53).
  std::uint64_t GetUint64(const std::string& key, std::uint64_t fallback);
  bool GetBool(const std::string& key, bool fallback);
  std::string GetString(const std::string& key);
  std::string GetString(const std::string& key, const std::string& fallback);
  /// A string that must be one of `choices`.
  std::string GetChoice(const std::string& key, const std::vector<std::string>& choices, const std::string& fallback);
  Eigen::Vector3d GetVec3(const std::string& key);
  Eigen::Vector3d GetVec3(const std::string& key, const Eigen::Vector3d& fallback);
  /// A scalar (broadcast to all three axes) or a 3-list; every entry > 0.
  Eigen::Vector3d GetPositiveVec3OrScalar(const std::string& key, const Eigen::Vector3d& fallback);
  /// A scalar (broadcast to all three axes) or a 3-list; every entry finite and >= 0.
  Eigen::Vector3d GetNonNegativeVec3OrScalar(const std::string& key, const Eigen::Vector3d& fallback);
  Eigen::Matrix3d GetMat3(const std::string& key);
  std::vector<double> GetDoubleList(const std::string& key);
  YamlMap GetMap(const std::string& key);
  std::optional<YamlMap> GetOptionalMap(const std::string& key);
  /// A sequence node (for lists of maps); marks the key read.
  YAML::Node GetSequence(const std::string& key);
  /// Marks a key as known without reading it (for keys a caller ignores on purpose).
  void Ignore(const std::string& key) { read_.insert(key); }

  /// Throws on the first key that was never read (a typo or an unsupported option).
  void Finish() const;
  /// A key this version renamed: if the file still uses `old_key`, fails at its
  /// line with "renamed to '<new_key>'" (a helpful refusal, not a silent alias).
  void RefuseRenamed(const std::string& old_key, const std::string& new_key) const;
  /// RefuseRenamed for each {old_key, new_key} pair, in order.
  void RefuseRenamed(std::initializer_list<std::pair<const char*, const char*>> old_to_new) const;

  [[noreturn]] void Fail(const std::string& key, const std::string& reason) const;
  [[noreturn]] void FailAt(const YAML::Node& at, const std::string& field, const std::string& reason) const;

 private:
  YAML::Node Required(const std::string& key);
  double ToDouble(const YAML::Node& n, const std::string& field) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> read_;
};

}  // namespace quadsmc::io
