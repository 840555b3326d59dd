#pragma once

// An MCAP writer written from the public specification: messages go into chunks (optionally zstd or lz4
// compressed, CRC-32 checked), each chunk is followed by one MessageIndex per channel, and Close() writes DataEnd
// (with the data-section CRC), a summary (Schemas, Channels, Statistics, ChunkIndexes) with SummaryOffsets, the
// Footer (with the summary CRC) and the trailing magic.
//
// Crash safety: every finished chunk goes to the file with one write(2), so a writer killed with SIGKILL leaves
// a file that McapReader recovers up to its last complete chunk. Schemas and Channels are written in the data
// section before the chunk that first uses them, so a recovered prefix is self-describing.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "devices/mcap/crc32.h"
#include "devices/mcap/mcap_format.h"

namespace tb::mcap {

struct McapWriterOptions {
  std::string profile = "teleop";        ///< Isaac Teleop's profile
  std::string library = "teleopbench";  ///< free-form writer name
  Compression compression = Compression::kNone;
  std::size_t chunk_size = 64 * 1024;    ///< a chunk is closed once its uncompressed records reach this many bytes
  bool sync_chunks = false;              ///< fdatasync after every chunk (survives power loss, not only SIGKILL)
};

class McapWriter {
 public:
  /// Creates (truncates) `path`, and its parent folders if missing, and writes the magic and the Header.
  /// @throws std::exception naming the file if it cannot be created, or if the compression is not built in.
  McapWriter(const std::string& path, McapWriterOptions options = {});
  /// Closes the file descriptor. Without Close() the file has no summary (it is still readable: see above).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Registers a schema; returns its id (1, 2, …).
  std::uint16_t AddSchema(std::string_view name, std::string_view encoding, std::span<const std::uint8_t> data);
  /// Registers a channel on a schema (0 = none); returns its id (1, 2, …).
  std::uint16_t AddChannel(std::uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                           const std::vector<std::pair<std::string, std::string>>& metadata = {});
  /// Appends one message to the current chunk (flushing the chunk when it is full). No allocation once the
  /// chunk buffers have grown to their working size.
  /// @throws std::exception on an unknown channel or an I/O error.
  void WriteMessage(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                    std::uint64_t publish_time, std::span<const std::uint8_t> data);
  /// Writes the current chunk to the file now (e.g. on a timer, to bound what a crash can lose).
  void FlushChunk();
  /// Flushes the last chunk and writes DataEnd, the summary, the Footer and the magic; then closes the file.
  /// @throws std::exception on an I/O error.
  void Close();

  const std::string& path() const { return path_; }
  std::uint64_t message_count() const { return message_count_; }
  std::uint64_t bytes_written() const { return file_offset_; }

 private:
  struct SchemaInfo {
    std::uint16_t id;
    std::string name;
    std::string encoding;
    std::vector<std::uint8_t> data;
  };
  struct ChannelInfo {
    std::uint16_t id;
    std::uint16_t schema_id;
    std::string topic;
    std::string message_encoding;
    std::vector<std::pair<std::string, std::string>> metadata;
    std::uint64_t message_count = 0;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> chunk_index;  // (log_time, offset) in the open chunk
  };
  struct ChunkIndexInfo {
    std::uint64_t start_time, end_time, chunk_offset, chunk_length;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
    std::uint64_t message_index_length, compressed_size, uncompressed_size;
  };

  void WriteToFile(std::span<const std::uint8_t> bytes);
  static void AppendSchemaRecord(std::vector<std::uint8_t>& out, const SchemaInfo& schema);
  static void AppendChannelRecord(std::vector<std::uint8_t>& out, const ChannelInfo& channel);

  std::string path_;
  McapWriterOptions options_;
  int fd_ = -1;
  std::uint64_t file_offset_ = 0;
  std::vector<SchemaInfo> schemas_;
  std::vector<ChannelInfo> channels_;
  std::vector<ChunkIndexInfo> chunk_indexes_;
  std::vector<std::uint8_t> chunk_records_;  // uncompressed records of the open chunk
  std::vector<std::uint8_t> compressed_;
  std::vector<std::uint8_t> out_;            // the bytes of the next write(2)
  std::uint64_t chunk_start_time_ = 0;
  std::uint64_t chunk_end_time_ = 0;
  std::uint64_t message_count_ = 0;
  std::uint64_t message_start_time_ = 0;
  std::uint64_t message_end_time_ = 0;
  Crc32 data_crc_;  // over every byte written before DataEnd
  bool closed_ = false;
};

}  // namespace tb::mcap
