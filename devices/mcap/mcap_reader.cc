#include "devices/mcap/mcap_reader.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

#include "devices/mcap/byte_io.h"
#include "devices/mcap/crc32.h"
#include "devices/mcap/mcap_format.h"
#include "retarget/core/error.h"
#include "retarget/core/read_file.h"

namespace tb::mcap {
namespace {

using internal::Cursor;

std::string Hex32(std::uint32_t value) {
  char text[16];
  std::snprintf(text, sizeof(text), "0x%08x", value);
  return text;
}

std::string RecordName(std::uint8_t opcode) {
  const std::string_view name = OpcodeName(opcode);
  if (name != "unknown") return std::string(name);
  char text[24];
  std::snprintf(text, sizeof(text), "opcode 0x%02x", static_cast<unsigned>(opcode));
  return text;
}

std::uint64_t ReadU64(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < 8; ++i) value |= static_cast<std::uint64_t>(bytes[at + i]) << (8 * i);
  return value;
}

bool ParseStringMap(Cursor& cursor, std::vector<std::pair<std::string, std::string>>& out) {
  std::span<const std::uint8_t> map;
  if (!cursor.GetPrefixed<std::uint32_t>(map)) return false;
  Cursor entries(map);
  while (entries.remaining() > 0) {
    std::string_view key;
    std::string_view value;
    if (!entries.GetString(key) || !entries.GetString(value)) return false;
    out.emplace_back(std::string(key), std::string(value));
  }
  return true;
}

}  // namespace

McapReader McapReader::Open(const std::string& path, McapReadOptions options) {
  return FromBytes(ReadRegularFileBytes(path, kMaxTraceFileBytes, "McapReader", "MCAP file"), path, options);
}

McapReader McapReader::FromBytes(std::vector<std::uint8_t> bytes, std::string name, McapReadOptions options) {
  McapReader reader;
  reader.bytes_ = std::move(bytes);
  reader.name_ = std::move(name);
  reader.Parse(options);
  return reader;
}

void McapReader::Fail(std::uint64_t offset, const std::string& problem) const {
  TB_THROW("McapReader: '", name_, "': corrupt at byte offset ", offset, ": ", problem);
}

const McapSchema* McapReader::FindSchema(std::uint16_t id) const {
  for (const McapSchema& schema : schemas_) {
    if (schema.id == id) return &schema;
  }
  return nullptr;
}

const McapChannel* McapReader::FindChannel(std::uint16_t id) const {
  for (const McapChannel& channel : channels_) {
    if (channel.id == id) return &channel;
  }
  return nullptr;
}

const McapChannel* McapReader::FindChannel(std::string_view topic) const {
  for (const McapChannel& channel : channels_) {
    if (channel.topic == topic) return &channel;
  }
  return nullptr;
}

void McapReader::AddSchema(std::uint64_t offset, McapSchema schema) {
  if (schema.id == 0) return;  // the spec: id 0 is not a schema, and readers ignore it
  if (const McapSchema* existing = FindSchema(schema.id)) {
    if (existing->name != schema.name || existing->encoding != schema.encoding || existing->data != schema.data) {
      Fail(offset, "Schema " + std::to_string(schema.id) + " redefined differently");
    }
    return;
  }
  schemas_.push_back(std::move(schema));
}

void McapReader::AddChannel(std::uint64_t offset, McapChannel channel) {
  if (const McapChannel* existing = FindChannel(channel.id)) {
    if (existing->topic != channel.topic || existing->schema_id != channel.schema_id ||
        existing->message_encoding != channel.message_encoding || existing->metadata != channel.metadata) {
      Fail(offset, "Channel " + std::to_string(channel.id) + " redefined differently");
    }
    return;
  }
  if (channel.schema_id != 0 && FindSchema(channel.schema_id) == nullptr) {
    Fail(offset, "Channel '" + channel.topic + "' refers to schema " + std::to_string(channel.schema_id) +
                     " before any Schema record defines it");
  }
  channels_.push_back(std::move(channel));
}

