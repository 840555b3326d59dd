// One joint unit, radians, on every trace path: the CSV header's units, the MCAP channels' position_unit metadata,
// and which joint-state topic a replay reads when a file has both (upstream's replay: `_tracked`).

#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/mcap/joint_state_codec.h"
#include "devices/mcap/mcap_reader.h"
#include "devices/mcap/mcap_writer.h"
#include "devices/replay/csv_trace.h"
#include "devices/replay/joint_trace.h"
#include "retarget/core/error.h"
#include "tests/devices_mcap/mcap_test_util.h"

namespace tb::devices {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using tb::testing::ReadText;
using tb::testing::ScratchPath;

constexpr double kExact = 0.0;
constexpr double kFloatTol = 1e-6;  // positions travel as float32 in the FlatBuffer

JointStateFrame Frame(std::int64_t t_ns, double gripper) {
  JointStateFrame frame;
  frame.device_id = "so101_leader";
  frame.sample_time_ns = frame.arrival_time_ns = t_ns;
  frame.joints = {{.name = "wrist_roll", .position = 0.25}, {.name = "gripper", .position = gripper}};
  return frame;
}

void WriteText(const std::string& path, const std::string& text) {
  tb::testing::WriteBytes(path, std::vector<std::uint8_t>(text.begin(), text.end()));
}

TEST(JointUnitsTest, CsvHeaderSaysRadiansAndDegreesAreConverted) {
  const std::string path = ScratchPath("units.csv");
  WriteText(path, "t_s,wrist_roll [deg],gripper[rad],elbow_flex\n0.0,90,1.25,-0.5\n");
  const JointTrace trace = LoadCsvTrace(path);
  ASSERT_EQ(trace.frames.size(), 1u);
  const JointStateFrame& frame = trace.frames[0];
  EXPECT_EQ(frame.joints[0].name, "wrist_roll");
  EXPECT_NEAR(frame.joints[0].position, std::numbers::pi / 2, 1e-15);
  EXPECT_EQ(frame.joints[1].name, "gripper");
  EXPECT_NEAR(frame.joints[1].position, 1.25, kExact);
  EXPECT_EQ(frame.joints[2].name, "elbow_flex");  // no unit: radians
  EXPECT_NEAR(frame.joints[2].position, -0.5, kExact);

  // Written back, every column says radians.
  const std::string out = ScratchPath("out.csv");
  SaveCsvTrace(trace, out);
  EXPECT_EQ(ReadText(out), "t_s,wrist_roll[rad],gripper[rad],elbow_flex[rad]\n0.000000,1.570796,1.250000,-0.500000\n");
}

TEST(JointUnitsTest, CsvHeaderUnitErrorsNameTheColumn) {
  const std::string path = ScratchPath("bad_units.csv");
  WriteText(path, "t_s,shoulder_pan[rad],gripper[percent]\n0.0,0,50\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("'" + path + "' line 1: column 3 'gripper[percent]'"),
                                             HasSubstr("unknown unit 'percent'; expected rad or deg"))));
  WriteText(path, "t_s,gripper[rad\n0.0,1\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); },
              ThrowsMessage<tb::Error>(HasSubstr("column 2 'gripper[rad': a unit is written in brackets at the end")));
  WriteText(path, "t_s,[rad]\n0.0,1\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); }, ThrowsMessage<tb::Error>(HasSubstr("line 1: column 2 has no name")));
  WriteText(path, "t_s,gripper[rad],gripper\n0.0,1,2\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); }, ThrowsMessage<tb::Error>(HasSubstr("joint 'gripper' appears twice")));
}

TEST(JointUnitsTest, McapChannelsSayRadiansAndAnotherUnitIsRefused) {
  const std::string path = ScratchPath("rad.mcap");
  SaveMcapTrace(JointTrace{.frames = {Frame(1000, 1.4)}}, path);
  const mcap::McapReader reader = mcap::McapReader::Open(path, {.allow_recovery = false});
  ASSERT_EQ(reader.channels().size(), 2u);
  for (const mcap::McapChannel& channel : reader.channels()) {
    const std::vector<std::pair<std::string, std::string>> expected = {{"position_unit", "rad"}};
    EXPECT_EQ(channel.metadata, expected) << channel.topic;
  }
  EXPECT_NEAR(LoadMcapTrace(path).frames[0].Find("gripper")->position, 1.4, kFloatTol);

  const std::string percent = ScratchPath("percent.mcap");
  {
    mcap::McapWriter writer(percent);
    const std::uint16_t schema =
        writer.AddSchema(mcap::kJointStateSchemaName, mcap::kFlatbufferEncoding, mcap::JointStateBinarySchema());
    const std::uint16_t channel = writer.AddChannel(schema, "leader/joint_state_tracked", mcap::kFlatbufferEncoding,
                                                    {{"position_unit", "percent"}});
    mcap::JointStateEncoder encoder;
    writer.WriteMessage(channel, 0, 1000, 1000, encoder.Encode(Frame(1000, 50.0)));
    writer.Close();
  }
  EXPECT_THAT([&] { LoadMcapTrace(percent); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("'" + percent + "' topic 'leader/joint_state_tracked'"),
                                             HasSubstr("positions are in 'percent'; expected 'rad'"))));
}

// Isaac Teleop writes every drained sample to `<source>/joint_state` and one per session step to
// `<source>/joint_state_tracked`, and its replay reads only the latter: so does LoadMcapTrace when both are there.
TEST(JointUnitsTest, AFileWithBothTopicsReplaysTheTrackedOne) {
  const std::string path = ScratchPath("both.mcap");
  {
    mcap::McapWriter writer(path);
    const std::uint16_t schema =
        writer.AddSchema(mcap::kJointStateSchemaName, mcap::kFlatbufferEncoding, mcap::JointStateBinarySchema());
    const std::uint16_t all = writer.AddChannel(schema, "leader/joint_state", mcap::kFlatbufferEncoding);
    const std::uint16_t tracked = writer.AddChannel(schema, "leader/joint_state_tracked", mcap::kFlatbufferEncoding);
    mcap::JointStateEncoder encoder;
    std::uint32_t sequence = 0;
    for (int step = 0; step < 3; ++step) {
      for (int sample = 0; sample < 4; ++sample) {  // four device samples per session step
        const std::int64_t t_ns = 1'000'000 * (4 * step + sample + 1);
        writer.WriteMessage(all, sequence++, t_ns, t_ns, encoder.Encode(Frame(t_ns, 0.1 * sample)));
      }
      const std::int64_t step_ns = 1'000'000 * (4 * step + 4);
      writer.WriteMessage(tracked, sequence++, step_ns, step_ns, encoder.Encode(Frame(step_ns, 0.3)));
    }
    writer.Close();
  }
  const JointTrace replayed = LoadMcapTrace(path);
  ASSERT_EQ(replayed.frames.size(), 3u);
  EXPECT_EQ(replayed.frames[2].sample_time_ns, 12'000'000);
  EXPECT_EQ(LoadMcapTrace(path, {.topic = "leader/joint_state"}).frames.size(), 12u);  // still reachable by name
}

}  // namespace
}  // namespace tb::devices
