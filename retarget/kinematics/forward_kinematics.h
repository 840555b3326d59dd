#pragma once

// Forward kinematics and geometric Jacobians over a kin::Model (Pinocchio's Model/Data split, Drake's names).
//
// Data is the workspace: made once from a model, it holds the pose X_WB of every link. ForwardKinematics fills it
// from a configuration q; the queries below read it. Neither ForwardKinematics nor the queries that write into a
// caller's matrix allocate, so they are safe on a per-frame path.
//
// World frame W = the root link's frame (the base is fixed). Poses come out as a 4x4 rigid transform
// (Eigen::Isometry3d) or as the 7-vector [x, y, z, qx, qy, qz, qw]: position in metres, then a unit quaternion with
// the scalar last (the layout upstream's retargeters emit), with the sign Eigen's Quaternion(const Matrix3&) gives,
// unflipped: that is what upstream's pinocchio::SE3ToXYZQUAT emits, so qw < 0 for some rotations of more than 120°.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "retarget/core/pose.h"
#include "retarget/kinematics/model.h"

namespace tb::kin {

using tb::Pose;  // [x, y, z, qx, qy, qz, qw]: retarget/core/pose.h

/// A 6 x nq geometric Jacobian.
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// Per-run workspace of forward kinematics for one Model (and its copies). Not thread-safe: one thread per Data.
class Data {
 public:
  /// Allocates everything forward kinematics needs for `model`.
  explicit Data(const Model& model);

  /// The id() of the model this workspace was made for.
  std::uint64_t model_id() const { return model_id_; }
  std::size_t num_links() const { return X_WB_.size(); }
  /// Whether ForwardKinematics has filled this workspace (the queries need it).
  bool has_kinematics() const { return has_kinematics_; }

 private:
  friend void ForwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q);
  friend const Eigen::Isometry3d& LinkTransform(const Model& model, const Data& data, LinkIndex link);
  friend void LinkJacobian(const Model& model, const Data& data, LinkIndex link, Eigen::Ref<Eigen::MatrixXd> J_WB);

  std::uint64_t model_id_;
  bool has_kinematics_ = false;
  std::vector<Eigen::Isometry3d> X_WB_;  // pose of each link B in the world, in model link order
};

/// Computes the pose of every link of `model` at configuration `q` (nq x 1, joint_names() order) into `data`.
/// Limits are not enforced: q is taken as given. Does not allocate.
/// @throws std::exception if `data` was made for another model, q.size() != nq ("expected N, got M"), or q holds a
///         NaN or infinite value.
void ForwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q);

/// X_WB: the pose of `link` in the world from the last ForwardKinematics.
/// @pre ForwardKinematics(model, data, q) has been called.
/// @throws std::exception if `data` belongs to another model, has no kinematics yet, or `link` is out of range.
const Eigen::Isometry3d& LinkTransform(const Model& model, const Data& data, LinkIndex link);

/// The pose of `link` in the world as [x, y, z, qx, qy, qz, qw]; see LinkTransform for preconditions.
Pose LinkPose(const Model& model, const Data& data, LinkIndex link);

/// Writes the geometric Jacobian of `link` at the last ForwardKinematics configuration into `J_WB` (6 x nq).
///
/// Rows 0-2 are linear, rows 3-5 angular, both expressed in the world frame W: [v_WBo; w_WB] = J_WB * q_dot, where
/// v_WBo is the velocity of the link origin Bo and w_WB the angular velocity of B. Columns of joints that are not
/// on the chain from the root to `link` are zero. Does not allocate.
/// @pre ForwardKinematics(model, data, q) has been called.
/// @throws std::exception if `J_WB` is not 6 x nq, or as LinkTransform.
void LinkJacobian(const Model& model, const Data& data, LinkIndex link, Eigen::Ref<Eigen::MatrixXd> J_WB);

/// The same, returned as a new matrix (allocates; for tests and set-up code).
Jacobian LinkJacobian(const Model& model, const Data& data, LinkIndex link);

}  // namespace tb::kin
