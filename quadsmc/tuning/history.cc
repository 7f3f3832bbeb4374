#include "quadsmc/tuning/history.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "quadsmc/io/text_file.h"

namespace quadsmc::tuning {

std::uint64_t Fnv1a64(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char ch : bytes) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  return h;
}

std::string HashHex(std::uint64_t h) {
  char b[32];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

HistoryWriter::HistoryWriter(const std::string& path, std::uint64_t hash, bool append) {
  const bool exists = io::PathExists(path);
  if (!std::filesystem::path(path).parent_path().empty()) std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  file_ = std::fopen(path.c_str(), append && exists ? "a" : "w");
  if (!file_) throw std::runtime_error(path + ": cannot open the history file for writing");
  if (!(append && exists)) {
    std::fprintf(file_, "%s config_hash=%s\n# objective n_constraints g... n_params u...\n", kHistoryHeader,
                 HashHex(hash).c_str());
    std::fflush(file_);
  }
}

HistoryWriter::~HistoryWriter() {
  if (file_) std::fclose(file_);
}

void HistoryWriter::Append(const HistoryEntry& e) {
  std::fprintf(file_, "%a %zu", e.value.objective, e.value.constraints.size());
  for (double g : e.value.constraints) std::fprintf(file_, " %a", g);
  std::fprintf(file_, " %zu", e.u.size());
  for (double u : e.u) std::fprintf(file_, " %a", u);
  std::fprintf(file_, "\n");
  std::fflush(file_);
}

EvaluationCache ReadHistory(const std::string& path, std::uint64_t hash) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the history file");
  std::string line;
  std::getline(in, line);
  const std::string expected = std::string(kHistoryHeader) + " config_hash=" + HashHex(hash);
  if (line.rfind(kHistoryHeader, 0) != 0) throw std::runtime_error(path + ":1: not a quadsmc tuning history");
  if (line != expected) throw std::runtime_error(path + ":1: written for another config (" + line.substr(line.find("config_hash")) + ", this config_hash=" + HashHex(hash) + ")");
  EvaluationCache cache;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    // strtod reads hex floats; istream >> double does not portably.
    std::vector<std::string> tok;
    for (std::string t; s >> t;) tok.push_back(t);
    auto num = [&](std::size_t i, bool* ok) {
      if (i >= tok.size()) {
        *ok = false;
        return 0.0;
      }
      char* end = nullptr;
      const double v = std::strtod(tok[i].c_str(), &end);
      if (*end != '\0') *ok = false;
      return v;
    };
    bool ok = true;
    HistoryEntry e;
    std::size_t i = 0;
    e.value.objective = num(i++, &ok);
    const auto nc = static_cast<std::size_t>(num(i++, &ok));
    for (std::size_t j = 0; j < nc && ok; ++j) e.value.constraints.push_back(num(i++, &ok));
    const auto nu = static_cast<std::size_t>(num(i++, &ok));
    for (std::size_t j = 0; j < nu && ok; ++j) e.u.push_back(num(i++, &ok));
    if (!ok || i != tok.size()) continue;  // a line cut by an interruption
    cache[e.u] = e.value;
  }
  return cache;
}

}  // namespace quadsmc::tuning
