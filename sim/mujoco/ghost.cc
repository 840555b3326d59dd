#include "sim/mujoco/ghost.h"

#include <algorithm>
#include <cmath>

#include <mujoco/mujoco.h>

#include "retarget/core/error.h"

namespace tb::sim {

struct GhostPoser::Scratch {
  struct DataDeleter {
    void operator()(mjData* d) const { mj_deleteData(d); }
  };
  std::unique_ptr<mjData, DataDeleter> data;
};

GhostPoser::GhostPoser(const Model& model, std::vector<std::string> joint_names, std::string prefix)
    : model_id_(model.id()),
      model_(model.raw()),
      joint_names_(std::move(joint_names)),
      scratch_(std::make_unique<Scratch>()) {
  const mjModel* m = model.raw();
  std::vector<std::string> model_joints;
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] == mjJNT_HINGE || m->jnt_type[j] == mjJNT_SLIDE) model_joints.emplace_back(m->names + m->name_jntadr[j]);
  }
  for (const std::string& name : joint_names_) {
    const std::optional<int> id = model.FindId("joint", name);
    TB_THROW_UNLESS(id && (m->jnt_type[*id] == mjJNT_HINGE || m->jnt_type[*id] == mjJNT_SLIDE),
                    "sim::GhostPoser: leader joint '", name, "' is not a hinge or slide joint of '", model.source(),
                    "'; leader joints: ", FormatNameList(joint_names_), "; model joints: ",
                    FormatNameList(model_joints));
    qpos_address_.push_back(m->jnt_qposadr[*id]);
  }
  for (int b = 1; b < m->nbody; ++b) {
    const std::string name = m->names + m->name_bodyadr[b];
    const std::optional<int> ghost = model.FindId("body", prefix + name);
    if (!ghost || m->body_mocapid[*ghost] < 0) continue;
    follower_body_.push_back(b);
    ghost_mocap_.push_back(m->body_mocapid[*ghost]);
  }
  TB_THROW_UNLESS(!follower_body_.empty(), "sim::GhostPoser: '", model.source(), "' has no mocap bodies named '",
                  prefix, "<body>'");
  scratch_->data.reset(mj_makeData(m));
  TB_THROW_UNLESS(scratch_->data != nullptr, "sim::GhostPoser: MuJoCo could not allocate scratch data");
}

GhostPoser::GhostPoser(GhostPoser&&) noexcept = default;
GhostPoser& GhostPoser::operator=(GhostPoser&&) noexcept = default;
GhostPoser::~GhostPoser() = default;

void GhostPoser::PoseGhost(std::span<const double> q, Data& data) {
  TB_THROW_UNLESS(q.size() == joint_names_.size(), "sim::GhostPoser::PoseGhost(): q size: expected ",
                  joint_names_.size(), ", got ", q.size());
  TB_THROW_UNLESS(data.model_id() == model_id_, "sim::GhostPoser::PoseGhost(): data belongs to another model");
  for (const double value : q) {
    if (!std::isfinite(value)) return;
  }
  mjData* s = scratch_->data.get();
  for (std::size_t i = 0; i < q.size(); ++i) s->qpos[qpos_address_[i]] = q[i];
  mj_kinematics(model_, s);
  mjData* d = data.raw();
  for (std::size_t i = 0; i < follower_body_.size(); ++i) {
    const int b = follower_body_[i];
    const int mocap = ghost_mocap_[i];
    std::copy(s->xpos + 3 * b, s->xpos + 3 * b + 3, d->mocap_pos + 3 * mocap);
    std::copy(s->xquat + 4 * b, s->xquat + 4 * b + 4, d->mocap_quat + 4 * mocap);
  }
}

}  // namespace tb::sim