// Schema and Channel records stand both at the top level and inside chunks; `where` says which, for messages.
void McapReader::AddSchemaRecord(std::uint64_t offset, std::span<const std::uint8_t> content,
                                 const std::string& where) {
  Cursor record(content);
  McapSchema schema;
  std::string_view name;
  std::string_view encoding;
  std::span<const std::uint8_t> data;
  if (!record.Get(schema.id) || !record.GetString(name) || !record.GetString(encoding) ||
      !record.GetPrefixed<std::uint32_t>(data)) {
    Fail(offset, "malformed Schema record" + where);
  }
  schema.name = name;
  schema.encoding = encoding;
  schema.data.assign(data.begin(), data.end());
  AddSchema(offset, std::move(schema));
}

void McapReader::AddChannelRecord(std::uint64_t offset, std::span<const std::uint8_t> content,
                                  const std::string& where) {
  Cursor record(content);
  McapChannel channel;
  std::string_view topic;
  std::string_view encoding;
  if (!record.Get(channel.id) || !record.Get(channel.schema_id) || !record.GetString(topic) ||
      !record.GetString(encoding) || !ParseStringMap(record, channel.metadata)) {
    Fail(offset, "malformed Channel record" + where);
  }
  channel.topic = topic;
  channel.message_encoding = encoding;
  AddChannel(offset, std::move(channel));
}

void McapReader::AddMessage(std::uint64_t offset, std::span<const std::uint8_t> content) {
  Cursor cursor(content);
  McapMessage message;
  if (!cursor.Get(message.channel_id) || !cursor.Get(message.sequence) || !cursor.Get(message.log_time) ||
      !cursor.Get(message.publish_time)) {
    Fail(offset, "Message record too short (" + std::to_string(content.size()) + " bytes, at least 22 needed)");
  }
  if (FindChannel(message.channel_id) == nullptr) {
    Fail(offset, "Message on channel " + std::to_string(message.channel_id) + " without a prior Channel record");
  }
  message.data = cursor.Rest();
  messages_.push_back(message);
}

void McapReader::ParseChunk(std::uint64_t offset, std::span<const std::uint8_t> content) {
  Cursor cursor(content);
  std::uint64_t start_time = 0;
  std::uint64_t end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t stored_crc = 0;
  std::string_view compression;
  std::span<const std::uint8_t> payload;
  if (!cursor.Get(start_time) || !cursor.Get(end_time) || !cursor.Get(uncompressed_size) ||
      !cursor.Get(stored_crc) || !cursor.GetString(compression) || !cursor.GetPrefixed<std::uint64_t>(payload)) {
    Fail(offset, "malformed Chunk record");
  }
  const std::optional<Compression> codec = CompressionFromWire(compression);
  if (!codec) Fail(offset, "Chunk uses unsupported compression '" + std::string(compression) + "'");
  std::span<const std::uint8_t> records = payload;
  if (*codec != Compression::kNone) {
    std::vector<std::uint8_t> buffer;
    try {
      Decompress(*codec, payload, uncompressed_size, buffer);
    } catch (const tb::Error& e) {  // rethrown with the file and offset, never swallowed
      Fail(offset, std::string("cannot decompress Chunk: ") + e.what());
    }
    decompressed_.push_back(std::move(buffer));
    records = decompressed_.back();
  } else if (payload.size() != uncompressed_size) {
    Fail(offset, "uncompressed Chunk holds " + std::to_string(payload.size()) + " bytes but declares " +
                     std::to_string(uncompressed_size));
  }
  if (stored_crc != 0) {
    const std::uint32_t computed = ComputeCrc32(records);
    if (computed != stored_crc) {
      Fail(offset, "Chunk CRC mismatch (stored " + Hex32(stored_crc) + ", computed " + Hex32(computed) + ")");
    }
  }
  const std::size_t messages_before = messages_.size();
  std::size_t at = 0;
  while (at < records.size()) {
    const std::string where = " in the Chunk, at chunk offset " + std::to_string(at);
    if (records.size() - at < kRecordPrefixSize) Fail(offset, "truncated record" + where);
    const std::uint8_t opcode = records[at];
    std::uint64_t length = 0;
    for (std::size_t i = 0; i < 8; ++i) length |= static_cast<std::uint64_t>(records[at + 1 + i]) << (8 * i);
    if (length > records.size() - at - kRecordPrefixSize) {
      Fail(offset, RecordName(opcode) + " record runs past the end of its Chunk" + where);
    }
    const auto inner = records.subspan(at + kRecordPrefixSize, static_cast<std::size_t>(length));
    Cursor record(inner);
    switch (static_cast<Opcode>(opcode)) {
      case Opcode::kSchema:
        AddSchemaRecord(offset, inner, where);
        break;
      case Opcode::kChannel:
        AddChannelRecord(offset, inner, where);
        break;
      case Opcode::kMessage:
        AddMessage(offset, inner);
        break;
      default:
        if (opcode < 0x80) Fail(offset, RecordName(opcode) + " record not allowed inside a Chunk" + where);
        break;  // private records are skipped, as the spec asks
    }
    at += kRecordPrefixSize + static_cast<std::size_t>(length);
  }
  chunks_.push_back({offset, content.size() + kRecordPrefixSize, std::string(compression), payload.size(),
                     uncompressed_size, messages_.size() - messages_before});
}

