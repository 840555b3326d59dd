#include "retarget/kinematics/forward_kinematics.h"

#include <cmath>
#include <cstddef>
#include <vector>

#include "retarget/core/error.h"

namespace tb::kin {
namespace {

void CheckData(const Model& model, const Data& data, const char* caller) {
  TB_THROW_UNLESS(data.model_id() == model.id() && data.num_links() == model.num_links(), caller,
                  "(): this kin::Data was made for a different model than '", model.source(),
                  "'; make one with kin::Data(model)");
}

void CheckQueryable(const Model& model, const Data& data, LinkIndex link, const char* caller) {
  CheckData(model, data, caller);
  TB_THROW_UNLESS(data.has_kinematics(), caller, "(): call ForwardKinematics(model, data, q) first");
  TB_THROW_UNLESS(link.value < model.num_links(), caller, "(): link index ", link.value, " is out of range for '",
                  model.source(), "', which has ", model.num_links(), " links");
}

// R * (rotation by `angle` about the unit `axis`), without forming the 3x3 for the common coordinate axes (the
// SO-101 rotates about z only): post-multiplying by a coordinate rotation only mixes two columns.
void RotateAboutAxis(Eigen::Matrix3d& R, const Eigen::Vector3d& axis, double angle) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  int fixed_column = -1;
  if (axis.x() == 1.0) fixed_column = 0;
  if (axis.y() == 1.0) fixed_column = 1;
  if (axis.z() == 1.0) fixed_column = 2;
  if (fixed_column >= 0) {
    // For a rotation about e_k, columns (k+1, k+2) mod 3 turn by the angle in their plane.
    const int a = (fixed_column + 1) % 3;
    const int b = (fixed_column + 2) % 3;
    const Eigen::Vector3d column_a = R.col(a);
    R.col(a) = c * column_a + s * R.col(b);
    R.col(b) = c * R.col(b) - s * column_a;
    return;
  }
  // Rodrigues: R_J = I + s [a]x + (1 - c) [a]x^2 = c I + s [a]x + (1 - c) a a^T.
  Eigen::Matrix3d skew;
  skew << 0.0, -axis.z(), axis.y(),  //
      axis.z(), 0.0, -axis.x(),      //
      -axis.y(), axis.x(), 0.0;
  const Eigen::Matrix3d R_J =
      c * Eigen::Matrix3d::Identity() + s * skew + (1.0 - c) * (axis * axis.transpose());
  R = R * R_J;
}

}  // namespace

Data::Data(const Model& model)
    : model_id_(model.id()), X_WB_(model.num_links(), Eigen::Isometry3d::Identity()) {}

void ForwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  CheckData(model, data, "kin::ForwardKinematics");
  TB_THROW_UNLESS(static_cast<std::size_t>(q.size()) == model.num_joints(),
                  "kin::ForwardKinematics(): q has the wrong size: expected ", model.num_joints(), ", got ", q.size(),
                  " (one value per movable joint of '", model.source(), "', in the order ",
                  FormatNameList(model.joint_names()), ")");
  if (!q.allFinite()) {
    for (std::size_t i = 0; i < model.num_joints(); ++i) {
      TB_THROW_UNLESS(std::isfinite(q[static_cast<Eigen::Index>(i)]), "kin::ForwardKinematics(): q[", i, "] (joint '",
                      model.joint_names()[i], "') is ", q[static_cast<Eigen::Index>(i)], "; expected a finite value");
    }
  }

  const std::vector<Joint>& joints = model.all_joints();
  data.X_WB_[0].setIdentity();
  for (std::size_t k = 0; k < joints.size(); ++k) {
    const Joint& joint = joints[k];
    const Eigen::Isometry3d& X_WP = data.X_WB_[joint.parent.value];
    // X_WC = X_WP * X_PJ * X_JC(q), with X_JC a rotation about or a translation along the joint axis.
    Eigen::Matrix3d R_WC = X_WP.linear() * joint.X_PJ.linear();
    Eigen::Vector3d p_WC = X_WP.translation() + X_WP.linear() * joint.X_PJ.translation();
    if (joint.q_index) {
      const double q_i = q[static_cast<Eigen::Index>(joint.q_index->value)];
      if (joint.type == JointType::kPrismatic) {
        p_WC += R_WC * (joint.axis_J * q_i);
      } else {
        RotateAboutAxis(R_WC, joint.axis_J, q_i);
      }
    }
    Eigen::Isometry3d& X_WC = data.X_WB_[k + 1];
    X_WC.linear() = R_WC;
    X_WC.translation() = p_WC;
  }
  data.has_kinematics_ = true;
}

const Eigen::Isometry3d& LinkTransform(const Model& model, const Data& data, LinkIndex link) {
  CheckQueryable(model, data, link, "kin::LinkTransform");
  return data.X_WB_[link.value];
}

Pose LinkPose(const Model& model, const Data& data, LinkIndex link) {
  const Eigen::Isometry3d& X_WB = LinkTransform(model, data, link);
  // Eigen's Quaternion(const Matrix3&) (Shepperd's branches) as is: neither normalised nor moved to qw >= 0, so the
  // vector is bit for bit what upstream's pinocchio::SE3ToXYZQUAT(oMf) gives for the same rotation matrix.
  const Eigen::Quaterniond q_WB(X_WB.linear());
  const Eigen::Vector3d& p = X_WB.translation();
  return Pose{p.x(), p.y(), p.z(), q_WB.x(), q_WB.y(), q_WB.z(), q_WB.w()};
}

void LinkJacobian(const Model& model, const Data& data, LinkIndex link, Eigen::Ref<Eigen::MatrixXd> J_WB) {
  CheckQueryable(model, data, link, "kin::LinkJacobian");
  TB_THROW_UNLESS(J_WB.rows() == 6 && static_cast<std::size_t>(J_WB.cols()) == model.num_joints(),
                  "kin::LinkJacobian(): the Jacobian has the wrong size: expected 6 x ", model.num_joints(), ", got ",
                  J_WB.rows(), " x ", J_WB.cols());
  J_WB.setZero();
  const Eigen::Vector3d p_WBo = LinkTransform(model, data, link).translation();
  const std::vector<Joint>& joints = model.all_joints();
  // Walk from the link up to the root. The child frame C of a joint shares its origin with the joint frame for a
  // revolute joint and its axis direction for every joint type, so X_WC alone gives the axis and pivot in W.
  for (std::size_t c = link.value; c != 0; c = joints[c - 1].parent.value) {
    const Joint& joint = joints[c - 1];
    if (!joint.q_index) continue;
    const Eigen::Index column = static_cast<Eigen::Index>(joint.q_index->value);
    const Eigen::Isometry3d& X_WC = data.X_WB_[c];
    const Eigen::Vector3d axis_W = X_WC.linear() * joint.axis_J;
    if (joint.type == JointType::kPrismatic) {
      J_WB.block<3, 1>(0, column) = axis_W;
    } else {
      J_WB.block<3, 1>(0, column) = axis_W.cross(p_WBo - X_WC.translation());
      J_WB.block<3, 1>(3, column) = axis_W;
    }
  }
}

Jacobian LinkJacobian(const Model& model, const Data& data, LinkIndex link) {
  Jacobian J_WB(6, static_cast<Eigen::Index>(model.num_joints()));
  LinkJacobian(model, data, link, J_WB);
  return J_WB;
}

}  // namespace tb::kin
