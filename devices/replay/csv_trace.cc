#include "devices/replay/csv_trace.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <cstdio>
#include <string_view>
#include <unordered_set>
#include <vector>

#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"
#include "retarget/core/read_file.h"

namespace tb::devices {
namespace {

std::vector<std::string_view> SplitCommas(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

std::string_view Trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) text.remove_suffix(1);
  return text;
}

// A joint column's header: the joint's name, optionally followed by its unit in brackets, "gripper[rad]" (what
// SaveCsvTrace writes) or "wrist_flex [deg]". The factor takes a value in that unit to radians.
struct JointColumn {
  std::string name;
  double to_radians = 1.0;
};

JointColumn ParseJointColumn(std::string_view header, const std::string& path, std::size_t column) {
  const std::size_t bracket = header.find('[');
  if (bracket == std::string_view::npos) return {std::string(header), 1.0};
  const std::string_view name = Trim(header.substr(0, bracket));
  TB_THROW_UNLESS(header.back() == ']', "LoadCsvTrace(): '", path, "' line 1: column ", column, " '", header,
                  "': a unit is written in brackets at the end, as in 'gripper[rad]'");
  const std::string_view unit = Trim(header.substr(bracket + 1, header.size() - bracket - 2));
  TB_THROW_UNLESS(!name.empty(), "LoadCsvTrace(): '", path, "' line 1: column ", column, " has no name");
  if (unit == "rad") return {std::string(name), 1.0};
  if (unit == "deg") return {std::string(name), std::numbers::pi / 180.0};
  TB_THROW("LoadCsvTrace(): '", path, "' line 1: column ", column, " '", header, "': unknown unit '", unit,
           "'; expected rad or deg (joint positions, the gripper included, are radians; a column in another unit, "
           "such as a gripper in percent, takes --gripper-scale without a unit)");
}

}  // namespace

JointTrace LoadCsvTrace(const std::string& path, const CsvTraceOptions& options) {
  return ParseCsvTrace(ReadRegularFile(path, kMaxTraceFileBytes, "LoadCsvTrace()", "CSV trace"), path, options);
}

