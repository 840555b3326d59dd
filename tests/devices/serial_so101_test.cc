// The real serial driver (SerialPort + FeetechBus + So101Leader) against the emulated bus over a real pty: trace
// positions, every injected fault, unplug and replug, and the port's error messages.

#include <sys/file.h>
#include <unistd.h>

#include <cmath>
#include <numbers>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/feetech/emulated_bus.h"
#include "devices/feetech/serial_port.h"
#include "devices/feetech/so101_leader.h"
#include "devices/replay/csv_trace.h"
#include "retarget/core/error.h"
#include "tests/devices/emulator_fixture.h"

namespace tb::feetech {
namespace {

using devices::ReadStatus;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::ThrowsMessage;
using testing::MonotonicNs;
using testing::ScratchDir;
using testing::StartEmulator;

constexpr double kTickRad = 2.0 * std::numbers::pi / kTicksPerTurn;
// Generous: these machines are shared and loaded, and a reply that misses its deadline turns into a retry. Only
// the silent-servo test waits for it on every read.
constexpr int kFastTimeoutUs = 20000;
// For the tests that assert no timeout at all: a reply is never late by this much, even on a loaded CI machine, and
// nothing waits for it unless a reply is lost.
constexpr int kNoFaultTimeoutUs = 250000;

So101LeaderConfig LeaderConfig(const std::string& port) {
  So101LeaderConfig config;
  config.port = port;
  config.timing.reply_timeout_us = kFastTimeoutUs;
  config.reconnect_interval_ms = 0;
  return config;
}

std::string TracePath() { return std::string(TB_SOURCE_DIR) + "/recordings/so101_bipu_startled.csv"; }

// ---- SerialPort errors name the port ----

TEST(SerialPortTest, MissingPortIsNamed) {
  EXPECT_THAT([] { SerialPort port(SerialPortConfig{"/dev/tb_no_such_tty"}); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("'/dev/tb_no_such_tty'"), HasSubstr("no such device"))));
}

TEST(SerialPortTest, UnsupportedBaudRateIsNamed) {
  EXPECT_THAT([] { SerialPort port(SerialPortConfig{"/dev/tb_no_such_tty", 123456}); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("unsupported baud rate 123456"),
                                             HasSubstr("'/dev/tb_no_such_tty'"), HasSubstr("1000000"),
                                             HasSubstr("128000"), HasSubstr("250000"), Not(HasSubstr("\n")))));
  // On a real terminal too: the rate is refused before anything is opened or changed.
  ScratchDir dir;
  auto emulator = StartEmulator(dir, {});
  std::string error;
  SerialPort port;
  EXPECT_FALSE(port.TryOpen(SerialPortConfig{emulator->link_path(), 76800}, error));
  EXPECT_THAT(error, AllOf(HasSubstr("unsupported baud rate 76800"), HasSubstr(emulator->link_path()),
                           Not(HasSubstr("\n"))));
  EXPECT_FALSE(port.is_open());
}

// Feetech's 128000 and 250000 have no termios B-constant: they go through termios2 (BOTHER). A pty takes any speed
// and the kernel reports back what was set, so the readback is exact here; the B-constant path is read back too.
TEST(SerialPortTest, FeetechRatesWithoutATermiosConstantAreSetThroughTermios2) {
  EXPECT_TRUE(SerialPort::IsSupportedBaudRate(128000));
  EXPECT_TRUE(SerialPort::IsSupportedBaudRate(250000));
  EXPECT_FALSE(SerialPort::IsSupportedBaudRate(123456));
  for (const int baud : {128000, 250000, 1'000'000, 115200}) {
    ScratchDir dir;
    EmulatedBusConfig bus_config;
    bus_config.baud_rate = baud;  // the emulator's wire-time model at the same rate
    auto emulator = StartEmulator(dir, bus_config);
    SerialPort port(SerialPortConfig{emulator->link_path(), baud});
    ASSERT_TRUE(port.is_open()) << baud;
    EXPECT_EQ(port.baud_rate(), baud);
    EXPECT_EQ(port.ReportedBaudRate(), baud);
    port.Close();
    EXPECT_EQ(port.ReportedBaudRate(), -1);

    // The whole driver at that rate: the leader opens, finds its six servos and reads them.
    So101LeaderConfig config = LeaderConfig(emulator->link_path());
    config.baud_rate = baud;
    config.timing.reply_timeout_us = kNoFaultTimeoutUs;
    So101Leader leader(config);
    leader.Open();
    leader.Activate();
    JointStateFrame frame;
    ASSERT_EQ(leader.Read(MonotonicNs(), frame), ReadStatus::kOk) << baud;
    EXPECT_EQ(frame.joints.size(), 6u);
    leader.Deactivate();
    leader.Close();
  }
}

