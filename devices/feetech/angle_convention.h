#pragma once

// Servo ticks -> joint values, in one of two conventions, and LeRobot's own normalisation modes.
//
// The device layer reports every SO-101 joint in radians, the gripper included (Isaac Teleop's plugin convention).
// Two rules turn a tick into those radians:
//
//   isaac (the default): Isaac Teleop's so101_leader plugin (NVIDIA/IsaacTeleop@eb2cbd57:
//     src/plugins/so101_leader/so101_leader_plugin.cpp, read_hardware):
//       rad = sign * (clamp(ticks, range_min, range_max) - home) * 2pi / 4096
//     with home = the file's home_ticks (plain-text .calib) or floor((range_min + range_max) / 2) (LeRobot JSON), and
//     sign = -1 for drive_mode 1 (or a negative .calib sign). Every joint, gripper included.
//
//   lerobot: what LeRobot itself reports for the same ticks (huggingface/lerobot@7427f318:
//     src/lerobot/motors/motors_bus.py, _normalize; its SO leader reads the body joints in DEGREES and the gripper in
//     RANGE_0_100, src/lerobot/teleoperators/so_leader/so_leader.py), expressed in radians:
//       body joints: LeRobot's DEGREES value, deg = (ticks - (range_min + range_max) / 2) * 360 / 4095 (float
//         midpoint, no clamp, drive_mode ignored, as LeRobot does), times pi / 180;
//       gripper: LeRobot's RANGE_0_100 value p (clamped to the range, 100 - p for drive_mode 1), as the angle of the
//         gripper's travel that p stands for: rad = (p / 100 - 1/2) * (range_max - range_min) * 2pi / 4095, i.e.
//         0 % is range_min's DEGREES angle and 100 % range_max's. Why this and not DEGREES on the gripper too: the
//         percent is what LeRobot reports for the gripper, clamped and with its drive_mode; this keeps exactly that
//         information (p = 100 * rad / ((range_max - range_min) * 2pi / 4095) + 50, exactly) while staying radians
//         about the range's middle, so inside the range (drive_mode 0) it equals the DEGREES formula and differs
//         from the Isaac rule by at most 0.09 deg, and a pipeline's gripper_open/gripper_close carry over.
//
// Differences between the two on the same ticks (tests/devices/angle_convention_test.cc): inside the range at most
// 0.088 deg (the 4095/4096 scale and the half-tick midpoint); beyond the range the Isaac rule clamps and LeRobot's
// DEGREES does not, so they differ by the distance beyond (360/4095 deg a tick: 13.5 deg for LeRobot's fixture
// elbow_flex, range 154..2334, at tick 0); and drive_mode 1 negates the Isaac value only.

#include <string_view>

#include "devices/feetech/calibration.h"

namespace tb::feetech {

enum class AngleConvention { kIsaac, kLeRobot };

/// The names, for messages and help.
inline constexpr std::string_view kAngleConventionNames = "isaac, lerobot";

/// "isaac" or "lerobot". @throws std::exception naming the value and the valid names.
AngleConvention ParseAngleConvention(std::string_view name);
std::string_view AngleConventionName(AngleConvention convention);

/// LeRobot's MotorNormMode values that an SO leader uses.
enum class LeRobotNormMode {
  kRangeM100To100,  ///< RANGE_M100_100: the body joints with use_degrees = False (older LeRobot releases)
  kRange0To100,     ///< RANGE_0_100: the gripper
  kDegrees,         ///< DEGREES: the body joints at HEAD (use_degrees = True)
};

/// LeRobot's resolution - 1 for the STS3215 (model_resolution_table: 4096).
inline constexpr int kLeRobotMaxResolution = 4095;

/// LeRobot's _normalize of one motor, exactly (same operations in the same order, in double as Python's float):
///   RANGE_M100_100: n = (clamp(t) - min) / (max - min) * 200 - 100, -n for drive_mode 1
///   RANGE_0_100:    n = (clamp(t) - min) / (max - min) * 100, 100 - n for drive_mode 1
///   DEGREES:        (t - (min + max) / 2) * 360 / 4095, no clamp, drive_mode ignored
/// @throws std::exception naming the motor if range_min == range_max (LeRobot raises too).
double LeRobotNormalize(int ticks, const MotorCalibration& motor, LeRobotNormMode mode);

/// LeRobot's _unnormalize of one motor, exactly, with Python's int() truncation toward zero:
///   RANGE_M100_100: u = -x for drive_mode 1; int((clamp(u, -100, 100) + 100) / 200 * (max - min) + min)
///   RANGE_0_100:    u = 100 - x for drive_mode 1; int(clamp(u, 0, 100) / 100 * (max - min) + min)
///   DEGREES:        int(x * 4095 / 360 + (min + max) / 2), no clamp
/// @throws std::exception naming the motor for range_min == range_max, a value that is not finite, or a result
/// outside int.
int LeRobotUnnormalize(double value, const MotorCalibration& motor, LeRobotNormMode mode);

/// One joint's rule, resolved once from its calibration: ticks (in the calibration's frame) -> radians, and the
/// inverse that an emulated servo uses to report a joint value. No allocation after construction.
class JointConversion {
 public:
  /// Isaac Teleop's defaults without a calibration: home 2048, range 0..4095, sign +1.
  JointConversion();
  /// @throws std::exception naming the motor for the lerobot convention with a plain-text calibration motor (its
  /// home_ticks and sign have no LeRobot meaning).
  JointConversion(const MotorCalibration& motor, bool is_gripper, AngleConvention convention);

  double ToRadians(int ticks) const;
  /// The tick nearest to reading `radians` (within [range_min, range_max] where the rule clamps; within the
  /// encoder's 0..4095 everywhere): ToRadians(ToTicks(x)) is within one tick of x for every x the rule can reach.
  int ToTicks(double radians) const;

  AngleConvention convention() const { return convention_; }
  int home_ticks() const { return home_; }

 private:
  AngleConvention convention_ = AngleConvention::kIsaac;
  bool gripper_ = false;
  MotorCalibration motor_;
  int sign_ = 1;
  int home_ = 2048;
};

}  // namespace tb::feetech