JointTrace ParseCsvTrace(std::string_view text, const std::string& path, const CsvTraceOptions& options) {
  // Lines one by one, '\n' or "\r\n" ended; the last one may lack its '\n'.
  std::size_t cursor = 0;
  const auto next_line = [&](std::string_view& line) {
    if (cursor >= text.size()) return false;
    const std::size_t end = std::min(text.find('\n', cursor), text.size());
    line = text.substr(cursor, end - cursor);
    cursor = end + 1;
    return true;
  };
  std::string_view line;
  TB_THROW_UNLESS(next_line(line), "LoadCsvTrace(): '", path, "' is empty");
  const std::vector<std::string_view> header = SplitCommas(line);
  TB_THROW_UNLESS(header.size() >= 2 && Trim(header[0]) == options.time_column, "LoadCsvTrace(): '", path,
                  "' line 1: the header must be '", options.time_column, ",<joint>,...', got '", Trim(line), "'");
  std::vector<std::string> names;         // names[0] is the time column
  std::vector<double> factors;            // the factor taking column i's values to the trace's unit
  names.emplace_back(options.time_column);
  factors.push_back(1.0);
  std::unordered_set<std::string_view> seen;  // a linear check: a hostile header may have many columns
  for (std::size_t i = 1; i < header.size(); ++i) {
    const std::string_view field = Trim(header[i]);
    TB_THROW_UNLESS(!field.empty(), "LoadCsvTrace(): '", path, "' line 1: column ", i + 1, " has no name");
    JointColumn column = ParseJointColumn(field, path, i + 1);
    const bool gripper = column.name == options.gripper_joint;
    factors.push_back(gripper ? column.to_radians * options.gripper_scale : column.to_radians);
    names.push_back(std::move(column.name));
  }
  for (std::size_t i = 1; i < names.size(); ++i) {
    TB_THROW_UNLESS(seen.insert(names[i]).second, "LoadCsvTrace(): '", path, "' line 1: joint '", names[i],
                    "' appears twice");
  }
  JointTrace trace;
  int line_number = 1;
  while (next_line(line)) {
    ++line_number;
    // A blank line is refused rather than skipped: in a hand-edited trace it is where something was deleted.
    TB_THROW_UNLESS(!Trim(line).empty(), "LoadCsvTrace(): '", path, "' line ", line_number,
                    ": blank; a trace has one sample per line and no blank lines");
    const std::vector<std::string_view> fields = SplitCommas(line);
    TB_THROW_UNLESS(fields.size() == names.size(), "LoadCsvTrace(): '", path, "' line ", line_number,
                    ": expected ", names.size(), " fields, got ", fields.size());
    JointStateFrame frame;
    frame.device_id = options.device_id;
    frame.joints.resize(names.size() - 1);
    double t_s = 0.0;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string_view field = Trim(fields[i]);
      double value = 0.0;
      const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
      TB_THROW_UNLESS(error == std::errc() && end == field.data() + field.size() && !field.empty(),
                      "LoadCsvTrace(): '", path, "' line ", line_number, ": column '", names[i],
                      "' is not a number: '", field, "'");
      TB_THROW_UNLESS(std::isfinite(value), "LoadCsvTrace(): '", path, "' line ", line_number, ": column '",
                      names[i], "' is not finite");
      if (i == 0) {
        t_s = value;
        continue;
      }
      JointSample& joint = frame.joints[i - 1];
      joint.name = names[i];
      joint.position = value * factors[i];
    }
    TB_THROW_UNLESS(t_s >= 0.0 && t_s < 9.2e9, "LoadCsvTrace(): '", path, "' line ", line_number, ": time ", t_s,
                    " s is out of range");
    frame.sample_time_ns = static_cast<std::int64_t>(std::llround(t_s * 1e9));
    frame.arrival_time_ns = frame.sample_time_ns;
    TB_THROW_UNLESS(trace.frames.empty() || frame.sample_time_ns > trace.frames.back().sample_time_ns,
                    "LoadCsvTrace(): '", path, "' line ", line_number, ": time ", t_s,
                    " s does not increase");
    trace.frames.push_back(std::move(frame));
  }
  TB_THROW_UNLESS(!trace.frames.empty(), "LoadCsvTrace(): '", path, "' has a header but no samples");
  return trace;
}

void SaveCsvTrace(const JointTrace& trace, const std::string& path, const CsvTraceOptions& options) {
  TB_THROW_UNLESS(!trace.frames.empty(), "SaveCsvTrace(): '", path, "': the trace is empty");
  const JointStateFrame& first = trace.frames.front();
  std::string text = options.time_column;
  for (const JointSample& joint : first.joints) text += "," + joint.name + "[rad]";
  text += "\n";
  char number[64];
  for (const JointStateFrame& frame : trace.frames) {
    TB_THROW_UNLESS(frame.joints.size() == first.joints.size(), "SaveCsvTrace(): '", path, "': frame at ",
                    frame.sample_time_ns, " ns has ", frame.joints.size(), " joints, the first has ",
                    first.joints.size());
    const double t_s = static_cast<double>(frame.sample_time_ns - first.sample_time_ns) * 1e-9;
    std::snprintf(number, sizeof(number), "%.*f", options.decimals, t_s);
    text += number;
    for (std::size_t i = 0; i < frame.joints.size(); ++i) {
      const JointSample& joint = frame.joints[i];
      TB_THROW_UNLESS(joint.name == first.joints[i].name, "SaveCsvTrace(): '", path, "': frame at ",
                      frame.sample_time_ns, " ns has joint '", joint.name, "' where the first has '",
                      first.joints[i].name, "'");
      std::snprintf(number, sizeof(number), ",%.*f", options.decimals, joint.position);
      text += number;
    }
    text += "\n";
  }
  WriteFileAtomically(path, text, "SaveCsvTrace()");
}

}  // namespace tb::devices