TEST(SerialPortTest, NonTerminalIsRejected) {
  EXPECT_THAT([] { SerialPort port(SerialPortConfig{"/dev/null"}); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("'/dev/null'"), HasSubstr("not a serial port"))));
}

TEST(SerialPortTest, SecondOpenIsBusy) {
  ScratchDir dir;
  auto emulator = StartEmulator(dir, {});
  SerialPort first(SerialPortConfig{emulator->link_path()});
  EXPECT_THAT([&] { SerialPort second(SerialPortConfig{emulator->link_path()}); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr(emulator->link_path()), HasSubstr("busy"))));
  first.Close();
  EXPECT_NO_THROW(SerialPort third(SerialPortConfig{emulator->link_path()}));  // the lock went with the close
}

TEST(SerialPortTest, PermissionDeniedHintsAtDialout) {
  if (::geteuid() == 0) GTEST_SKIP() << "root opens any device; permission errors cannot be provoked";
  ScratchDir dir;
  auto emulator = StartEmulator(dir, {});
  const std::string slave = emulator->slave_path();
  ASSERT_EQ(::chmod(slave.c_str(), 0), 0);
  EXPECT_THAT([&] { SerialPort port(SerialPortConfig{emulator->link_path()}); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("permission denied"), HasSubstr("dialout"))));
}

// ---- So101Leader end to end ----

TEST(So101LeaderTest, PositionsMatchTheTraceWithinOneTick) {
  ScratchDir dir;
  EmulatedBusConfig bus_config;
  bus_config.trace = devices::LoadCsvTrace(TracePath());
  bus_config.step_per_sync_read = true;  // read k sees trace row k
  auto emulator = StartEmulator(dir, bus_config);
  EXPECT_EQ(emulator->torque_enable(1), 1);

  So101LeaderConfig config = LeaderConfig(emulator->link_path());
  config.timing.reply_timeout_us = kNoFaultTimeoutUs;  // the test asserts that no reply timed out
  So101Leader leader(config);
  leader.Open();
  leader.Activate();
  for (std::uint8_t id = 1; id <= 6; ++id) EXPECT_EQ(emulator->torque_enable(id), 0) << "servo " << int{id};

  JointStateFrame frame;
  constexpr int kReads = 60;
  for (int k = 0; k < kReads; ++k) {
    const std::int64_t now = MonotonicNs();
    ASSERT_EQ(leader.Read(now, frame), ReadStatus::kOk) << "read " << k;
    EXPECT_EQ(frame.device_id, "so101_leader");
    EXPECT_EQ(frame.sample_time_ns, now);
    ASSERT_EQ(frame.joints.size(), 6u);
    const JointStateFrame& row = bus_config.trace.frames[static_cast<std::size_t>(k)];
    for (std::size_t i = 0; i < 5; ++i) {
      EXPECT_EQ(frame.joints[i].name, kSo101JointNames[i]);
      EXPECT_TRUE(frame.joints[i].valid);
      EXPECT_NEAR(frame.joints[i].position, row.Find(kSo101JointNames[i])->position, kTickRad)
          << frame.joints[i].name << " read " << k;
    }
    // No calibration: the gripper is radians about tick 2048, like IsaacTeleop's hardware mode.
    const double gripper = (EmulatedActualTicks(kGripperIndex, row.Find("gripper")->position) - 2048) * kTickRad;
    EXPECT_NEAR(frame.joints[kGripperIndex].position, gripper, 1e-12);
  }
  EXPECT_EQ(leader.counters().reads, kReads);
  EXPECT_EQ(leader.counters().ok_reads, kReads);
  EXPECT_EQ(leader.counters().timeouts, 0);
  leader.Deactivate();
  leader.Close();
}

