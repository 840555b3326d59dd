#pragma once

// `teleopbench render`: one still image of a scene in a given state, for docs and bug reports.
//
//   teleopbench render scenes/so101_follower.xml --keyframe home --joint shoulder_pan=0.5 --camera front --out a.png

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sim/render/renderer.h"

namespace CLI {
class App;
}  // namespace CLI

namespace tb::cli {

struct RenderOptions {
  std::string scene;
  std::string out;
  std::string preset;                  ///< a gain preset of the scene (rendering does not depend on it)
  std::string keyframe;                ///< start from this keyframe; empty: qpos0
  std::vector<double> qpos;            ///< the whole qpos, in the model's order (nq values)
  std::string timeseries;              ///< a run's timeseries.csv: pose the follower from its row at `time_s`
  double time_s = 0.0;                 ///< the row's t_s (the nearest row)
  bool ghost = false;                  ///< with `timeseries`: pose the ghost leader from the row's leader columns
  std::vector<std::string> joints;     ///< "JOINT=VALUE" (rad or m), applied last
  std::string size = "640x480";
  std::string camera = "free";
  std::string quality = "fast";
  std::string gl = "osmesa";
};

/// "WxH" with each side in [kMinRenderSide, kMaxRenderSide]. @throws UsageError naming `flag`.
std::pair<int, int> ParseImageSize(std::string_view text, std::string_view flag);

/// Adds the `render` subcommand to `app`.
void AddRenderCommand(CLI::App& app);

/// Renders the still and writes the PNG. @throws std::exception naming the scene, joint, camera or file.
void RunRender(const RenderOptions& options);

}  // namespace tb::cli
