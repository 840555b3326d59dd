#pragma once

// The ghost leader: a visual-only copy of the follower (mocap bodies "ghost_<body>" with contype = conaffinity = 0
// geoms, see scenes/so101_follower.xml) posed from the leader's joint positions, for a video overlay.
//
// Mocap bodies take no part in the dynamics, so posing them never changes the simulation. The poses come from
// MuJoCo's kinematics of the follower's bodies (not its geoms and sites) on a scratch mjData: ghost_<B> gets the
// pose body B would have at the leader's joint positions.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "sim/mujoco/model.h"

namespace tb::sim {

/// Poses the ghost leader of one model. Keeps a pointer to the model: the Model must outlive it.
/// The geom group of the ghost's visual geoms in teleopbench's scenes: hidden by MuJoCo's default visualisation
/// (groups 0-2), so the ghost shows only where a renderer asks for it.
inline constexpr int kGhostGeomGroup = 3;

class GhostPoser {
 public:
  /// @param joint_names  the leader's joints in the order PoseGhost receives them; each must be a follower joint
  /// @param prefix       ghost body names are prefix + follower body name
  /// @throws std::exception if the model has no ghost bodies, or a joint name is not a hinge or slide joint of the
  ///         model (listing the names given and the model's joints).
  GhostPoser(const Model& model, std::vector<std::string> joint_names, std::string prefix = "ghost_");
  GhostPoser(GhostPoser&&) noexcept;
  GhostPoser& operator=(GhostPoser&&) noexcept;
  ~GhostPoser();

  const std::vector<std::string>& joint_names() const { return joint_names_; }
  /// Number of ghost bodies found.
  std::size_t num_bodies() const { return follower_body_.size(); }

  /// Writes the ghost's mocap poses into `data` for leader joint positions q (rad or m, joint_names() order).
  /// Non-finite entries leave the ghost where it was. Does not allocate. The poses show in the next render (or
  /// after Forward()).
  /// @pre `data` was made for the same model (checked; aborts otherwise, see model.h's error policy).
  /// @throws std::exception if q.size() != joint_names().size().
  void PoseGhost(std::span<const double> q, Data& data);

 private:
  struct Scratch;
  void BodyKinematics(int body) const;

  std::uint64_t model_id_;
  const mjModel_* model_;
  std::vector<std::string> joint_names_;
  std::vector<QposAddress> qpos_address_;
  std::vector<int> follower_body_;  // body ids
  std::vector<int> ghost_mocap_;    // mocap ids of the matching ghost bodies
  std::vector<int> chain_bodies_;   // the ghosted bodies and their ancestors, parents first
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace tb::sim