// The emulator takes the same trace type every reader produces and resolves the servos' joints by name once.
TEST(EmulatedBusTest, TraceWithoutAnSo101JointIsRefusedNamingIt) {
  EmulatedBusConfig config;
  config.link_path = "/tmp/unused_link";
  devices::JointTrace trace = devices::LoadCsvTrace(TracePath());
  for (JointStateFrame& frame : trace.frames) {
    std::erase_if(frame.joints, [](const JointSample& joint) { return joint.name == "wrist_roll"; });
  }
  config.trace = trace;
  EXPECT_THAT([&] { EmulatedBus bus(config); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("trace frame 0 has no joint [wrist_roll]"),
                                             HasSubstr("the emulator needs every SO-101 joint"))));
}

TEST(So101LeaderTest, CalibrationClampsSignsAndNormalisesTheGripper) {
  ScratchDir dir;
  EmulatedBusConfig bus_config;  // synthetic leader
  bus_config.step_per_sync_read = true;
  auto emulator = StartEmulator(dir, bus_config);

  So101LeaderConfig config = LeaderConfig(emulator->link_path());
  Calibration calibration = DefaultSo101Calibration();
  calibration.motors[0].drive_mode = 1;                        // shoulder_pan inverted
  calibration.motors[1].range_min = 2048 - 100;                // shoulder_lift clamped to +-100 ticks
  calibration.motors[1].range_max = 2048 + 100;
  calibration.motors[5].range_min = kEmulatedGripperMinTicks;  // the emulator's gripper range
  calibration.motors[5].range_max = kEmulatedGripperMaxTicks;
  config.calibration = calibration;
  config.normalize_gripper = true;
  So101Leader leader(config);
  leader.Open();
  leader.Activate();
  JointStateFrame frame;
  for (int k = 0; k < 30; ++k) {
    ASSERT_EQ(leader.Read(MonotonicNs(), frame), ReadStatus::kOk);
    const auto expected = SyntheticLeaderJoints(k);
    // home = (0 + 4095) / 2 = 2047, one tick below the emulator's 2048.
    EXPECT_NEAR(frame.joints[0].position, -(expected[0] + kTickRad), kTickRad);
    EXPECT_NEAR(frame.joints[1].position, std::clamp(expected[1], -100 * kTickRad, 100 * kTickRad), kTickRad);
    const double gripper_fraction = static_cast<double>(EmulatedActualTicks(kGripperIndex, expected[5]) -
                                                        kEmulatedGripperMinTicks) /
                                    (kEmulatedGripperMaxTicks - kEmulatedGripperMinTicks);
    EXPECT_NEAR(frame.joints[5].position, gripper_fraction, 1e-12);
    EXPECT_GE(frame.joints[5].position, 0.0);
    EXPECT_LE(frame.joints[5].position, 1.0);
  }
}

TEST(So101LeaderTest, ReadRateIsLimitedAndCheckedAgainstTheBus) {
  ScratchDir dir;
  auto emulator = StartEmulator(dir, {});
  So101LeaderConfig config = LeaderConfig(emulator->link_path());
  config.read_rate_hz = 1e6;
  So101Leader too_fast(config);
  EXPECT_NEAR(too_fast.bus_limit_hz(), 1e6 / 620.0, 1e-6);  // 14 + 6 x 8 bytes at 10 us per byte
  EXPECT_THAT([&] { too_fast.Open(); }, ThrowsMessage<tb::Error>(HasSubstr("exceeds the bus limit")));

  config.read_rate_hz = 100.0;
  So101Leader leader(config);
  leader.Open();
  leader.Activate();
  JointStateFrame frame;
  const std::int64_t t0 = MonotonicNs();
  EXPECT_EQ(leader.Read(t0, frame), ReadStatus::kOk);
  EXPECT_EQ(leader.Read(t0 + 5'000'000, frame), ReadStatus::kNoData);  // 5 ms later: not yet
  EXPECT_EQ(leader.Read(t0 + 10'000'000, frame), ReadStatus::kOk);
  // Three reads, of which the early one found no data: LeaderDevice counts every Read of an active device.
  EXPECT_EQ(leader.counters().reads, 3);
  EXPECT_EQ(leader.counters().failed_reads, 1);
}

