#include "devices/feetech/calibration.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

constexpr int kHalfTurnTicks = kHomedMiddleTicks;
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

// Isaac Teleop's defaults for a joint a plain-text file does not name (so101_leader_plugin.cpp, the constructor).
constexpr int kIsaacDefaultHomeTicks = 2048;
constexpr std::string_view kTextColumns = "name servo_id sign home_ticks [range_min range_max]";

bool EndsWith(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

// A whole token as an integer (an optional '+' as istream's >> takes), or nullopt.
std::optional<int> ParseInteger(std::string_view token) {
  if (token.starts_with('+')) token.remove_prefix(1);
  int value = 0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (error != std::errc() || end != token.data() + token.size() || token.empty()) return std::nullopt;
  return value;
}

// A whole token as a finite number, or nullopt.
std::optional<double> ParseNumber(std::string_view token) {
  const std::string text(token);
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno != 0 || !std::isfinite(value)) return std::nullopt;
  return value;
}

// The whitespace-separated tokens of one line (istream's whitespace: a '\r' of a CRLF file is one too).
std::vector<std::string_view> SplitColumns(std::string_view line) {
  constexpr std::string_view kSpace = " \t\r\v\f";
  std::vector<std::string_view> columns;
  std::size_t at = line.find_first_not_of(kSpace);
  while (at != std::string_view::npos) {
    const std::size_t end = line.find_first_of(kSpace, at);
    columns.push_back(line.substr(at, end == std::string_view::npos ? std::string_view::npos : end - at));
    at = end == std::string_view::npos ? end : line.find_first_not_of(kSpace, end);
  }
  return columns;
}

// An environment variable, or empty when unset (an empty value counts as unset).
std::string Environment(const char* name) {
  const char* value = std::getenv(name);
  return value == nullptr ? std::string() : std::string(value);
}

// Python's os.path.expanduser for the forms an environment variable takes: "~" and "~/...".
std::filesystem::path ExpandUser(const std::string& path) {
  if (path != "~" && !path.starts_with("~/")) return path;
  const std::string home = Environment("HOME");
  TB_THROW_UNLESS(!home.empty(), "LeRobotCalibrationCandidates(): '", path, "' starts with ~ but HOME is not set");
  return std::filesystem::path(home) / path.substr(std::min<std::size_t>(path.size(), 2));
}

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
  calibration.format = CalibrationFormat::kLeRobotJson;
  calibration.source = source;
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

Calibration ParseCalibrationText(std::string_view text, const std::string& source) {
  Calibration calibration = DefaultSo101Calibration();
  calibration.format = CalibrationFormat::kIsaacText;
  calibration.source = source;
  for (MotorCalibration& motor : calibration.motors) motor.home_ticks = kIsaacDefaultHomeTicks;
  std::array<int, kSo101JointNames.size()> line_of{};  // the line that named each joint; 0: its default
  int line_number = 0;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    std::string_view line = text.substr(at, end - at);
    at = end + 1;
    ++line_number;
    line = line.substr(0, line.find('#'));  // '#' starts a comment, anywhere on the line
    const std::vector<std::string_view> columns = SplitColumns(line);
    if (columns.empty()) continue;
    const std::string where = internal::Concat("ParseCalibrationText(): ", source, ":", line_number, ": ");
    TB_THROW_UNLESS(columns.size() == 4 || columns.size() == 6, where, "expected '", kTextColumns, "', got ",
                    columns.size(), columns.size() == 1 ? " column" : " columns",
                    columns.size() == 5 ? " (a range needs both range_min and range_max)" : "");
    const std::string_view name = columns[0];
    const std::optional<int> id = ParseInteger(columns[1]);
    TB_THROW_UNLESS(id && *id >= 0 && *id <= kMaxServoId, where, "servo_id '", columns[1],
                    "' is not an integer in [0, ", int{kMaxServoId}, "]");
    const std::optional<double> sign = ParseNumber(columns[2]);
    TB_THROW_UNLESS(sign.has_value(), where, "sign '", columns[2], "' is not a number (negative: inverted)");
    const std::optional<int> home = ParseInteger(columns[3]);
    TB_THROW_UNLESS(home && *home >= 0 && *home <= kMaxPositionTicks, where, "home_ticks '", columns[3],
                    "' is not an integer in [0, 4095]");
    int range_min = 0;
    int range_max = kMaxPositionTicks;
    if (columns.size() == 6) {
      const std::optional<int> low = ParseInteger(columns[4]);
      const std::optional<int> high = ParseInteger(columns[5]);
      TB_THROW_UNLESS(low && high, where, "range '", columns[4], " ", columns[5], "' is not two integers");
      // Upstream's validity rule; where upstream then silently takes 0..4095, this is an error.
      TB_THROW_UNLESS(*low >= 0 && *high <= kMaxPositionTicks && *low < *high, where, "range [", *low, ", ", *high,
                      "] is not an increasing range inside [0, 4095]");
      range_min = *low;
      range_max = *high;
    }
    const auto joint = std::find(kSo101JointNames.begin(), kSo101JointNames.end(), name);
    if (joint == kSo101JointNames.end()) {
      calibration.warnings.push_back(internal::Concat(source, ":", line_number, ": unknown joint '", name,
                                                      "' skipped; the SO-101 joints are ",
                                                      FormatNameList(kSo101JointNames)));
      continue;
    }
    const auto index = static_cast<std::size_t>(joint - kSo101JointNames.begin());
    TB_THROW_UNLESS(line_of[index] == 0, where, "joint '", name, "' is already calibrated on line ", line_of[index]);
    line_of[index] = line_number;
    MotorCalibration& motor = calibration.motors[index];
    motor.id = *id;
    motor.drive_mode = *sign < 0.0 ? 1 : 0;  // upstream: a sign below 0 is -1, anything else +1
    motor.home_ticks = *home;
    motor.range_min = range_min;
    motor.range_max = range_max;
  }
  TB_THROW_UNLESS(std::any_of(line_of.begin(), line_of.end(), [](int line) { return line != 0; }),
                  "ParseCalibrationText(): ", source, ": names no joint; expected lines '", kTextColumns,
                  "' for the SO-101 joints ", FormatNameList(kSo101JointNames));
  // Two joints on one servo id would read the same servo: refused, naming where each id came from.
  for (std::size_t i = 0; i < calibration.motors.size(); ++i) {
    for (std::size_t j = i + 1; j < calibration.motors.size(); ++j) {
      if (calibration.motors[i].id != calibration.motors[j].id) continue;
      const auto origin = [&](std::size_t k) {
        return line_of[k] != 0 ? internal::Concat("line ", line_of[k]) : std::string("its default: index + 1");
      };
      TB_THROW("ParseCalibrationText(): ", source, ":", std::max(line_of[i], line_of[j]), ": servo id ",
               calibration.motors[i].id, " is both '", calibration.motors[i].name, "''s (", origin(i), ") and '",
               calibration.motors[j].name, "''s (", origin(j), "); every servo on a bus has its own id");
    }
  }
  return calibration;
}

