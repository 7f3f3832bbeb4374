// libFuzzer target: a calibration YAML as export reads it (io::ReadCalibrationFile).
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "quadsmc/io/calibration_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadsmc;
  const auto dir = fuzz::FreshFolder();
  const std::string path = fuzz::WriteInput(dir, "input.yaml", fuzz::AsString(data, size));
  fuzz::ExpectValueOrInputError([&] { (void)io::ReadCalibrationFile(path); });
  return 0;
}
