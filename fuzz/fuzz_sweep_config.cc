// libFuzzer target: a sweep config YAML file (sweep::ReadSweepConfig).
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "quadsmc/sweep/sweep_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadsmc;
  const auto dir = fuzz::FreshFolder();
  const std::string path = fuzz::WriteInput(dir, "input.yaml", fuzz::AsString(data, size));
  fuzz::ExpectValueOrInputError([&] { (void)sweep::ReadSweepConfig(path); });
  return 0;
}
