#include "devices/feetech/so101_leader.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string_view>
#include <utility>

#include "devices/feetech/protocol.h"
#include "retarget/core/error.h"

namespace tb::feetech {
namespace {

using devices::LifecycleState;
using devices::ReadStatus;

constexpr std::string_view kGripperName = "gripper";

}  // namespace

So101Leader::So101Leader(So101LeaderConfig config) : config_(std::move(config)), bus_(port_, config_.timing) {
  TB_THROW_UNLESS(!config_.port.empty(), "So101Leader(): no serial port given");
  TB_THROW_UNLESS(SerialPort::IsSupportedBaudRate(config_.baud_rate), "So101Leader(): unsupported baud rate ",
                  config_.baud_rate, " for '", config_.port, "'");
  TB_THROW_UNLESS(config_.max_retries >= 0 && config_.max_retries <= 10, "So101Leader(): max_retries ",
                  config_.max_retries, " is outside [0, 10]");
  TB_THROW_UNLESS(config_.read_rate_hz >= 0.0 && std::isfinite(config_.read_rate_hz), "So101Leader(): read rate ",
                  config_.read_rate_hz, " Hz is not a finite non-negative number");
  const bool lerobot = config_.angle_convention == AngleConvention::kLeRobot;
  TB_THROW_UNLESS(!lerobot || config_.calibration, "So101Leader(): '", config_.port,
                  "': the lerobot angle convention needs a LeRobot calibration (JSON); LeRobot reads no arm without "
                  "one");
  TB_THROW_UNLESS(!lerobot || config_.calibration->format == CalibrationFormat::kLeRobotJson, "So101Leader(): '",
                  config_.calibration->source, "' is Isaac Teleop's plain-text calibration, whose home_ticks and "
                  "signs have no LeRobot meaning: the lerobot angle convention needs a LeRobot calibration (JSON)");
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    Joint& joint = joints_[i];
    joint.name = std::string(kSo101JointNames[i]);
    joint.id = config_.servo_ids[i];
    joint.normalize = config_.normalize_gripper && joint.name == kGripperName;
    joint.motor.range_min = 0;
    joint.motor.range_max = kMaxPositionTicks;
    if (config_.calibration) {
      const MotorCalibration* motor = config_.calibration->Find(joint.name);
      if (motor == nullptr) {
        std::vector<std::string> names;
        for (const MotorCalibration& m : config_.calibration->motors) names.push_back(m.name);
        TB_THROW("So101Leader(): the calibration has no joint '", joint.name, "'; it has ", FormatNameList(names));
      }
      joint.id = static_cast<std::uint8_t>(motor->id);
      joint.motor = *motor;
      joint.conversion = JointConversion(*motor, joint.name == kGripperName, config_.angle_convention);
      joint.file_homing_offset = motor->homing_offset;
    }
    TB_THROW_UNLESS(joint.id <= kMaxServoId, "So101Leader(): joint '", joint.name, "' has servo id ", int{joint.id},
                    ", above ", int{kMaxServoId});
    positions_[i] = 0.0;  // the zero pose until the servo is read, as upstream's plugin starts
  }
}

So101Leader::~So101Leader() { port_.Close(); }  // the hooks are not called from a destructor

double So101Leader::bus_limit_hz() const {
  const auto wire = SyncReadWireTime(kNumJoints, 2, config_.baud_rate, config_.timing.return_delay_us);
  return 1e9 / static_cast<double>(wire.count());
}

double So101Leader::ToJointValue(const Joint& joint, int ticks) const {
  const int file_ticks = ticks + joint.tick_shift;
  if (joint.normalize) return LeRobotNormalize(file_ticks, joint.motor, LeRobotNormMode::kRange0To100) / 100.0;
  return joint.conversion.ToRadians(file_ticks);
}

void So101Leader::OnOpen() {
  if (config_.read_rate_hz > 0.0) {
    TB_THROW_UNLESS(config_.read_rate_hz <= bus_limit_hz(), "So101Leader::Open(): '", config_.port, "': read rate ",
                    config_.read_rate_hz, " Hz exceeds the bus limit of ", bus_limit_hz(), " Hz at ",
                    config_.baud_rate, " baud");
    read_period_ns_ = static_cast<std::int64_t>(1e9 / config_.read_rate_hz);
  }
  port_ = SerialPort(SerialPortConfig{config_.port, config_.baud_rate, true});
  int answered = 0;
  for (const Joint& joint : joints_) {
    ReplyOutcome outcome = bus_.Ping(joint.id);
    for (int retry = 0; retry < config_.max_retries && outcome != ReplyOutcome::kOk; ++retry) {
      outcome = bus_.Ping(joint.id);
    }
    if (outcome == ReplyOutcome::kOk) ++answered;
  }
  if (answered == 0) {
    port_.Close();
    std::vector<std::string> ids;
    for (const Joint& joint : joints_) ids.push_back(std::to_string(joint.id));
    TB_THROW("So101Leader::Open(): no servo answered on '", config_.port, "' (ids ", FormatNameList(ids), " at ",
             config_.baud_rate, " baud); is the arm powered and the baud rate right?");
  }
  // LeRobot's ranges are in the frame of the offset that the file recorded: a reading (Actual - live offset) is
  // moved into it by (live offset - file offset). Isaac Teleop's compensate_homing shifts home and range by the
  // opposite, which is the same. A plain-text file records no offset. A servo that does not answer keeps the shift
  // it had (none at the first Open), as upstream assumes the offsets match.
  if (config_.calibration && config_.calibration->format == CalibrationFormat::kLeRobotJson) {
    for (Joint& joint : joints_) {
      std::uint8_t raw[2] = {0, 0};
      std::uint8_t error_bits = 0;
      if (bus_.Read(joint.id, reg::kHomingOffset, raw, error_bits) != ReplyOutcome::kOk) continue;
      joint.tick_shift = DecodeSignMagnitude(LoadU16(raw), kHomingOffsetSignBit) - joint.file_homing_offset;
    }
  }
  disconnected_ = false;
  has_read_ = false;
}

