#include "python/run.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "devices/replay/joint_trace.h"
#include "retarget/core/error.h"
#include "sim/cli/run_command.h"

namespace tb::python {
namespace {

namespace py = pybind11;

// A Python keyword's name as run's flag: upstream-style snake_case to the CLI's kebab-case.
std::string FlagOfKeyword(std::string keyword) {
  std::replace(keyword.begin(), keyword.end(), '_', '-');
  return keyword;
}

std::string KeywordOfFlag(std::string flag) {
  std::replace(flag.begin(), flag.end(), '-', '_');
  return flag;
}

// One keyword argument as run's command-line arguments: `--flag=VALUE`; a bool as `--flag=true|false` (CLI11 takes
// either for a flag, so that False overrides a scenario's `video: true`); a list or tuple as the flag followed by
// its items (the repeatable flags, and --x-fl's seven numbers); None as nothing (the scenario's or run's default).
void AppendKeyword(const std::string& flag, const py::handle value, std::vector<std::string>& arguments) {
  if (value.is_none()) return;
  if (py::isinstance<py::bool_>(value)) {
    arguments.push_back("--" + flag + (value.cast<bool>() ? "=true" : "=false"));
  } else if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    arguments.push_back("--" + flag);
    for (const py::handle item : value) arguments.push_back(py::str(item));
  } else {
    arguments.push_back("--" + flag + "=" + std::string(py::str(value)));
  }
}

// run's flags that write files besides report.json and timeseries.csv (sim/cli/run_command.cc).
constexpr std::array<std::string_view, 3> kCaptureFlags = {"plots", "video", "frames"};

// A path argument (str or os.PathLike) as text.
std::string PathText(const py::object& path) { return py::str(py::module_::import("os").attr("fspath")(path)); }

py::array_t<double> ToArray(const std::vector<double>& values) {
  py::array_t<double> array(static_cast<py::ssize_t>(values.size()));
  if (!values.empty()) std::memcpy(array.mutable_data(), values.data(), values.size() * sizeof(double));
  return array;
}

py::dict Run(const py::object& scenario, const py::kwargs& keywords) {
  // Checked here, before CLI11 sees them, so that the message speaks of keywords, not flags.
  const std::vector<std::string> flags = cli::RunFlagNames();
  std::vector<std::string> arguments;
  const bool writes_files = keywords.contains("out") && !keywords["out"].is_none();
  for (const auto& [key, value] : keywords) {
    const std::string keyword = py::str(key);
    const std::string flag = FlagOfKeyword(keyword);
    if (std::find(flags.begin(), flags.end(), flag) == flags.end()) {
      std::vector<std::string> accepted = {"scenario"};
      for (const std::string& name : flags) accepted.push_back(KeywordOfFlag(name));
      TB_THROW("teleopbench.run(): unknown keyword '", keyword, "'; expected one of ", FormatNameList(accepted),
               " (run's flags, '-' written '_')");
    }
    TB_THROW_UNLESS(writes_files || std::find(kCaptureFlags.begin(), kCaptureFlags.end(), flag) == kCaptureFlags.end() ||
                        !py::isinstance<py::bool_>(value) || !value.cast<bool>(),
                    "teleopbench.run(): ", keyword, "=True writes into the output folder, and run() writes no files "
                    "unless it is given one: add out=DIR");
    AppendKeyword(flag, value, arguments);
  }
  // Without an output folder, the captures a scenario asks for (the default one films and plots) are not made;
  // they change nothing the run measures.
  if (!writes_files) {
    for (const std::string_view flag : kCaptureFlags) {
      if (!keywords.contains(KeywordOfFlag(std::string(flag)))) arguments.push_back("--" + std::string(flag) + "=false");
    }
  }
  if (!scenario.is_none()) {
    arguments.push_back("--");  // what follows is the scenario, even if it starts with '-'
    arguments.push_back(PathText(scenario));
  }
  cli::RunResult result;
  {
    // The loop touches no Python object: other Python threads run meanwhile.
    const py::gil_scoped_release release;
    result = cli::ExecuteRun(cli::ParseRunArguments(arguments));
  }
  py::dict out;
  out["report"] = py::module_::import("json").attr("loads")(result.outputs.report_json);
  py::dict timeseries;
  for (const loop::TimeseriesColumn& column : result.outputs.timeseries) {
    timeseries[py::str(column.name)] = ToArray(column.values);
  }
  out["timeseries"] = std::move(timeseries);
  if (!result.outputs.criteria.empty()) out["passed"] = result.outputs.passed();
  out["summary"] = result.summary;
  return out;
}

// A frame's joints in the first frame's order: the positions etc. of `names`, or an error naming the joint.
const JointSample& JointOf(const JointStateFrame& frame, const std::string& name, const devices::McapJointStates& states,
                           const std::string& path, std::size_t index) {
  const JointSample* joint = frame.Find(name);
  TB_THROW_UNLESS(joint != nullptr, "teleopbench.load_mcap(): '", path, "' topic '", states.topic, "' frame ", index,
                  " (sample time ", frame.sample_time_ns, " ns) has no joint '", name,
                  "', which the first frame has; a recording's frames must name the same joints");
  return *joint;
}

py::dict LoadMcap(const py::object& path_object, const py::object& topic) {
  const std::string path = PathText(path_object);
  devices::McapTraceOptions options;
  if (!topic.is_none()) options.topic = py::str(topic);
  devices::McapJointStates states;
  {
    const py::gil_scoped_release release;
    states = devices::ReadMcapJointStates(path, options);
  }
  const std::vector<JointStateFrame>& frames = states.trace.frames;
  const std::size_t n = frames.size();
  std::vector<std::string> names;
  if (n > 0) {
    for (const JointSample& joint : frames.front().joints) names.push_back(joint.name);
  }
  const std::size_t j_count = names.size();
  const auto shape = std::vector<py::ssize_t>{static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(j_count)};
  py::array_t<std::int64_t> log_time(static_cast<py::ssize_t>(n));
  py::array_t<std::int64_t> sample_time(static_cast<py::ssize_t>(n));
  py::array_t<double> positions(shape), velocities(shape), efforts(shape);
  py::array_t<bool> valid(shape);
  auto log_time_view = log_time.mutable_unchecked<1>();
  auto sample_time_view = sample_time.mutable_unchecked<1>();
  auto position_view = positions.mutable_unchecked<2>();
  auto velocity_view = velocities.mutable_unchecked<2>();
  auto effort_view = efforts.mutable_unchecked<2>();
  auto valid_view = valid.mutable_unchecked<2>();
  bool has_velocity = false, has_effort = false;
  for (std::size_t k = 0; k < n; ++k) {
    const JointStateFrame& frame = frames[k];
    TB_THROW_UNLESS(frame.joints.size() == j_count, "teleopbench.load_mcap(): '", path, "' topic '", states.topic,
                    "' frame ", k, " (sample time ", frame.sample_time_ns, " ns) has ", frame.joints.size(),
                    " joints, the first frame ", j_count, "; a recording's frames must name the same joints");
    const auto row = static_cast<py::ssize_t>(k);
    log_time_view(row) = states.log_time_ns[k];
    sample_time_view(row) = frame.sample_time_ns;
    for (std::size_t j = 0; j < j_count; ++j) {
      const JointSample& joint = JointOf(frame, names[j], states, path, k);
      const auto col = static_cast<py::ssize_t>(j);
      position_view(row, col) = joint.position;
      velocity_view(row, col) = joint.velocity;
      effort_view(row, col) = joint.effort;
      valid_view(row, col) = joint.valid;
      has_velocity = has_velocity || joint.has_velocity;
      has_effort = has_effort || joint.has_effort;
    }
  }
  py::dict out;
  out["topic"] = states.topic;
  out["device_id"] = n > 0 ? frames.front().device_id : std::string();
  out["joint_names"] = names;
  out["log_time_ns"] = std::move(log_time);
  out["sample_time_ns"] = std::move(sample_time);
  out["positions"] = std::move(positions);
  // JointStateOutput's has_velocity / has_effort (devices/mcap/joint_state.fbs): without them the fields hold no data.
  if (has_velocity) out["velocities"] = std::move(velocities);
  if (has_effort) out["efforts"] = std::move(efforts);
  out["valid"] = std::move(valid);
  out["recovery_note"] = states.trace.recovery_note;
  return out;
}

}  // namespace

