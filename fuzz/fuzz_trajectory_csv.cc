// libFuzzer target: a t,x,y,z,yaw trajectory CSV (io::ReadTrajectoryCsv).
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "quadsmc/io/scenario_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadsmc;
  const auto dir = fuzz::FreshFolder();
  const std::string path = fuzz::WriteInput(dir, "input.csv", fuzz::AsString(data, size));
  fuzz::ExpectValueOrInputError([&] { (void)io::ReadTrajectoryCsv(path); });
  return 0;
}