// What Parse carries from record to record.
struct McapReader::ParseState {
  bool seen_header = false;
  bool in_summary = false;
  std::size_t summary_start = 0;
  std::size_t statistics_offset = 0;
  std::vector<std::uint64_t> chunk_index_offsets;
};

// A file whose last 37 bytes are a Footer and the magic is complete: anything running past its end is corruption.
// Without that trailer the file was cut short (e.g. a killed recording) and may be recovered.
bool McapReader::CheckMagicAndTrailer() const {
  const std::size_t size = bytes_.size();
  if (size < kMagic.size() || !std::equal(kMagic.begin(), kMagic.end(), bytes_.begin())) {
    Fail(0, size < kMagic.size() ? "file is " + std::to_string(size) + " bytes, shorter than the MCAP magic"
                                 : std::string("not an MCAP file (bad magic)"));
  }
  return size >= kMagic.size() * 2 + kFooterRecordSize &&
         std::equal(kMagic.begin(), kMagic.end(), bytes_.end() - kMagic.size()) &&
         bytes_[size - kMagic.size() - kFooterRecordSize] == static_cast<std::uint8_t>(Opcode::kFooter) &&
         ReadU64(bytes_, size - kMagic.size() - kFooterRecordSize + 1) == 20;
}

void McapReader::Truncated(std::size_t at, const std::string& what, const McapReadOptions& options) {
  recovery_note_ = "file ends at byte offset " + std::to_string(bytes_.size()) + " " + what + "; kept " +
                   std::to_string(messages_.size()) + " messages in " + std::to_string(chunks_.size()) +
                   " complete chunks";
  if (!options.allow_recovery) Fail(at, "truncated: " + recovery_note_);
  recovered_ = true;
}

