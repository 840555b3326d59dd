#pragma once

// The Feetech STS/SMS serial protocol ("protocol 0") as pure functions: no I/O, no allocation.
//
// Instruction packet (host -> servo):  FF FF ID LEN INST PARAM... CHK     LEN = params + 2
// Status packet      (servo -> host):  FF FF ID LEN ERR  DATA...  CHK     LEN = data + 2
// CHK = ~(ID + LEN + INST|ERR + sum of params) & 0xFF. Multi-byte fields are little-endian.
//
// Both directions share one framing, so one parser serves the driver (status packets) and the emulator
// (instruction packets). Builders write into a caller-provided buffer and return the packet size.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace tb::feetech {

inline constexpr std::uint8_t kHeaderByte = 0xFF;
inline constexpr std::uint8_t kBroadcastId = 0xFE;
inline constexpr std::uint8_t kMaxServoId = 0xFC;
/// The vendor SDK's limit for a TX or RX packet, header and checksum included.
inline constexpr std::size_t kMaxPacketBytes = 250;
/// Header (2) + ID + LEN + INST/ERR + CHK: the size of a packet with no parameters.
inline constexpr std::size_t kPacketOverheadBytes = 6;

/// STS3215: 4096 ticks per turn (12-bit magnetic encoder).
inline constexpr int kTicksPerTurn = 4096;
inline constexpr int kMaxPositionTicks = kTicksPerTurn - 1;
/// Model_Number of an STS3215.
inline constexpr std::uint16_t kModelSts3215 = 777;

/// Instruction codes.
enum class Instruction : std::uint8_t {
  kPing = 0x01,
  kRead = 0x02,
  kWrite = 0x03,
  kRegWrite = 0x04,
  kAction = 0x05,
  kSyncRead = 0x82,
  kSyncWrite = 0x83,
};

/// Control-table addresses (STS/SMS series) that teleopbench uses.
namespace reg {
inline constexpr std::uint8_t kModelNumber = 3;       ///< 2 bytes, read-only
inline constexpr std::uint8_t kId = 5;                ///< 1 byte, EEPROM
inline constexpr std::uint8_t kReturnDelay = 7;       ///< 1 byte, unit 2 us
inline constexpr std::uint8_t kMinPositionLimit = 9;  ///< 2 bytes
inline constexpr std::uint8_t kMaxPositionLimit = 11; ///< 2 bytes
inline constexpr std::uint8_t kHomingOffset = 31;     ///< 2 bytes, sign-magnitude bit 11
inline constexpr std::uint8_t kTorqueEnable = 40;     ///< 1 byte
inline constexpr std::uint8_t kGoalPosition = 42;     ///< 2 bytes, sign-magnitude bit 15
inline constexpr std::uint8_t kLock = 55;             ///< 1 byte
inline constexpr std::uint8_t kPresentPosition = 56;  ///< 2 bytes, sign-magnitude bit 15
inline constexpr std::uint8_t kPresentVelocity = 58;  ///< 2 bytes, sign-magnitude bit 15
}  // namespace reg

/// Sign bits of the sign-magnitude registers.
inline constexpr int kPositionSignBit = 15;       ///< Goal/Present_Position, Goal/Present_Velocity
inline constexpr int kHomingOffsetSignBit = 11;   ///< Homing_Offset (range +-2047)
inline constexpr int kLoadSignBit = 10;           ///< Present_Load

/// Bits of a status packet's ERR byte (bits 4, 6 and 7 are unused).
namespace status_bit {
inline constexpr std::uint8_t kVoltage = 0x01;
inline constexpr std::uint8_t kAngle = 0x02;
inline constexpr std::uint8_t kOverheat = 0x04;
inline constexpr std::uint8_t kOverCurrent = 0x08;
inline constexpr std::uint8_t kOverload = 0x20;
}  // namespace status_bit

/// "voltage|overheat" for an ERR byte; "none" for 0; unknown bits as "bit4" etc.
std::string DescribeStatusError(std::uint8_t error_bits);

/// The checksum of a packet body: `~(sum of bytes) & 0xFF`, where `body` runs from ID to the last parameter.
std::uint8_t Checksum(std::span<const std::uint8_t> body);

/// Little-endian 16-bit helpers.
inline std::uint16_t LoadU16(const std::uint8_t* bytes) {
  return static_cast<std::uint16_t>(bytes[0] | (bytes[1] << 8));
}
inline void StoreU16(std::uint16_t value, std::uint8_t* bytes) {
  bytes[0] = static_cast<std::uint8_t>(value & 0xFF);
  bytes[1] = static_cast<std::uint8_t>(value >> 8);
}

