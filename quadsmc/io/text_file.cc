#include "quadsmc/io/text_file.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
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
  const auto starts_with = [&](std::initializer_list<unsigned char> bom) {
    return text.size() >= bom.size() && std::equal(bom.begin(), bom.end(), text.begin(), [](unsigned char b, char c) {
             return b == static_cast<unsigned char>(c);
           });
  };
  // UTF-32 LE starts like UTF-16 LE: test it first.
  if (starts_with({0xFF, 0xFE, 0x00, 0x00}) || starts_with({0x00, 0x00, 0xFE, 0xFF}) || starts_with({0xFF, 0xFE}) ||
      starts_with({0xFE, 0xFF})) {
    throw InputError(path, 1, "", "the file is UTF-16 or UTF-32 text: save it as UTF-8");
  }
  if (starts_with({0xEF, 0xBB, 0xBF})) text.erase(0, 3);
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
