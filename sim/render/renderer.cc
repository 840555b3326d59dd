#include "sim/render/renderer.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <vector>

#include "retarget/core/error.h"

namespace tb::sim {
namespace {

// Geoms the scene may hold: the SO-101 follower with its ghost has about 60; room for richer scenes, and for the
// markers' geoms on top (kGeomsPerMarker each).
constexpr int kMaxSceneGeoms = 2000;
constexpr int kGeomsPerMarker = 4;

// A marker: three axes of kMarkerAxisM, kMarkerWidthM thick, and a translucent ball where they meet.
constexpr double kMarkerAxisM = 0.06;
constexpr double kMarkerWidthM = 0.004;
constexpr double kMarkerBallM = 0.012;
constexpr std::array<std::array<float, 4>, 3> kAxisRgba = {{{0.9f, 0.15f, 0.15f, 1.0f},
                                                            {0.15f, 0.8f, 0.15f, 1.0f},
                                                            {0.2f, 0.35f, 0.95f, 1.0f}}};
constexpr std::array<float, 4> kBallRgba = {1.0f, 0.85f, 0.2f, 0.45f};

std::vector<std::string> NamesOf(const mjModel* m, int count, const int* addresses) {
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) names.emplace_back(m->names + addresses[i]);
  return names;
}

// MuJoCo's camera for `spec` in model `m` (a copy of `model`, which names it in errors).
mjvCamera MakeCamera(const Model& model, const mjModel* m, const CameraSpec& spec) {
  mjvCamera camera;
  mjv_defaultFreeCamera(m, &camera);
  switch (spec.kind) {
    case CameraSpec::Kind::kFree: break;
    case CameraSpec::Kind::kNamed: {
      const int id = mj_name2id(m, mjOBJ_CAMERA, spec.name.c_str());
      TB_THROW_UNLESS(id >= 0, "OffscreenRenderer: '", model.source(), "' has no camera '", spec.name,
                      "'; its cameras are ", FormatNameList(NamesOf(m, m->ncam, m->name_camadr)),
                      " (or use free, track)");
      camera.type = mjCAMERA_FIXED;
      camera.fixedcamid = id;
      break;
    }
    case CameraSpec::Kind::kTrack: {
      int body = -1;
      if (spec.name.empty()) {
        const int site = mj_name2id(m, mjOBJ_SITE, "ee");
        TB_THROW_UNLESS(site >= 0, "OffscreenRenderer: '", model.source(),
                        "' has no site 'ee' to track; name a body (track:BODY)");
        body = m->site_bodyid[site];
      } else {
        body = mj_name2id(m, mjOBJ_BODY, spec.name.c_str());
        TB_THROW_UNLESS(body >= 0, "OffscreenRenderer: '", model.source(), "' has no body '", spec.name,
                        "' to track; its bodies are ", FormatNameList(NamesOf(m, m->nbody, m->name_bodyadr)));
      }
      camera.type = mjCAMERA_TRACKING;
      camera.trackbodyid = body;
      camera.distance = 0.5;  // close enough to see the jaw, far enough to keep the wrist in the picture
      break;
    }
  }
  if (spec.lookat) std::copy(spec.lookat->begin(), spec.lookat->end(), camera.lookat);
  if (spec.distance) camera.distance = *spec.distance;
  if (spec.azimuth) camera.azimuth = *spec.azimuth;
  if (spec.elevation) camera.elevation = *spec.elevation;
  return camera;
}

}  // namespace

