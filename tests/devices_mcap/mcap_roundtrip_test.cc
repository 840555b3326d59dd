// MCAP writer -> reader: bit-identical round trips (uncompressed, zstd, lz4), CRC corruption detected with its
// byte offset, truncated and SIGKILLed files recovered up to their last complete chunk.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/mcap/crc32.h"
#include "devices/mcap/mcap_format.h"
#include "devices/mcap/mcap_reader.h"
#include "devices/mcap/mcap_writer.h"
#include "retarget/core/error.h"
#include "tests/devices_mcap/mcap_test_util.h"

namespace tb::mcap {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using tb::testing::ReadBytes;
using tb::testing::ScratchPath;
using tb::testing::WriteBytes;

struct Sent {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time;
  std::vector<std::uint8_t> data;
};

// Writes `count` random messages on two channels; returns what was sent.
std::vector<Sent> WriteRandomFile(const std::string& path, Compression compression, int count,
                                  std::size_t chunk_size = 4096) {
  std::mt19937 random{42};
  McapWriterOptions options;
  options.compression = compression;
  options.chunk_size = chunk_size;
  McapWriter writer(path, options);
  const std::vector<std::uint8_t> schema_data = {1, 2, 3, 4};
  const std::uint16_t schema = writer.AddSchema("test.Schema", "flatbuffer", schema_data);
  const std::uint16_t a = writer.AddChannel(schema, "a/joint_state", "flatbuffer");
  const std::uint16_t b = writer.AddChannel(schema, "b/other", "flatbuffer", {{"key", "value"}});
  std::vector<Sent> sent;
  for (int i = 0; i < count; ++i) {
    Sent message{i % 3 == 0 ? b : a, static_cast<std::uint32_t>(i), 1'000'000'000ull + 11'111'111ull * i, {}};
    message.data.resize(random() % 300);
    // Compressible but not constant: a small alphabet.
    for (auto& byte : message.data) byte = static_cast<std::uint8_t>(random() % 7);
    writer.WriteMessage(message.channel, message.sequence, message.log_time, message.log_time, message.data);
    sent.push_back(std::move(message));
  }
  writer.Close();
  return sent;
}

TEST(Crc32Test, KnownValue) {
  const std::string text = "123456789";
  EXPECT_EQ(ComputeCrc32({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}), 0xCBF43926u);
  Crc32 crc;
  crc.Update(text.data(), 4);
  crc.Update(text.data() + 4, 5);
  EXPECT_EQ(crc.value(), 0xCBF43926u);
}

class RoundTripTest : public ::testing::TestWithParam<Compression> {};

TEST_P(RoundTripTest, BitIdentical) {
  if (!CompressionAvailable(GetParam())) GTEST_SKIP() << "codec not built in";
  const std::string path = ScratchPath("round_trip.mcap");
  const std::vector<Sent> sent = WriteRandomFile(path, GetParam(), 500);
  const McapReader reader = McapReader::Open(path, {.allow_recovery = false});
  EXPECT_FALSE(reader.recovered());
  EXPECT_TRUE(reader.has_summary());
  EXPECT_EQ(reader.profile(), "teleop");
  ASSERT_EQ(reader.schemas().size(), 1u);
  EXPECT_EQ(reader.schemas()[0].name, "test.Schema");
  ASSERT_EQ(reader.channels().size(), 2u);
  EXPECT_EQ(reader.channels()[1].metadata.at(0).second, "value");
  EXPECT_GT(reader.chunks().size(), 5u);
  for (const auto& chunk : reader.chunks()) {
    EXPECT_EQ(chunk.compression, GetParam() == Compression::kNone ? "" : std::string(CompressionName(GetParam())));
  }
  ASSERT_TRUE(reader.statistics().has_value());
  EXPECT_EQ(reader.statistics()->message_count, sent.size());
  ASSERT_EQ(reader.messages().size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    const McapMessage& got = reader.messages()[i];
    EXPECT_EQ(got.channel_id, sent[i].channel);
    EXPECT_EQ(got.sequence, sent[i].sequence);
    EXPECT_EQ(got.log_time, sent[i].log_time);
    EXPECT_EQ(got.publish_time, sent[i].log_time);
    ASSERT_TRUE(std::equal(got.data.begin(), got.data.end(), sent[i].data.begin(), sent[i].data.end())) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Compressions, RoundTripTest,
                         ::testing::Values(Compression::kNone, Compression::kZstd, Compression::kLz4),
                         [](const auto& param_info) { return std::string(CompressionName(param_info.param)); });

TEST(McapReaderTest, EmptyFileIsValid) {
  const std::string path = ScratchPath("empty.mcap");
  McapWriter(path).Close();
  const McapReader reader = McapReader::Open(path, {.allow_recovery = false});
  EXPECT_TRUE(reader.messages().empty());
  EXPECT_EQ(reader.statistics()->message_count, 0u);
}

TEST(McapReaderTest, ChunkCrcCorruptionReportsByteOffset) {
  const std::string path = ScratchPath("corrupt.mcap");
  WriteRandomFile(path, Compression::kNone, 200);
  const McapReader good = McapReader::Open(path);
  const McapChunkInfo chunk = good.chunks().at(2);
  std::vector<std::uint8_t> bytes = ReadBytes(path);
  bytes[chunk.offset + chunk.length - 5] ^= 0x40;  // inside the chunk's records: only the CRC can notice
  WriteBytes(path, bytes);
  EXPECT_THAT([&] { McapReader::Open(path); },
              ThrowsMessage<tb::Error>(HasSubstr("corrupt at byte offset " + std::to_string(chunk.offset) +
                                                 ": Chunk CRC mismatch")));
}

TEST(McapReaderTest, CompressedChunkCorruptionIsReported) {
  if (!CompressionAvailable(Compression::kZstd)) GTEST_SKIP() << "zstd not built in";
  const std::string path = ScratchPath("corrupt_zstd.mcap");
  WriteRandomFile(path, Compression::kZstd, 200);
  const McapChunkInfo chunk = McapReader::Open(path).chunks().at(1);
  std::vector<std::uint8_t> bytes = ReadBytes(path);
  bytes[chunk.offset + chunk.length - 20] ^= 0xFF;
  WriteBytes(path, bytes);
  EXPECT_THAT([&] { McapReader::Open(path); },
              ThrowsMessage<tb::Error>(HasSubstr("corrupt at byte offset " + std::to_string(chunk.offset))));
}

TEST(McapReaderTest, SummaryCorruptionIsDetected) {
  const std::string path = ScratchPath("corrupt_summary.mcap");
  WriteRandomFile(path, Compression::kNone, 50);
  std::vector<std::uint8_t> bytes = ReadBytes(path);
  bytes[bytes.size() - 45] ^= 0x01;  // inside the last SummaryOffset's group_length
  WriteBytes(path, bytes);
  EXPECT_THAT([&] { McapReader::Open(path); }, ThrowsMessage<tb::Error>(HasSubstr("summary CRC mismatch")));
}

TEST(McapReaderTest, BadMagicAndTrailingBytes) {
  const std::string path = ScratchPath("magic.mcap");
  WriteRandomFile(path, Compression::kNone, 10);
  std::vector<std::uint8_t> bytes = ReadBytes(path);
  bytes.push_back(0);
  EXPECT_THAT([&] { McapReader::FromBytes(bytes, "x.mcap"); },
              ThrowsMessage<tb::Error>(HasSubstr("1 bytes after the Footer and trailing magic")));
  bytes.pop_back();
  bytes[5] = '1';
  EXPECT_THAT([&] { McapReader::FromBytes(bytes, "x.mcap"); },
              ThrowsMessage<tb::Error>(HasSubstr("'x.mcap': corrupt at byte offset 0: not an MCAP file")));
  EXPECT_THAT([&] { McapReader::Open(ScratchPath("missing.mcap")); },
              ThrowsMessage<tb::Error>(HasSubstr("cannot read MCAP file '" + ScratchPath("missing.mcap") +
                                                 "': no such file")));
  EXPECT_THAT([&] { McapReader::Open("/dev/zero"); },  // it would never end
              ThrowsMessage<tb::Error>(HasSubstr("'/dev/zero': not a regular file")));
}

TEST(McapReaderTest, TruncatedAfterAChunkIsRecovered) {
  const std::string path = ScratchPath("truncated.mcap");
  WriteRandomFile(path, Compression::kNone, 300);
  const McapReader full = McapReader::Open(path);
  ASSERT_GT(full.chunks().size(), 4u);
  const McapChunkInfo cut = full.chunks()[3];
  std::uint64_t expected = 0;
  for (std::size_t i = 0; i < 3; ++i) expected += full.chunks()[i].message_count;
  std::vector<std::uint8_t> bytes = ReadBytes(path);
  bytes.resize(cut.offset + cut.length / 2);  // the writer died inside the fourth chunk
  const McapReader recovered = McapReader::FromBytes(bytes, "cut.mcap");
  EXPECT_TRUE(recovered.recovered());
  EXPECT_FALSE(recovered.has_summary());
  EXPECT_EQ(recovered.messages().size(), expected);
  EXPECT_EQ(recovered.chunks().size(), 3u);
  EXPECT_THAT(recovered.recovery_note(), HasSubstr("inside a Chunk record that starts at byte offset " +
                                                   std::to_string(cut.offset)));
  EXPECT_THAT([&] { McapReader::FromBytes(bytes, "cut.mcap", {.allow_recovery = false}); },
              ThrowsMessage<tb::Error>(HasSubstr("truncated: file ends at byte offset")));
}

TEST(McapReaderTest, SigkilledWriterIsReadableUpToItsLastChunk) {
  const std::string path = ScratchPath("killed.mcap");
  constexpr int kChunks = 4;
  constexpr int kPerChunk = 25;
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The recording process: flushes kChunks chunks, reports each, then keeps a half-filled chunk in memory.
    ::close(ready[0]);
    McapWriter writer(path);
    const std::uint16_t schema = writer.AddSchema("s", "flatbuffer", {});
    const std::uint16_t channel = writer.AddChannel(schema, "leader/joint_state", "flatbuffer");
    const std::vector<std::uint8_t> payload(100, 7);
    std::uint32_t sequence = 0;
    for (int c = 0; c < kChunks; ++c) {
      for (int m = 0; m < kPerChunk; ++m, ++sequence) writer.WriteMessage(channel, sequence, sequence, sequence, payload);
      writer.FlushChunk();
      const char byte = 'c';
      if (::write(ready[1], &byte, 1) != 1) ::_exit(2);
    }
    for (int m = 0; m < 10; ++m, ++sequence) writer.WriteMessage(channel, sequence, sequence, sequence, payload);
    while (true) ::pause();
  }
  ::close(ready[1]);
  char byte = 0;
  for (int c = 0; c < kChunks; ++c) ASSERT_EQ(::read(ready[0], &byte, 1), 1);
  ::close(ready[0]);
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_EQ(WTERMSIG(status), SIGKILL);

  const McapReader reader = McapReader::Open(path);
  EXPECT_TRUE(reader.recovered());
  EXPECT_THAT(reader.recovery_note(), HasSubstr("without a Footer"));
  EXPECT_EQ(reader.chunks().size(), static_cast<std::size_t>(kChunks));
  ASSERT_EQ(reader.messages().size(), static_cast<std::size_t>(kChunks * kPerChunk));
  EXPECT_EQ(reader.messages().back().sequence, static_cast<std::uint32_t>(kChunks * kPerChunk - 1));
}

TEST(McapWriterTest, ErrorsNameTheProblem) {
  // The file's folders are made when missing; a folder that cannot be made (below a regular file) is named, and so
  // is a file that cannot be created (the path is a folder).
  const std::string nested = ScratchPath("new/deeper/x.mcap");
  McapWriter(nested).Close();
  EXPECT_TRUE(std::filesystem::is_regular_file(nested));
  const std::string regular_file = ScratchPath("regular_file");
  WriteBytes(regular_file, {1});
  EXPECT_THAT([&] { McapWriter writer(regular_file + "/x.mcap"); },
              ThrowsMessage<tb::Error>(HasSubstr("cannot create the folder '" + regular_file + "' for '" +
                                                 regular_file + "/x.mcap'")));
  const std::string folder = ScratchPath("new");
  EXPECT_THAT([&] { McapWriter writer(folder); }, ThrowsMessage<tb::Error>(HasSubstr("cannot create '" + folder + "'")));
  McapWriter writer(ScratchPath("errors.mcap"));
  EXPECT_THAT([&] { writer.WriteMessage(3, 0, 0, 0, {}); },
              ThrowsMessage<tb::Error>(HasSubstr("unknown channel id 3")));
  EXPECT_THAT([&] { writer.AddChannel(5, "t", "flatbuffer"); },
              ThrowsMessage<tb::Error>(HasSubstr("unknown schema id 5")));
  EXPECT_THAT([&] { ParseCompression("brotli"); },
              ThrowsMessage<tb::Error>(HasSubstr("valid: [none, zstd, lz4]")));
}

}  // namespace
}  // namespace tb::mcap