void So101Leader::TorqueOff() {
  const std::uint8_t zero[1] = {0};
  for (const Joint& joint : joints_) {
    for (int attempt = 0; attempt <= config_.max_retries; ++attempt) {
      if (bus_.Write(joint.id, reg::kTorqueEnable, zero) == ReplyOutcome::kOk) break;
    }
    // LeRobot unlocks EEPROM with torque off; harmless for a leader, and the calibration flow needs it.
    for (int attempt = 0; attempt <= config_.max_retries; ++attempt) {
      if (bus_.Write(joint.id, reg::kLock, zero) == ReplyOutcome::kOk) break;
    }
  }
}

void So101Leader::OnActivate() { TorqueOff(); }

void So101Leader::OnClose() { port_.Close(); }

bool So101Leader::TryReconnect(std::int64_t now_ns) {
  if (now_ns - last_reconnect_attempt_ns_ < static_cast<std::int64_t>(config_.reconnect_interval_ms) * 1'000'000) {
    return false;
  }
  last_reconnect_attempt_ns_ = now_ns;
  if (!port_.TryOpen(SerialPortConfig{config_.port, config_.baud_rate, true}, reconnect_error_)) return false;
  TorqueOff();  // a replugged arm was power-cycled: its servos may hold torque again
  disconnected_ = false;
  ++mutable_counters().reconnects;
  return true;
}

void So101Leader::FillFrame(std::int64_t now_ns, JointStateFrame& frame) const {
  // Assigning equal short strings and resizing within capacity does not allocate after the first frame.
  frame.device_id = config_.device_id;
  frame.joints.resize(kNumJoints);
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    JointSample& sample = frame.joints[i];
    sample.name = joints_[i].name;
    sample.position = positions_[i];
    sample.valid = valid_[i];
    sample.has_velocity = false;
    sample.has_effort = false;
  }
  frame.sample_time_ns = now_ns;
  frame.arrival_time_ns = now_ns;
}

ReadStatus So101Leader::OnRead(std::int64_t now_ns, JointStateFrame& frame) {
  // Rate limiting: no bus read this time (LeaderDevice counts it as a read that found no data).
  if (read_period_ns_ > 0 && has_read_ && now_ns - last_bus_read_ns_ < read_period_ns_) return ReadStatus::kNoData;
  devices::DeviceCounters& device_counters = mutable_counters();
  has_read_ = true;
  last_bus_read_ns_ = now_ns;

  auto disconnected = [&] {
    port_.Close();
    disconnected_ = true;
    valid_.fill(false);
    FillFrame(now_ns, frame);
    return ReadStatus::kDisconnected;
  };
  if (disconnected_ && !TryReconnect(now_ns)) return disconnected();

  std::array<bool, kNumJoints> got{};
  std::size_t num_requested = kNumJoints;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    request_ids_[i] = joints_[i].id;
    request_joints_[i] = i;
  }
  for (int attempt = 0; attempt <= config_.max_retries && num_requested > 0; ++attempt) {
    const std::span<const std::uint8_t> ids(request_ids_.data(), num_requested);
    const std::int64_t checksum_before = bus_.counters().checksum_errors;
    if (!bus_.SyncRead(reg::kPresentPosition, 2, ids, std::span(data_.data(), 2 * num_requested),
                       std::span(outcomes_.data(), num_requested), std::span(error_bits_.data(), num_requested))) {
      return disconnected();
    }
    device_counters.checksum_errors += bus_.counters().checksum_errors - checksum_before;
    std::size_t still_missing = 0;
    for (std::size_t k = 0; k < num_requested; ++k) {
      const std::size_t i = request_joints_[k];
      ServoCounters& servo = servo_counters_[i];
      if (attempt > 0) ++servo.retries;
      switch (outcomes_[k]) {
        case ReplyOutcome::kOk: {
          ++servo.replies;
          if (error_bits_[k] != 0) {
            ++servo.status_errors;
            servo.last_error_bits = error_bits_[k];
          }
          const int ticks = DecodeSignMagnitude(LoadU16(&data_[2 * k]), kPositionSignBit);
          positions_[i] = ToJointValue(joints_[i], ticks);
          got[i] = true;
          continue;
        }
        case ReplyOutcome::kTimeout:
          ++servo.timeouts;
          ++device_counters.timeouts;
          break;
        case ReplyOutcome::kBadChecksum: ++servo.checksum_errors; break;
        case ReplyOutcome::kBadLength: ++servo.bad_lengths; break;
        case ReplyOutcome::kDisconnected: return disconnected();
      }
      // Compact the retry list in place (k >= still_missing, so nothing unread is overwritten).
      request_ids_[still_missing] = request_ids_[k];
      request_joints_[still_missing] = i;
      ++still_missing;
    }
    num_requested = still_missing;
  }

  std::size_t num_valid = 0;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    valid_[i] = got[i];
    if (got[i]) {
      ++num_valid;
    } else {
      ++servo_counters_[i].invalid_frames;
    }
  }
  if (num_valid == 0) return ReadStatus::kNoData;  // every servo silent: the frame is left as it was
  FillFrame(now_ns, frame);
  return num_valid == kNumJoints ? ReadStatus::kOk : ReadStatus::kPartial;
}

}  // namespace tb::feetech
