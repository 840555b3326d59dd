#pragma once

// SO-101 leader calibration in LeRobot's JSON format, and the calibration flow that produces it.
//
// File shape (as LeRobot writes it, indent 4, all integers):
//   { "shoulder_pan": {"id": 1, "drive_mode": 0, "homing_offset": -33, "range_min": 743, "range_max": 3458}, ... }
// `homing_offset` is the value in the servo's Homing_Offset register (31); the ranges are ticks in the servo's homed
// frame (Present_Position = Actual - Homing_Offset).

#include <array>
#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/core/joint_state.h"

namespace tb::feetech {

class FeetechBus;

using tb::kSo101JointNames;  // retarget/core/joint_state.h

struct MotorCalibration {
  std::string name;
  int id = 0;
  int drive_mode = 0;     ///< 0 = not inverted, 1 = inverted (the joint's sign flips)
  int homing_offset = 0;  ///< ticks, in [-2047, 2047]
  int range_min = 0;      ///< ticks, homed frame
  int range_max = 4095;   ///< ticks, homed frame
};

struct Calibration {
  std::vector<MotorCalibration> motors;
  /// The motor named `name`, or nullptr.
  const MotorCalibration* Find(std::string_view name) const;
};

/// Upstream's defaults with no file: ids 1..6, drive_mode 0, offset 0, range 0..4095.
Calibration DefaultSo101Calibration();

/// Parses LeRobot calibration JSON; `source` names the file in messages. Refused: a motor or key written twice, two
/// motors with one id, and a key a LeRobot calibration does not have.
/// @throws std::exception naming the source and motor for malformed JSON, a missing or non-integer field, or an
/// invalid value (range_min >= range_max, a range outside 0..4095, |homing_offset| > 2047).
Calibration ParseCalibrationJson(std::string_view text, const std::string& source);
/// Reads and parses a file. @throws std::exception naming the file.
Calibration LoadCalibrationFile(const std::string& path);
/// LeRobot-style JSON (indent 4, motors in the order given).
std::string CalibrationToJson(const Calibration& calibration);
/// Writes the JSON to a temporary file next to `path` and renames it into place, so a reader never sees a
/// half-written file. @throws std::exception naming the path.
void SaveCalibrationFile(const Calibration& calibration, const std::string& path);

/// The calibration flow's configuration.
struct CalibrationFlowConfig {
  std::array<std::uint8_t, 6> servo_ids = {1, 2, 3, 4, 5, 6};
  /// Joints whose range is set to the full turn instead of swept (LeRobot: wrist_roll, which turns freely).
  std::vector<std::string> full_turn_joints = {"wrist_roll"};
  int homing_samples = 8;     ///< reads averaged for the middle pose
  int sweep_interval_ms = 10; ///< time between reads while sweeping
  /// The smallest swept range accepted (ticks; 200 = 17.6 deg). Every SO-101 joint spans well over 90 deg, so a
  /// narrower range means the joint was hardly moved, and its calibration would clamp the arm to that sliver.
  int min_sweep_range_ticks = 200;
};

/// What the flow asks of its user (a terminal, or a script in tests).
struct CalibrationUser {
  /// Shows `message` and returns when the user is ready (e.g. after Enter).
  std::function<void(std::string_view message)> wait_until_ready;
  /// Shows `message` once; then called repeatedly while sweeping, returns true when the user is done.
  std::function<void(std::string_view message)> begin_sweep;
  std::function<bool()> sweep_done;
};

/// LeRobot's flow: torque off and unlock every servo; the user holds the arm in the middle of its range; the
/// homing offsets are reset, the middle pose read, and Homing_Offset = position - 2047 written so that pose reads
/// 2047; then the user sweeps every joint and the minimum and maximum positions seen become the ranges (written to
/// the servos' position limits too). Progress goes to `log`.
/// @throws std::exception naming the port and servo if a servo does not answer or a joint was not moved.
Calibration RunCalibrationFlow(FeetechBus& bus, const CalibrationFlowConfig& config, const CalibrationUser& user,
                               std::ostream& log);

}  // namespace tb::feetech
