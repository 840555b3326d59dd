#pragma once

// Offscreen rendering of a MuJoCo scene to RGB frames, through MuJoCo's own renderer (mjv/mjr) on an offscreen GL
// context (gl_context.h): no display, any size, rows top-down, nothing allocated per frame.
//
//   sim::OffscreenRenderer renderer(model, {.width = 640, .height = 480, .cameras = {sim::ParseCamera("front")}});
//   std::vector<std::uint8_t> rgb(renderer.frame_bytes());
//   renderer.Render(data, rgb);                        // 640 x 480 x 3 bytes, the top row first
//
// With several cameras the frame is split into views side by side, left to right, each as tall as the frame and an
// equal share of its width (two cameras at 1280x480: two 640x480 views).
//
// The renderer keeps its own copy of the model (mj_copyModel): the offscreen buffer's size and sample count are
// model fields that mjr_makeContext reads, and the caller's Model stays const. MuJoCo's outputs are deterministic
// here: the same scene, state and settings give the same bytes, with OSMesa and with EGL on Mesa's llvmpipe.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/core/pose.h"
#include "sim/mujoco/model.h"
#include "sim/render/gl_context.h"

namespace tb::sim {

/// Which camera renders.
struct CameraSpec {
  enum class Kind {
    kFree,   ///< MuJoCo's free camera about the model's centre (or `lookat`, `distance`, `azimuth`, `elevation`)
    kNamed,  ///< a <camera> of the model, by name
    kTrack,  ///< a free camera that follows a body: the end-effector site's body, or `name`'s body
  };
  Kind kind = Kind::kFree;
  std::string name;  ///< kNamed: the camera; kTrack: a body (empty: the body of site "ee")
  std::optional<std::array<double, 3>> lookat;  ///< kFree: m; unset: the model's centre
  std::optional<double> distance;               ///< kFree, kTrack: m
  std::optional<double> azimuth;                ///< deg
  std::optional<double> elevation;              ///< deg
};

/// "free", "track", "track:BODY" or a camera name.
CameraSpec ParseCamera(std::string_view text);
/// One camera or several separated by commas ("front,track"), left to right.
/// @throws std::exception if an item is empty or there are more than kMaxRenderViews.
std::vector<CameraSpec> ParseCameras(std::string_view text);

inline constexpr std::size_t kMaxRenderViews = 4;

/// Rendering quality. kFast (the default, for CI): no multisampling, no shadows, no reflections, about 5x faster
/// on a software rasteriser. kNice: 4x MSAA, shadows and reflections, as MuJoCo's viewer.
enum class RenderQuality { kFast, kNice };

/// "fast" or "nice". @throws std::exception listing both otherwise.
RenderQuality ParseRenderQuality(std::string_view name);

struct RenderConfig {
  int width = 640;   ///< pixels, in [kMinRenderSide, kMaxRenderSide]
  int height = 480;
  /// The views, left to right (1 to kMaxRenderViews); each is width / cameras.size() pixels wide.
  std::vector<CameraSpec> cameras{CameraSpec{}};
  /// Geom groups shown besides MuJoCo's default 0-2 (e.g. sim::kGhostGeomGroup), each in [0, 5].
  std::vector<int> extra_geom_groups;
  RenderQuality quality = RenderQuality::kFast;
  GlBackend backend = GlBackend::kOsmesa;
};

/// What is drawn over the scene in one frame.
struct FrameAnnotations {
  const char* labels = nullptr;   ///< text at the top left of the first view in MuJoCo's font, lines split by '\n'
  const char* values = nullptr;   ///< the column beside `labels`, line for line
  std::span<const Pose> markers;  ///< poses in the world, each drawn as an axis triad (x red, y green, z blue)
};

/// Most markers one frame draws; more are left out (the scene's geom buffer is sized for them).
inline constexpr std::size_t kMaxRenderMarkers = 8;

inline constexpr int kMinRenderSide = 16;
inline constexpr int kMaxRenderSide = 4096;

/// Renders frames of one model. Not copyable; use it on the thread that made it (its GL context is current there).
class OffscreenRenderer {
 public:
  /// Creates the GL context, copies the model with the requested offscreen size, and resolves the camera.
  /// @throws std::exception naming the size, camera (listing the model's cameras) or body if one is wrong, or the
  ///         GL backend if it cannot be created.
  OffscreenRenderer(const Model& model, RenderConfig config);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  int width() const { return config_.width; }
  int height() const { return config_.height; }
  /// width x height x 3: the size of one RGB frame.
  std::size_t frame_bytes() const;
  const RenderConfig& config() const { return config_; }

  /// Renders `data`'s current state (positions as they are: call Forward after writing qpos) into `rgb`, 8-bit RGB,
  /// rows top-down, one view per camera, with `annotations` over it. Does not allocate.
  /// @pre data was made for the model given at construction (checked; aborts otherwise); rgb.size() == frame_bytes().
  void Render(Data& data, std::span<std::uint8_t> rgb, const FrameAnnotations& annotations = {});

 private:
  struct Mujoco;  // MuJoCo's scene, context, cameras and options (renderer.cc)

  void AddMarkers(std::span<const Pose> markers);
  RenderConfig config_;
  std::uint64_t model_id_ = 0;
  GlContext gl_;
  std::unique_ptr<Mujoco> mujoco_;
  std::unique_ptr<std::uint8_t[]> row_;  // one row, for flipping bottom-up to top-down in place
};

}  // namespace tb::sim
