#pragma once

// An MCAP reader written from the public specification. It reads the whole file into memory (recordings are a few
// MB), walks the data section record by record, checks every CRC (chunk, data section, summary), decompresses
// zstd and lz4 chunks, and cross-checks the summary (Statistics, ChunkIndexes) against what it found.
//
// Truncated files (a recording killed mid-write has no summary and may end inside a chunk) are recovered up to
// the last complete record when McapReadOptions::allow_recovery is set: recovered() is then true and
// recovery_note() says where the file ends. Corruption (a CRC mismatch, a malformed record, a message on an
// unknown channel) always throws, with the byte offset of the record at fault.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tb::mcap {

struct McapSchema {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;
  std::vector<std::uint8_t> data;
};

struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;
  std::vector<std::pair<std::string, std::string>> metadata;
};

/// One message; `data` points into the reader's buffers and lives as long as the reader.
struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  std::span<const std::uint8_t> data;
};

struct McapStatistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::vector<std::pair<std::uint16_t, std::uint64_t>> channel_message_counts;
};

/// A chunk found in the data section.
struct McapChunkInfo {
  std::uint64_t offset = 0;             ///< file offset of the Chunk record
  std::uint64_t length = 0;             ///< whole record, prefix included
  std::string compression;              ///< "" (none), "zstd", "lz4"
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint64_t message_count = 0;
};

struct McapReadOptions {
  /// Accept a file that ends early (no Footer, or a record cut short) and keep what precedes the cut.
  bool allow_recovery = true;
};

class McapReader {
 public:
  /// Reads and validates `path`. @throws std::exception naming the file and the byte offset of any corruption.
  static McapReader Open(const std::string& path, McapReadOptions options = {});
  /// Reads and validates an in-memory file; `name` appears in messages.
  static McapReader FromBytes(std::vector<std::uint8_t> bytes, std::string name = "<memory>",
                              McapReadOptions options = {});

  McapReader(McapReader&&) = default;
  McapReader& operator=(McapReader&&) = default;

  const std::string& name() const { return name_; }
  const std::string& profile() const { return profile_; }
  const std::string& library() const { return library_; }
  std::uint64_t file_size() const { return bytes_.size(); }

  const std::vector<McapSchema>& schemas() const { return schemas_; }
  const std::vector<McapChannel>& channels() const { return channels_; }
  /// Every message in file order.
  const std::vector<McapMessage>& messages() const { return messages_; }
  const std::vector<McapChunkInfo>& chunks() const { return chunks_; }

  /// Nullptr if there is no schema or channel with that id / topic.
  const McapSchema* FindSchema(std::uint16_t id) const;
  const McapChannel* FindChannel(std::uint16_t id) const;
  const McapChannel* FindChannel(std::string_view topic) const;

  /// True when the file has a summary section (then statistics() is set if it held a Statistics record).
  bool has_summary() const { return has_summary_; }
  const std::optional<McapStatistics>& statistics() const { return statistics_; }

  /// True when the file ended early and was recovered (see the file comment).
  bool recovered() const { return recovered_; }
  /// Where and why the file ended early, e.g. "file ends at byte offset 5120 inside a Chunk record ...".
  const std::string& recovery_note() const { return recovery_note_; }

 private:
  struct ParseState;

  McapReader() = default;
  // Parsing, record by record (the MCAP spec's record kinds).
  void Parse(const McapReadOptions& options);
  bool CheckMagicAndTrailer() const;
  void Truncated(std::size_t at, const std::string& what, const McapReadOptions& options);
  void ParseHeader(std::size_t offset, std::uint8_t opcode, std::span<const std::uint8_t> content);
  void CheckSection(std::size_t offset, std::uint8_t opcode, const ParseState& state);
  void ParseDataEnd(std::size_t offset, std::size_t end, std::span<const std::uint8_t> content, ParseState& state);
  void ParseStatistics(std::size_t offset, std::span<const std::uint8_t> content, ParseState& state);
  void ParseFooter(std::size_t offset, std::size_t end, std::span<const std::uint8_t> content,
                   const ParseState& state, const McapReadOptions& options);
  void ParseChunk(std::uint64_t offset, std::span<const std::uint8_t> content);
  void AddSchemaRecord(std::uint64_t offset, std::span<const std::uint8_t> content, const std::string& where);
  void AddChannelRecord(std::uint64_t offset, std::span<const std::uint8_t> content, const std::string& where);
  void AddSchema(std::uint64_t offset, McapSchema schema);
  void AddChannel(std::uint64_t offset, McapChannel channel);
  void AddMessage(std::uint64_t offset, std::span<const std::uint8_t> content);
  [[noreturn]] void Fail(std::uint64_t offset, const std::string& problem) const;

  std::string name_;
  std::vector<std::uint8_t> bytes_;
  std::vector<std::vector<std::uint8_t>> decompressed_;  // inner buffers never move, so message spans stay valid
  std::string profile_;
  std::string library_;
  std::vector<McapSchema> schemas_;
  std::vector<McapChannel> channels_;
  std::vector<McapMessage> messages_;
  std::vector<McapChunkInfo> chunks_;
  std::optional<McapStatistics> statistics_;
  bool has_summary_ = false;
  bool recovered_ = false;
  std::string recovery_note_;
};

}  // namespace tb::mcap
