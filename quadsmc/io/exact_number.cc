#include "quadsmc/io/exact_number.h"

#include <charconv>

namespace quadsmc::io {

std::string ExactNumber(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace quadsmc::io