std::vector<CameraSpec> ParseCameras(std::string_view text) {
  std::vector<CameraSpec> cameras;
  for (std::size_t start = 0;;) {
    const std::size_t comma = text.find(',', start);
    const std::string_view item = text.substr(start, comma == std::string_view::npos ? text.npos : comma - start);
    TB_THROW_UNLESS(!item.empty(), "cameras '", text, "': an empty camera name; expected NAME[,NAME...]");
    cameras.push_back(ParseCamera(item));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  TB_THROW_UNLESS(cameras.size() <= kMaxRenderViews, "cameras '", text, "': ", cameras.size(),
                  " cameras; a frame holds at most ", kMaxRenderViews, " views");
  return cameras;
}

CameraSpec ParseCamera(std::string_view text) {
  CameraSpec spec;
  if (text.empty() || text == "free") return spec;
  if (text == "track" || text.starts_with("track:")) {
    spec.kind = CameraSpec::Kind::kTrack;
    if (text.size() > 6) spec.name = std::string(text.substr(6));
    return spec;
  }
  spec.kind = CameraSpec::Kind::kNamed;
  spec.name = std::string(text);
  return spec;
}

RenderQuality ParseRenderQuality(std::string_view name) {
  if (name == "fast") return RenderQuality::kFast;
  if (name == "nice") return RenderQuality::kNice;
  TB_THROW("render quality must be one of [fast, nice], got '", name, "'");
}

struct OffscreenRenderer::Mujoco {
  struct ModelDeleter {
    void operator()(mjModel* m) const { mj_deleteModel(m); }
  };
  std::unique_ptr<mjModel, ModelDeleter> model;
  mjvScene scene{};
  mjrContext context{};
  std::vector<mjvCamera> cameras;  // one per view
  mjvOption option{};
  bool scene_made = false;
  bool context_made = false;

  ~Mujoco() {
    if (context_made) mjr_freeContext(&context);
    if (scene_made) mjv_freeScene(&scene);
  }
};

OffscreenRenderer::OffscreenRenderer(const Model& model, RenderConfig config)
    : config_(std::move(config)), model_id_(model.id()), gl_(config_.backend), mujoco_(std::make_unique<Mujoco>()) {
  TB_THROW_UNLESS(config_.width >= kMinRenderSide && config_.width <= kMaxRenderSide &&
                      config_.height >= kMinRenderSide && config_.height <= kMaxRenderSide,
                  "OffscreenRenderer: size ", config_.width, "x", config_.height, " is outside [", kMinRenderSide,
                  ", ", kMaxRenderSide, "] per side");
  Mujoco& mj = *mujoco_;
  mj.model.reset(mj_copyModel(nullptr, model.raw()));
  TB_DEMAND(mj.model != nullptr);
  mjModel* m = mj.model.get();
  // The offscreen buffer is sized from the request, not from the file's offwidth/offheight.
  m->vis.global.offwidth = config_.width;
  m->vis.global.offheight = config_.height;
  const bool nice = config_.quality == RenderQuality::kNice;
  m->vis.quality.offsamples = nice ? 4 : 0;

  mjv_defaultOption(&mj.option);
  for (const int group : config_.extra_geom_groups) {
    TB_THROW_UNLESS(group >= 0 && group < mjNGROUP, "OffscreenRenderer: geom group ", group, " is outside [0, ",
                    mjNGROUP - 1, "]");
    mj.option.geomgroup[group] = 1;
  }
  mjv_defaultScene(&mj.scene);
  mjv_makeScene(m, &mj.scene, kMaxSceneGeoms + kGeomsPerMarker * static_cast<int>(kMaxRenderMarkers));
  mj.scene_made = true;
  mj.scene.flags[mjRND_SHADOW] = nice ? 1 : 0;
  mj.scene.flags[mjRND_REFLECTION] = nice ? 1 : 0;
  mjr_defaultContext(&mj.context);
  // MuJoCo's overlay font in pixels does not scale with the image: the smaller font below 720 rows.
  mjr_makeContext(m, &mj.context, config_.height < 720 ? mjFONTSCALE_100 : mjFONTSCALE_150);
  mj.context_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &mj.context);
  TB_THROW_UNLESS(mj.context.currentBuffer == mjFB_OFFSCREEN && mj.context.offWidth == config_.width &&
                      mj.context.offHeight == config_.height,
                  "OffscreenRenderer: the ", ToString(config_.backend), " context gave no ", config_.width, "x",
                  config_.height, " offscreen buffer");

  TB_THROW_UNLESS(!config_.cameras.empty() && config_.cameras.size() <= kMaxRenderViews, "OffscreenRenderer: ",
                  config_.cameras.size(), " cameras; give 1 to ", kMaxRenderViews);
  TB_THROW_UNLESS(config_.width / static_cast<int>(config_.cameras.size()) >= kMinRenderSide, "OffscreenRenderer: ",
                  config_.cameras.size(), " views in ", config_.width, " pixels are narrower than ", kMinRenderSide,
                  " each");
  for (const CameraSpec& camera : config_.cameras) mj.cameras.push_back(MakeCamera(model, m, camera));

  row_ = std::make_unique<std::uint8_t[]>(static_cast<std::size_t>(config_.width) * 3);
}

