#include "sim/mujoco/ghost.h"

#include <algorithm>
#include <cmath>

#include <mujoco/mujoco.h>

#include "retarget/core/error.h"

namespace tb::sim {

struct GhostPoser::Scratch {
  explicit Scratch(const Model& model) : data(model) {}
  Data data;  // the leader's configuration: the simulation's Data only receives the mocap poses
};

GhostPoser::GhostPoser(const Model& model, std::vector<std::string> joint_names, std::string prefix)
    : model_id_(model.id()),
      model_(model.raw()),
      joint_names_(std::move(joint_names)),
      scratch_(std::make_unique<Scratch>(model)) {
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
    qpos_address_.push_back(QposAddress{m->jnt_qposadr[*id]});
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
  // Every ghosted body and its ancestors, parents first (MuJoCo numbers a parent before its children).
  std::vector<std::uint8_t> needed(static_cast<std::size_t>(m->nbody), 0);
  for (const int body : follower_body_) {
    for (int b = body; b > 0; b = m->body_parentid[b]) needed[static_cast<std::size_t>(b)] = 1;
  }
  for (int b = 1; b < m->nbody; ++b) {
    if (needed[static_cast<std::size_t>(b)]) chain_bodies_.push_back(b);
  }
  // Bodies off the ghost's chains (the world, fixed bases) keep the poses of Data's first full pass.
}

// The world pose of body b from its parent's and its joints, as mj_kinematics computes it (MuJoCo's engine_core_smooth
// mj_kinematics: the body frame in the parent's, then each hinge rotates about its anchor and each slide shifts along
// its axis). Only the ghost's bodies are updated: the full pass also places every geom and site of the scene, which
// costs as much again as the bodies and is not needed for mocap poses.
void GhostPoser::BodyKinematics(int b) const {
  const mjModel* m = model_;
  mjData* s = scratch_->data.raw();
  mjtNum* xpos = s->xpos + 3 * b;
  mjtNum* xquat = s->xquat + 4 * b;
  const int parent = m->body_parentid[b];
  mju_rotVecQuat(xpos, m->body_pos + 3 * b, s->xquat + 4 * parent);
  mju_addTo3(xpos, s->xpos + 3 * parent);
  mju_mulQuat(xquat, s->xquat + 4 * parent, m->body_quat + 4 * b);
  for (int j = m->body_jntadr[b]; j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
    const int address = m->jnt_qposadr[j];
    const mjtNum* axis = m->jnt_axis + 3 * j;
    const mjtNum angle = s->qpos[address] - m->qpos0[address];
    if (m->jnt_type[j] == mjJNT_SLIDE) {
      mjtNum world_axis[3];
      mju_rotVecQuat(world_axis, axis, xquat);
      mju_addToScl3(xpos, world_axis, angle);
    } else if (m->jnt_type[j] == mjJNT_HINGE) {
      mjtNum anchor[3], local[4], offset[3];
      mju_rotVecQuat(anchor, m->jnt_pos + 3 * j, xquat);
      mju_addTo3(anchor, xpos);
      mju_axisAngle2Quat(local, axis, angle);
      mju_mulQuat(xquat, xquat, local);
      mju_rotVecQuat(offset, m->jnt_pos + 3 * j, xquat);
      mju_sub3(xpos, anchor, offset);
    }
  }
  mju_normalize4(xquat);
}

GhostPoser::GhostPoser(GhostPoser&&) noexcept = default;
GhostPoser& GhostPoser::operator=(GhostPoser&&) noexcept = default;
GhostPoser::~GhostPoser() = default;

void GhostPoser::PoseGhost(std::span<const double> q, Data& data) {
  TB_THROW_UNLESS(q.size() == joint_names_.size(), "sim::GhostPoser::PoseGhost(): q size: expected ",
                  joint_names_.size(), ", got ", q.size());
  TB_DEMAND(data.model_id() == model_id_);
  for (const double value : q) {
    if (!std::isfinite(value)) return;
  }
  mjData* s = scratch_->data.raw();
  for (std::size_t i = 0; i < q.size(); ++i) s->qpos[qpos_address_[i].value] = q[i];
  for (const int b : chain_bodies_) BodyKinematics(b);
  mjData* d = data.raw();
  for (std::size_t i = 0; i < follower_body_.size(); ++i) {
    const int b = follower_body_[i];
    const int mocap = ghost_mocap_[i];
    std::copy(s->xpos + 3 * b, s->xpos + 3 * b + 3, d->mocap_pos + 3 * mocap);
    std::copy(s->xquat + 4 * b, s->xquat + 4 * b + 4, d->mocap_quat + 4 * mocap);
  }
}

}  // namespace tb::sim
