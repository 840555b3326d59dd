#pragma once

// CSV joint traces (the recordings/ format): a header `t_s,<joint>[rad],<joint>[rad],...` and one row per sample, the
// time in seconds from the first sample, then each joint's position. Joint positions are radians, the gripper
// included (Isaac Teleop's SO-101 plugin convention): a column may say so, `gripper[rad]`, or say `[deg]` to be
// converted; a column without a unit is read as radians. Import rejects a malformed header, an unknown unit, ragged
// rows, non-numeric or non-finite values and times that do not strictly increase, naming file and line.

#include <string>
#include <string_view>

#include "devices/replay/joint_trace.h"

namespace tb::devices {

struct CsvTraceOptions {
  std::string device_id = "so101_leader";  ///< written into every imported frame
  std::string time_column = "t_s";
  /// Import: multiplies the column named `gripper_joint`, for a file whose gripper is in another unit than its
  /// header says (1: none; the recordings/ CSVs are radians).
  double gripper_scale = 1.0;
  std::string gripper_joint = "gripper";
  int decimals = 6;  ///< export: digits after the point for times and positions
};

/// Reads a CSV trace; t_ns = round(t_s · 1e9), sample_time_ns = arrival_time_ns = t_ns, every joint valid.
/// @throws std::exception naming the file and line on any format error (a blank line, a repeated column, a time that
///         does not increase), or if the path is not a regular file of at most kMaxTraceFileBytes.
JointTrace LoadCsvTrace(const std::string& path, const CsvTraceOptions& options = {});

/// The same for CSV text held in memory; `path` names it in messages.
JointTrace ParseCsvTrace(std::string_view text, const std::string& path, const CsvTraceOptions& options = {});

/// Writes `trace` as CSV (times relative to the first frame), atomically (temporary file + rename). The joint
/// columns are the first frame's joint names, each with its unit, `[rad]`; every frame must have the same joints.
/// @throws std::exception naming the file on failure.
void SaveCsvTrace(const JointTrace& trace, const std::string& path, const CsvTraceOptions& options = {});

}  // namespace tb::devices
