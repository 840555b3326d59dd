// The calibration flow against the emulator (scripted: no prompts, a timed sweep), the JSON round trip, and a
// leader reading with the calibration it produced.

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/feetech/bus.h"
#include "devices/feetech/calibration.h"
#include "devices/feetech/emulated_bus.h"
#include "devices/feetech/so101_leader.h"
#include "retarget/core/error.h"
#include "tests/devices/emulator_fixture.h"

namespace tb::feetech {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using testing::MonotonicNs;
using testing::ScratchDir;
using testing::StartEmulator;

constexpr double kTickRad = 2.0 * std::numbers::pi / kTicksPerTurn;

TEST(CalibrationJsonTest, RoundTripsLeRobotFiles) {
  // The values of a public LeRobot calibration test fixture, in LeRobot's own layout.
  const std::string text = R"({
    "shoulder_pan": {"id": 1, "drive_mode": 0, "homing_offset": -33, "range_min": 743, "range_max": 3458},
    "shoulder_lift": {"id": 2, "drive_mode": 0, "homing_offset": -36, "range_min": 915, "range_max": 3273},
    "elbow_flex": {"id": 3, "drive_mode": 0, "homing_offset": 667, "range_min": 154, "range_max": 2334},
    "wrist_flex": {"id": 4, "drive_mode": 0, "homing_offset": -69, "range_min": 805, "range_max": 3142},
    "wrist_roll": {"id": 5, "drive_mode": 0, "homing_offset": 81, "range_min": 66, "range_max": 3894},
    "gripper": {"id": 6, "drive_mode": 0, "homing_offset": 63, "range_min": 1456, "range_max": 2901}
  })";
  const Calibration parsed = ParseCalibrationJson(text, "fixture");
  ASSERT_EQ(parsed.motors.size(), 6u);
  const MotorCalibration* elbow = parsed.Find("elbow_flex");
  ASSERT_NE(elbow, nullptr);
  EXPECT_EQ(elbow->id, 3);
  EXPECT_EQ(elbow->homing_offset, 667);
  EXPECT_EQ(elbow->range_min, 154);
  const Calibration again = ParseCalibrationJson(CalibrationToJson(parsed), "again");
  EXPECT_EQ(CalibrationToJson(again), CalibrationToJson(parsed));
  EXPECT_THAT(CalibrationToJson(parsed), HasSubstr("\n    \"shoulder_pan\": {\n        \"id\": 1,"));

  ScratchDir dir;
  const std::string path = dir.File("calib.json");
  SaveCalibrationFile(parsed, path);
  EXPECT_EQ(CalibrationToJson(LoadCalibrationFile(path)), CalibrationToJson(parsed));
}

TEST(CalibrationJsonTest, ErrorsNameTheFileAndMotor) {
  EXPECT_THAT([] { ParseCalibrationJson("{", "a.json"); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("'a.json'"), HasSubstr("not valid JSON"))));
  EXPECT_THAT([] { ParseCalibrationJson(R"({"gripper": {"id": 6, "drive_mode": 0, "homing_offset": 0,
                                            "range_min": 10}})", "b.json"); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("'b.json'"), HasSubstr("motor 'gripper' has no 'range_max'"))));
  EXPECT_THAT([] { ParseCalibrationJson(R"({"gripper": {"id": 6, "drive_mode": 0, "homing_offset": 0,
                                            "range_min": 10, "range_max": 5}})", "c.json"); },
              ThrowsMessage<tb::Error>(HasSubstr("range [10, 5]")));
  EXPECT_THAT([] { LoadCalibrationFile("/nonexistent/calib.json"); },
              ThrowsMessage<tb::Error>(HasSubstr("'/nonexistent/calib.json'")));
}

// What nlohmann alone would accept silently: one copy of a repeated key winning, a stray key, an id that wraps.
TEST(CalibrationJsonTest, RefusesWhatWouldSilentlyLoseOrBendAValue) {
  constexpr const char* kMotor = R"({"id": 1, "drive_mode": 0, "homing_offset": 0, "range_min": 10, "range_max": 20})";
  const auto file = [](const std::string& motors) { return "{" + motors + "}"; };
  EXPECT_THAT([&] { ParseCalibrationJson(file(std::string(R"("pan": )") + kMotor + R"(, "pan": )" + kMotor), "d.json"); },
              ThrowsMessage<tb::Error>(HasSubstr("'d.json': key 'pan' appears twice in one object")));
  EXPECT_THAT([&] {
    ParseCalibrationJson(file(R"("pan": {"id": 1, "id": 2, "drive_mode": 0, "homing_offset": 0, "range_min": 10,
                                 "range_max": 20})"), "e.json");
  }, ThrowsMessage<tb::Error>(HasSubstr("'e.json': key 'id' appears twice in one object")));
  EXPECT_THAT([&] { ParseCalibrationJson(file(std::string(R"("pan": )") + kMotor + R"(, "lift": )" + kMotor), "f.json"); },
              ThrowsMessage<tb::Error>(HasSubstr("motor 'pan': id 1 is already another motor's")));
  EXPECT_THAT([&] {
    ParseCalibrationJson(file(R"("pan": {"id": 1, "drive_mode": 0, "homing_offset": 0, "range_min": 10,
                                 "range_max": 20, "homing_ofset": 3})"), "g.json");
  }, ThrowsMessage<tb::Error>(HasSubstr("motor 'pan': unknown key 'homing_ofset'; a LeRobot calibration has [id, ")));
  EXPECT_THAT([&] {
    ParseCalibrationJson(file(R"("pan": {"id": 18446744073709551615, "drive_mode": 0, "homing_offset": 0,
                                 "range_min": 10, "range_max": 20})"), "h.json");
  }, ThrowsMessage<tb::Error>(HasSubstr("motor 'pan': 'id' 18446744073709551615 is out of range")));
}

