// libFuzzer target for the Feetech packet parser: any byte stream, parsed packet by packet as the driver and the
// emulator do. ParsePacket must never read out of bounds, must always make progress or ask for more bytes, and a
// packet it accepts must rebuild to the same bytes.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "devices/feetech/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tb::feetech;
  std::span<const std::uint8_t> bytes(data, size);
  std::size_t offset = 0;
  while (offset < bytes.size()) {
    const ParseResult parsed = ParsePacket(bytes.subspan(offset));
    if (parsed.consumed > bytes.size() - offset) std::abort();
    if (parsed.status == ParseStatus::kIncomplete) break;
    if (parsed.consumed == 0) std::abort();  // a complete verdict must consume something, or a caller loops
    if (parsed.status == ParseStatus::kOk) {
      std::uint8_t rebuilt[kMaxPacketBytes];
      const std::size_t n = BuildStatus(parsed.packet.id, parsed.packet.code, parsed.packet.params, rebuilt);
      const std::uint8_t* original = bytes.data() + offset + parsed.consumed - n;
      if (n == 0 || std::memcmp(rebuilt, original, n) != 0) std::abort();
      // Sign-magnitude decode of any 16-bit field stays within its magnitude.
      if (parsed.packet.params.size() >= 2) {
        const int v = DecodeSignMagnitude(LoadU16(parsed.packet.params.data()), kPositionSignBit);
        if (v > 32767 || v < -32767) std::abort();
      }
    }
    offset += parsed.consumed;
  }
  return 0;
}
