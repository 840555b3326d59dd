#pragma once

// An emulated Feetech bus: six STS3215 servos of an SO-101 leader arm behind a pseudo-terminal, so that the real
// serial driver (SerialPort + So101Leader) can be tested end to end without hardware.
//
// The emulator opens a pty, symlinks its slave at `link_path`, and answers PING, READ, WRITE, SYNC READ and SYNC
// WRITE from a per-servo control table. Present_Position follows a joint trace (or IsaacTeleop's synthetic leader).
// Replies are paced like the wire: 10 bits per byte at the configured baud, plus each servo's Return_Delay_Time.
// Faults are injected from a seeded generator, so a test sees the same faults every run.
//
// Joint values (radians, gripper included: Isaac Teleop's SO-101 plugin convention) -> "actual" encoder ticks, before
// the servo subtracts its Homing_Offset: ticks = 2048 + round(rad * 4096 / 2pi). The gripper's ticks stop at its end
// stops 2000..3000, the gripper range of IsaacTeleop's README and of LeRobot's IsaacTeleop bridge defaults
// (open -0.0736 rad .. closed 1.4603 rad). That is the mapping with no calibration. With one (the calibration the
// driver reading the bus uses), the servos invert the driver's rule instead, so that the driver reads the trace back
// within a tick in either angle convention: a joint reports JointConversion::ToTicks(rad) (angle_convention.h; the
// gripper then stops at the calibration's gripper range), and each servo starts with the file's Homing_Offset, as an
// arm LeRobot calibrated holds it.

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "devices/feetech/angle_convention.h"
#include "devices/feetech/calibration.h"
#include "devices/feetech/protocol.h"
#include "retarget/core/joint_state.h"

namespace tb::feetech {

inline constexpr int kEmulatedHomeTicks = 2048;
inline constexpr int kEmulatedGripperMinTicks = 2000;
inline constexpr int kEmulatedGripperMaxTicks = 3000;
inline constexpr std::size_t kSo101Joints = 6;
inline constexpr std::size_t kGripperIndex = 5;

/// IsaacTeleop's synthetic leader at frame `frame` (90 Hz): arm joint i = 0.6 sin(2 pi frame / 90 + 0.5 i) rad,
/// gripper = 0.5 (1 + sin(2 pi frame / 90)) in [0, 1], which upstream's plugin publishes in the field that carries
/// radians on hardware, and which is taken as radians here too.
std::array<double, kSo101Joints> SyntheticLeaderJoints(std::int64_t frame);

/// Actual encoder ticks of joint `index` at joint value `value` (the mapping in the file comment).
int EmulatedActualTicks(std::size_t index, double value);

/// Seeded fault injection. Probabilities apply to every reply independently, in this order: silent, dropped,
/// truncated, wrong id, corrupted checksum (at most one fault per reply).
struct EmulatedFaults {
  std::uint32_t seed = 1;
  double drop_probability = 0.0;      ///< the reply is not sent
  double truncate_probability = 0.0;  ///< only the first half of the reply is sent
  double wrong_id_probability = 0.0;  ///< the reply carries id + 16 (an id nobody asked for), valid checksum
  double corrupt_probability = 0.0;   ///< the checksum byte is flipped
  int silent_servo_id = 0;            ///< this servo never answers (0: none)
};

struct EmulatedBusConfig {
  std::string link_path;           ///< where the pty slave is symlinked; an existing path must be a pty link
  int baud_rate = 1'000'000;       ///< for the wire-time model only (a pty has no baud rate)
  bool model_wire_time = true;     ///< pace replies like the wire; false: answer as fast as possible
  int return_delay_us = 0;         ///< initial Return_Delay_Time of every servo (rounded down to 2 us units)
  std::array<std::uint8_t, kSo101Joints> ids = {1, 2, 3, 4, 5, 6};
  /// The joints the servos report, by name (every SO-101 joint, in radians, as devices::LoadCsvTrace reads the
  /// recordings/ CSVs); no frames: the synthetic leader.
  JointTrace trace;
  /// false: the trace advances with wall time since Start (looping). true: the k-th SYNC READ of every servo's
  /// Present_Position (k from 0) sees row k (or synthetic frame k), so a test knows which row each read saw;
  /// retries of fewer servos see the row of the read they repeat.
  bool step_per_sync_read = false;
  EmulatedFaults faults;
  /// The calibration and convention of the driver that reads this bus, whose rule the servos invert (above);
  /// nullopt: the fixed mapping. The servos' ids stay `ids`.
  std::optional<Calibration> calibration;
  AngleConvention angle_convention = AngleConvention::kIsaac;
};

/// Counters of what the emulator did (read from any thread).
struct EmulatorCounters {
  std::atomic<std::int64_t> requests{0};
  std::atomic<std::int64_t> sync_reads{0};
  std::atomic<std::int64_t> replies{0};
  std::atomic<std::int64_t> bad_requests{0};  ///< framing or checksum errors in what the host sent
  std::atomic<std::int64_t> dropped{0};
  std::atomic<std::int64_t> truncated{0};
  std::atomic<std::int64_t> wrong_id{0};
  std::atomic<std::int64_t> corrupted{0};
  std::atomic<std::int64_t> silent{0};
};

class EmulatedBus {
 public:
  /// @throws std::exception if the config is invalid (empty link path, bad baud rate, a trace frame without one of
  ///         the SO-101 joints: the message names the frame, the missing joints and the ones it has).
  explicit EmulatedBus(EmulatedBusConfig config);
  ~EmulatedBus();
  EmulatedBus(const EmulatedBus&) = delete;
  EmulatedBus& operator=(const EmulatedBus&) = delete;

