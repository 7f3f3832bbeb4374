// libFuzzer target: a `calibrate --options` YAML file (apps::ApplyOptionsFile),
// applied over the defaults of every method.
#include <cstddef>
#include <cstdint>

#include "apps/calibrate_options_file.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadsmc;
  const auto dir = fuzz::FreshFolder();
  const std::string path = fuzz::WriteInput(dir, "options.yaml", fuzz::AsString(data, size));
  fuzz::ExpectValueOrInputError([&] {
    apps::CalibrateOptions options;
    apps::ApplyOptionsFile(path, options);
  });
  return 0;
}
