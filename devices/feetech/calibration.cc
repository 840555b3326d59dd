#include "devices/feetech/calibration.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "devices/feetech/bus.h"
#include "devices/feetech/protocol.h"
#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"
#include "retarget/core/read_file.h"

namespace tb::feetech {
namespace {

// LeRobot's half-turn homing: the middle pose reads int(4095 / 2).
constexpr int kHalfTurnTicks = 2047;
constexpr int kMaxHomingOffset = 2047;

void Validate(const MotorCalibration& motor, const std::string& source) {
  TB_THROW_UNLESS(motor.id >= 0 && motor.id <= kMaxServoId, source, ": motor '", motor.name, "': id ", motor.id,
                  " is outside [0, ", int{kMaxServoId}, "]");
  TB_THROW_UNLESS(motor.drive_mode == 0 || motor.drive_mode == 1, source, ": motor '", motor.name,
                  "': drive_mode ", motor.drive_mode, " is not 0 or 1");
  TB_THROW_UNLESS(std::abs(motor.homing_offset) <= kMaxHomingOffset, source, ": motor '", motor.name,
                  "': homing_offset ", motor.homing_offset, " is outside [-2047, 2047]");
  TB_THROW_UNLESS(motor.range_min >= 0 && motor.range_max <= kMaxPositionTicks && motor.range_min < motor.range_max,
                  source, ": motor '", motor.name, "': range [", motor.range_min, ", ", motor.range_max,
                  "] is not an increasing range inside [0, 4095]");
}

std::string PortName(FeetechBus& bus) { return "'" + bus.port().path() + "'"; }

}  // namespace

const MotorCalibration* Calibration::Find(std::string_view name) const {
  for (const MotorCalibration& motor : motors) {
    if (motor.name == name) return &motor;
  }
  return nullptr;
}

Calibration DefaultSo101Calibration() {
  Calibration calibration;
  for (std::size_t i = 0; i < kSo101JointNames.size(); ++i) {
    calibration.motors.push_back({std::string(kSo101JointNames[i]), static_cast<int>(i + 1), 0, 0, 0,
                                  kMaxPositionTicks});
  }
  return calibration;
}

Calibration ParseCalibrationJson(std::string_view text, const std::string& source) {
  const std::string where = "ParseCalibrationJson(): '" + source + "'";
  // nlohmann keeps the last of two equal keys without a word; the callback sees every key, so a motor (or a field)
  // written twice is refused instead of one copy silently winning.
  std::vector<std::set<std::string>> keys_by_depth;
  std::string duplicate;
  const auto find_duplicates = [&](int /*depth*/, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    if (event == nlohmann::json::parse_event_t::object_start) keys_by_depth.emplace_back();
    if (event == nlohmann::json::parse_event_t::object_end && !keys_by_depth.empty()) keys_by_depth.pop_back();
    if (event == nlohmann::json::parse_event_t::key && !keys_by_depth.empty() &&
        !keys_by_depth.back().insert(parsed.get<std::string>()).second && duplicate.empty()) {
      duplicate = parsed.get<std::string>();
    }
    return true;
  };
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text, find_duplicates);
  } catch (const nlohmann::json::parse_error& e) {
    TB_THROW(where, ": not valid JSON: ", e.what());
  }
  TB_THROW_UNLESS(duplicate.empty(), where, ": key '", duplicate, "' appears twice in one object");
  TB_THROW_UNLESS(json.is_object(), where, ": expected an object of motors, got ", json.type_name());
  static constexpr std::array<std::string_view, 5> kFields = {"id", "drive_mode", "homing_offset", "range_min",
                                                              "range_max"};
  Calibration calibration;
  std::set<int> ids;
  for (const auto& item : json.items()) {
    // Named references rather than a structured binding: the lambda below captures them, which clang only allows
    // for structured bindings from version 16.
    const std::string& name = item.key();
    const nlohmann::json& value = item.value();
    TB_THROW_UNLESS(value.is_object(), where, ": motor '", name, "' is not an object");
    for (const auto& [key, field_value] : value.items()) {
      TB_THROW_UNLESS(std::find(kFields.begin(), kFields.end(), key) != kFields.end(), where, ": motor '", name,
                      "': unknown key '", key, "'; a LeRobot calibration has ", FormatNameList(kFields));
    }
    auto field = [&](std::string_view key) {
      const auto it = value.find(key);
      TB_THROW_UNLESS(it != value.end(), where, ": motor '", name, "' has no '", key, "'");
      TB_THROW_UNLESS(it->is_number_integer(), where, ": motor '", name, "': '", key, "' is not an integer");
      // Read by its own sign: 2^64 - 1 read as a signed value would pass as -1.
      const bool in_range = it->is_number_unsigned()
                                ? it->get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<int>::max())
                                : it->get<std::int64_t>() >= std::numeric_limits<int>::min() &&
                                      it->get<std::int64_t>() <= std::numeric_limits<int>::max();
      TB_THROW_UNLESS(in_range, where, ": motor '", name, "': '", key, "' ", it->dump(), " is out of range");
      return static_cast<int>(it->get<std::int64_t>());
    };
    MotorCalibration motor;
    motor.name = name;
    motor.id = field("id");
    motor.drive_mode = field("drive_mode");
    motor.homing_offset = field("homing_offset");
    motor.range_min = field("range_min");
    motor.range_max = field("range_max");
    Validate(motor, where);
    TB_THROW_UNLESS(ids.insert(motor.id).second, where, ": motor '", name, "': id ", motor.id,
                    " is already another motor's; every servo on a bus has its own id");
    calibration.motors.push_back(std::move(motor));
  }
  return calibration;
}