  /// Creates the pty, links it and starts answering on a thread. @throws std::exception if the pty or the link
  /// cannot be created (the message names the link path).
  void Start();
  /// Stops the thread, closes the pty and removes the link. Idempotent; returns within a few milliseconds.
  void Stop();
  /// Simulates pulling the USB cable: closes the pty (the driver's reads and writes fail) and removes the link.
  /// Returns once done.
  void Unplug();
  /// Plugs back in: a new pty linked at the same path. Returns once done. @throws std::exception as Start.
  void Replug();

  const std::string& link_path() const { return config_.link_path; }
  /// The pty slave currently linked (empty while unplugged).
  std::string slave_path() const;
  const EmulatorCounters& counters() const { return counters_; }
  /// Homing_Offset register of servo `id` (decoded), for tests of the calibration flow.
  int homing_offset(std::uint8_t id) const;
  /// Torque_Enable register of servo `id`.
  int torque_enable(std::uint8_t id) const;

 private:
  struct Servo {
    std::uint8_t id = 0;
    std::array<std::uint8_t, 256> table{};
  };

  void Run();
  // Reads what the master has and serves every complete request in it; false if nothing was read.
  bool ServeAvailable(int fd);
  bool OpenPty(std::string& error);  // with mutex_ held
  void ClosePty();                   // with mutex_ held
  void Wake();
  void Handle(const Packet& packet, std::int64_t received_ns, std::size_t request_size);
  // Sends one status packet at the time the wire would deliver it; `bus_ns` is when the bus becomes free.
  void Reply(Servo& servo, std::span<const std::uint8_t> data, std::int64_t& bus_ns);
  void RefreshPresentPositions();
  // Actual ticks of servo `index` reporting joint value `value` (the mapping in the file comment).
  int ActualTicks(std::size_t index, double value) const;
  Servo* FindServo(std::uint8_t id);
  std::array<double, kSo101Joints> CurrentJoints();
  void SleepUntil(std::int64_t deadline_ns);

  EmulatedBusConfig config_;
  std::array<Servo, kSo101Joints> servos_{};
  EmulatorCounters counters_;
  std::mt19937 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};

  mutable std::mutex mutex_;  // guards the fds, slave_path_ and servo tables against the control thread
  std::condition_variable changed_;
  int master_fd_ = -1;
  int slave_fd_ = -1;  // held open so that the master never sees a hang-up between driver sessions
  std::string slave_path_;
  bool want_plugged_ = true;
  bool plugged_ = false;
  int wake_fd_ = -1;  // eventfd: wakes the thread for Stop/Unplug/Replug
  std::atomic<bool> stop_{false};
  mutable std::atomic<int> control_pending_{0};  // control calls waiting for mutex_
  std::thread thread_;
  std::int64_t start_ns_ = 0;
  std::int64_t step_ = 0;  // the trace row or synthetic frame (step_per_sync_read)
  // The trace in servo order, resolved by joint name once.
  std::vector<double> trace_time_s_;
  std::vector<std::array<double, kSo101Joints>> trace_rows_;
  // With a calibration: each joint's motor and rule, resolved by name once.
  std::array<MotorCalibration, kSo101Joints> motors_{};
  std::array<JointConversion, kSo101Joints> conversions_{};
  bool stepped_ = false;
  std::array<std::uint8_t, 1024> rx_{};
  std::size_t rx_size_ = 0;
  std::array<std::uint8_t, 256> tx_{};
  std::string replug_error_;
};

}  // namespace tb::feetech
