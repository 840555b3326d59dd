// libFuzzer target for the XR record decoders (devices/mcap/xr_codec.h): any byte string as each of the four
// records Isaac Teleop's XR trackers write (head, hand, controller, pedal). Each decoder must either decode it or
// throw tb::Error -- the FlatBuffers verifier runs first -- never crash or read out of bounds.

#include <cstddef>
#include <cstdint>
#include <span>

#include "devices/mcap/xr_codec.h"
#include "retarget/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  try {
    tb::devices::HeadSample head;
    tb::mcap::DecodeHeadRecord(bytes, head);
  } catch (const tb::Error&) {
  }
  try {
    tb::devices::HandSample hand;
    tb::mcap::DecodeHandRecord(bytes, hand);
  } catch (const tb::Error&) {
  }
  try {
    tb::devices::ControllerSample controller;
    tb::mcap::DecodeControllerRecord(bytes, controller);
  } catch (const tb::Error&) {
  }
  try {
    tb::devices::PedalSample pedal;
    tb::mcap::DecodePedalRecord(bytes, pedal);
  } catch (const tb::Error&) {
    // Rejected input: the expected outcome for most fuzz inputs.
  }
  return 0;
}
