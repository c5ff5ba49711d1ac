// CRC-32C (Castagnoli), as used by TFRecord framing in TensorBoard event files.
#pragma once

#include <cstddef>
#include <cstdint>

namespace seac::train {

// CRC-32C of `n` bytes, continuing from `crc` (0 to start). "123456789" -> 0xe3069283.
// SSE4.2's crc32 instruction where the CPU has it, a table otherwise.
std::uint32_t crc32c(const void* data, std::size_t n, std::uint32_t crc = 0);
// The table version on every CPU (tests compare the two).
std::uint32_t crc32c_portable(const void* data, std::size_t n, std::uint32_t crc = 0);
// TFRecord's masked CRC: rotate right by 15 and add 0xa282ead8.
std::uint32_t masked_crc32c(const void* data, std::size_t n);

}  // namespace seac::train
