#pragma once

// MCAP constants from the public specification (https://mcap.dev/spec): the magic, the record opcodes, and the
// chunk compressions teleopbench supports.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace tb::mcap {

/// "\x89MCAP0\r\n": at the start and at the end of every file.
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

/// Every record is `opcode:u8 | content_length:u64 | content`.
inline constexpr std::size_t kRecordPrefixSize = 9;
/// The footer record is always 29 bytes; with the trailing magic, the last 37 bytes of a complete file.
inline constexpr std::size_t kFooterRecordSize = 29;

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// The record's name for messages ("Chunk", "opcode 0x42" for unknown ones is formatted by the caller).
std::string_view OpcodeName(std::uint8_t opcode);

/// Chunk compression. The names on the wire are "", "zstd" and "lz4" (LZ4 frame format).
enum class Compression : std::uint8_t { kNone, kZstd, kLz4 };

std::string_view CompressionName(Compression compression);
/// Parses "none" (or ""), "zstd", "lz4". @throws std::exception for any other name, listing the choices.
Compression ParseCompression(std::string_view name);
/// The wire name ("" for kNone), or nullopt if `wire` is not one teleopbench reads.
std::optional<Compression> CompressionFromWire(std::string_view wire);
/// Whether this build links the codec (zstd and lz4 are optional at build time).
bool CompressionAvailable(Compression compression);

/// Compresses `input` into `output` (replacing its contents). @throws std::exception if the codec is not built in
/// or fails.
void Compress(Compression compression, std::span<const std::uint8_t> input, std::vector<std::uint8_t>& output);
/// Decompresses `input` into `output`, which must come out exactly `uncompressed_size` bytes long.
/// @throws std::exception naming the problem (the caller adds the file and offset).
void Decompress(Compression compression, std::span<const std::uint8_t> input, std::uint64_t uncompressed_size,
                std::vector<std::uint8_t>& output);

}  // namespace tb::mcap