void McapReader::Parse(const McapReadOptions& options) {
  const std::size_t size = bytes_.size();
  const bool has_trailer = CheckMagicAndTrailer();
  ParseState state;
  std::size_t offset = kMagic.size();
  while (true) {
    if (offset == size) return Truncated(offset, "without a Footer (no summary)", options);
    if (size - offset < kRecordPrefixSize) {
      return Truncated(offset, "inside a record prefix at byte offset " + std::to_string(offset), options);
    }
    const std::uint8_t opcode = bytes_[offset];
    const std::uint64_t length = ReadU64(bytes_, offset + 1);
    if (length > size - offset - kRecordPrefixSize) {
      if (has_trailer) {
        Fail(offset, RecordName(opcode) + " record of " + std::to_string(length) +
                         " bytes runs past the end of the file");
      }
      return Truncated(offset, "inside a " + RecordName(opcode) + " record that starts at byte offset " +
                                   std::to_string(offset), options);
    }
    const auto content = std::span<const std::uint8_t>(bytes_).subspan(offset + kRecordPrefixSize,
                                                                       static_cast<std::size_t>(length));
    const std::size_t end = offset + kRecordPrefixSize + static_cast<std::size_t>(length);
    const Opcode op = static_cast<Opcode>(opcode);
    if (!state.seen_header) {
      ParseHeader(offset, opcode, content);
      state.seen_header = true;
      offset = end;
      continue;
    }
    CheckSection(offset, opcode, state);
    switch (op) {
      case Opcode::kHeader:
        Fail(offset, "a second Header record");
      case Opcode::kFooter:
        return ParseFooter(offset, end, content, state, options);
      case Opcode::kSchema:
        AddSchemaRecord(offset, content, "");
        break;
      case Opcode::kChannel:
        AddChannelRecord(offset, content, "");
        break;
      case Opcode::kMessage:
        AddMessage(offset, content);
        break;
      case Opcode::kChunk:
        ParseChunk(offset, content);
        break;
      case Opcode::kMessageIndex: {
        Cursor cursor(content);
        std::uint16_t channel_id = 0;
        std::span<const std::uint8_t> entries;
        if (!cursor.Get(channel_id) || !cursor.GetPrefixed<std::uint32_t>(entries) || entries.size() % 16 != 0) {
          Fail(offset, "malformed MessageIndex record");
        }
        break;
      }
      case Opcode::kDataEnd:
        ParseDataEnd(offset, end, content, state);
        break;
      case Opcode::kStatistics:
        ParseStatistics(offset, content, state);
        break;
      case Opcode::kChunkIndex: {
        Cursor cursor(content);
        std::uint64_t start_time = 0;
        std::uint64_t end_time = 0;
        std::uint64_t chunk_offset = 0;
        if (!cursor.Get(start_time) || !cursor.Get(end_time) || !cursor.Get(chunk_offset)) {
          Fail(offset, "malformed ChunkIndex record");
        }
        state.chunk_index_offsets.push_back(chunk_offset);
        break;
      }
      case Opcode::kAttachment:
      case Opcode::kMetadata:
      case Opcode::kAttachmentIndex:
      case Opcode::kMetadataIndex:
      case Opcode::kSummaryOffset:
        break;  // teleopbench writes none of these and needs none to read joint states
      default:
        if (opcode == 0) Fail(offset, "invalid opcode 0x00");
        break;  // reserved and private opcodes are skipped, as the spec asks
    }
    offset = end;
  }
}

void McapReader::ParseHeader(std::size_t offset, std::uint8_t opcode, std::span<const std::uint8_t> content) {
  if (static_cast<Opcode>(opcode) != Opcode::kHeader) {
    Fail(offset, "expected a Header record, found " + RecordName(opcode));
  }
  Cursor cursor(content);
  std::string_view profile;
  std::string_view library;
  if (!cursor.GetString(profile) || !cursor.GetString(library)) Fail(offset, "malformed Header record");
  profile_ = profile;
  library_ = library;
}

// Data records belong before DataEnd, summary records after it.
void McapReader::CheckSection(std::size_t offset, std::uint8_t opcode, const ParseState& state) {
  const Opcode op = static_cast<Opcode>(opcode);
  const bool summary_record = op == Opcode::kStatistics || op == Opcode::kChunkIndex ||
                              op == Opcode::kAttachmentIndex || op == Opcode::kMetadataIndex ||
                              op == Opcode::kSummaryOffset;
  const bool data_record = op == Opcode::kMessage || op == Opcode::kChunk || op == Opcode::kMessageIndex ||
                           op == Opcode::kAttachment || op == Opcode::kMetadata;
  if (summary_record && !state.in_summary) Fail(offset, RecordName(opcode) + " record before DataEnd");
  if (data_record && state.in_summary) Fail(offset, RecordName(opcode) + " record in the summary section");
  if (state.in_summary && op != Opcode::kFooter) has_summary_ = true;
}

void McapReader::ParseDataEnd(std::size_t offset, std::size_t end, std::span<const std::uint8_t> content,
                              ParseState& state) {
  Cursor cursor(content);
  std::uint32_t crc = 0;
  if (!cursor.Get(crc)) Fail(offset, "malformed DataEnd record");
  if (crc != 0) {
    const std::uint32_t computed = ComputeCrc32(std::span<const std::uint8_t>(bytes_).first(offset));
    if (computed != crc) {
      Fail(offset, "data section CRC mismatch (stored " + Hex32(crc) + ", computed " + Hex32(computed) + ")");
    }
  }
  state.in_summary = true;
  state.summary_start = end;
}