TEST(So101LeaderTest, OpenWithNoServoNamesThePort) {
  ScratchDir dir;
  EmulatedBusConfig bus_config;
  bus_config.ids = {11, 12, 13, 14, 15, 16};  // nobody at 1..6
  auto emulator = StartEmulator(dir, bus_config);
  So101Leader leader(LeaderConfig(emulator->link_path()));
  EXPECT_THAT([&] { leader.Open(); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("no servo answered"), HasSubstr(emulator->link_path()))));
}

TEST(So101LeaderTest, CalibrationWithoutAJointListsTheJoints) {
  So101LeaderConfig config = LeaderConfig("/dev/null");
  Calibration calibration = DefaultSo101Calibration();
  calibration.motors.pop_back();
  config.calibration = calibration;
  EXPECT_THAT([&] { So101Leader leader(config); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("no joint 'gripper'"), HasSubstr("wrist_roll]"))));
}

// ---- faults: each is survived, and shows in the status and the counters ----

struct FaultRun {
  int ok = 0;
  int partial = 0;
  int no_data = 0;
  int disconnected = 0;
};

FaultRun ReadMany(So101Leader& leader, int reads, JointStateFrame& frame) {
  FaultRun run;
  for (int k = 0; k < reads; ++k) {
    switch (leader.Read(MonotonicNs(), frame)) {
      case ReadStatus::kOk: ++run.ok; break;
      case ReadStatus::kPartial: ++run.partial; break;
      case ReadStatus::kNoData: ++run.no_data; break;
      case ReadStatus::kDisconnected: ++run.disconnected; break;
      case ReadStatus::kEndOfStream: break;
    }
    if (frame.joints.size() == 6) {
      for (const JointSample& joint : frame.joints) EXPECT_TRUE(std::isfinite(joint.position));
    }
  }
  return run;
}

class So101FaultTest : public ::testing::Test {
 protected:
  void Start(const EmulatedFaults& faults, int max_retries = 1) {
    EmulatedBusConfig bus_config;
    bus_config.faults = faults;
    emulator_ = StartEmulator(dir_, bus_config);
    So101LeaderConfig config = LeaderConfig(emulator_->link_path());
    config.max_retries = max_retries;
    leader_ = std::make_unique<So101Leader>(config);
    leader_->Open();
    leader_->Activate();
  }
  ScratchDir dir_;
  std::unique_ptr<EmulatedBus> emulator_;
  std::unique_ptr<So101Leader> leader_;
  JointStateFrame frame_;
};

constexpr int kFaultReads = 150;

TEST_F(So101FaultTest, CorruptedChecksums) {
  Start({.seed = 7, .corrupt_probability = 0.1}, /*max_retries=*/0);
  const FaultRun run = ReadMany(*leader_, kFaultReads, frame_);
  EXPECT_EQ(run.ok + run.partial + run.no_data, kFaultReads);
  EXPECT_GT(run.partial, 0);
  EXPECT_GT(leader_->counters().checksum_errors, 0);
  EXPECT_LE(leader_->counters().checksum_errors, emulator_->counters().corrupted.load());
  std::int64_t per_servo = 0;
  for (std::size_t i = 0; i < 6; ++i) per_servo += leader_->servo_counters(i).checksum_errors;
  EXPECT_GT(per_servo, 0);
  EXPECT_LE(per_servo, leader_->bus_counters().checksum_errors);  // the bus also counts Open's pings
}