// The emulated arm with the synthetic leader on the emulator's own clock: each SYNC READ of the positions sees the
// next 90 Hz frame, so a sweep covers whole cycles however slowly a loaded machine reads (no wall-clock timing in
// these tests); and a bus on its port.
struct SteppedEmulatedArm {
  SteppedEmulatedArm()
      : emulator(StartEmulator(dir, EmulatedBusConfig{.step_per_sync_read = true})),
        port(SerialPortConfig{emulator->link_path()}),
        bus(port, BusTiming{.return_delay_us = 0, .reply_timeout_us = 20000}) {}

  ScratchDir dir;
  std::unique_ptr<EmulatedBus> emulator;
  SerialPort port;
  FeetechBus bus;
};

TEST(CalibrationFlowTest, ScriptedRunAgainstTheEmulatorThenReadsWithIt) {
  SteppedEmulatedArm arm;
  const ScratchDir& dir = arm.dir;
  const auto& emulator = arm.emulator;
  SerialPort& port = arm.port;
  FeetechBus& bus = arm.bus;
  CalibrationUser user;
  int prompts = 0;
  user.wait_until_ready = [&](std::string_view) { ++prompts; };
  user.begin_sweep = [&](std::string_view) { ++prompts; };
  // 95 reads: more than one 90-frame cycle of the synthetic leader, so every joint reaches both extremes.
  constexpr int kSweepReads = 95;
  int sweep_reads = 0;
  user.sweep_done = [&] { return ++sweep_reads >= kSweepReads; };
  std::ostringstream log;
  const Calibration calibration = RunCalibrationFlow(bus, CalibrationFlowConfig{.sweep_interval_ms = 0}, user, log);
  EXPECT_EQ(prompts, 2);
  ASSERT_EQ(calibration.motors.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    const MotorCalibration& motor = calibration.motors[i];
    EXPECT_EQ(motor.name, kSo101JointNames[i]);
    EXPECT_EQ(motor.id, static_cast<int>(i + 1));
    EXPECT_EQ(motor.drive_mode, 0);
    // The servo now holds the offset the file records.
    EXPECT_EQ(emulator->homing_offset(static_cast<std::uint8_t>(i + 1)), motor.homing_offset) << motor.name;
  }
  // Arm joints swept +-0.6 rad = +-391 ticks about the actual 2048; the ranges are in the homed frame.
  for (std::size_t i : {0u, 1u, 2u, 3u}) {
    const MotorCalibration& motor = calibration.motors[i];
    EXPECT_NEAR(motor.range_max - motor.range_min, 2 * 391, 12) << motor.name;
    EXPECT_NEAR((motor.range_min + motor.range_max) / 2 + motor.homing_offset, 2048, 6) << motor.name;
  }
  EXPECT_EQ(calibration.motors[4].range_min, 0);  // wrist_roll: full turn, as LeRobot does
  EXPECT_EQ(calibration.motors[4].range_max, 4095);
  // The synthetic gripper swings 0..1 rad (radians, like every joint) = 2048..2700 ticks.
  EXPECT_NEAR(calibration.motors[5].range_max - calibration.motors[5].range_min,
              EmulatedActualTicks(kGripperIndex, 1.0) - EmulatedActualTicks(kGripperIndex, 0.0), 12);
  port.Close();

  // Round trip: the file the flow made, read back, drives a leader on the same (now homed) servos.
  const std::string path = dir.File("calib.json");
  SaveCalibrationFile(calibration, path);
  So101LeaderConfig config;
  config.port = emulator->link_path();
  config.calibration = LoadCalibrationFile(path);
  config.normalize_gripper = true;
  config.timing.reply_timeout_us = 20000;
  So101Leader leader(config);
  leader.Open();
  leader.Activate();
  JointStateFrame frame;
  double max_abs = 0.0;
  for (int k = 0; k < 40; ++k) {
    ASSERT_NE(leader.Read(MonotonicNs(), frame), devices::ReadStatus::kDisconnected);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_LE(std::abs(frame.joints[i].position), 0.6 + 8 * kTickRad) << frame.joints[i].name;
      max_abs = std::max(max_abs, std::abs(frame.joints[i].position));
    }
    EXPECT_GE(frame.joints[5].position, 0.0);
    EXPECT_LE(frame.joints[5].position, 1.0);
  }
  EXPECT_GT(max_abs, 0.3);  // it moved, and zero is the middle of the swept range
}

TEST(CalibrationFlowTest, ASweepTooShortToMeanAnythingIsRefused) {
  SteppedEmulatedArm arm;
  CalibrationUser user;
  user.wait_until_ready = [](std::string_view) {};
  user.begin_sweep = [](std::string_view) {};
  int sweep_reads = 0;
  user.sweep_done = [&] { return ++sweep_reads >= 2; };  // two 90 Hz frames: each joint moves a few ticks
  std::ostringstream log;
  EXPECT_THAT([&] { RunCalibrationFlow(arm.bus, CalibrationFlowConfig{.sweep_interval_ms = 0}, user, log); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("joint 'shoulder_pan' (servo 1) moved only "),
                                             HasSubstr("a range needs at least 200: move every joint"))));
}

}  // namespace
}  // namespace tb::feetech
