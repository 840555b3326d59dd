// libFuzzer target for the Feetech calibration reader (devices/feetech/calibration.h, LeRobot's JSON format): any
// byte string. ParseCalibrationJson must either return a calibration or throw a std::exception -- never crash,
// read out of bounds or loop -- and a calibration it returns must satisfy the validation it documents (an id in
// 0..kMaxServoId, drive_mode 0 or 1, a range in 0..4095 with range_min < range_max, |homing_offset| <= 2047) and
// survive a round trip through CalibrationToJson.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>

#include "devices/feetech/calibration.h"
#include "devices/feetech/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tb::feetech;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Calibration parsed;
  try {
    parsed = ParseCalibrationJson(text, "fuzz.json");
  } catch (const std::exception&) {
    return 0;  // rejected file: the expected outcome for most fuzz inputs
  }
  for (const MotorCalibration& motor : parsed.motors) {
    if (motor.range_min < 0 || motor.range_max > 4095 || motor.range_min >= motor.range_max) std::abort();
    if (motor.id < 0 || motor.id > kMaxServoId || (motor.drive_mode != 0 && motor.drive_mode != 1)) std::abort();
    if (motor.homing_offset < -2047 || motor.homing_offset > 2047) std::abort();
    if (parsed.Find(motor.name) == nullptr) std::abort();
  }
  // What was accepted writes back and reads again to the same thing (exceptions here escape: a finding).
  const std::string json = CalibrationToJson(parsed);
  const Calibration again = ParseCalibrationJson(json, "again.json");
  if (CalibrationToJson(again) != json) {
    std::fprintf(stderr, "calibration_fuzz: the round trip changed the calibration:\n%s", json.c_str());
    std::abort();
  }
  return 0;
}
