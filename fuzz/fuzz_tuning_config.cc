// libFuzzer target: a tuning config YAML (tuning::ReadTuningConfig).
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "quadsmc/tuning/tuning_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadsmc;
  const auto dir = fuzz::FreshFolder();
  const std::string path = fuzz::WriteInput(dir, "input.yaml", fuzz::AsString(data, size));
  fuzz::ExpectValueOrInputError([&] { (void)tuning::ReadTuningConfig(path); });
  return 0;
}
