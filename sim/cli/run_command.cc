#include "sim/cli/run_command.h"

#include <unistd.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "retarget/core/error.h"
#include "retarget/pipeline/parameter_file.h"
#include "retarget/pipeline/pipeline_file.h"
#include "retarget/core/atomic_file.h"
#include "sim/cli/render_command.h"
#include "sim/cli/stream_spec.h"
#include "sim/cli/data_files.h"
#include "sim/cli/live_parameters.h"
#include "sim/cli/progress_line.h"
#include "sim/cli/scenario.h"
#include "sim/cli/usage.h"
#include "sim/loop/capture.h"
#include "sim/loop/run_html.h"
#include "sim/loop/run_plots.h"
#include "sim/loop/run_report.h"
#include "sim/mujoco/ghost.h"
#include "sim/mujoco/model.h"

namespace tb::cli {
namespace {

// The bounds of run's numeric flags: wide enough for any sane run, narrow enough that no flag can make the run
// allocate without limit or never end (the run's memory is checked as a whole by the loop, too).
constexpr double kMaxDurationS = 24 * 3600.0;
constexpr double kMinControlRateHz = 1.0;
constexpr double kMaxControlRateHz = 10'000.0;
constexpr double kMaxSubsteps = 1000;
constexpr double kMaxLatencyS = 10.0;
constexpr double kMaxBurstLength = 100'000;
constexpr double kMaxNoiseStddev = 10.0;
constexpr double kMaxGripperScale = 1e6;
constexpr double kMaxSeed = 9'007'199'254'740'992.0;  // 2^53: every integer up to it is exact in the check's double
constexpr double kMaxPoseValue = 1e3;
constexpr double kMaxWorkspaceScale = 100.0;
constexpr double kMaxIkWeight = 1e6;
constexpr double kMaxIkIterations = 10'000;

// --params NODE=FILE, then --set NODE.PARAM=VALUE.
void ApplyParameters(const RunOptions& options, retarget::Graph& graph) {
  const auto parameters_of = [&](std::string_view flag, const std::string& item, const std::string& node) {
    retarget::ParameterState* state =
        ParseFlagValue(internal::Concat("teleopbench run: ", flag, " '", item, "'"),
                       [&] { return graph.FindNode(node).parameter_state(); });
    TB_USAGE_UNLESS(state != nullptr, "teleopbench run: ", flag, " '", item, "': node '", node,
                    "' has no live-tunable parameters");
    return state;
  };
  for (const std::string& item : options.parameter_files) {
    const std::size_t eq = item.find('=');
    TB_USAGE_UNLESS(eq != std::string::npos && eq > 0 && eq + 1 < item.size(), "teleopbench run: --params '", item,
                    "': expected NODE=FILE");
    retarget::ParameterState* state = parameters_of("--params", item, item.substr(0, eq));
    ParseFlagValue("teleopbench run: --params", [&] { pipeline::LoadParameterFile(*state, item.substr(eq + 1)); });
  }
  for (const std::string& item : options.set_parameters) {
    const std::size_t eq = item.find('=');
    TB_USAGE_UNLESS(eq != std::string::npos && eq > 0, "teleopbench run: --set '", item,
                    "': expected NODE.PARAM=VALUE");
    ParseFlagValue("teleopbench run: --set '" + item + "'",
                   [&] { SetPipelineParameter(graph, item.substr(0, eq), item.substr(eq + 1)); });
  }
  graph.SyncParameters();  // in effect now, before the first frame (this is the thread that will compute the graph)
}

std::unique_ptr<devices::LeaderDevice> MakeStream(const RunOptions& options, const sim::Model& model) {
  const StreamSpec spec = ParseStreamSpec(options.stream, "teleopbench run: --stream");
  TB_USAGE_UNLESS(options.loop.realtime || (spec.kind != StreamKind::kSo101 && spec.kind != StreamKind::kEmulated),
                  "teleopbench run: --stream '", options.stream,
                  "': a live device needs --realtime (without it, run steps in sim time, faster than real time); or "
                  "record it first (teleopbench record --device ", options.stream, " --out REC.mcap) and run that");
  StreamOptions stream;
  ParseFlagValue("teleopbench run", [&] {
    SetLeaderCalibration(stream, options.calibration, options.calibration_id, options.angle_convention);
  });
  stream.bus_faults.drop_probability = options.bus_drop;
  stream.bus_faults.corrupt_probability = options.bus_corrupt;
  stream.bus_faults.seed = static_cast<std::uint32_t>(options.loop.device_faults.seed);
  stream.gripper_scale = options.gripper_scale;
  stream.strict = options.strict;
  stream.profile.duration_s = options.loop.duration_s;
  stream.profile.center = loop::SyntheticLeaderCenter(model, stream.profile);
  return MakeLeaderDevice(spec, stream);
}

// When stderr is a terminal, the shared progress line (sim/cli/progress_line.h) as the run goes: sim time, percent,
// ETA, frames captured; nothing otherwise (CI logs, pipes, tests). Forwards every call to the capture, if any.
class RunProgress final : public loop::TickObserver {
 public:
  RunProgress(loop::TickObserver* inner, const loop::RunCapture* capture, double duration_s)
      : inner_(inner), capture_(capture), duration_s_(duration_s) {}
  void OnRunStart(const loop::ClosedLoop& loop) override {
    start_ = std::chrono::steady_clock::now();
    if (inner_ != nullptr) inner_->OnRunStart(loop);
  }
  void OnTick(const loop::ClosedLoop& loop, sim::Data& data, std::int64_t end_ns) override {
    if (inner_ != nullptr) inner_->OnTick(loop, data, end_ns);
    if (!line_.Due()) return;
    const double t_s = static_cast<double>(end_ns) * 1e-9;
    const double fraction = duration_s_ > 0.0 ? std::min(t_s / duration_s_, 1.0) : 1.0;
    const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    char frames[32] = "";
    if (capture_ != nullptr) {
      std::snprintf(frames, sizeof(frames), "  %lld frames", static_cast<long long>(capture_->frames()));
    }
    line_.Show("teleopbench run: t %.1f/%.1f s  %3.0f %%  ETA %.0f s%s", t_s, duration_s_, 100.0 * fraction,
               ProgressLine::EtaSeconds(elapsed_s, fraction), frames);
  }
  void OnRunEnd(const loop::ClosedLoop& loop) override {
    line_.Clear();  // for the summary
    if (inner_ != nullptr) inner_->OnRunEnd(loop);
  }

