#include "sim/render/renderer.h"

#include <mujoco/mujoco.h>

#include <cstring>
#include <vector>

#include "retarget/core/error.h"

namespace tb::sim {
namespace {

// Geoms the scene may hold: the SO-101 follower with its ghost has about 60; room for richer scenes.
constexpr int kMaxSceneGeoms = 2000;

std::vector<std::string> NamesOf(const mjModel* m, int count, const int* addresses) {
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) names.emplace_back(m->names + addresses[i]);
  return names;
}

}  // namespace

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
  mjvCamera camera{};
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
  mjv_makeScene(m, &mj.scene, kMaxSceneGeoms);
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

  const CameraSpec& camera = config_.camera;
  mjv_defaultFreeCamera(m, &mj.camera);
  switch (camera.kind) {
    case CameraSpec::Kind::kFree: break;
    case CameraSpec::Kind::kNamed: {
      const int id = mj_name2id(m, mjOBJ_CAMERA, camera.name.c_str());
      TB_THROW_UNLESS(id >= 0, "OffscreenRenderer: '", model.source(), "' has no camera '", camera.name,
                      "'; its cameras are ", FormatNameList(NamesOf(m, m->ncam, m->name_camadr)),
                      " (or use free, track)");
      mj.camera.type = mjCAMERA_FIXED;
      mj.camera.fixedcamid = id;
      break;
    }
    case CameraSpec::Kind::kTrack: {
      int body = -1;
      if (camera.name.empty()) {
        const int site = mj_name2id(m, mjOBJ_SITE, "ee");
        TB_THROW_UNLESS(site >= 0, "OffscreenRenderer: '", model.source(),
                        "' has no site 'ee' to track; name a body (track:BODY)");
        body = m->site_bodyid[site];
      } else {
        body = mj_name2id(m, mjOBJ_BODY, camera.name.c_str());
        TB_THROW_UNLESS(body >= 0, "OffscreenRenderer: '", model.source(), "' has no body '", camera.name,
                        "' to track; its bodies are ", FormatNameList(NamesOf(m, m->nbody, m->name_bodyadr)));
      }
      mj.camera.type = mjCAMERA_TRACKING;
      mj.camera.trackbodyid = body;
      mj.camera.distance = 0.5;  // close enough to see the jaw, far enough to keep the wrist in the picture
      break;
    }
  }
  if (camera.lookat) std::copy(camera.lookat->begin(), camera.lookat->end(), mj.camera.lookat);
  if (camera.distance) mj.camera.distance = *camera.distance;
  if (camera.azimuth) mj.camera.azimuth = *camera.azimuth;
  if (camera.elevation) mj.camera.elevation = *camera.elevation;

  row_ = std::make_unique<std::uint8_t[]>(static_cast<std::size_t>(config_.width) * 3);
}

OffscreenRenderer::~OffscreenRenderer() = default;

std::size_t OffscreenRenderer::frame_bytes() const {
  return static_cast<std::size_t>(config_.width) * static_cast<std::size_t>(config_.height) * 3;
}

void OffscreenRenderer::Render(Data& data, std::span<std::uint8_t> rgb, const char* overlay_labels,
                               const char* overlay_values) {
  TB_DEMAND(data.model_id() == model_id_);
  TB_DEMAND(rgb.size() == frame_bytes());
  Mujoco& mj = *mujoco_;
  const mjrRect viewport{0, 0, config_.width, config_.height};
  mjv_updateScene(mj.model.get(), data.raw(), &mj.option, nullptr, &mj.camera, mjCAT_ALL, &mj.scene);
  mjr_render(viewport, &mj.scene, &mj.context);
  if (overlay_labels != nullptr) {
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, overlay_labels, overlay_values, &mj.context);
  }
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

}  // namespace tb::sim
