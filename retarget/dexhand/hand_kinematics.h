#pragma once

// The robot hand as dex-retargeting sees it (dexsuite/dex-retargeting@3f56141b: robot_wrapper.py,
// kinematics_adaptor.py), on our kin::Model:
//
// - dof order: pinocchio's, which dex-retargeting and Isaac Teleop report: depth first from the root link, a link's
//   child joints visited in lexicographic (byte) order of joint name, because urdfdom keeps joints in a name-keyed
//   std::map and pinocchio walks its child lists. kin::Model numbers joints in file order instead, so this class
//   maps between the two. (LEAP: 1, 0, 2, 3, 12, 13, 14, 15, 5, 4, 6, 7, 9, 8, 10, 11.)
// - only revolute and prismatic joints (pinocchio's wrapper refuses a continuous joint: nq = 2, nv = 1);
// - mimic joints stay ordinary dofs here; mimic_joints() lists them for the optimiser's adaptor;
// - the optional 6-DoF dummy free joint of add_dummy_free_joint: dummy_x/y/z_translation_joint (prismatic, +-5 m)
//   then dummy_x/y/z_rotation_joint (revolute, +-2 pi), chained above the URDF's root with identity origins, so
//   they are the first six dofs; the new root link is "dummy_root_link" and the links between the dummy joints
//   are named after them ("dummy_x_translation_link", ...).
// - link positions and their position Jacobians dp/dq (3 x dofs, in the root frame): for a revolute dof k above the
//   link, column k = a_k x (p - o_k) with the world axis a_k through o_k; prismatic: a_k; other columns 0. This is
//   what upstream computes as R_link * (pinocchio's LOCAL frame Jacobian)[:3].
//
// After construction nothing here allocates: ForwardKinematics and the queries work in place.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "retarget/kinematics/forward_kinematics.h"
#include "retarget/kinematics/model.h"

namespace tb::dex {

/// A mimic joint in dof indices: q[dof] = multiplier * q[source_dof] + offset.
struct MimicDof {
  std::size_t dof = 0;
  std::size_t source_dof = 0;
  double multiplier = 1.0;
  double offset = 0.0;
};

class HandKinematics {
 public:
  /// Loads `urdf_path` (mimic joints allowed), optionally adding the dummy free joint.
  /// @throws std::exception naming the file for an unreadable URDF or one with a continuous joint.
  static HandKinematics FromUrdfFile(const std::string& urdf_path, bool add_dummy_free_joint);

  /// @throws std::exception naming the model's source and the joint if a movable joint is continuous.
  explicit HandKinematics(kin::Model model);

  const kin::Model& model() const { return model_; }
  std::size_t num_dofs() const { return dof_names_.size(); }
  /// Dof names in pinocchio's order.
  const std::vector<std::string>& dof_names() const { return dof_names_; }
  std::optional<std::size_t> FindDof(std::string_view name) const;
  /// Position limits in dof order.
  const Eigen::VectorXd& lower_limits() const { return lower_; }
  const Eigen::VectorXd& upper_limits() const { return upper_; }
  /// The URDF's mimic joints, in dof order of the mimic joint.
  const std::vector<MimicDof>& mimic_joints() const { return mimic_; }

  /// The link (a URDF link, not a fixed joint) called `name`.
  /// @throws std::exception naming the model and `what` (the config key), listing the links; it says so when
  ///         `name` is a joint rather than a link.
  kin::LinkIndex FindLink(std::string_view name, std::string_view what) const;

  /// Forward kinematics at `q` (num_dofs(), dof order). Does not allocate.
  /// @pre q is finite and has num_dofs() entries.
  void ForwardKinematics(const Eigen::Ref<const Eigen::VectorXd>& q);
  /// The origin of `link` in the root frame, from the last ForwardKinematics.
  Eigen::Vector3d LinkPosition(kin::LinkIndex link) const;
  /// dp/dq of `link`'s origin, 3 x num_dofs() in dof order, from the last ForwardKinematics. Does not allocate.
  void LinkPositionJacobian(kin::LinkIndex link, Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> J) const;

 private:
  kin::Model model_;
  kin::Data data_;
  std::vector<std::string> dof_names_;
  std::vector<std::size_t> dof_of_q_;  // kin q index -> dof index
  std::vector<std::size_t> q_of_dof_;  // dof index -> kin q index
  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  std::vector<MimicDof> mimic_;
  Eigen::VectorXd q_kin_;  // ForwardKinematics' scratch, in kin order
};

/// `model` with the dummy free joint above its root (see the file comment).
kin::Model AddDummyFreeJoint(const kin::Model& model);

}  // namespace tb::dex