 private:
  loop::TickObserver* inner_;
  const loop::RunCapture* capture_;
  double duration_s_;
  ProgressLine line_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// The capture's settings from the flags (the files are placed in the run's output folder later).
loop::CaptureConfig MakeCaptureConfig(const RunOptions& options) {
  const auto [width, height] = ParseImageSize(options.size, "teleopbench run: --size");
  TB_USAGE_UNLESS(!options.video || (width % 2 == 0 && height % 2 == 0), "teleopbench run: --size '", options.size,
                  "': a video needs even sides (H.264 4:2:0)");
  loop::CaptureConfig config;
  config.render.width = width;
  config.render.height = height;
  config.render.cameras = ParseFlagValue("teleopbench run: --camera", [&] { return sim::ParseCameras(options.camera); });
  config.render.quality =
      ParseFlagValue("teleopbench run: --quality", [&] { return sim::ParseRenderQuality(options.quality); });
  config.render.backend = ParseFlagValue("teleopbench run: --gl", [&] { return sim::ParseGlBackend(options.gl); });
  config.fps = options.fps;
  config.hud = !options.no_hud;
  return config;
}

void AddFaultOptions(CLI::App* command, const std::string& prefix, loop::FaultConfig& faults,
                     std::vector<std::string>& offsets, std::vector<std::string>& scales, const std::string& where) {
  command->add_option("--" + prefix + "-delay", faults.delay_s, "Fixed latency " + where + " (s)")
      ->check(InRange(0, kMaxLatencyS));
  command->add_option("--" + prefix + "-jitter", faults.jitter_s, "Extra latency, uniform in [0, J] " + where + " (s)")
      ->check(InRange(0, kMaxLatencyS));
  command->add_option("--" + prefix + "-dropout", faults.dropout_probability, "Probability a sample is lost " + where)
      ->check(InRange(0, 1));
  command->add_option("--" + prefix + "-burst-prob", faults.burst_probability,
                      "Probability a sample starts a burst of losses " + where)
      ->check(InRange(0, 1));
  command->add_option("--" + prefix + "-burst-len", faults.burst_length, "Samples lost per burst")
      ->check(InRange(0, kMaxBurstLength));
  command->add_option("--" + prefix + "-noise", faults.noise_stddev, "Gaussian noise std-dev " + where + " (rad)")
      ->check(InRange(0, kMaxNoiseStddev));
  command->add_option("--" + prefix + "-offset", offsets, "JOINT=RAD: a constant offset " + where + " (repeatable)");
  command->add_option("--" + prefix + "-scale", scales,
                      "JOINT=GAIN: multiply the joint's values " + where + " (before the offset; repeatable)");
  command->add_option("--" + prefix + "-flip", faults.sign_flips, "JOINT: invert its sign " + where + " (repeatable)");
}

// The `run` subcommand with every flag, bound to `options` (the CLI's, or a library call's: ParseRunArguments).
CLI::App* AddRunOptions(CLI::App& app, RunOptions& target) {
  RunOptions* options = &target;
  CLI::App* command = app.add_subcommand(
      "run", "Run the closed loop: a leader stream -> pipeline -> MuJoCo follower, scored into report.json");
  command->add_option("scenario", options->scenario,
                      std::string("Scenario file or built-in name, whose keys give the flags not given here (default: ") +
                          std::string(kDefaultScenario) + ")");
  command->add_option("--scene", options->scene, "Follower scene (MJCF or URDF), or a built-in name")
      ->capture_default_str();
  command
      ->add_option("--preset", options->preset,
                   std::string("Gain preset of the scene (scenes/so101_follower.xml: ") + kBundledScenePresets +
                       "; see scenes/README.md; \"\" for the file's own gains). The default applies only to a "
                       "scene that declares it: others run on their own gains")
      ->capture_default_str();
  command->add_option("--kp", options->kp, "Stiffness of every position actuator, N·m/rad (overrides the preset's)")
      ->check(InRange(0, 1e6, /*min_open=*/true));
  command
      ->add_option("--stream", options->stream,
                   std::string("Leader stream: ") + std::string(kStreamSyntax) + " (a recording, not a live device)")
      ->capture_default_str();
  command->add_option("--gripper-scale", options->gripper_scale,
                      "CSV traces: a factor taking the gripper column to radians (1: it is radians)")
      ->capture_default_str()
      ->check(InRange(0, kMaxGripperScale, /*min_open=*/true));
  command->add_option("--pipeline", options->pipeline,
                      "Pipeline file or built-in name (default so101_follower_<action>, in scenes/pipelines/; "
                      "--action base has no default)");
  command->add_option("--action", options->action,
                      "Action adapter: joint (joint targets), task (ee_pose + IK) or base (a mobile base's root "
                      "command [vel_x, vel_y, rot_vel_z, hip_height], velocities in the base frame; e.g. --scene "
                      "mobile_base --pipeline mobile_base_foot_pedal --stream xr:pedals)")
      ->capture_default_str();
  command->add_option("--duration", options->loop.duration_s, "Sim time to run (s)")
      ->capture_default_str()
      ->check(InRange(0, kMaxDurationS, /*min_open=*/true));
  command->add_option("--control-rate", options->loop.control_rate_hz, "Control ticks per second of sim time")
      ->capture_default_str()
      ->check(InRange(kMinControlRateHz, kMaxControlRateHz));
  command
      ->add_option("--initial-pose", options->loop.initial_pose,
                   "Where the follower starts: leader (at the leader's first sample; task mode: the IK solution of "
                   "the first command; base mode: at rest, the hip at the first command's height), zero, or a "
                   "keyframe of the scene (so101_follower: home, rest; mobile_base: home)")
      ->capture_default_str();
  command->add_option("--score-from", options->score_from_s,
                      "Settle window: score from S seconds on (default 0 with --initial-pose leader, 1 otherwise)")
      ->check(InRange(0, kMaxDurationS));
  command
      ->add_option("--substeps", options->loop.substeps,
                   "mj_step calls per tick (0: control period / timestep); substeps x timestep must equal the "
                   "control period, so that sim time stays the clock")
      ->capture_default_str()
      ->check(InRange(0, kMaxSubsteps));
  AddFaultOptions(command, "device", options->loop.device_faults, options->device_offsets, options->device_scales,
                  "between the device and the graph");
  AddFaultOptions(command, "actuator", options->loop.actuator_faults, options->actuator_offsets,
                  options->actuator_scales,
                  "between the graph and the actuators");
  command->add_option("--seed", options->loop.device_faults.seed, "Seed of the fault injection")
      ->capture_default_str()
      ->check(InRange(0, kMaxSeed));
  command->add_option("--x-fl", options->x_fl, "Task mode: leader base in the follower base, x y z qx qy qz qw")
      ->expected(7)
      ->check(InRange(-kMaxPoseValue, kMaxPoseValue));
  command->add_option("--workspace-scale", options->loop.task.workspace_scale, "Task mode: leader -> follower scale")
      ->capture_default_str()
      ->check(InRange(0, kMaxWorkspaceScale, /*min_open=*/true));
  command->add_option("--ik-damping", options->loop.task.ik.damping, "Task mode: DLS damping")
      ->capture_default_str()
      ->check(InRange(0, kMaxIkWeight));
  command->add_option("--ik-iterations", options->loop.task.ik.max_iterations, "Task mode: IK iterations per tick")
      ->capture_default_str()
      ->check(InRange(1, kMaxIkIterations));
  command->add_option("--ik-position-weight", options->loop.task.ik.position_weight, "Task mode: 1/m")
      ->capture_default_str()
      ->check(InRange(0, kMaxIkWeight));
  command->add_option("--ik-orientation-weight", options->loop.task.ik.orientation_weight,
                      "Task mode: 1/rad (0: position only)")
      ->capture_default_str()
      ->check(InRange(0, kMaxIkWeight));
  command->add_option("--gripper-joint", options->loop.task.gripper_joint,
                      "Task mode: the joint of the follower's gripper actuator (e.g. finger_joint1 on the Panda)")
      ->capture_default_str();
  command->add_option("--gripper-input", options->gripper_input,
                      "Task mode: the action's gripper value: closedness ([0, 1], 1 closed), signed ([-1, 1], 1 closed) "
                      "or open-signed ([-1, 1], -1 closed: Isaac Teleop's GripperRetargeter)")
      ->capture_default_str();
  command->add_option("--set", options->set_parameters,
                      "NODE.PARAM=VALUE: set a live-tunable pipeline parameter before the run (repeatable), e.g. "
                      "leader_joints.offset.elbow_flex=0.1");
  command->add_option("--params", options->parameter_files,
                      "NODE=FILE: load a parameter file (JSON {name: value}, as tune's best.json) into node NODE");
  command->add_flag("--realtime", options->loop.realtime,
                    "Pace the loop on the wall clock (a live SO-101 or the emulated bus); missed deadlines are counted");
  command->add_option("--bus-drop", options->bus_drop,
                      "--stream emulated: probability a servo reply is lost on the bus (seeded by --seed)")
      ->check(InRange(0, 1));
  command->add_option("--bus-corrupt", options->bus_corrupt,
                      "--stream emulated: probability a servo reply has a bad checksum (seeded by --seed)")
      ->check(InRange(0, 1));
  AddLeaderCalibrationOptions(command, options->calibration, options->calibration_id, options->angle_convention);
  command->add_flag("--stdin-params", options->stdin_parameters,
                    "With --realtime: apply 'set NODE.PARAM VALUE' lines from stdin at the next frame");
  command->add_option("--watch-params", options->watched_parameter_files,
                      "NODE=FILE, with --realtime: load the parameter file into NODE whenever it changes");
  command->add_flag("--quiet", options->quiet, "Print no summary (errors and criteria failures still exit non-zero)");
  command->add_flag("--ghost", options->loop.pose_ghost, "Pose the scene's ghost leader from the leader's joints");
  command->add_flag("--strict", options->strict,
                    "Refuse an MCAP recording that was cut short (default: use the part kept, with a warning)");
  command->add_option("--out", options->out,
                      "Output folder for report.json, timeseries.csv (and video.mp4, frames), replaced as a whole "
                      "(default: teleopbench-out/<scenario name>)");
  command->add_flag("--plots", options->plots,
                    "Plot the run into DIR/plot_{joints,errors,ee,summary}.png (gnuplot, Debian's gnuplot-nox)");
  command->add_flag("--video", options->video, "Capture the run to DIR/video.mp4 (H.264), the ghost leader and a HUD in it");
  command->add_flag("--frames", options->frames, "Capture the run as PNG frames DIR/frame_NNNNNN.png");
  command->add_option("--camera", options->camera, "Capture camera: a camera of the scene, free, track or track:BODY; several separated by commas are views side by side")
      ->capture_default_str();
  command->add_option("--size", options->size, "Capture size WxH (even sides for video)")->capture_default_str();
  command->add_option("--fps", options->fps, "Capture frames per second of sim time")
      ->capture_default_str()
      ->check(InRange(1, 240));
  command->add_option("--quality", options->quality, "Capture quality: fast (CI) or nice (MSAA, shadows, reflections)")
      ->capture_default_str();
  command->add_option("--gl", options->gl, "GL backend: osmesa or egl")->capture_default_str();
  command->add_flag("--no-hud", options->no_hud, "Capture without the HUD (time, joint errors, events)");
  command->add_flag("--no-ghost", options->no_ghost, "Capture without the ghost leader");
  return command;
}

// After parsing: the scenario's keys give the flags the command line left out (scenario.h).
void ApplyRunScenario(RunOptions& options, CLI::App& command) {
  const Scenario scenario = LoadScenario(options.scenario.empty() ? kDefaultScenario : options.scenario, command);
  ApplyScenario(scenario, command);
  // Given on the command line or by the scenario (its key counts as the flag): then the scene must declare it.
  options.preset_given = command.get_option("--preset")->count() > 0;
  options.name = scenario.name;
  options.pass = scenario.pass;
  options.inline_pipeline = scenario.inline_pipeline;
  options.pipeline_source = scenario.path + " (inline pipeline)";
}

}  // namespace

void AddRunCommand(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* command = AddRunOptions(app, *options);
  command->callback([options, command] {
    ApplyRunScenario(*options, *command);
    RunClosedLoop(*options);
  });
}

std::vector<std::string> RunFlagNames() {
  CLI::App app;
  RunOptions options;
  std::vector<std::string> names;
  for (const CLI::Option* option : AddRunOptions(app, options)->get_options()) {
    for (const std::string& name : option->get_lnames()) {
      if (name != "help") names.push_back(name);
    }
  }
  return names;
}

RunOptions ParseRunArguments(const std::vector<std::string>& arguments) {
  CLI::App app("teleopbench", "teleopbench");
  RunOptions options;
  CLI::App* command = AddRunOptions(app, options);
  // CLI11 takes the arguments last first.
  std::vector<std::string> reversed(arguments.rbegin(), arguments.rend());
  reversed.push_back("run");
  try {  // the CLI is a catch site: CLI11's parse errors become usage errors, as teleopbench's main makes them
    app.parse(reversed);
  } catch (const CLI::Error& error) {
    throw UsageError(std::string("teleopbench run: ") + error.what());
  }
  ApplyRunScenario(options, *command);
  return options;
}

RunResult ExecuteRun(RunOptions options) {
  options.loop.action_mode =
      ParseFlagValue("teleopbench run: --action", [&] { return loop::ParseActionMode(options.action); });
  TB_USAGE_UNLESS(options.gripper_input == "closedness" || options.gripper_input == "signed" ||
                      options.gripper_input == "open-signed",
                  "teleopbench run: --gripper-input must be 'closedness', 'signed' or 'open-signed', got '",
                  options.gripper_input, "'");
  TB_USAGE_UNLESS(options.loop.task.ik.position_weight > 0 || options.loop.task.ik.orientation_weight > 0,
                  "teleopbench run: --ik-position-weight and --ik-orientation-weight are both 0: the IK would have "
                  "nothing to track");
  options.loop.task.gripper_input =
      options.gripper_input == "signed"        ? sim::GripperInput::kSigned
      : options.gripper_input == "open-signed" ? sim::GripperInput::kOpenSigned
                                               : sim::GripperInput::kClosedness;
  // Built-in names and bundled files (scenes/..., recordings/...) are found from any folder.
  options.scene = ResolveDataPath(options.scene, DataKind::kScene);
  // The default pipeline is the SO-101's for the action; a mobile base's depends on its device, so it is asked for.
  TB_USAGE_UNLESS(options.loop.action_mode != loop::ActionMode::kBase || !options.pipeline.empty() ||
                      !options.inline_pipeline.empty(),
                  "teleopbench run: --action base needs --pipeline (there is no default base pipeline), e.g. "
                  "--pipeline mobile_base_locomotion with --stream xr:thumbsticks, or mobile_base_foot_pedal with "
                  "--stream xr:pedals");
  if (options.pipeline.empty() && options.inline_pipeline.empty()) options.pipeline = "so101_follower_" + options.action;
  if (!options.pipeline.empty()) options.pipeline = ResolveDataPath(options.pipeline, DataKind::kPipeline);
  options.stream = ResolveStreamPath(options.stream, "teleopbench run: --stream");
  options.loop.device_faults.offsets = ParseJointValues(options.device_offsets, "teleopbench run: --device-offset", "elbow_flex=0.1");
  options.loop.actuator_faults.offsets = ParseJointValues(options.actuator_offsets, "teleopbench run: --actuator-offset", "elbow_flex=0.1");
  options.loop.device_faults.scales =
      ParseJointValues(options.device_scales, "teleopbench run: --device-scale", "elbow_flex=0.9");
  options.loop.actuator_faults.scales =
      ParseJointValues(options.actuator_scales, "teleopbench run: --actuator-scale", "elbow_flex=0.9");
  options.loop.actuator_faults.seed = options.loop.device_faults.seed + 1;  // independent streams, one seed
  if (!options.x_fl.empty()) {
    std::copy(options.x_fl.begin(), options.x_fl.end(), options.loop.task.X_FL.begin());
  }

  options.loop.score_from_s = options.score_from_s.value_or(
      options.loop.initial_pose == "leader" ? 0.0 : kSettleWindowAwayFromLeaderS);
  TB_USAGE_UNLESS(std::isfinite(options.loop.score_from_s) && options.loop.score_from_s >= 0 &&
                      options.loop.score_from_s < options.loop.duration_s,
                  "teleopbench run: --score-from must be in [0, --duration = ", options.loop.duration_s, "), got ",
                  options.loop.score_from_s);

  const StreamSpec stream_spec = ParseStreamSpec(options.stream, "teleopbench run: --stream");
  const bool writes_files = !options.out.empty();
  if (writes_files) {
    CheckOutputIsNotAnInput("teleopbench run", {"--out", options.out},
                            {{"--scene", options.scene}, {"--pipeline", options.pipeline},
                             {"--stream", stream_spec.path}, {"--calibration", options.calibration}},
                            /*output_is_folder=*/true);
    // Before the run, not after it; a usage error: the flag names a folder the run may not replace.
    ParseFlagValue("teleopbench run", [&] { loop::CheckRunOutputFolder(options.out, "--out"); });
  }
  const bool capturing = options.video || options.frames;
  TB_USAGE_UNLESS(writes_files || (!capturing && !options.plots),
                  "teleopbench run: --plots, --video and --frames write into the output folder: give --out DIR");
  std::optional<loop::CaptureConfig> capture_config;
  if (capturing) capture_config = MakeCaptureConfig(options);
  options.loop.pose_ghost = options.loop.pose_ghost || (capturing && !options.no_ghost);
  if (capture_config && options.loop.pose_ghost) capture_config->render.extra_geom_groups = {sim::kGhostGeomGroup};

  const sim::Model model = sim::Model::FromFile(
      options.scene, sim::LoadOptions{.gain_preset = options.preset,
                                      .kp = options.kp,
                                      .gain_preset_if_declared = !options.preset_given});
  options.preset = model.gain_preset();  // what was applied: the report says so
  ParseFlagValue("teleopbench run: --initial-pose", [&] { loop::CheckInitialPose(options.loop.initial_pose, model); });
  retarget::Graph graph = options.pipeline.empty()
                              ? pipeline::ParsePipeline(options.inline_pipeline, options.pipeline_source)
                              : pipeline::LoadPipelineFile(options.pipeline);
  options.loop.leader_description = "--stream '" + options.stream + "'";
  // A leader arm, or an XR stream (tracked controllers) that writes the graph's XR sources itself.
  std::unique_ptr<devices::LeaderDevice> leader;
  std::unique_ptr<loop::XrStream> xr;
  std::unique_ptr<loop::ClosedLoop> loop_holder;
  TB_USAGE_UNLESS(stream_spec.kind == StreamKind::kEmulated || (options.bus_drop == 0 && options.bus_corrupt == 0),
                  "teleopbench run: --bus-drop and --bus-corrupt act on the emulated bus: use --stream emulated");
  if (stream_spec.kind == StreamKind::kXr) {
    TB_USAGE_UNLESS(options.calibration.empty() && options.calibration_id.empty() && options.angle_convention == "isaac",
                    "teleopbench run: --calibration, --id and --angle-convention are for a leader arm, not an XR stream");
    xr = MakeXrStream(stream_spec, options.strict);
    loop_holder = std::make_unique<loop::ClosedLoop>(options.loop, *xr, graph, model);
  } else {
    leader = MakeStream(options, model);
    loop_holder = std::make_unique<loop::ClosedLoop>(options.loop, *leader, graph, model);
  }
  loop::ClosedLoop& closed_loop = *loop_holder;
  // After the loop has taken the leader references from the pipeline as loaded: --set and --params change the
  // command, never the truth the follower is scored against (so tuning cannot move its own target).
  ApplyParameters(options, graph);
  TB_USAGE_UNLESS(options.loop.realtime || (!options.stdin_parameters && options.watched_parameter_files.empty()),
                  "teleopbench run: --stdin-params and --watch-params need --realtime (a run in sim time is over "
                  "before a change could arrive)");
  std::vector<LiveParameters::WatchedFile> watched;
  for (const std::string& item : options.watched_parameter_files) {
    const std::size_t eq = item.find('=');
    TB_USAGE_UNLESS(eq != std::string::npos && eq > 0 && eq + 1 < item.size(), "teleopbench run: --watch-params '",
                    item, "': expected NODE=FILE");
    watched.push_back({item.substr(0, eq), item.substr(eq + 1)});
  }


  // Every output goes into a temporary folder beside --out, swapped in whole at the end (or removed).
  std::optional<PendingDirectory> out;
  if (writes_files) out.emplace(options.out, "teleopbench run: --out");
  std::optional<loop::RunCapture> capture;
  if (capture_config) {  // only with an output folder (checked above)
    if (options.video) capture_config->video = out->temporary() / "video.mp4";
    if (options.frames) capture_config->frames_dir = out->temporary();
    capture.emplace(model, *capture_config);
    closed_loop.SetObserver(&*capture);
  }
  std::optional<RunProgress> progress;
  if (::isatty(STDERR_FILENO) != 0) {
    progress.emplace(capture ? &*capture : nullptr, capture ? &*capture : nullptr, options.loop.duration_s);
    closed_loop.SetObserver(&*progress);
  }
  // Started last, so that a change's time is measured from (within a millisecond of) the loop's first tick.
  std::optional<LiveParameters> live;
  if (options.stdin_parameters || !watched.empty()) live.emplace(graph, options.stdin_parameters, std::move(watched));
  closed_loop.Run();
  const std::vector<loop::ParameterChange> changes = live ? live->Stop() : std::vector<loop::ParameterChange>{};
  const scoring::RunScores scores = closed_loop.ComputeScores();
  loop::RunDescription description = {{"scenario", options.name},
                                             {"scene", options.scene},
                                             {"preset", options.preset},
                                             {"stream", options.stream},
                                             {"pipeline", options.pipeline.empty() ? options.pipeline_source
                                                                                   : options.pipeline}};
  if (options.kp) description["kp"] = internal::Concat(*options.kp);
  RunResult result;
  result.name = options.name;
  result.outputs = loop::MakeRunOutputs(description, closed_loop, scores, options.pass, changes);
  result.summary = loop::FormatSummary(closed_loop, scores);
  result.stats = closed_loop.stats();
  result.captured_frames = capture ? capture->frames() : 0;
  if (!out) return result;
  loop::WriteRunOutputs(out->temporary(), result.outputs);
  if (options.plots) loop::WriteRunPlots(out->temporary(), closed_loop, scores);
  // Last: the page embeds the plots and links the video written above.
  loop::WriteRunHtml(out->temporary(), description, closed_loop, scores, result.outputs.report_json);
  out->Commit();
  return result;
}

void RunClosedLoop(RunOptions options) {
  if (options.out.empty()) options.out = "teleopbench-out/" + options.name;
  const bool plots = options.plots, video = options.video, frames = options.frames, quiet = options.quiet;
  const std::string out = options.out;
  const RunResult result = ExecuteRun(std::move(options));
  if (!quiet) std::fputs(result.summary.c_str(), stdout);
  const loop::ClosedLoopStats& stats = result.stats;
  std::string captured;
  if (plots) captured += ", plot_*.png";
  if (video) captured += ", video.mp4";
  if (frames) captured += ", frame_*.png";
  if (video || frames) captured += " (" + std::to_string(result.captured_frames) + " frames)";
  if (!quiet) std::fprintf(stderr, "teleopbench run: %lld ticks in %.3f s wall (%.0f ticks/s); wrote %s: report.json, "
                       "timeseries.csv, report.html%s\n",
               static_cast<long long>(stats.ticks), stats.wall_time_s,
               stats.wall_time_s > 0 ? static_cast<double>(stats.ticks) / stats.wall_time_s : 0.0,
               out.c_str(), captured.c_str());
  const std::vector<loop::CriterionResult>& criteria = result.outputs.criteria;
  if (criteria.empty()) return;
  std::size_t failed = 0;
  for (const loop::CriterionResult& criterion : criteria) {
    if (!quiet) std::printf("%s  %s\n", criterion.passed ? "pass" : "FAIL", criterion.verdict.c_str());
    failed += criterion.passed ? 0 : 1;
  }
  if (failed > 0) {
    const auto first = std::find_if(criteria.begin(), criteria.end(),
                                    [](const loop::CriterionResult& criterion) { return !criterion.passed; });
    throw CriteriaFailed(internal::Concat("scenario '", result.name, "': ", failed, " of ", criteria.size(),
                                          " pass criteria failed; first: ", first->verdict));
  }
}

}  // namespace tb::cli