OffscreenRenderer::~OffscreenRenderer() = default;

std::size_t OffscreenRenderer::frame_bytes() const {
  return static_cast<std::size_t>(config_.width) * static_cast<std::size_t>(config_.height) * 3;
}

void OffscreenRenderer::Render(Data& data, std::span<std::uint8_t> rgb, const FrameAnnotations& annotations) {
  TB_DEMAND(data.model_id() == model_id_);
  TB_DEMAND(rgb.size() == frame_bytes());
  Mujoco& mj = *mujoco_;
  const int views = static_cast<int>(mj.cameras.size());
  for (int v = 0; v < views; ++v) {
    // View v spans [v W / n, (v + 1) W / n): the views tile the frame's width exactly.
    const int left = v * config_.width / views;
    const mjrRect view{left, 0, (v + 1) * config_.width / views - left, config_.height};
    mjv_updateScene(mj.model.get(), data.raw(), &mj.option, nullptr, &mj.cameras[static_cast<std::size_t>(v)],
                    mjCAT_ALL, &mj.scene);
    AddMarkers(annotations.markers);
    mjr_render(view, &mj.scene, &mj.context);
    if (v == 0 && annotations.labels != nullptr) {
      mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, view, annotations.labels, annotations.values, &mj.context);
    }
  }
  const mjrRect viewport{0, 0, config_.width, config_.height};
  mjr_readPixels(rgb.data(), nullptr, viewport, &mj.context);
  // GL reads rows bottom-up; images and video want the top row first.
  const std::size_t stride = static_cast<std::size_t>(config_.width) * 3;
  for (int top = 0, bottom = config_.height - 1; top < bottom; ++top, --bottom) {
    std::uint8_t* a = rgb.data() + static_cast<std::size_t>(top) * stride;
    std::uint8_t* b = rgb.data() + static_cast<std::size_t>(bottom) * stride;
    std::memcpy(row_.get(), a, stride);
    std::memcpy(a, b, stride);
    std::memcpy(b, row_.get(), stride);
  }
}

void OffscreenRenderer::AddMarkers(std::span<const Pose> markers) {
  mjvScene& scene = mujoco_->scene;
  for (const Pose& pose : markers.first(std::min(markers.size(), kMaxRenderMarkers))) {
    if (scene.ngeom + kGeomsPerMarker > scene.maxgeom) return;  // a scene at its limit: MuJoCo's own geoms first
    mjtNum quat[4] = {pose[6], pose[3], pose[4], pose[5]};  // MuJoCo's quaternions are scalar first
    mju_normalize4(quat);
    mjtNum mat[9];
    mju_quat2Mat(mat, quat);
    const mjtNum ball[3] = {kMarkerBallM, 0, 0};
    mjvGeom* geom = &scene.geoms[scene.ngeom++];
    mjv_initGeom(geom, mjGEOM_SPHERE, ball, pose.data(), mat, kBallRgba.data());
    geom->category = mjCAT_DECOR;
    for (int axis = 0; axis < 3; ++axis) {
      geom = &scene.geoms[scene.ngeom++];
      mjv_initGeom(geom, mjGEOM_CAPSULE, nullptr, nullptr, nullptr, kAxisRgba[static_cast<std::size_t>(axis)].data());
      geom->category = mjCAT_DECOR;
      // The axis's direction is column `axis` of the rotation matrix (row-major).
      mjv_makeConnector(geom, mjGEOM_CAPSULE, kMarkerWidthM, pose[0], pose[1], pose[2],
                        pose[0] + kMarkerAxisM * mat[axis], pose[1] + kMarkerAxisM * mat[3 + axis],
                        pose[2] + kMarkerAxisM * mat[6 + axis]);
    }
  }
}

}  // namespace tb::sim
