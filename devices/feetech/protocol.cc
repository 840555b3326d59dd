#include "devices/feetech/protocol.h"

#include <cstdlib>

#include "retarget/core/error.h"

namespace tb::feetech {
namespace {

// Writes header, id, LEN, code, the payload and the checksum. The payload may come in two pieces (a SYNC READ's
// address/length and its id list) so that no builder needs a scratch buffer.
std::size_t BuildPacket(std::uint8_t id, std::uint8_t code, std::span<const std::uint8_t> head,
                        std::span<const std::uint8_t> tail, std::span<std::uint8_t> out) {
  const std::size_t payload = head.size() + tail.size();
  const std::size_t total = payload + kPacketOverheadBytes;
  if (total > kMaxPacketBytes || total > out.size()) return 0;
  out[0] = kHeaderByte;
  out[1] = kHeaderByte;
  out[2] = id;
  out[3] = static_cast<std::uint8_t>(payload + 2);
  out[4] = code;
  std::size_t at = 5;
  for (const std::uint8_t b : head) out[at++] = b;
  for (const std::uint8_t b : tail) out[at++] = b;
  out[at] = Checksum(out.subspan(2, at - 2));
  return total;
}

}  // namespace

std::string DescribeStatusError(std::uint8_t error_bits) {
  if (error_bits == 0) return "none";
  static constexpr const char* kNames[8] = {"voltage", "angle", "overheat", "over_current",
                                            "bit4",    "overload", "bit6",  "bit7"};
  std::string out;
  for (int bit = 0; bit < 8; ++bit) {
    if ((error_bits & (1u << bit)) == 0) continue;
    if (!out.empty()) out += '|';
    out += kNames[bit];
  }
  return out;
}

std::uint8_t Checksum(std::span<const std::uint8_t> body) {
  unsigned sum = 0;
  for (const std::uint8_t b : body) sum += b;
  return static_cast<std::uint8_t>(~sum & 0xFFu);
}

std::uint16_t EncodeSignMagnitude(int value, int sign_bit) {
  TB_THROW_UNLESS(sign_bit >= 1 && sign_bit <= 15, "EncodeSignMagnitude(): sign bit ", sign_bit,
                  " is not in [1, 15]");
  const int max_magnitude = (1 << sign_bit) - 1;
  const int magnitude = std::abs(value);
  TB_THROW_UNLESS(magnitude <= max_magnitude, "EncodeSignMagnitude(): |", value, "| exceeds ", max_magnitude,
                  " (sign bit ", sign_bit, ")");
  const unsigned sign = value < 0 ? (1u << sign_bit) : 0u;
  return static_cast<std::uint16_t>(sign | static_cast<unsigned>(magnitude));
}

int DecodeSignMagnitude(std::uint16_t raw, int sign_bit) {
  const unsigned mask = (1u << sign_bit) - 1u;
  const int magnitude = static_cast<int>(raw & mask);
  return (raw & (1u << sign_bit)) != 0 ? -magnitude : magnitude;
}

std::size_t BuildInstruction(std::uint8_t id, Instruction instruction, std::span<const std::uint8_t> params,
                             std::span<std::uint8_t> out) {
  return BuildPacket(id, static_cast<std::uint8_t>(instruction), params, {}, out);
}

std::size_t BuildStatus(std::uint8_t id, std::uint8_t error_bits, std::span<const std::uint8_t> data,
                        std::span<std::uint8_t> out) {
  return BuildPacket(id, error_bits, data, {}, out);
}

std::size_t BuildPing(std::uint8_t id, std::span<std::uint8_t> out) {
  return BuildInstruction(id, Instruction::kPing, {}, out);
}

std::size_t BuildRead(std::uint8_t id, std::uint8_t address, std::uint8_t length, std::span<std::uint8_t> out) {
  const std::uint8_t params[2] = {address, length};
  return BuildInstruction(id, Instruction::kRead, params, out);
}

std::size_t BuildWrite(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data,
                       std::span<std::uint8_t> out) {
  const std::uint8_t head[1] = {address};
  return BuildPacket(id, static_cast<std::uint8_t>(Instruction::kWrite), head, data, out);
}

std::size_t BuildSyncRead(std::uint8_t address, std::uint8_t length, std::span<const std::uint8_t> ids,
                          std::span<std::uint8_t> out) {
  const std::uint8_t head[2] = {address, length};
  return BuildPacket(kBroadcastId, static_cast<std::uint8_t>(Instruction::kSyncRead), head, ids, out);
}

std::size_t BuildSyncWrite(std::uint8_t address, std::uint8_t length, std::span<const std::uint8_t> ids,
                           std::span<const std::uint8_t> data, std::span<std::uint8_t> out) {
  if (data.size() != ids.size() * length) return 0;
  const std::size_t payload = 2 + ids.size() * (length + 1u);
  const std::size_t total = payload + kPacketOverheadBytes;
  if (total > kMaxPacketBytes || total > out.size()) return 0;
  out[0] = kHeaderByte;
  out[1] = kHeaderByte;
  out[2] = kBroadcastId;
  out[3] = static_cast<std::uint8_t>(payload + 2);
  out[4] = static_cast<std::uint8_t>(Instruction::kSyncWrite);
  out[5] = address;
  out[6] = length;
  std::size_t at = 7;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    out[at++] = ids[k];
    for (std::size_t j = 0; j < length; ++j) out[at++] = data[k * length + j];
  }
  out[at] = Checksum(out.subspan(2, at - 2));
  return total;
}

ParseResult ParsePacket(std::span<const std::uint8_t> bytes) {
  ParseResult result;
  // Find "FF FF" followed by a non-FF id byte: a run of FF bytes (idle line noise) is skipped up to its last pair.
  std::size_t start = 0;
  while (true) {
    while (start < bytes.size() && bytes[start] != kHeaderByte) ++start;
    if (start + 1 >= bytes.size()) {
      // Keep a trailing lone FF: it may be the first half of a header.
      result.consumed = start;
      return result;
    }
    if (bytes[start + 1] != kHeaderByte) {
      start += 1;
      continue;
    }
    if (start + 2 < bytes.size() && bytes[start + 2] == kHeaderByte) {
      start += 1;  // FF FF FF: the header may begin one byte later
      continue;
    }
    break;
  }
  if (start + 4 > bytes.size()) {  // need ID and LEN
    result.consumed = start;
    return result;
  }
  const std::uint8_t id = bytes[start + 2];
  const std::uint8_t length = bytes[start + 3];
  const std::size_t total = static_cast<std::size_t>(length) + 4;
  if (length < 2 || total > kMaxPacketBytes) {
    result.status = ParseStatus::kBadLength;
    result.consumed = start + 1;
    return result;
  }
  if (start + total > bytes.size()) {
    result.consumed = start;
    return result;
  }
  const std::span<const std::uint8_t> packet = bytes.subspan(start, total);
  result.packet.id = id;
  if (Checksum(packet.subspan(2, total - 3)) != packet[total - 1]) {
    result.status = ParseStatus::kBadChecksum;
    result.consumed = start + 1;
    return result;
  }
  result.status = ParseStatus::kOk;
  result.consumed = start + total;
  result.packet.code = packet[4];
  result.packet.params = packet.subspan(5, total - kPacketOverheadBytes);
  return result;
}

const char* ParseStatusName(ParseStatus status) {
  switch (status) {
    case ParseStatus::kOk: return "ok";
    case ParseStatus::kIncomplete: return "incomplete";
    case ParseStatus::kBadLength: return "bad_length";
    case ParseStatus::kBadChecksum: return "bad_checksum";
  }
  return "unknown";
}

}  // namespace tb::feetech
