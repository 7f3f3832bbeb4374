// libFuzzer target: a flight-log folder (io::ReadFlightLog). The input is cut
// at lines "=== NAME" into the folder's files (imu.csv, uwb.csv, anchors.yaml,
// truth.csv, anchor_ranges.csv, log.yaml), so that one input reaches the
// cross-file checks (anchor ids, rates) as well as each CSV reader.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_input.h"
#include "quadsmc/io/flight_log.h"

namespace {

bool KnownFile(const std::string& name) {
  for (const char* f : {"imu.csv", "uwb.csv", "anchors.yaml", "truth.csv", "anchor_ranges.csv", "log.yaml"}) {
    if (name == f) return true;
  }
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadsmc;
  const auto dir = fuzz::FreshFolder();
  const std::string text = fuzz::AsString(data, size);
  std::string name = "imu.csv";  // text before the first marker
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t marker = text.find("=== ", pos);
    const std::size_t end = marker == std::string::npos ? text.size() : marker;
    if (KnownFile(name)) fuzz::WriteInput(dir, name, text.substr(pos, end - pos));
    if (marker == std::string::npos) break;
    const std::size_t eol = text.find('\n', marker);
    name = text.substr(marker + 4, (eol == std::string::npos ? text.size() : eol) - marker - 4);
    pos = eol == std::string::npos ? text.size() + 1 : eol + 1;
  }
  fuzz::ExpectValueOrInputError([&] { (void)io::ReadFlightLog(dir.string()); });
  return 0;
}