/// Encodes `value` as sign-magnitude with the sign at `sign_bit`. @throws std::exception if |value| does not fit in
/// the `sign_bit` magnitude bits or sign_bit is not in [1, 15].
std::uint16_t EncodeSignMagnitude(int value, int sign_bit);
/// Decodes a sign-magnitude field: magnitude = raw & ((1 << sign_bit) - 1), negative if bit `sign_bit` is set.
/// Bits above the sign bit are ignored. @pre 1 <= sign_bit <= 15.
int DecodeSignMagnitude(std::uint16_t raw, int sign_bit);

/// Builds an instruction packet `FF FF id LEN inst params CHK` into `out`.
/// @return the packet size (params.size() + 6), or 0 if `out` is too small or the packet would exceed
/// kMaxPacketBytes. Never throws.
std::size_t BuildInstruction(std::uint8_t id, Instruction instruction, std::span<const std::uint8_t> params,
                             std::span<std::uint8_t> out);
/// Builds a status packet `FF FF id LEN error data CHK` (what a servo sends; used by the emulator and tests).
/// @return the packet size, or 0 as for BuildInstruction.
std::size_t BuildStatus(std::uint8_t id, std::uint8_t error_bits, std::span<const std::uint8_t> data,
                        std::span<std::uint8_t> out);

/// PING `id`. @return the size (6) or 0 if `out` is too small.
std::size_t BuildPing(std::uint8_t id, std::span<std::uint8_t> out);
/// READ `length` bytes at `address` from `id`.
std::size_t BuildRead(std::uint8_t id, std::uint8_t address, std::uint8_t length, std::span<std::uint8_t> out);
/// WRITE `data` at `address` of `id`.
std::size_t BuildWrite(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data,
                       std::span<std::uint8_t> out);
/// SYNC READ (to the broadcast id) `length` bytes at `address` from every servo in `ids`; each answers with its own
/// status packet, in list order.
std::size_t BuildSyncRead(std::uint8_t address, std::uint8_t length, std::span<const std::uint8_t> ids,
                          std::span<std::uint8_t> out);
/// SYNC WRITE (to the broadcast id) `length` bytes at `address`: `data` holds ids.size() * length bytes, servo k's
/// bytes at [k * length, (k + 1) * length). No servo replies. @return 0 also if data.size() is not
/// ids.size() * length.
std::size_t BuildSyncWrite(std::uint8_t address, std::uint8_t length, std::span<const std::uint8_t> ids,
                           std::span<const std::uint8_t> data, std::span<std::uint8_t> out);

/// One parsed packet. `params` points into the parsed buffer (instruction parameters or status data).
struct Packet {
  std::uint8_t id = 0;
  std::uint8_t code = 0;  ///< the instruction (instruction packets) or the ERR byte (status packets)
  std::span<const std::uint8_t> params;
};

enum class ParseStatus : std::uint8_t {
  kOk,           ///< a packet was parsed
  kIncomplete,   ///< no complete packet yet: keep the bytes after `consumed` and wait for more
  kBadLength,    ///< a header with an impossible ID or LEN: drop `consumed` bytes and parse again
  kBadChecksum,  ///< a complete packet whose checksum is wrong: drop `consumed` bytes and parse again
};

/// The outcome of ParsePacket. Whatever the status, the caller drops the first `consumed` bytes (junk before a
/// header, a rejected header byte, or the parsed packet) and may call ParsePacket again on the rest.
struct ParseResult {
  ParseStatus status = ParseStatus::kIncomplete;
  std::size_t consumed = 0;
  Packet packet;  ///< valid when status == kOk (and its id when kBadChecksum)
};

/// Finds and parses the first packet in `bytes`. It skips bytes up to an `FF FF` header, rejects ID 0xFF and
/// LEN < 2 or a packet longer than kMaxPacketBytes (one byte dropped, so that a false header inside data cannot
/// swallow the next real packet), and checks the checksum. A bad checksum also drops only the first header byte:
/// after a truncated packet, the next real header is then found again. Never throws; safe on any input.
ParseResult ParsePacket(std::span<const std::uint8_t> bytes);

/// Name of a ParseStatus ("ok", "incomplete", "bad_length", "bad_checksum").
const char* ParseStatusName(ParseStatus status);

}  // namespace tb::feetech
