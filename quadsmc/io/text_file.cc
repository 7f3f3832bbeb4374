#include "quadsmc/io/text_file.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>

namespace quadsmc::io {

namespace {

void CheckNotAFolder(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "", "is a folder, not a file");
}

// The length of a UTF-8 byte-order mark at the start of `head` (0 or 3); throws for UTF-16/32.
std::size_t ByteOrderMark(const std::string& path, const std::string& head) {
  const auto starts_with = [&](std::initializer_list<unsigned char> bom) {
    return head.size() >= bom.size() && std::equal(bom.begin(), bom.end(), head.begin(), [](unsigned char b, char c) {
             return b == static_cast<unsigned char>(c);
           });
  };
  // UTF-32 LE starts like UTF-16 LE: test it first.
  if (starts_with({0xFF, 0xFE, 0x00, 0x00}) || starts_with({0x00, 0x00, 0xFE, 0xFF}) || starts_with({0xFF, 0xFE}) ||
      starts_with({0xFE, 0xFF})) {
    throw InputError(path, 1, "", "the file is UTF-16 or UTF-32 text: save it as UTF-8");
  }
  return starts_with({0xEF, 0xBB, 0xBF}) ? 3 : 0;
}

}  // namespace

std::string ReadTextFile(const std::string& path) {
  CheckNotAFolder(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", std::string("cannot open file (") + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path, 0, "", "read error");
  std::string text = ss.str();
  text.erase(0, ByteOrderMark(path, text.substr(0, 4)));
  return text;
}

std::ifstream OpenTextFile(const std::string& path) {
  CheckNotAFolder(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", std::string("cannot open file (") + std::strerror(errno) + ")");
  std::string head(4, '\0');
  in.read(head.data(), 4);
  if (in.bad()) throw InputError(path, 0, "", "read error");
  head.resize(static_cast<std::size_t>(in.gcount()));
  const std::size_t bom = ByteOrderMark(path, head);
  in.clear();
  in.seekg(static_cast<std::streamoff>(bom));
  return in;
}

std::string NotAFileReason(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec) ? "is a folder, not a file" : "no such file";
}

bool PathExists(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

bool IsRegularFile(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

bool IsDirectory(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec);
}

std::string Excerpt(const std::string& text, std::size_t max_chars) {
  if (text.size() <= max_chars) return text;
  return text.substr(0, max_chars) + "... (" + std::to_string(text.size()) + " characters)";
}

}  // namespace quadsmc::io
