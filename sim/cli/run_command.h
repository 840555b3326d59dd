#pragma once

// `teleopbench run`: the closed loop. A leader stream (a recorded trace or a synthetic profile) feeds a pipeline,
// whose action drives the MuJoCo follower; the run is scored into report.json, timeseries.csv and a summary table.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/loop/closed_loop.h"
#include "sim/loop/criteria.h"
#include "sim/loop/run_report.h"

namespace CLI {
class App;
}  // namespace CLI

namespace tb::cli {

/// run's default gain preset; a scene that does not declare it runs on its own gains.
inline constexpr std::string_view kDefaultPreset = "kp998_kv";

struct RunOptions {
  /// A scenario file or built-in name whose keys give the flags not on the command line (scenario.h); empty: the
  /// default scenario.
  std::string scenario;
  std::string scene = "so101_follower";  ///< a scene file, or a built-in name (data_files.h)
  /// A gain preset of the scene. The default, the faithful STS3215 of scenes/so101_follower.xml (kv inside the
  /// force-limited actuator), applies only to a scene that declares it; other scenes keep their own gains.
  std::string preset = std::string(kDefaultPreset);
  /// --preset was given (on the command line or by the scenario): a scene that does not declare it is an error.
  bool preset_given = false;
  std::optional<double> kp;         ///< overrides the preset's stiffness (N·m/rad), e.g. to tune it
  /// "synthetic:<profile>" (upstream, step, chirp, sweep) or a trace file (.csv or .mcap).
  std::string stream = "synthetic:upstream";
  double gripper_scale = 1.0;  ///< CSV traces: multiplies the gripper column (1: the trace holds radians, as it should)
  std::string pipeline;         ///< empty: the built-in so101_follower_<joint|task> (scenes/pipelines/)
  std::string inline_pipeline;  ///< a scenario's pipeline given inline (YAML text); used when `pipeline` is empty
  std::string pipeline_source;  ///< names the inline pipeline in messages
  std::string action = "joint";
  std::string gripper_input = "closedness";  ///< task mode: "closedness" ([0, 1]) or "signed" ([-1, 1])
  std::string out;   ///< empty: teleopbench-out/<name>
  std::string name = "run";  ///< the scenario's name: the default output folder's
  std::vector<loop::Criterion> pass;  ///< the scenario's pass criteria
  bool strict = false;  ///< a recording cut short is an error, not a warning
  // Capture (sim/loop/capture.h): into the --out folder, beside report.json.
  bool plots = false;            ///< DIR/plot_*.png (gnuplot)
  bool video = false;            ///< DIR/video.mp4
  bool frames = false;           ///< DIR/frame_NNNNNN.png
  std::string camera = "front";  ///< a camera of the scene, free, track or track:BODY
  std::string size = "640x480";
  int fps = 30;
  std::string quality = "fast";
  std::string gl = "osmesa";
  bool no_hud = false;
  bool no_ghost = false;  ///< capture without the ghost leader (it is posed by default when capturing)
  /// "NODE.PARAM=VALUE": a live-tunable parameter of the pipeline, set before the run (a number or true/false).
  std::vector<std::string> set_parameters;
  /// "NODE=FILE": a ParameterState file (retarget/pipeline/parameter_file.h) loaded into the node before the run.
  std::vector<std::string> parameter_files;
  bool quiet = false;  ///< no summary on stdout (teleopbench tune runs many)
  /// Live changes during a realtime run: `set NODE.PARAM VALUE` lines on stdin, and watched "NODE=FILE" parameter
  /// files (live_parameters.h).
  bool stdin_parameters = false;
  std::vector<std::string> watched_parameter_files;
  std::vector<std::string> device_offsets;  ///< "joint=rad"
  std::vector<std::string> actuator_offsets;
  std::vector<std::string> device_scales;  ///< "joint=gain"
  double bus_drop = 0.0;     ///< --stream emulated: probability a servo reply is lost
  double bus_corrupt = 0.0;  ///< --stream emulated: probability a reply's checksum is bad
  std::string calibration;     ///< --stream so101/emulated: calibration file, LeRobot JSON or plain text
  std::string calibration_id;  ///< --stream so101/emulated: LeRobot calibration id (not with calibration)
  std::string angle_convention = "isaac";  ///< --stream so101/emulated: isaac | lerobot
  std::vector<std::string> actuator_scales;
  std::vector<double> x_fl;                 ///< task mode: leader base in follower base, [x y z qx qy qz qw]
  /// The settle window, s; unset: 0 with --initial-pose leader, kSettleWindowAwayFromLeaderS otherwise.
  std::optional<double> score_from_s;
  loop::ClosedLoopConfig loop;
};

/// The default settle window when the follower does not start at the leader: a kp998_kv SO-101 crosses its widest
/// start gap (pi rad at about 5 rad/s) in under 0.7 s and settles within 1 s.
inline constexpr double kSettleWindowAwayFromLeaderS = 1.0;

/// The gain presets of the bundled scenes/so101_follower.xml, for --preset's help (a test keeps it in step with
/// the file).
inline constexpr const char* kBundledScenePresets = "kp998_kv, menagerie, kp998, kp17.8";

/// Adds the `run` subcommand to `app`.
void AddRunCommand(CLI::App& app);

/// run's long flag names without the leading "--" (every flag of run but --help and --version), in the order
/// `teleopbench run --help` lists them: the keys a scenario may give, and the Python module's keywords.
std::vector<std::string> RunFlagNames();

/// Parses run's arguments (what follows `teleopbench run` on a command line: flags and at most one scenario) and
/// applies the scenario (the default one when none is given) as the CLI does, so that a library caller gets the
/// options `teleopbench run` would run. `out` stays empty unless --out is given (the CLI's RunClosedLoop chooses
/// the default folder). @throws UsageError naming the flag or scenario key at fault.
RunOptions ParseRunArguments(const std::vector<std::string>& arguments);

/// What a closed-loop run produced, in memory.
struct RunResult {
  std::string name;          ///< the scenario's name
  loop::RunOutputs outputs;  ///< report.json's text, timeseries.csv's columns, the criteria's verdicts
  std::string summary;       ///< the summary table
  loop::ClosedLoopStats stats;
  std::int64_t captured_frames = 0;  ///< video or PNG frames captured
};

/// Runs the closed loop and scores it: the whole of `teleopbench run` but its printing. With options.out set, also
/// writes the run's files there exactly as the CLI does (report.json, timeseries.csv, report.html, the captures);
/// with it empty, writes nothing (--plots, --video and --frames then are a usage error). A failed pass criterion
/// is a verdict in the result, not an exception.
/// @throws std::exception naming the scene, pipeline, stream or option that is wrong.
RunResult ExecuteRun(RunOptions options);

/// `teleopbench run`: ExecuteRun into options.out (default teleopbench-out/<name>), then prints the summary table
/// (and the criteria's verdicts) to stdout. @throws what ExecuteRun throws; CriteriaFailed after writing the
/// outputs when a pass criterion fails.
void RunClosedLoop(RunOptions options);

}  // namespace tb::cli