bool IsJsonCalibrationPath(std::string_view path) { return EndsWith(path, ".json"); }

Calibration LoadCalibrationFile(const std::string& path) {
  const std::string text = ReadRegularFile(path, kMaxConfigFileBytes, "LoadCalibrationFile()", "calibration");
  return IsJsonCalibrationPath(path) ? ParseCalibrationJson(text, path) : ParseCalibrationText(text, path);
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

std::string CalibrationToText(const Calibration& calibration) {
  std::ostringstream out;
  out << "# SO-101 leader calibration, Isaac Teleop's plain-text format (written by teleopbench)\n"
      << "# angle = sign * (clamp(ticks, range_min, range_max) - home_ticks) * 2pi/4096\n"
      << "# name        id  sign  home_ticks  range_min  range_max\n";
  for (const MotorCalibration& motor : calibration.motors) {
    const int home = motor.home_ticks.value_or((motor.range_min + motor.range_max) / 2);
    constexpr std::size_t kNameWidth = 14;  // the longest joint name and a space
    out << motor.name << std::string(motor.name.size() < kNameWidth ? kNameWidth - motor.name.size() : 1, ' ')
        << motor.id << "  "
        << (motor.drive_mode != 0 ? "-1" : "1") << "  " << home << "  " << motor.range_min << "  " << motor.range_max
        << "\n";
  }
  return out.str();
}

void SaveCalibrationFile(const Calibration& calibration, const std::string& path) {
  WriteFileAtomically(path, IsJsonCalibrationPath(path) ? CalibrationToJson(calibration) : CalibrationToText(calibration),
                      "SaveCalibrationFile()");
}

std::vector<std::string> LeRobotCalibrationCandidates(std::string_view id) {
  TB_THROW_UNLESS(!id.empty() && id != "." && id != ".." && id.find('/') == std::string_view::npos,
                  "LeRobotCalibrationCandidates(): calibration id '", id,
                  "' is not a name (LeRobot's --teleop.id, e.g. my_leader); for a file, give its path as the "
                  "calibration instead");
  // huggingface/lerobot@7427f318:src/lerobot/utils/constants.py: HF_LEROBOT_CALIBRATION, defaulting to
  // HF_LEROBOT_HOME / "calibration", HF_LEROBOT_HOME defaulting to HF_HOME / "lerobot"; HF_HOME is huggingface_hub's.
  std::filesystem::path root;
  if (const std::string calibration = Environment("HF_LEROBOT_CALIBRATION"); !calibration.empty()) {
    root = ExpandUser(calibration);
  } else if (const std::string lerobot_home = Environment("HF_LEROBOT_HOME"); !lerobot_home.empty()) {
    root = ExpandUser(lerobot_home) / "calibration";
  } else {
    std::filesystem::path hf_home;
    if (const std::string home = Environment("HF_HOME"); !home.empty()) {
      hf_home = ExpandUser(home);
    } else if (const std::string cache = Environment("XDG_CACHE_HOME"); !cache.empty()) {
      hf_home = ExpandUser(cache) / "huggingface";
    } else {
      hf_home = ExpandUser("~/.cache") / "huggingface";
    }
    root = hf_home / "lerobot" / "calibration";
  }
  // Teleoperator.__init__ (src/lerobot/teleoperators/teleoperator.py): <root>/teleoperators/<name>/<id>.json.
  std::vector<std::string> candidates;
  for (std::string_view folder : kLeRobotLeaderFolders) {
    candidates.push_back((root / "teleoperators" / folder / (std::string(id) + ".json")).string());
  }
  return candidates;
}

std::string FindLeRobotCalibration(std::string_view id) {
  const std::vector<std::string> candidates = LeRobotCalibrationCandidates(id);
  for (const std::string& candidate : candidates) {
    std::error_code error;
    if (std::filesystem::exists(candidate, error)) return candidate;
  }
  TB_THROW("FindLeRobotCalibration(): no LeRobot calibration for id '", id, "': tried ", FormatNameList(candidates),
           " (the root is $HF_LEROBOT_CALIBRATION, else $HF_LEROBOT_HOME/calibration, else "
           "$HF_HOME/lerobot/calibration, else ~/.cache/huggingface/lerobot/calibration)");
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