void BindRun(py::module_& m) {
  m.def("run", &Run, py::arg("scenario") = py::none(),
        "run(scenario=None, **options) -> dict: the closed loop of `teleopbench run` (the same code). The keywords "
        "are run's flags, '-' written '_' (scene, preset, stream, pipeline, action, duration, seed, ...); a bool "
        "sets a flag, a list a repeatable flag. Writes no files unless out=DIR is given. Returns {'report': "
        "report.json as a dict, 'timeseries': {column: float64 array, one value per tick; NaN for an empty cell}, "
        "'summary': the summary table, and 'passed' when the scenario has pass criteria}.");
  m.def("load_mcap", &LoadMcap, py::arg("path"), py::arg("topic") = py::none(),
        "load_mcap(path, topic=None) -> dict: a joint-state MCAP recording (core.JointStateOutputRecord, as run "
        "--stream FILE.mcap replays it; topic None: the one the replay reads) as arrays: 'log_time_ns' and "
        "'sample_time_ns' int64[N], 'joint_names' list[str] (the first frame's order), 'positions' float64[N, J], "
        "'velocities' / 'efforts' float64[N, J] when the recording has them, 'valid' bool[N, J], 'device_id', "
        "'topic', 'recovery_note' (empty unless the file was cut short).");
}

}  // namespace tb::python
