// libFuzzer target for Isaac Teleop's plain-text calibration reader (devices/feetech/calibration.h,
// ParseCalibrationText): any byte string. The parser must either return a calibration or throw a std::exception --
// never crash, read out of bounds or loop -- and a calibration it returns must be what its documentation promises:
// the six SO-101 joints in bus order (a joint the file does not name keeps upstream's defaults), each with a servo
// id in 0..kMaxServoId that no other joint has, drive_mode 0 or 1, home_ticks in 0..4095, an increasing range inside
// 0..4095 and no homing offset; and it must survive a round trip through CalibrationToText.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>

#include "devices/feetech/calibration.h"
#include "devices/feetech/protocol.h"

namespace {

// Aborts (a finding) with `what` unless `ok`.
void Require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "calibration_text_fuzz: %s\n", what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tb::feetech;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Calibration parsed;
  try {
    parsed = ParseCalibrationText(text, "fuzz.calib");
  } catch (const std::exception&) {
    return 0;  // rejected file: the expected outcome for most fuzz inputs
  }
  Require(parsed.format == CalibrationFormat::kIsaacText, "the format is not Isaac Teleop's text");
  Require(parsed.motors.size() == kSo101JointNames.size(), "not one motor per SO-101 joint");
  for (std::size_t i = 0; i < parsed.motors.size(); ++i) {
    const MotorCalibration& motor = parsed.motors[i];
    Require(motor.name == kSo101JointNames[i], "a motor out of the SO-101 joint order");
    Require(motor.id >= 0 && motor.id <= kMaxServoId, "a servo id outside 0..kMaxServoId");
    Require(motor.drive_mode == 0 || motor.drive_mode == 1, "a drive_mode other than 0 or 1");
    Require(motor.home_ticks.has_value() && *motor.home_ticks >= 0 && *motor.home_ticks <= 4095,
            "home_ticks missing or outside 0..4095");
    Require(motor.range_min >= 0 && motor.range_max <= 4095 && motor.range_min < motor.range_max,
            "a range that is not increasing inside 0..4095");
    Require(motor.homing_offset == 0, "a homing offset, which the text format does not record");
    for (std::size_t j = 0; j < i; ++j) Require(parsed.motors[j].id != motor.id, "two joints share a servo id");
  }
  // What was accepted writes back and reads again to the same thing (exceptions here escape: a finding).
  const std::string written = CalibrationToText(parsed);
  const Calibration again = ParseCalibrationText(written, "again.calib");
  Require(again.warnings.empty(), "the written file has a line the reader skips");
  if (CalibrationToText(again) != written) {
    std::fprintf(stderr, "calibration_text_fuzz: the round trip changed the calibration:\n%s", written.c_str());
    std::abort();
  }
  return 0;
}
