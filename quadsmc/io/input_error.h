// The one error type for bad user input: "file:line: field: reason".
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace quadsmc::io {

/// Thrown by every reader on bad input. what() is one line that names the
/// file, the 1-based line (0 when unknown) and the field.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, int line, const std::string& field, const std::string& reason)
      : std::runtime_error(Format(file, line, field, reason)), file_(file), line_(line), field_(field) {}

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& field() const { return field_; }

 private:
  static std::string Format(const std::string& file, int line, const std::string& field, const std::string& reason) {
    // ostringstream rather than operator+: GCC 12 -O2 reports a false
    // -Wrestrict on chained std::string concatenation.
    std::ostringstream s;
    s << Printable(file);  // a name from the file may be the "file" (a scenario that is not found)
    if (line > 0) s << ':' << line;
    s << ": ";
    if (!field.empty()) s << "field '" << Printable(field) << "': ";
    s << Printable(reason);
    return s.str();
  }
  // The message is one line whatever the input held: a key or a parser's message may quote control
  // characters of the file (a newline in a key, an escape in a quoted string), shown as \xHH.
  static std::string Printable(const std::string& text) {
    std::string out;
    out.reserve(text.size());
    for (const char c : text) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 || u == 0x7f) {
        static constexpr char kHex[] = "0123456789abcdef";
        out += "\\x";
        out += kHex[u >> 4];
        out += kHex[u & 0xf];
      } else {
        out += c;
      }
    }
    return out;
  }
  std::string file_;
  int line_ = 0;
  std::string field_;
};

}  // namespace quadsmc::io
