#include "sim/cli/render_command.h"

#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>

#include "retarget/core/error.h"
#include "sim/cli/usage.h"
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
  CheckOutputIsNotAnInput("render", {"--out", options.out}, {{"SCENE", options.scene}});

  const sim::Model model = sim::Model::FromFile(options.scene, sim::LoadOptions{options.preset});
  sim::Data data(model);
  ParseFlagValue("render: --keyframe", [&] { sim::Reset(model, data, options.keyframe); });
  if (!options.qpos.empty()) {
    TB_USAGE_UNLESS(options.qpos.size() == static_cast<std::size_t>(model.nq()), "render: --qpos: '", model.source(),
                    "' has nq = ", model.nq(), ", got ", options.qpos.size(), " values");
    std::copy(options.qpos.begin(), options.qpos.end(), data.qpos().begin());
  }
  for (const auto& [joint, value] : ParseJointValues(options.joints, "render: --joint", "shoulder_pan=0.5")) {
    data.qpos(JointAddress(model, joint)) = value;
  }
  sim::Forward(model, data);

  sim::OffscreenRenderer renderer(model, config);
  std::vector<std::uint8_t> rgb(renderer.frame_bytes());
  renderer.Render(data, rgb);
  sim::WritePng(options.out, width, height, rgb, "render: --out");
  std::fprintf(stderr, "teleopbench render: wrote %s (%dx%d, camera %s, %s)\n", options.out.c_str(), width, height,
               options.camera.c_str(), std::string(sim::ToString(config.backend)).c_str());
}

}  // namespace tb::cli
