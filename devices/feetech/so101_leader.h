#pragma once

// The SO-101 leader arm: six Feetech STS3215 servos on a serial bus, read as a tb::devices::LeaderDevice.
//
// Per Read: one SYNC READ of Present_Position for all servos, then up to `max_retries` SYNC READs of the servos
// that did not answer. A joint whose servo still did not answer is flagged invalid and holds its last value
// (IsaacTeleop publishes it as valid; we do not). If the port goes away, Read returns kDisconnected and later
// Reads try to reopen it every `reconnect_interval_ms`.
//
// Ticks -> joint value, per joint with its calibration (LeRobot JSON or Isaac Teleop's plain text), in radians on
// every joint, by the config's angle convention (angle_convention.h):
//   isaac (default): sign * (clamp(ticks, range_min, range_max) - home) * 2pi / 4096, home = the file's home_ticks
//     or (range_min + range_max) / 2 by integer division, sign = drive_mode ? -1 : +1            [rad]
//   lerobot: LeRobot's own values for the ticks (DEGREES on the body joints, RANGE_0_100 on the gripper) in radians
//   gripper with normalize_gripper (either convention): LeRobot's RANGE_0_100 / 100, i.e. (clamp(ticks) - range_min) /
//     (range_max - range_min), 1 - that if inverted                                             [0, 1]
// With a LeRobot JSON calibration, when a servo's live Homing_Offset differs from the file's, its ticks are moved
// into the file's frame by the difference (at Open; Isaac Teleop's compensate_homing), so that a file stays valid
// for a servo whose offset was rewritten.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "devices/feetech/angle_convention.h"
#include "devices/feetech/bus.h"
#include "devices/feetech/calibration.h"
#include "devices/feetech/serial_port.h"
#include "devices/leader_device.h"

namespace tb::feetech {

struct So101LeaderConfig {
  std::string port;                                           ///< serial device path
  int baud_rate = 1'000'000;
  std::array<std::uint8_t, 6> servo_ids = {1, 2, 3, 4, 5, 6};  ///< in joint order (kSo101JointNames)
  /// Per-joint calibration by joint name; nullopt: ids from servo_ids, home 2048, range 0..4095, sign +1.
  std::optional<Calibration> calibration;
  /// How ticks become radians. kLeRobot needs a LeRobot JSON calibration.
  AngleConvention angle_convention = AngleConvention::kIsaac;
  bool normalize_gripper = false;  ///< gripper in [0, 1] over its range instead of radians
  /// Bus reads per second; 0: every Read reads the bus. Above the wire-time limit Open throws.
  double read_rate_hz = 0.0;
  BusTiming timing;                ///< return delay and reply timeout slack
  int max_retries = 1;             ///< extra SYNC READs for the servos that missed one, within a Read
  int reconnect_interval_ms = 100; ///< between reopen attempts after a disconnect (loop time, from now_ns)
  std::string device_id = "so101_leader";
};

/// Per-servo fault counters over the device's lifetime.
struct ServoCounters {
  std::int64_t replies = 0;          ///< good position replies
  std::int64_t timeouts = 0;         ///< position requests it did not answer (retries included)
  std::int64_t checksum_errors = 0;
  std::int64_t bad_lengths = 0;
  std::int64_t status_errors = 0;    ///< replies with a non-zero ERR byte
  std::int64_t retries = 0;          ///< retry requests sent for it
  std::int64_t invalid_frames = 0;   ///< frames in which its joint was flagged invalid
  std::uint8_t last_error_bits = 0;  ///< the last non-zero ERR byte (DescribeStatusError)
};

class So101Leader final : public devices::LeaderDevice {
 public:
  /// @throws std::exception if the config is invalid (a calibration without a joint, a bad id or rate); the
  /// message names the joint and lists the valid choices.
  explicit So101Leader(So101LeaderConfig config);
  ~So101Leader() override;

  const std::string& device_id() const override { return config_.device_id; }
  std::vector<std::string> joint_names() const override { return So101JointNames(); }

  /// The full-arm read-rate limit from wire time (SYNC READ request + six replies at 10 bits/byte, return delays).
  double bus_limit_hz() const;
  const ServoCounters& servo_counters(std::size_t joint) const { return servo_counters_.at(joint); }
  const BusCounters& bus_counters() const { return bus_.counters(); }
  const So101LeaderConfig& config() const { return config_; }

 protected:
  /// Opens the port and pings every servo. @throws std::exception naming the port if it cannot be opened, if no
  /// servo answers, or if read_rate_hz exceeds the bus limit.
  void OnOpen() override;
  /// Torque off (and EEPROM unlock) on every servo, so a person can move the arm. A servo that does not answer is
  /// counted, not fatal: its joint reads invalid.
  void OnActivate() override;
  devices::ReadStatus OnRead(std::int64_t now_ns, JointStateFrame& frame) override;
  /// Closes the port; the device can be opened again.
  void OnClose() override;

 private:
  struct Joint {
    std::string name;
    std::uint8_t id = 0;
    JointConversion conversion;
    MotorCalibration motor;  ///< the calibration's range and drive_mode (normalize_gripper)
    int file_homing_offset = 0;
    int tick_shift = 0;  ///< live Homing_Offset - the file's: added to a reading to move it into the file's frame
    bool normalize = false;
  };
  static constexpr std::size_t kNumJoints = 6;

  double ToJointValue(const Joint& joint, int ticks) const;
  void TorqueOff();
  bool TryReconnect(std::int64_t now_ns);
  void FillFrame(std::int64_t now_ns, JointStateFrame& frame) const;

  So101LeaderConfig config_;
  SerialPort port_;
  FeetechBus bus_;
  std::array<Joint, kNumJoints> joints_{};
  std::array<double, kNumJoints> positions_{};
  std::array<bool, kNumJoints> valid_{};
  std::array<ServoCounters, kNumJoints> servo_counters_{};
  std::int64_t read_period_ns_ = 0;
  std::int64_t last_bus_read_ns_ = 0;
  bool has_read_ = false;
  bool disconnected_ = false;
  std::int64_t last_reconnect_attempt_ns_ = 0;
  std::string reconnect_error_;  // the last reopen failure, kept for diagnostics
  // SYNC READ scratch, sized once.
  std::array<std::uint8_t, kNumJoints> request_ids_{};
  std::array<std::size_t, kNumJoints> request_joints_{};
  std::array<std::uint8_t, kNumJoints * 2> data_{};
  std::array<ReplyOutcome, kNumJoints> outcomes_{};
  std::array<std::uint8_t, kNumJoints> error_bits_{};
};

}  // namespace tb::feetech
