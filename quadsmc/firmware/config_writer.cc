#include "quadsmc/firmware/config_writer.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <utility>

#include "quadsmc/firmware/checksums.h"

namespace quadsmc::firmware {

std::string FloatLiteral(float f) {
  char b[48];
  std::snprintf(b, sizeof b, "%.9g", static_cast<double>(f));
  std::string s = b;
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s + "f";
}

void ConfigWriter::Line(const std::string& s) { text_ += s + "\n"; }

void ConfigWriter::Floats(int indent, const std::string& c_field, const std::string& path, std::vector<float> v,
                          const std::string& unit, int rows) {
  std::string lit;
  const int cols = static_cast<int>(v.size()) / rows;
  for (int r = 0; r < rows; ++r) {
    if (rows > 1) lit += (r ? ", {" : "{");
    for (int c = 0; c < cols; ++c) lit += (c ? ", " : "") + FloatLiteral(v[r * cols + c]);
    if (rows > 1) lit += "}";
  }
  const bool brace = v.size() > 1;
  text_ += std::string(indent, ' ') + c_field + (brace ? "{" : "") + lit + (brace ? "}" : "") + ",  /* " + path + " [" +
           unit + "]" + SourceNote() + " */\n";
  entries_.push_back(ConfigEntry{path, std::move(v), {}, unit, TakeSource()});
}

void ConfigWriter::Float(int indent, const std::string& c_field, const std::string& path, double v,
                         const std::string& unit) {
  Floats(indent, c_field, path, {static_cast<float>(v)}, unit);
}

void ConfigWriter::Int(int indent, const std::string& c_field, const std::string& path, int v,
                       const std::string& unit) {
  text_ += std::string(indent, ' ') + c_field + std::to_string(v) + ",  /* " + path + " [" + unit + "]" + SourceNote() +
           " */\n";
  entries_.push_back(ConfigEntry{path, {}, {v}, unit, TakeSource()});
}

void ConfigWriter::Source(std::string s) { source_ = std::move(s); }

std::string ConfigWriter::SourceNote() const { return source_.empty() ? "" : "; from " + source_; }

std::string ConfigWriter::TakeSource() { return std::exchange(source_, std::string()); }

std::vector<float> Float3(const Vec3d& v) {
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

std::vector<float> Float33(const Mat3d& m) {
  std::vector<float> out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.push_back(static_cast<float>(m(r, c)));
  }
  return out;
}

std::string HasMacroName(const std::string& what) {
  std::string m = "QUADSMC_CONFIG_HAS_";
  for (char ch : what) m += (ch == '.' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(ch))));
  return m;
}

std::string CloseArrayDeclarations(const std::string& text) {
  std::string fixed;
  std::istringstream in(text);
  std::string line;
  bool pending = false;
  while (std::getline(in, line)) {
    if (pending) {
      const auto pos = line.find("},  /*");
      if (pos != std::string::npos) line.replace(pos, 6, "};  /*");
      pending = false;
    }
    if (line.size() > 2 && line.compare(line.size() - 2, 2, " =") == 0) pending = true;
    fixed += line + "\n";
  }
  return fixed;
}

std::optional<ConfigEntry> FirstNonFiniteEntry(const std::vector<ConfigEntry>& entries) {
  for (const ConfigEntry& e : entries) {
    for (float f : e.f) {
      if (!std::isfinite(f)) return e;
    }
  }
  return std::nullopt;
}

std::uint32_t ValuesCrc(const std::vector<ConfigEntry>& entries) {
  std::string bytes;
  const auto put = [&](std::uint32_t u) {
    for (int k = 0; k < 4; ++k) bytes.push_back(static_cast<char>((u >> (8 * k)) & 0xFFu));
  };
  for (const ConfigEntry& e : entries) {
    for (float f : e.f) {
      std::uint32_t u;
      std::memcpy(&u, &f, 4);
      put(u);
    }
    for (int i : e.i) put(static_cast<std::uint32_t>(i));
  }
  return Crc32(bytes);
}

std::string Hex32(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08XU", v);
  return b;
}

nlohmann::json EntriesJson(const std::vector<ConfigEntry>& entries) {
  nlohmann::json arr = nlohmann::json::array();
  for (const ConfigEntry& e : entries) {
    nlohmann::json v;
    if (!e.i.empty()) {
      v = e.i.size() == 1 ? nlohmann::json(e.i[0]) : nlohmann::json(e.i);
    } else {
      std::vector<double> d(e.f.begin(), e.f.end());
      v = d.size() == 1 ? nlohmann::json(d[0]) : nlohmann::json(d);
    }
    nlohmann::json j = {{"name", e.path}, {"value", v}, {"unit", e.unit}};
    if (!e.source.empty()) j["source"] = e.source;
    arr.push_back(j);
  }
  return arr;
}

}  // namespace quadsmc::firmware
