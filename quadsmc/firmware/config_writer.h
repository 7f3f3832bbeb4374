// The building blocks of quadsmc_config.h: float32 literals, a writer that
// renders C initialiser lines and records the same values for the CRC and the
// manifest, and the checks and fix-ups applied to what it wrote. Used by the
// exporter; each piece is tested alone in tests/firmware/config_writer_test.cc.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadsmc/core/so3.h"

namespace quadsmc::firmware {

/// A float32 as a C literal that parses back to the same float: nine significant digits
/// (enough for any float32), ".0" added to integers ("1.35000002f", "1.0f", "9.99999975e-06f").
std::string FloatLiteral(float f);

/// One exported value: its dotted path (the manifest key) and its float32 or int entries.
struct ConfigEntry {
  std::string path;
  std::vector<float> f;
  std::vector<int> i;
  std::string unit;
  std::string source;  ///< where the value came from ("": said by the section)
};

/// Renders header lines and records the same values, in the same order, for
/// the CRC and the manifest.
class ConfigWriter {
 public:
  /// A line written as it is (no value recorded).
  void Line(const std::string& s);
  /// `c_field{v0, v1, ...},  /* path [unit] */`; rows > 1 nests the values as a row-major matrix.
  void Floats(int indent, const std::string& c_field, const std::string& path, std::vector<float> v,
              const std::string& unit, int rows = 1);
  void Float(int indent, const std::string& c_field, const std::string& path, double v, const std::string& unit);
  void Int(int indent, const std::string& c_field, const std::string& path, int v, const std::string& unit);
  /// The source of the next value, written into its comment and the manifest.
  void Source(std::string s);

  std::string text() const { return text_; }
  const std::vector<ConfigEntry>& entries() const { return entries_; }

 private:
  std::string SourceNote() const;
  std::string TakeSource();
  std::string text_;
  std::vector<ConfigEntry> entries_;
  std::string source_;
};

std::vector<float> Float3(const Vec3d& v);
/// Row-major.
std::vector<float> Float33(const Mat3d& m);

/// `QUADSMC_CONFIG_HAS_<WHAT>`: dots become underscores, letters upper case.
std::string HasMacroName(const std::string& what);

/// The Writer ends every value with ",": right inside a braced initialiser,
/// wrong for a value that is a whole `name[3] =` declaration. Closes the value
/// line after each line that ends in " =" with ";" instead.
std::string CloseArrayDeclarations(const std::string& text);

/// The first entry with a float that is not finite (NaN or overflow in float32), if any.
std::optional<ConfigEntry> FirstNonFiniteEntry(const std::vector<ConfigEntry>& entries);

/// CRC-32 over the little-endian IEEE-754 binary32 bytes of every value in
/// order, integers as int32 (the header's QUADSMC_CONFIG_VALUES_CRC32).
std::uint32_t ValuesCrc(const std::vector<ConfigEntry>& entries);

/// "0x%08XU": a C unsigned literal.
std::string Hex32(std::uint32_t v);

/// The manifest's `values` array: name, value (scalar or list), unit, source when known.
nlohmann::json EntriesJson(const std::vector<ConfigEntry>& entries);

}  // namespace quadsmc::firmware
