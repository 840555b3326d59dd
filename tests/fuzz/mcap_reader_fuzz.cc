// libFuzzer target for the MCAP reader: any byte string, read strictly and with recovery. The reader must either
// accept it or throw tb::Error -- never crash, read out of bounds, or allocate without limit -- and what it
// accepts must be consistent (every message on a known channel, strict reading never "recovered").

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "devices/mcap/mcap_reader.h"
#include "retarget/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using tb::mcap::McapReader;
  for (const bool recover : {false, true}) {
    try {
      const McapReader reader =
          McapReader::FromBytes(std::vector<std::uint8_t>(data, data + size), "fuzz", {.allow_recovery = recover});
      if (!recover && reader.recovered()) std::abort();
      std::size_t total = 0;
      for (const auto& message : reader.messages()) {
        if (reader.FindChannel(message.channel_id) == nullptr) std::abort();
        for (const std::uint8_t byte : message.data) total += byte;  // touch every byte: ASan checks the spans
      }
      if (total == 1) return 0;  // keeps the loop from being optimised away
    } catch (const tb::Error&) {
      // Rejected input: the expected outcome for most fuzz inputs.
    }
  }
  return 0;
}
