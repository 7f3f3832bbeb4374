#include "quadsmc/firmware/checksums.h"

#include "quadsmc/io/sha256.h"

namespace quadsmc::firmware {

std::uint32_t Crc32(std::string_view bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xFFFFFFFFu;
}

std::string Sha256Hex(std::string_view bytes) { return io::Sha256Hex(bytes); }

}  // namespace quadsmc::firmware
