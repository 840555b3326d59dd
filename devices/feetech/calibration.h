#pragma once

// SO-101 leader calibration files, LeRobot's JSON and Isaac Teleop's plain text, where LeRobot keeps them, and the
// calibration flow that produces them.
//
// LeRobot JSON (a path ending in .json; as LeRobot writes it, indent 4, all integers):
//   { "shoulder_pan": {"id": 1, "drive_mode": 0, "homing_offset": -33, "range_min": 743, "range_max": 3458}, ... }
// `homing_offset` is the value in the servo's Homing_Offset register (31); the ranges are ticks in the servo's homed
// frame (Present_Position = Actual - Homing_Offset).
//
// Isaac Teleop's plain text (any other path, as NVIDIA/IsaacTeleop@eb2cbd57:src/plugins/so101_leader/
// so101_leader_plugin.cpp load_calibration decides), one joint a line, '#' starts a comment:
//   name servo_id sign home_ticks [range_min range_max]
// sign < 0 inverts the joint (read here as drive_mode 1); home_ticks is the tick of the joint's zero pose; the range
// defaults to 0..4095. A joint the file does not name keeps upstream's defaults (id = its index + 1, sign +1, home
// 2048, range 0..4095). The file records no homing offset, so the servos' Homing_Offset is not compared with it.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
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
  /// Plain text: the tick of the joint's zero pose, given explicitly. nullopt (LeRobot JSON): the zero is the
  /// range's middle.
  std::optional<int> home_ticks;
};

enum class CalibrationFormat {
  kLeRobotJson,  ///< LeRobot's JSON: the homing offsets are compared with the servos' (compensate_homing)
  kIsaacText,    ///< Isaac Teleop's plain text: explicit home ticks and signs, no homing offsets
};

struct Calibration {
  std::vector<MotorCalibration> motors;
  CalibrationFormat format = CalibrationFormat::kLeRobotJson;
  std::string source;                 ///< the file it was read from (for messages), or empty
  std::vector<std::string> warnings;  ///< what reading it skipped (plain text: unknown joint names), one line each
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
/// Parses Isaac Teleop's plain-text format (above) by upstream's rules, except that where upstream silently skips a
/// line or a value this throws, naming `source`:LINE and what was expected: a line without the four leading columns
/// or with a fifth but no sixth or more than six, a column that is not a number (sign) or an integer (the others), a
/// servo id outside 0..252 (kMaxServoId), home_ticks outside 0..4095, a range that is not increasing inside 0..4095
/// (upstream: silently 0..4095), a joint or servo id named twice (upstream: the last line wins), and a file that names
/// no joint.
/// An unknown joint name is skipped with a warning (in `warnings`), as upstream does.
Calibration ParseCalibrationText(std::string_view text, const std::string& source);
/// Reads and parses a file: LeRobot JSON if the path ends in ".json", plain text otherwise (upstream's rule).
/// @throws std::exception naming the file.
Calibration LoadCalibrationFile(const std::string& path);
/// LeRobot-style JSON (indent 4, motors in the order given).
std::string CalibrationToJson(const Calibration& calibration);
/// Isaac Teleop's plain text, with all six columns; a motor without home_ticks gets floor((min + max) / 2), the zero
/// the JSON file stands for under the isaac convention; drive_mode 1 is written as sign -1.
std::string CalibrationToText(const Calibration& calibration);
/// Writes the file (JSON if the path ends in ".json", plain text otherwise) to a temporary file next to `path` and
/// renames it into place, so a reader never sees a half-written file. @throws std::exception naming the path.
void SaveCalibrationFile(const Calibration& calibration, const std::string& path);
/// Whether `path` is read as LeRobot JSON (it ends in ".json") rather than plain text.
bool IsJsonCalibrationPath(std::string_view path);

/// LeRobot's teleoperator folder names for an SO leader: "so_leader" at HEAD (huggingface/lerobot@7427f318:
/// src/lerobot/teleoperators/so_leader/so_leader.py, SOLeader.name), "so101_leader" in older releases.
inline constexpr std::array<std::string_view, 2> kLeRobotLeaderFolders = {"so_leader", "so101_leader"};

/// The files LeRobot's SO leader with calibration id `id` would be read from, in the order tried:
/// <root>/teleoperators/<folder>/<id>.json for each of kLeRobotLeaderFolders. The root is LeRobot's calibration
/// folder (huggingface/lerobot@7427f318:src/lerobot/utils/constants.py, HF_LEROBOT_CALIBRATION): $HF_LEROBOT_CALIBRATION,
/// else $HF_LEROBOT_HOME/calibration, else $HF_HOME/lerobot/calibration, else huggingface_hub's default HF_HOME
/// ($XDG_CACHE_HOME/huggingface, else ~/.cache/huggingface) + /lerobot/calibration. A leading ~ is the home folder
/// (LeRobot's expanduser); an empty variable counts as unset.
/// @throws std::exception if `id` is empty or not a plain file name (a '/', "." or ".."), or no home folder is known.
std::vector<std::string> LeRobotCalibrationCandidates(std::string_view id);
/// The first of LeRobotCalibrationCandidates(id) that exists. @throws std::exception naming the id and every path
/// tried when none does.
std::string FindLeRobotCalibration(std::string_view id);

/// LeRobot's half-turn homing: after the flow writes Homing_Offset = position - 2047 (int(4095 / 2)), the middle
/// pose reads this.
inline constexpr int kHomedMiddleTicks = 2047;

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