TEST_F(So101FaultTest, DroppedRepliesAreRetried) {
  Start({.seed = 11, .drop_probability = 0.05}, /*max_retries=*/2);
  constexpr int kReads = 60;  // every drop costs a reply timeout
  const FaultRun run = ReadMany(*leader_, kReads, frame_);
  EXPECT_EQ(run.disconnected, 0);
  EXPECT_GT(leader_->counters().timeouts, 0);
  std::int64_t retries = 0;
  for (std::size_t i = 0; i < 6; ++i) retries += leader_->servo_counters(i).retries;
  EXPECT_GT(retries, 0);
  // With two retries at 5 % loss nearly every frame recovers.
  EXPECT_GT(run.ok, kReads * 9 / 10);
}

TEST_F(So101FaultTest, TruncatedPackets) {
  Start({.seed = 3, .truncate_probability = 0.05}, /*max_retries=*/0);
  const FaultRun run = ReadMany(*leader_, 80, frame_);
  EXPECT_EQ(run.disconnected, 0);
  EXPECT_GT(run.partial, 0);
  EXPECT_GT(emulator_->counters().truncated.load(), 0);
  EXPECT_GT(leader_->counters().timeouts + leader_->counters().checksum_errors, 0);
}

TEST_F(So101FaultTest, WrongIds) {
  Start({.seed = 5, .wrong_id_probability = 0.05}, /*max_retries=*/1);
  const FaultRun run = ReadMany(*leader_, 60, frame_);
  EXPECT_EQ(run.disconnected, 0);
  EXPECT_GT(leader_->bus_counters().wrong_id, 0);
  // Every wrong id the bus saw was injected, or is the late reply of a transaction that had already timed out (on a
  // loaded machine the emulator's thread can answer after the deadline; that reply then arrives unasked).
  EXPECT_LE(leader_->bus_counters().wrong_id,
            emulator_->counters().wrong_id.load() + leader_->bus_counters().timeouts);
  EXPECT_GT(run.ok, 0);
}

TEST_F(So101FaultTest, SilentServoIsInvalidAndHeld) {
  Start({.silent_servo_id = 3}, /*max_retries=*/1);
  constexpr int kReads = 15;
  const FaultRun run = ReadMany(*leader_, kReads, frame_);
  EXPECT_EQ(run.partial, kReads);
  ASSERT_EQ(frame_.joints.size(), 6u);
  EXPECT_FALSE(frame_.joints[2].valid);
  EXPECT_DOUBLE_EQ(frame_.joints[2].position, 0.0);  // never read: held at its home value
  EXPECT_TRUE(frame_.joints[1].valid);
  EXPECT_TRUE(frame_.joints[3].valid);
  const ServoCounters& silent = leader_->servo_counters(2);
  EXPECT_EQ(silent.timeouts, 2 * kReads);  // the read and its retry
  EXPECT_EQ(silent.retries, kReads);
  EXPECT_EQ(silent.invalid_frames, kReads);
  EXPECT_EQ(leader_->servo_counters(0).timeouts, 0);
  EXPECT_EQ(leader_->counters().partial_reads, kReads);
}

TEST_F(So101FaultTest, UnplugAndReplugReconnects) {
  Start({});
  EXPECT_EQ(ReadMany(*leader_, 5, frame_).ok, 5);
  const double held = frame_.joints[0].position;
  emulator_->Unplug();
  const FaultRun unplugged = ReadMany(*leader_, 5, frame_);
  EXPECT_EQ(unplugged.disconnected, 5);
  ASSERT_EQ(frame_.joints.size(), 6u);
  for (const JointSample& joint : frame_.joints) EXPECT_FALSE(joint.valid);
  EXPECT_DOUBLE_EQ(frame_.joints[0].position, held);
  EXPECT_EQ(leader_->counters().reconnects, 0);

  emulator_->Replug();
  // The first read after the replug reopens the port (reconnect_interval_ms = 0 here).
  const FaultRun replugged = ReadMany(*leader_, 5, frame_);
  EXPECT_EQ(replugged.ok, 5);
  EXPECT_EQ(leader_->counters().reconnects, 1);
  EXPECT_EQ(emulator_->torque_enable(1), 0);
  EXPECT_EQ(leader_->counters().failed_reads, 5);
}

}  // namespace
}  // namespace tb::feetech
