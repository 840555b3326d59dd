#include "devices/mcap/mcap_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "devices/mcap/byte_io.h"
#include "retarget/core/error.h"

namespace tb::mcap {

using internal::BeginRecord;
using internal::EndRecord;
using internal::PutBytes;
using internal::PutLe;
using internal::PutString;

McapWriter::McapWriter(const std::string& path, McapWriterOptions options)
    : path_(path), options_(std::move(options)) {
  TB_THROW_UNLESS(CompressionAvailable(options_.compression), "McapWriter(): this build has no ",
                  CompressionName(options_.compression), " support; valid here: [none",
                  CompressionAvailable(Compression::kZstd) ? ", zstd" : "",
                  CompressionAvailable(Compression::kLz4) ? ", lz4" : "", "]");
  // The file's folder is made if missing, as every output of teleopbench's is (tb::PendingFile does the same).
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::error_code folder_error;
  if (!folder.empty()) std::filesystem::create_directories(folder, folder_error);
  TB_THROW_UNLESS(!folder_error, "McapWriter(): cannot create the folder '", folder.string(), "' for '", path,
                  "': ", folder_error.message());
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  TB_THROW_UNLESS(fd_ >= 0, "McapWriter(): cannot create '", path, "': ", std::strerror(errno));
  out_.clear();
  PutBytes(out_, kMagic);
  const std::size_t header = BeginRecord(out_, static_cast<std::uint8_t>(Opcode::kHeader));
  PutString(out_, options_.profile);
  PutString(out_, options_.library);
  EndRecord(out_, header);
  WriteToFile(out_);
}

McapWriter::~McapWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void McapWriter::WriteToFile(std::span<const std::uint8_t> bytes) {
  data_crc_.Update(bytes);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    TB_THROW_UNLESS(n >= 0, "McapWriter: cannot write '", path_, "': ", std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
  file_offset_ += bytes.size();
}

void McapWriter::AppendSchemaRecord(std::vector<std::uint8_t>& out, const SchemaInfo& schema) {
  const std::size_t start = BeginRecord(out, static_cast<std::uint8_t>(Opcode::kSchema));
  PutLe<std::uint16_t>(out, schema.id);
  PutString(out, schema.name);
  PutString(out, schema.encoding);
  PutLe<std::uint32_t>(out, static_cast<std::uint32_t>(schema.data.size()));
  PutBytes(out, schema.data);
  EndRecord(out, start);
}

void McapWriter::AppendChannelRecord(std::vector<std::uint8_t>& out, const ChannelInfo& channel) {
  const std::size_t start = BeginRecord(out, static_cast<std::uint8_t>(Opcode::kChannel));
  PutLe<std::uint16_t>(out, channel.id);
  PutLe<std::uint16_t>(out, channel.schema_id);
  PutString(out, channel.topic);
  PutString(out, channel.message_encoding);
  std::size_t map_bytes = 0;
  for (const auto& [key, value] : channel.metadata) map_bytes += 8 + key.size() + value.size();
  PutLe<std::uint32_t>(out, static_cast<std::uint32_t>(map_bytes));
  for (const auto& [key, value] : channel.metadata) {
    PutString(out, key);
    PutString(out, value);
  }
  EndRecord(out, start);
}

std::uint16_t McapWriter::AddSchema(std::string_view name, std::string_view encoding,
                                    std::span<const std::uint8_t> data) {
  TB_THROW_UNLESS(!closed_, "McapWriter::AddSchema(): '", path_, "' is closed");
  TB_THROW_UNLESS(schemas_.size() < 0xFFFE, "McapWriter::AddSchema(): too many schemas");
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  schemas_.push_back({id, std::string(name), std::string(encoding), {data.begin(), data.end()}});
  // Written now, outside any chunk: it precedes every chunk that can use it, in the file and in a recovered prefix.
  out_.clear();
  AppendSchemaRecord(out_, schemas_.back());
  WriteToFile(out_);
  return id;
}

std::uint16_t McapWriter::AddChannel(std::uint16_t schema_id, std::string_view topic,
                                     std::string_view message_encoding,
                                     const std::vector<std::pair<std::string, std::string>>& metadata) {
  TB_THROW_UNLESS(!closed_, "McapWriter::AddChannel(): '", path_, "' is closed");
  TB_THROW_UNLESS(schema_id <= schemas_.size(), "McapWriter::AddChannel(): unknown schema id ", schema_id,
                  " for topic '", topic, "'");
  TB_THROW_UNLESS(!message_encoding.empty(), "McapWriter::AddChannel(): topic '", topic,
                  "' needs a message encoding");
  TB_THROW_UNLESS(channels_.size() < 0xFFFE, "McapWriter::AddChannel(): too many channels");
  const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
  ChannelInfo channel{id, schema_id, std::string(topic), std::string(message_encoding), metadata, 0, {}};
  channels_.push_back(std::move(channel));
  out_.clear();
  AppendChannelRecord(out_, channels_.back());
  WriteToFile(out_);
  return id;
}

void McapWriter::WriteMessage(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                              std::uint64_t publish_time, std::span<const std::uint8_t> data) {
  TB_THROW_UNLESS(!closed_, "McapWriter::WriteMessage(): '", path_, "' is closed");
  TB_THROW_UNLESS(channel_id >= 1 && channel_id <= channels_.size(), "McapWriter::WriteMessage(): unknown channel id ",
                  channel_id, " (", channels_.size(), " channels)");
  ChannelInfo& channel = channels_[channel_id - 1];
  if (chunk_records_.empty()) {
    chunk_start_time_ = log_time;
    chunk_end_time_ = log_time;
  }
  chunk_start_time_ = std::min(chunk_start_time_, log_time);
  chunk_end_time_ = std::max(chunk_end_time_, log_time);
  if (message_count_ == 0) {
    message_start_time_ = log_time;
    message_end_time_ = log_time;
  }
  message_start_time_ = std::min(message_start_time_, log_time);
  message_end_time_ = std::max(message_end_time_, log_time);
  channel.chunk_index.emplace_back(log_time, chunk_records_.size());
  const std::size_t start = BeginRecord(chunk_records_, static_cast<std::uint8_t>(Opcode::kMessage));
  PutLe<std::uint16_t>(chunk_records_, channel_id);
  PutLe<std::uint32_t>(chunk_records_, sequence);
  PutLe<std::uint64_t>(chunk_records_, log_time);
  PutLe<std::uint64_t>(chunk_records_, publish_time);
  PutBytes(chunk_records_, data);
  EndRecord(chunk_records_, start);
  ++channel.message_count;
  ++message_count_;
  if (chunk_records_.size() >= options_.chunk_size) FlushChunk();
}

void McapWriter::FlushChunk() {
  if (chunk_records_.empty() || closed_) return;
  const std::uint32_t crc = ComputeCrc32(chunk_records_);
  std::span<const std::uint8_t> payload = chunk_records_;
  if (options_.compression != Compression::kNone) {
    Compress(options_.compression, chunk_records_, compressed_);
    payload = compressed_;
  }
  const std::string_view wire_name =
      options_.compression == Compression::kNone ? std::string_view() : CompressionName(options_.compression);

  // The chunk and its message indexes leave in one write(2): a SIGKILL cannot split them in user space.
  out_.clear();
  const std::uint64_t chunk_offset = file_offset_;
  const std::size_t chunk = BeginRecord(out_, static_cast<std::uint8_t>(Opcode::kChunk));
  PutLe<std::uint64_t>(out_, chunk_start_time_);
  PutLe<std::uint64_t>(out_, chunk_end_time_);
  PutLe<std::uint64_t>(out_, chunk_records_.size());
  PutLe<std::uint32_t>(out_, crc);
  PutString(out_, wire_name);
  PutLe<std::uint64_t>(out_, payload.size());
  PutBytes(out_, payload);
  EndRecord(out_, chunk);
  const std::uint64_t chunk_length = out_.size();

  ChunkIndexInfo index{chunk_start_time_, chunk_end_time_, chunk_offset, chunk_length, {}, 0,
                       payload.size(), chunk_records_.size()};
  for (ChannelInfo& channel : channels_) {
    if (channel.chunk_index.empty()) continue;
    index.message_index_offsets.emplace_back(channel.id, file_offset_ + out_.size());
    const std::size_t start = BeginRecord(out_, static_cast<std::uint8_t>(Opcode::kMessageIndex));
    PutLe<std::uint16_t>(out_, channel.id);
    PutLe<std::uint32_t>(out_, static_cast<std::uint32_t>(channel.chunk_index.size() * 16));
    for (const auto& [time, offset] : channel.chunk_index) {
      PutLe<std::uint64_t>(out_, time);
      PutLe<std::uint64_t>(out_, offset);
    }
    EndRecord(out_, start);
    channel.chunk_index.clear();
  }
  index.message_index_length = out_.size() - chunk_length;
  WriteToFile(out_);
  if (options_.sync_chunks) ::fdatasync(fd_);
  chunk_indexes_.push_back(std::move(index));
  chunk_records_.clear();
}

void McapWriter::Close() {
  if (closed_) return;
  FlushChunk();
  closed_ = true;
  out_.clear();
  const std::size_t data_end = BeginRecord(out_, static_cast<std::uint8_t>(Opcode::kDataEnd));
  // The data-section CRC covers every byte before this record; data_crc_ has seen exactly those.
  PutLe<std::uint32_t>(out_, data_crc_.value());
  EndRecord(out_, data_end);
  const std::uint64_t summary_start = file_offset_ + out_.size();

  struct Group {
    Opcode opcode;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto begin_group = [&](Opcode opcode) { groups.push_back({opcode, file_offset_ + out_.size(), 0}); };
  auto end_group = [&]() { groups.back().length = file_offset_ + out_.size() - groups.back().start; };

  if (!schemas_.empty()) {
    begin_group(Opcode::kSchema);
    for (const SchemaInfo& schema : schemas_) AppendSchemaRecord(out_, schema);
    end_group();
  }
  if (!channels_.empty()) {
    begin_group(Opcode::kChannel);
    for (const ChannelInfo& channel : channels_) AppendChannelRecord(out_, channel);
    end_group();
  }
  begin_group(Opcode::kStatistics);
  {
    const std::size_t start = BeginRecord(out_, static_cast<std::uint8_t>(Opcode::kStatistics));
    PutLe<std::uint64_t>(out_, message_count_);
    PutLe<std::uint16_t>(out_, static_cast<std::uint16_t>(schemas_.size()));
    PutLe<std::uint32_t>(out_, static_cast<std::uint32_t>(channels_.size()));
    PutLe<std::uint32_t>(out_, 0);  // attachments
    PutLe<std::uint32_t>(out_, 0);  // metadata
    PutLe<std::uint32_t>(out_, static_cast<std::uint32_t>(chunk_indexes_.size()));
    PutLe<std::uint64_t>(out_, message_start_time_);
    PutLe<std::uint64_t>(out_, message_end_time_);
    PutLe<std::uint32_t>(out_, static_cast<std::uint32_t>(channels_.size() * 10));
    for (const ChannelInfo& channel : channels_) {
      PutLe<std::uint16_t>(out_, channel.id);
      PutLe<std::uint64_t>(out_, channel.message_count);
    }
    EndRecord(out_, start);
  }
  end_group();
  if (!chunk_indexes_.empty()) {
    begin_group(Opcode::kChunkIndex);
    for (const ChunkIndexInfo& index : chunk_indexes_) {
      const std::size_t start = BeginRecord(out_, static_cast<std::uint8_t>(Opcode::kChunkIndex));
      PutLe<std::uint64_t>(out_, index.start_time);
      PutLe<std::uint64_t>(out_, index.end_time);
      PutLe<std::uint64_t>(out_, index.chunk_offset);
      PutLe<std::uint64_t>(out_, index.chunk_length);
      PutLe<std::uint32_t>(out_, static_cast<std::uint32_t>(index.message_index_offsets.size() * 10));
      for (const auto& [channel, offset] : index.message_index_offsets) {
        PutLe<std::uint16_t>(out_, channel);
        PutLe<std::uint64_t>(out_, offset);
      }
      PutLe<std::uint64_t>(out_, index.message_index_length);
      PutString(out_, options_.compression == Compression::kNone ? std::string_view()
                                                                 : CompressionName(options_.compression));
      PutLe<std::uint64_t>(out_, index.compressed_size);
      PutLe<std::uint64_t>(out_, index.uncompressed_size);
      EndRecord(out_, start);
    }
    end_group();
  }
  const std::uint64_t summary_offset_start = file_offset_ + out_.size();
  for (const Group& group : groups) {
    const std::size_t start = BeginRecord(out_, static_cast<std::uint8_t>(Opcode::kSummaryOffset));
    PutLe<std::uint8_t>(out_, static_cast<std::uint8_t>(group.opcode));
    PutLe<std::uint64_t>(out_, group.start);
    PutLe<std::uint64_t>(out_, group.length);
    EndRecord(out_, start);
  }
  // The Footer's length is written up front (it is always 20), because the summary CRC covers it.
  PutLe<std::uint8_t>(out_, static_cast<std::uint8_t>(Opcode::kFooter));
  PutLe<std::uint64_t>(out_, kFooterRecordSize - kRecordPrefixSize);
  PutLe<std::uint64_t>(out_, summary_start);
  PutLe<std::uint64_t>(out_, summary_offset_start);
  // The summary CRC runs from summary_start through the footer's summary_offset_start field.
  const std::size_t summary_at = static_cast<std::size_t>(summary_start - file_offset_);
  const std::uint32_t summary_crc =
      ComputeCrc32(std::span<const std::uint8_t>(out_.data() + summary_at, out_.size() - summary_at));
  PutLe<std::uint32_t>(out_, summary_crc);
  PutBytes(out_, kMagic);
  WriteToFile(out_);
  const int fd = fd_;
  fd_ = -1;
  TB_THROW_UNLESS(::close(fd) == 0, "McapWriter::Close(): cannot close '", path_, "': ", std::strerror(errno));
}

}  // namespace tb::mcap
