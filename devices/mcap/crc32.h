#pragma once

// CRC-32 as MCAP uses it (IEEE 802.3 / zlib: reflected polynomial 0xEDB88320, init and final XOR 0xFFFFFFFF).

#include <cstddef>
#include <cstdint>
#include <span>

namespace tb::mcap {

/// An incremental CRC-32: feed byte ranges with Update, read the value with value(). Crc32 of "123456789" is
/// 0xCBF43926.
class Crc32 {
 public:
  void Update(std::span<const std::uint8_t> bytes);
  void Update(const void* data, std::size_t size) {
    Update(std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(data), size));
  }
  std::uint32_t value() const { return state_ ^ 0xFFFFFFFFu; }
  void Reset() { state_ = 0xFFFFFFFFu; }

 private:
  std::uint32_t state_ = 0xFFFFFFFFu;
};

/// The CRC-32 of one byte range.
std::uint32_t ComputeCrc32(std::span<const std::uint8_t> bytes);

}  // namespace tb::mcap
