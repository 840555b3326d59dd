// `teleopbench inspect` and `convert` (the functions behind the subcommands).

#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/mcap/mcap_reader.h"
#include "retarget/core/error.h"
#include "sim/cli/recording_commands.h"
#include "tests/devices_mcap/mcap_test_util.h"

namespace tb::cli {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using tb::testing::ScratchPath;

std::string Recording(const std::string& name) { return std::string(TB_SOURCE_DIR) + "/recordings/" + name; }

TEST(InspectTest, PrintsChannelsSchemasCountsDurationAndRate) {
  const std::string path = ScratchPath("startled.mcap");
  RunConvert({.in = Recording("so101_bipu_startled.csv"), .out = path});
  ::testing::internal::CaptureStdout();
  RunInspect(path);
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_THAT(out, HasSubstr("profile 'teleop'"));
  EXPECT_THAT(out, HasSubstr("status:   complete, indexed"));
  EXPECT_THAT(out, HasSubstr("[1] core.JointStateOutputRecord (flatbuffer, "));
  EXPECT_THAT(out, HasSubstr("[1] leader/joint_state  (flatbuffer, schema 1)  566 messages  10.826 s  52.2 Hz"));
  EXPECT_THAT(out, HasSubstr("[2] leader/joint_state_tracked"));
  EXPECT_THAT(out, HasSubstr("      metadata: position_unit=rad\n"));
  EXPECT_THAT(out, HasSubstr("messages: 1132, duration 10.826 s"));
}

TEST(InspectTest, ReportsRecoveryAndCorruptionWithByteOffset) {
  const std::string path = ScratchPath("a.mcap");
  RunConvert({.in = Recording("so101_cute_tapochek_ahe.csv"), .out = path});
  std::vector<std::uint8_t> bytes = tb::testing::ReadBytes(path);
  const mcap::McapReader reader = mcap::McapReader::Open(path);
  const auto chunk = reader.chunks().at(1);

  std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(chunk.offset + 100));
  const std::string cut_path = ScratchPath("cut.mcap");
  tb::testing::WriteBytes(cut_path, cut);
  ::testing::internal::CaptureStdout();
  RunInspect(cut_path);
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_THAT(out, HasSubstr("RECOVERED (incomplete file): file ends at byte offset " +
                             std::to_string(chunk.offset + 100) + " inside a Chunk record"));

  bytes[chunk.offset + 200] ^= 0x10;
  const std::string bad_path = ScratchPath("bad.mcap");
  tb::testing::WriteBytes(bad_path, bytes);
  EXPECT_THAT([&] { RunInspect(bad_path); },
              ThrowsMessage<tb::Error>(HasSubstr("corrupt at byte offset " + std::to_string(chunk.offset))));
}

TEST(ConvertTest, McapToCsvAndErrors) {
  const std::string mcap_path = ScratchPath("ahe.mcap");
  RunConvert({.in = Recording("so101_cute_tapochek_ahe.csv"), .out = mcap_path,
              .compression = mcap::CompressionAvailable(mcap::Compression::kLz4) ? mcap::Compression::kLz4
                                                                                 : mcap::Compression::kNone});
  const std::string csv_path = ScratchPath("ahe.csv");
  RunConvert({.in = mcap_path, .out = csv_path});
  EXPECT_EQ(tb::testing::ReadText(csv_path).substr(0, 60),
            tb::testing::ReadText(Recording("so101_cute_tapochek_ahe.csv")).substr(0, 60));
  // A file that is neither .csv nor .mcap is refused, not guessed at; so is a conversion to the same format.
  EXPECT_THAT([&] { RunConvert({.in = "a.txt", .out = "b.mcap"}); },
              ThrowsMessage<tb::Error>(HasSubstr("convert: IN 'a.txt': not a stream; expected")));
  EXPECT_THAT([&] { RunConvert({.in = "a.csv", .out = "b.csv"}); },
              ThrowsMessage<tb::Error>(HasSubstr("supported: CSV -> MCAP and MCAP -> CSV")));
  // A failed conversion leaves no output behind.
  const std::string never = ScratchPath("never.mcap");
  EXPECT_THAT([&] { RunConvert({.in = ScratchPath("missing.csv"), .out = never}); },
              ThrowsMessage<tb::Error>(HasSubstr("missing.csv': no such file")));
  EXPECT_FALSE(std::filesystem::exists(never));
}

TEST(RecordTest, SyntheticWithSimClock) {
  const std::string path = ScratchPath("synthetic.mcap");
  RunRecord({.device = "synthetic", .out = path, .duration_s = 2.0, .sim_clock = true});
  const mcap::McapReader reader = mcap::McapReader::Open(path, {.allow_recovery = false});
  EXPECT_EQ(reader.messages().size(), 2u * 181u);  // frames 0..180 inclusive at 90 Hz
  EXPECT_THAT([&] { RunRecord({.device = "bogus", .out = path}); },
              ThrowsMessage<tb::Error>(HasSubstr("record: --device 'bogus': not a stream; expected synthetic[")));
}

}  // namespace
}  // namespace tb::cli
