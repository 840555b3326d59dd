#include "devices/feetech/angle_convention.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "devices/feetech/protocol.h"
#include "retarget/core/error.h"

namespace tb::feetech {
namespace {

constexpr double kIsaacRadiansPerTick = 2.0 * std::numbers::pi / kTicksPerTurn;
// LeRobot's DEGREES scale, 360 deg over its resolution - 1, in radians.
constexpr double kLeRobotRadiansPerTick = 2.0 * std::numbers::pi / kLeRobotMaxResolution;
constexpr double kDegreesToRadians = std::numbers::pi / 180.0;

void CheckRange(const MotorCalibration& motor, const char* caller) {
  TB_THROW_UNLESS(motor.range_min != motor.range_max, caller, ": motor '", motor.name, "': range_min == range_max (",
                  motor.range_min, "); LeRobot cannot normalise it either");
}

int ClampToEncoder(double ticks) {
  return static_cast<int>(std::clamp(std::round(ticks), 0.0, static_cast<double>(kMaxPositionTicks)));
}

}  // namespace

AngleConvention ParseAngleConvention(std::string_view name) {
  if (name == "isaac") return AngleConvention::kIsaac;
  if (name == "lerobot") return AngleConvention::kLeRobot;
  TB_THROW("ParseAngleConvention(): unknown angle convention '", name, "'; valid: [", kAngleConventionNames, "]");
}

std::string_view AngleConventionName(AngleConvention convention) {
  return convention == AngleConvention::kLeRobot ? "lerobot" : "isaac";
}

double LeRobotNormalize(int ticks, const MotorCalibration& motor, LeRobotNormMode mode) {
  CheckRange(motor, "LeRobotNormalize()");
  const int min = motor.range_min;
  const int max = motor.range_max;
  const bool inverted = motor.drive_mode != 0;  // Feetech's apply_drive_mode is True
  const int bounded = std::min(max, std::max(min, ticks));
  switch (mode) {
    case LeRobotNormMode::kRangeM100To100: {
      const double norm = static_cast<double>(bounded - min) / static_cast<double>(max - min) * 200.0 - 100.0;
      return inverted ? -norm : norm;
    }
    case LeRobotNormMode::kRange0To100: {
      const double norm = static_cast<double>(bounded - min) / static_cast<double>(max - min) * 100.0;
      return inverted ? 100.0 - norm : norm;
    }
    case LeRobotNormMode::kDegrees: {
      const double middle = static_cast<double>(min + max) / 2.0;
      return (static_cast<double>(ticks) - middle) * 360.0 / kLeRobotMaxResolution;
    }
  }
  TB_THROW("LeRobotNormalize(): unknown mode");
}

int LeRobotUnnormalize(double value, const MotorCalibration& motor, LeRobotNormMode mode) {
  CheckRange(motor, "LeRobotUnnormalize()");
  TB_THROW_UNLESS(std::isfinite(value), "LeRobotUnnormalize(): motor '", motor.name, "': value ", value,
                  " is not finite");
  const double min = motor.range_min;
  const double max = motor.range_max;
  const bool inverted = motor.drive_mode != 0;
  double ticks = 0.0;
  switch (mode) {
    case LeRobotNormMode::kRangeM100To100: {
      const double bounded = std::min(100.0, std::max(-100.0, inverted ? -value : value));
      ticks = (bounded + 100.0) / 200.0 * (max - min) + min;
      break;
    }
    case LeRobotNormMode::kRange0To100: {
      const double bounded = std::min(100.0, std::max(0.0, inverted ? 100.0 - value : value));
      ticks = bounded / 100.0 * (max - min) + min;
      break;
    }
    case LeRobotNormMode::kDegrees: {
      const double middle = (min + max) / 2.0;
      ticks = value * kLeRobotMaxResolution / 360.0 + middle;
      break;
    }
  }
  // Python's int(): toward zero. Only DEGREES (unclamped) can leave int's range.
  const double truncated = std::trunc(ticks);
  TB_THROW_UNLESS(truncated >= std::numeric_limits<int>::min() && truncated <= std::numeric_limits<int>::max(),
                  "LeRobotUnnormalize(): motor '", motor.name, "': value ", value, " gives ticks beyond int");
  return static_cast<int>(truncated);
}

JointConversion::JointConversion() {
  motor_.range_min = 0;
  motor_.range_max = kMaxPositionTicks;
}

JointConversion::JointConversion(const MotorCalibration& motor, bool is_gripper, AngleConvention convention)
    : convention_(convention), gripper_(is_gripper), motor_(motor) {
  TB_THROW_UNLESS(convention != AngleConvention::kLeRobot || !motor.home_ticks.has_value(), "JointConversion(): motor '",
                  motor.name, "': the lerobot convention needs a LeRobot calibration (JSON); a plain-text one's "
                  "home_ticks and sign have no LeRobot meaning");
  CheckRange(motor, "JointConversion()");
  sign_ = motor.drive_mode != 0 ? -1 : 1;
  // Isaac Teleop: the file's home_ticks, or for a LeRobot file the range's middle by integer division
  // (so101_leader_plugin.cpp, load_lerobot_calibration).
  home_ = motor.home_ticks.value_or((motor.range_min + motor.range_max) / 2);
}

double JointConversion::ToRadians(int ticks) const {
  if (convention_ == AngleConvention::kIsaac) {
    return sign_ * (std::clamp(ticks, motor_.range_min, motor_.range_max) - home_) * kIsaacRadiansPerTick;
  }
  if (!gripper_) return LeRobotNormalize(ticks, motor_, LeRobotNormMode::kDegrees) * kDegreesToRadians;
  const double percent = LeRobotNormalize(ticks, motor_, LeRobotNormMode::kRange0To100);
  return (percent / 100.0 - 0.5) * (motor_.range_max - motor_.range_min) * kLeRobotRadiansPerTick;
}

int JointConversion::ToTicks(double radians) const {
  if (!std::isfinite(radians)) return home_;  // nothing a servo could report: its zero pose
  const double min = motor_.range_min;
  const double max = motor_.range_max;
  if (convention_ == AngleConvention::kIsaac) {
    const double ticks = home_ + sign_ * radians / kIsaacRadiansPerTick;
    return ClampToEncoder(std::clamp(ticks, min, max));
  }
  if (!gripper_) return ClampToEncoder(radians / kLeRobotRadiansPerTick + (min + max) / 2.0);
  // The gripper's percent, then the tick it stands for (LeRobot's _unnormalize, rounded rather than truncated).
  const double percent = radians / ((max - min) * kLeRobotRadiansPerTick) * 100.0 + 50.0;
  const double fraction = std::clamp((motor_.drive_mode != 0 ? 100.0 - percent : percent) / 100.0, 0.0, 1.0);
  return ClampToEncoder(min + fraction * (max - min));
}

}  // namespace tb::feetech