Calibration LoadCalibrationFile(const std::string& path) {
  return ParseCalibrationJson(ReadRegularFile(path, kMaxConfigFileBytes, "LoadCalibrationFile()", "calibration"),
                              path);
}

std::string CalibrationToJson(const Calibration& calibration) {
  // nlohmann's object sorts keys; LeRobot files list motors in bus order, so ordered_json keeps ours.
  nlohmann::ordered_json json = nlohmann::ordered_json::object();
  for (const MotorCalibration& motor : calibration.motors) {
    json[motor.name] = {{"id", motor.id},
                        {"drive_mode", motor.drive_mode},
                        {"homing_offset", motor.homing_offset},
                        {"range_min", motor.range_min},
                        {"range_max", motor.range_max}};
  }
  return json.dump(4) + "\n";
}

void SaveCalibrationFile(const Calibration& calibration, const std::string& path) {
  WriteFileAtomically(path, CalibrationToJson(calibration), "SaveCalibrationFile()");
}

Calibration RunCalibrationFlow(FeetechBus& bus, const CalibrationFlowConfig& config, const CalibrationUser& user,
                               std::ostream& log) {
  constexpr std::size_t kN = 6;
  const std::span<const std::uint8_t> ids(config.servo_ids);
  auto write_byte = [&](std::size_t i, std::uint8_t address, std::uint8_t value, const char* what) {
    const std::uint8_t data[1] = {value};
    ReplyOutcome outcome = ReplyOutcome::kTimeout;
    for (int attempt = 0; attempt < 3 && outcome != ReplyOutcome::kOk; ++attempt) {
      outcome = bus.Write(ids[i], address, data);
    }
    TB_THROW_UNLESS(outcome == ReplyOutcome::kOk, "RunCalibrationFlow(): ", PortName(bus), ": servo ",
                    int{ids[i]}, " (", kSo101JointNames[i], ") did not acknowledge ", what, ": ",
                    ReplyOutcomeName(outcome));
  };
  auto write_word = [&](std::size_t i, std::uint8_t address, std::uint16_t value, const char* what) {
    std::uint8_t data[2];
    StoreU16(value, data);
    ReplyOutcome outcome = ReplyOutcome::kTimeout;
    for (int attempt = 0; attempt < 3 && outcome != ReplyOutcome::kOk; ++attempt) {
      outcome = bus.Write(ids[i], address, data);
    }
    TB_THROW_UNLESS(outcome == ReplyOutcome::kOk, "RunCalibrationFlow(): ", PortName(bus), ": servo ",
                    int{ids[i]}, " (", kSo101JointNames[i], ") did not acknowledge ", what, ": ",
                    ReplyOutcomeName(outcome));
  };
  // One SYNC READ of every position; a servo that misses it is retried, then reported.
  std::array<std::uint8_t, kN * 2> data{};
  std::array<ReplyOutcome, kN> outcomes{};
  std::array<std::uint8_t, kN> error_bits{};
  auto read_positions = [&](std::array<int, kN>& ticks, std::array<bool, kN>& ok) {
    TB_THROW_UNLESS(bus.SyncRead(reg::kPresentPosition, 2, ids, data, outcomes, error_bits),
                    "RunCalibrationFlow(): ", PortName(bus), " went away");
    for (std::size_t i = 0; i < kN; ++i) {
      ok[i] = outcomes[i] == ReplyOutcome::kOk;
      if (ok[i]) ticks[i] = DecodeSignMagnitude(LoadU16(&data[2 * i]), kPositionSignBit);
    }
  };

  for (std::size_t i = 0; i < kN; ++i) {
    write_byte(i, reg::kTorqueEnable, 0, "torque off");
    write_byte(i, reg::kLock, 0, "unlock");
  }
  user.wait_until_ready("Move the arm to the middle of its range of motion, then press Enter.");
  for (std::size_t i = 0; i < kN; ++i) write_word(i, reg::kHomingOffset, 0, "Homing_Offset = 0");
  std::array<std::int64_t, kN> sums{};
  std::array<int, kN> counts{};
  for (int sample = 0; sample < config.homing_samples; ++sample) {
    std::array<int, kN> ticks{};
    std::array<bool, kN> ok{};
    read_positions(ticks, ok);
    for (std::size_t i = 0; i < kN; ++i) {
      if (ok[i]) {
        sums[i] += ticks[i];
        ++counts[i];
      }
    }
  }
  Calibration calibration;
  for (std::size_t i = 0; i < kN; ++i) {
    TB_THROW_UNLESS(counts[i] > 0, "RunCalibrationFlow(): ", PortName(bus), ": servo ", int{ids[i]}, " (",
                    kSo101JointNames[i], ") did not report its position");
    const int middle = static_cast<int>((sums[i] + counts[i] / 2) / counts[i]);
    const int offset = std::clamp(middle - kHalfTurnTicks, -kMaxHomingOffset, kMaxHomingOffset);
    write_word(i, reg::kHomingOffset, EncodeSignMagnitude(offset, kHomingOffsetSignBit), "Homing_Offset");
    calibration.motors.push_back({std::string(kSo101JointNames[i]), ids[i], 0, offset, kHalfTurnTicks,
                                  kHalfTurnTicks});
  }
  log << "homing offsets written; the middle pose now reads " << kHalfTurnTicks << "\n";

  user.begin_sweep("Move every joint through its whole range of motion, then press Enter.");
  std::int64_t sweeps = 0;
  do {
    std::array<int, kN> ticks{};
    std::array<bool, kN> ok{};
    read_positions(ticks, ok);
    for (std::size_t i = 0; i < kN; ++i) {
      if (!ok[i]) continue;
      MotorCalibration& motor = calibration.motors[i];
      motor.range_min = std::min(motor.range_min, ticks[i]);
      motor.range_max = std::max(motor.range_max, ticks[i]);
    }
    ++sweeps;
    std::this_thread::sleep_for(std::chrono::milliseconds(config.sweep_interval_ms));
  } while (!user.sweep_done());
  log << "sweep: " << sweeps << " reads\n";

  for (std::size_t i = 0; i < kN; ++i) {
    MotorCalibration& motor = calibration.motors[i];
    if (std::find(config.full_turn_joints.begin(), config.full_turn_joints.end(), motor.name) !=
        config.full_turn_joints.end()) {
      motor.range_min = 0;
      motor.range_max = kMaxPositionTicks;
    }
    const int swept = motor.range_max - motor.range_min;
    TB_THROW_UNLESS(swept >= config.min_sweep_range_ticks, "RunCalibrationFlow(): ", PortName(bus), ": joint '",
                    motor.name, "' (servo ", motor.id, ") moved only ", swept, " ticks (",
                    swept * 360.0 / (kMaxPositionTicks + 1), " deg) during the sweep; a range needs at least ",
                    config.min_sweep_range_ticks, ": move every joint from end to end (a longer sweep)");
    write_word(i, reg::kMinPositionLimit, static_cast<std::uint16_t>(motor.range_min), "Min_Position_Limit");
    write_word(i, reg::kMaxPositionLimit, static_cast<std::uint16_t>(motor.range_max), "Max_Position_Limit");
    log << "  " << motor.name << ": id " << motor.id << ", homing_offset " << motor.homing_offset << ", range ["
        << motor.range_min << ", " << motor.range_max << "]\n";
  }
  return calibration;
}

}  // namespace tb::feetech
