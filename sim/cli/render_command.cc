#include "sim/cli/render_command.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <memory>

#include "devices/replay/csv_trace.h"
#include "retarget/core/error.h"
#include "retarget/core/joint_state.h"
#include "sim/cli/usage.h"
#include "sim/mujoco/ghost.h"
#include "sim/mujoco/model.h"
#include "sim/render/png.h"

namespace tb::cli {
namespace {

// The position of `joint` in qpos, or a usage error listing what the scene has.
sim::QposAddress JointAddress(const sim::Model& model, const std::string& joint) {
  const std::optional<sim::QposAddress> address = model.JointQposAddress(joint);
  if (address) return *address;
  std::vector<std::string> names;
  for (const std::string& name : model.JointNames()) {
    if (model.JointQposAddress(name)) names.push_back(name);
  }
  throw UsageError(internal::Concat("render: --joint '", joint, "': '", model.source(),
                                    "' has no hinge or slide joint of that name; its hinge and slide joints are ",
                                    FormatNameList(names)));
}

// The row of a run's timeseries.csv nearest to `time_s` (the first of two equally near).
const JointStateFrame& NearestRow(const JointTrace& series, const std::string& path, double time_s) {
  TB_USAGE_UNLESS(!series.frames.empty(), "render: --timeseries '", path, "' has no rows");
  const std::int64_t t_ns = std::llround(time_s * 1e9);
  const auto after = std::lower_bound(series.frames.begin(), series.frames.end(), t_ns,
                                      [](const JointStateFrame& row, std::int64_t t) { return row.sample_time_ns < t; });
  const double last_s = static_cast<double>(series.frames.back().sample_time_ns) * 1e-9;
  TB_USAGE_UNLESS(time_s <= last_s + 1e-9, "render: --time ", time_s, ": '", path, "' spans 0 to ", last_s, " s");
  if (after == series.frames.begin()) return *after;
  if (after == series.frames.end()) return series.frames.back();
  const auto before = std::prev(after);
  return t_ns - before->sample_time_ns <= after->sample_time_ns - t_ns ? *before : *after;
}

// Poses the follower (and, with `ghost`, the ghost leader) from the row of `options.timeseries` at options.time_s:
// each hinge or slide joint J of the scene takes column follower_J (the ghost: leader_J) where the file has it.
void PoseFromTimeseries(const RenderOptions& options, const sim::Model& model, sim::Data& data) {
  const JointTrace series = devices::LoadCsvTrace(options.timeseries);
  const JointStateFrame& row = NearestRow(series, options.timeseries, options.time_s);
  std::vector<std::string> posed, leader_joints;
  std::vector<double> leader_values;
  for (const std::string& joint : model.JointNames()) {
    const std::optional<sim::QposAddress> address = model.JointQposAddress(joint);
    if (!address) continue;
    if (const JointSample* follower = row.Find("follower_" + joint)) {
      data.qpos(*address) = follower->position;
      posed.push_back(joint);
    }
    if (const JointSample* leader = row.Find("leader_" + joint)) {
      leader_joints.push_back(joint);
      leader_values.push_back(leader->position);
    }
  }
  TB_USAGE_UNLESS(!posed.empty(), "render: --timeseries '", options.timeseries, "' has no column follower_J for a joint J of '",
                  model.source(), "' (a run's timeseries.csv of this scene has one per scored joint)");
  if (!options.ghost) return;
  TB_USAGE_UNLESS(model.FindId("body", "ghost_base_link").has_value(), "render: --ghost: '", model.source(),
                  "' has no ghost leader (bodies ghost_*)");
  sim::GhostPoser ghost(model, leader_joints);
  ghost.PoseGhost(leader_values, data);
}

}  // namespace

std::pair<int, int> ParseImageSize(std::string_view text, std::string_view flag) {
  const std::size_t x = text.find('x');
  int width = 0, height = 0;
  const bool parsed =
      x != std::string_view::npos &&
      std::from_chars(text.data(), text.data() + x, width).ptr == text.data() + x &&
      std::from_chars(text.data() + x + 1, text.data() + text.size(), height).ptr == text.data() + text.size();
  TB_USAGE_UNLESS(parsed && width >= sim::kMinRenderSide && width <= sim::kMaxRenderSide &&
                      height >= sim::kMinRenderSide && height <= sim::kMaxRenderSide,
                  flag, " '", text, "': expected WIDTHxHEIGHT with each side in [", sim::kMinRenderSide, ", ",
                  sim::kMaxRenderSide, "], e.g. 640x480");
  return {width, height};
}

void AddRenderCommand(CLI::App& app) {
  auto options = std::make_shared<RenderOptions>();
  CLI::App* command = app.add_subcommand("render", "Render one still of a scene in a given state to PNG");
  command->add_option("scene", options->scene, "Scene (MJCF or URDF)")->required();
  command->add_option("--out", options->out, "PNG file to write (atomically)")->required();
  command->add_option("--preset", options->preset, "Gain preset of the scene (does not change the picture)");
  command->add_option("--keyframe", options->keyframe, "Start from this keyframe of the scene (default: qpos0)");
  command->add_option("--qpos", options->qpos, "The whole qpos, nq values in the model's order")
      ->check(InRange(-1e3, 1e3));
  CLI::Option* timeseries = command->add_option(
      "--timeseries", options->timeseries,
      "A run's timeseries.csv: pose the follower from its follower_* columns at --time (after --keyframe, --qpos)");
  command->add_option("--time", options->time_s, "The time of the --timeseries row, s (the nearest row)")
      ->check(InRange(0, 1e7))
      ->needs(timeseries);
  command->add_flag("--ghost", options->ghost, "With --timeseries: show the ghost leader at the row's leader_* columns")
      ->needs(timeseries);
  command->add_option("--joint", options->joints, "JOINT=VALUE (rad or m), applied after the rest (repeatable)");
  command->add_option("--size", options->size, "Image size WxH")->capture_default_str();
  command->add_option("--camera", options->camera, "A camera of the scene, free, track or track:BODY; several separated by commas are views side by side")
      ->capture_default_str();
  command->add_option("--quality", options->quality, "fast (no MSAA, shadows, reflections) or nice")
      ->capture_default_str();
  command->add_option("--gl", options->gl, "GL backend: osmesa or egl")->capture_default_str();
  command->callback([options] { RunRender(*options); });
}

void RunRender(const RenderOptions& options) {
  const auto [width, height] = ParseImageSize(options.size, "render: --size");
  sim::RenderConfig config{.width = width, .height = height};
  config.cameras = ParseFlagValue("render: --camera", [&] { return sim::ParseCameras(options.camera); });
  config.quality = ParseFlagValue("render: --quality", [&] { return sim::ParseRenderQuality(options.quality); });
  config.backend = ParseFlagValue("render: --gl", [&] { return sim::ParseGlBackend(options.gl); });
  CheckOutputIsNotAnInput("render", {"--out", options.out},
                          {{"SCENE", options.scene}, {"--timeseries", options.timeseries}});

  const sim::Model model = sim::Model::FromFile(options.scene, sim::LoadOptions{options.preset});
  sim::Data data(model);
  ParseFlagValue("render: --keyframe", [&] { sim::Reset(model, data, options.keyframe); });
  if (!options.qpos.empty()) {
    TB_USAGE_UNLESS(options.qpos.size() == static_cast<std::size_t>(model.nq()), "render: --qpos: '", model.source(),
                    "' has nq = ", model.nq(), ", got ", options.qpos.size(), " values");
    std::copy(options.qpos.begin(), options.qpos.end(), data.qpos().begin());
  }
  if (!options.timeseries.empty()) PoseFromTimeseries(options, model, data);
  for (const auto& [joint, value] : ParseJointValues(options.joints, "render: --joint", "shoulder_pan=0.5")) {
    data.qpos(JointAddress(model, joint)) = value;
  }
  sim::Forward(model, data);

  if (options.ghost) config.extra_geom_groups = {sim::kGhostGeomGroup};
  sim::OffscreenRenderer renderer(model, config);
  std::vector<std::uint8_t> rgb(renderer.frame_bytes());
  renderer.Render(data, rgb);
  sim::WritePng(options.out, width, height, rgb, "render: --out");
  std::fprintf(stderr, "teleopbench render: wrote %s (%dx%d, camera %s, %s)\n", options.out.c_str(), width, height,
               options.camera.c_str(), std::string(sim::ToString(config.backend)).c_str());
}

}  // namespace tb::cli