void McapReader::ParseStatistics(std::size_t offset, std::span<const std::uint8_t> content, ParseState& state) {
  if (statistics_) Fail(offset, "a second Statistics record");
  Cursor cursor(content);
  McapStatistics stats;
  std::span<const std::uint8_t> counts;
  if (!cursor.Get(stats.message_count) || !cursor.Get(stats.schema_count) || !cursor.Get(stats.channel_count) ||
      !cursor.Get(stats.attachment_count) || !cursor.Get(stats.metadata_count) || !cursor.Get(stats.chunk_count) ||
      !cursor.Get(stats.message_start_time) || !cursor.Get(stats.message_end_time) ||
      !cursor.GetPrefixed<std::uint32_t>(counts) || counts.size() % 10 != 0) {
    Fail(offset, "malformed Statistics record");
  }
  Cursor entries(counts);
  while (entries.remaining() > 0) {
    std::uint16_t channel = 0;
    std::uint64_t count = 0;
    entries.Get(channel);
    entries.Get(count);
    stats.channel_message_counts.emplace_back(channel, count);
  }
  statistics_ = std::move(stats);
  state.statistics_offset = offset;
}

// The Footer ends the file: its summary CRC, the trailing magic, and the summary's counts against what was read.
void McapReader::ParseFooter(std::size_t offset, std::size_t end, std::span<const std::uint8_t> content,
                             const ParseState& state, const McapReadOptions& options) {
  const std::size_t size = bytes_.size();
  Cursor cursor(content);
  std::uint64_t footer_summary_start = 0;
  std::uint64_t summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
  if (!cursor.Get(footer_summary_start) || !cursor.Get(summary_offset_start) || !cursor.Get(summary_crc)) {
    Fail(offset, "malformed Footer record");
  }
  if (footer_summary_start != 0 && (!state.in_summary || footer_summary_start != state.summary_start)) {
    Fail(offset, "Footer summary_start " + std::to_string(footer_summary_start) +
                     " does not point just after DataEnd");
  }
  if (footer_summary_start != 0 && summary_crc != 0) {
    const std::uint32_t computed = ComputeCrc32(std::span<const std::uint8_t>(bytes_).subspan(
        state.summary_start, offset + kRecordPrefixSize + 16 - state.summary_start));
    if (computed != summary_crc) {
      Fail(state.summary_start, "summary CRC mismatch (stored " + Hex32(summary_crc) + ", computed " +
                                    Hex32(computed) + ")");
    }
  }
  if (size - end < kMagic.size()) return Truncated(end, "before the trailing magic", options);
  if (!std::equal(kMagic.begin(), kMagic.end(), bytes_.begin() + static_cast<std::ptrdiff_t>(end))) {
    Fail(end, "bad trailing magic");
  }
  if (end + kMagic.size() != size) {
    Fail(end + kMagic.size(), std::to_string(size - end - kMagic.size()) + " bytes after the Footer and trailing magic");
  }
  if (statistics_) {
    if (statistics_->message_count != messages_.size()) {
      Fail(state.statistics_offset, "Statistics count " + std::to_string(statistics_->message_count) +
                                        " messages, the file holds " + std::to_string(messages_.size()));
    }
    if (statistics_->chunk_count != chunks_.size()) {
      Fail(state.statistics_offset, "Statistics count " + std::to_string(statistics_->chunk_count) +
                                        " chunks, the file holds " + std::to_string(chunks_.size()));
    }
  }
  for (const std::uint64_t chunk_offset : state.chunk_index_offsets) {
    const bool found = std::any_of(chunks_.begin(), chunks_.end(),
                                   [&](const McapChunkInfo& chunk) { return chunk.offset == chunk_offset; });
    if (!found) {
      Fail(state.summary_start, "a ChunkIndex points at byte offset " + std::to_string(chunk_offset) +
                                    ", where there is no Chunk");
    }
  }
}

}  // namespace tb::mcap
