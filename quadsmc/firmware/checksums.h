// Checksums of the export: CRC-32 of the header's values and SHA-256 of the inputs.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace quadsmc::firmware {

/// CRC-32/ISO-HDLC (zlib, IEEE 802.3): reflected polynomial 0xEDB88320,
/// init and final xor 0xFFFFFFFF. Crc32("123456789") = 0xCBF43926.
std::uint32_t Crc32(std::string_view bytes);

/// SHA-256 (FIPS 180-4) as 64 lower-case hex digits.
std::string Sha256Hex(std::string_view bytes);

}  // namespace quadsmc::firmware
