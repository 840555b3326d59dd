// One lifecycle policy for every leader device: LeaderDevice checks each transition and counts each read, so the
// same sequence behaves the same on the synthetic leader, a trace replay and the real SO-101 driver on the emulated
// bus.

#include <functional>
#include <memory>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/feetech/emulated_leader.h"
#include "devices/leader_device.h"
#include "devices/profile_leader.h"
#include "devices/replay/trace_replay.h"
#include "retarget/core/error.h"
#include "tests/devices/emulator_fixture.h"

namespace tb::devices {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

struct DeviceKind {
  std::string name;
  std::function<std::unique_ptr<LeaderDevice>()> make;
};

devices::JointTrace TwoSampleTrace() {
  JointTrace trace;
  for (int k = 0; k < 2; ++k) {
    JointStateFrame frame;
    frame.device_id = "so101_leader";
    frame.sample_time_ns = k * 10'000'000LL;
    frame.arrival_time_ns = frame.sample_time_ns;
    frame.joints.push_back(JointSample{.name = "shoulder_pan", .position = 0.1 * k, .valid = true});
    trace.frames.push_back(frame);
  }
  return trace;
}

const DeviceKind kDevices[] = {
    {"profile", [] { return std::make_unique<ProfileLeader>(ProfileLeaderConfig{}); }},
    {"replay", [] { return std::make_unique<TraceReplay>(TwoSampleTrace()); }},
    {"emulated_so101", [] { return std::make_unique<feetech::EmulatedSo101Leader>(feetech::EmulatedSo101LeaderConfig{}); }},
};

class LeaderLifecycleTest : public ::testing::TestWithParam<DeviceKind> {};

TEST_P(LeaderLifecycleTest, TransitionsAreCheckedOnceForEveryDevice) {
  std::unique_ptr<LeaderDevice> device = GetParam().make();
  JointStateFrame frame;
  EXPECT_EQ(device->state(), LifecycleState::kUnconfigured);

  // Out of order: refused with the device and both states named, the state unchanged.
  EXPECT_THAT([&] { device->Activate(); },
              ThrowsMessage<tb::Error>(HasSubstr("': Activate() in state unconfigured; expected inactive")));
  EXPECT_THAT([&] { device->Deactivate(); },
              ThrowsMessage<tb::Error>(HasSubstr("Deactivate() in state unconfigured; expected active")));
  EXPECT_EQ(device->state(), LifecycleState::kUnconfigured);
  // Reading a device that is not active answers "no data", touches nothing, and is counted.
  EXPECT_EQ(device->Read(0, frame), ReadStatus::kNoData);
  EXPECT_EQ(device->counters().inactive_reads, 1);
  EXPECT_EQ(device->counters().reads, 0);

  device->Open();
  EXPECT_EQ(device->state(), LifecycleState::kInactive);
  EXPECT_THAT([&] { device->Open(); }, ThrowsMessage<tb::Error>(HasSubstr("Open() in state inactive")));
  device->Activate();
  EXPECT_EQ(device->state(), LifecycleState::kActive);
  const ReadStatus status = device->Read(feetech::testing::MonotonicNs(), frame);
  EXPECT_TRUE(status == ReadStatus::kOk || status == ReadStatus::kPartial) << ReadStatusName(status);
  EXPECT_EQ(device->counters().reads, 1);
  EXPECT_EQ(device->counters().ok_reads + device->counters().partial_reads, 1);

  // Close from active deactivates first; a second Close is a no-op; the device opens again.
  device->Close();
  EXPECT_EQ(device->state(), LifecycleState::kUnconfigured);
  device->Close();
  device->Open();
  device->Activate();
  device->Deactivate();
  EXPECT_EQ(device->state(), LifecycleState::kInactive);

  device->Finalize();
  EXPECT_EQ(device->state(), LifecycleState::kFinalized);
  EXPECT_THAT([&] { device->Open(); }, ThrowsMessage<tb::Error>(HasSubstr("Open() in state finalized")));
  EXPECT_THAT([&] { device->Close(); }, ThrowsMessage<tb::Error>(HasSubstr("Close() after Finalize()")));
  device->Finalize();  // idempotent
}

INSTANTIATE_TEST_SUITE_P(Devices, LeaderLifecycleTest, ::testing::ValuesIn(kDevices),
                         [](const ::testing::TestParamInfo<DeviceKind>& param) { return param.param.name; });

}  // namespace
}  // namespace tb::devices
