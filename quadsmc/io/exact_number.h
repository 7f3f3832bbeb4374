// Numbers as text that reads back to the same double.
#pragma once

#include <string>

namespace quadsmc::io {

/// The shortest decimal form of `v` that strtod reads back to the same double ("1e-09", "-0", "0.1").
std::string ExactNumber(double v);

}  // namespace quadsmc::io
