#include "quadsmc/io/text_file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace quadsmc::io {

std::string ReadTextFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "", "is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", std::string("cannot open file (") + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path, 0, "", "read error");
  std::string text = ss.str();
  const auto starts_with = [&](const char* bom, std::size_t n) {
    return text.size() >= n && text.compare(0, n, bom, n) == 0;
  };
  // UTF-32 LE starts like UTF-16 LE: test it first.
  if (starts_with("\xFF\xFE\x00\x00", 4) || starts_with("\x00\x00\xFE\xFF", 4) || starts_with("\xFF\xFE", 2) ||
      starts_with("\xFE\xFF", 2)) {
    throw InputError(path, 1, "", "the file is UTF-16 or UTF-32 text: save it as UTF-8");
  }
  if (starts_with("\xEF\xBB\xBF", 3)) text.erase(0, 3);
  return text;
}

std::string NotAFileReason(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec) ? "is a folder, not a file" : "no such file";
}

std::string Excerpt(const std::string& text, std::size_t max_chars) {
  if (text.size() <= max_chars) return text;
  return text.substr(0, max_chars) + "... (" + std::to_string(text.size()) + " characters)";
}

}  // namespace quadsmc::io
