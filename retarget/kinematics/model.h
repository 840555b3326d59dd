#pragma once

// The immutable kinematic model of a fixed-base robot: links (frames) and the joints between them, loaded from a
// URDF. As in Pinocchio's Model/Data split (and MuJoCo's mjModel/mjData), the Model is const, the Data is the
// workspace, and algorithms are free functions.
//
//   const kin::Model model = kin::Model::FromUrdfFile("scenes/so101_leader.urdf");
//   kin::Data data(model);
//   const kin::LinkIndex ee = model.FindLink("gripper_frame_link");   // resolve names once
//   kin::ForwardKinematics(model, data, q);                            // then per frame, no allocation
//   const kin::Pose pose = kin::LinkPose(model, data, ee);             // [x, y, z, qx, qy, qz, qw]
//
// Conventions (Drake monogram notation: X_AB is the pose of frame B in frame A, p_AB its translation, R_AB its
// rotation):
// - The world frame W is the root link's frame: the base is fixed and X_W,root is the identity.
// - Links are stored in depth-first pre-order from the root, so a link's parent always has a smaller index and
//   forward kinematics is one pass. Children are visited in the order their joints appear in the file.
// - Joint k of all_joints() connects link k + 1 (its child) to that link's parent. Its frame J is the URDF joint
//   <origin> in the parent link frame P (X_PJ); the child link frame C equals J at q = 0 and moves about (revolute,
//   continuous) or along (prismatic) the unit axis expressed in J.
// - "Joint" in num_joints(), joint_names(), joint() and FindJoint() means a movable joint; JointIndex is its position
//   in the configuration vector q (nq = num_joints()). Fixed joints are kept in all_joints() and give their child
//   link a frame like any other.
// - Units are SI: radians for revolute and continuous joints, metres for prismatic ones.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tb::kin {

/// Index of a link frame in a Model (position in link_names()). Typed so a joint index cannot stand in for it.
struct LinkIndex {
  std::size_t value = 0;
  friend bool operator==(LinkIndex, LinkIndex) = default;
};

/// Index of a movable joint in a Model, which is also its position in the configuration vector q.
struct JointIndex {
  std::size_t value = 0;
  friend bool operator==(JointIndex, JointIndex) = default;
};

/// The joint types teleopbench supports: URDF's single-DOF joints and fixed joints.
enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic };

/// The URDF spelling of a joint type ("fixed", "revolute", "continuous", "prismatic").
std::string_view ToString(JointType type);

/// A URDF <mimic>: the joint's position is meant to be multiplier * q[joint] + offset. The model records it, but the
/// joint stays an ordinary movable joint with its own place in q, as in pinocchio; whoever fills q applies the
/// coupling (retarget/dexhand/hand_kinematics.h does, as dex-retargeting's MimicJointKinematicAdaptor).
struct JointMimic {
  std::string joint;        ///< the mimicked (source) joint: a movable joint of the same model
  double multiplier = 1.0;  ///< URDF default 1
  double offset = 0.0;      ///< rad or m; URDF default 0
};

/// How a URDF is read where consumers differ.
struct UrdfOptions {
  /// Keep mimic joints as movable joints with Joint::mimic set, instead of refusing the file. Off by default: a
  /// consumer that does not apply the coupling would silently treat the joint as independent.
  bool allow_mimic_joints = false;
};

/// One URDF joint: the parent-to-child transform at q = 0 and how the child moves.
struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  LinkIndex parent;  ///< the parent link P
  LinkIndex child;   ///< the child link C
  /// Pose of the joint frame J in the parent link frame P (the URDF <origin>); X_PC at q = 0.
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();
  /// Unit motion axis expressed in J; zero for a fixed joint.
  Eigen::Vector3d axis_J = Eigen::Vector3d::Zero();
  double lower = 0.0;           ///< position limit, rad or m; -inf for a continuous joint, 0 for a fixed one
  double upper = 0.0;           ///< position limit, rad or m; +inf for a continuous joint, 0 for a fixed one
  double velocity_limit = 0.0;  ///< rad/s or m/s as given in the URDF <limit>; 0 when absent
  double effort_limit = 0.0;    ///< N·m or N as given in the URDF <limit>; 0 when absent
  /// Position in q for a movable joint, none for a fixed one. Assigned by the Model (any input value is replaced).
  std::optional<JointIndex> q_index;
  /// The URDF <mimic> of a movable joint (only with UrdfOptions::allow_mimic_joints), none otherwise.
  std::optional<JointMimic> mimic;

  bool is_movable() const { return type != JointType::kFixed; }
};

/// An immutable tree of links and joints with a fixed base. Cheap to share by const reference; copies are
/// interchangeable (they keep the same id(), so a Data made for one works with the other).
class Model {
 public:
  /// Builds a model from links in tree order and their joints.
  /// @param source       where the model came from (a file path), used in error messages
  /// @param link_names   every link, root first; a link's parent must come before it
  /// @param joints       joints[k] must have child == LinkIndex{k + 1} and a parent before it; movable joints need a
  ///                     unit axis (within 1e-9) and lower <= upper; X_PJ must be a rigid transform; a mimic
  ///                     must name another movable joint, with a finite multiplier and offset
  /// @throws std::exception if any of that does not hold, or a link or joint name is empty or repeated.
  Model(std::string source, std::vector<std::string> link_names, std::vector<Joint> joints);

  /// Loads a URDF file with urdfdom. Movable joints are numbered in depth-first order from the root link, children
  /// in file order (never urdfdom's alphabetical maps). Thread-safe with respect to other teleopbench loads.
  /// @throws std::exception naming the file and the element if the file cannot be read, is not a valid URDF, has a
  ///         floating, planar or other multi-DOF joint, a mimic joint (unless `options` allows them; then a mimic
  ///         of a joint that is not movable), or a movable joint with a zero axis or lower > upper.
  static Model FromUrdfFile(const std::string& path, const UrdfOptions& options = {});

  /// Same as FromUrdfFile for URDF text held in memory; `source_name` stands for the file name in messages.
  /// Mesh file names are not resolved (kinematics never reads them).
  static Model FromUrdfString(const std::string& urdf_xml, const std::string& source_name,
                              const UrdfOptions& options = {});

  /// The file (or source name) the model came from.
  const std::string& source() const { return source_; }
  /// Identifies this model (and its copies); Data records it.
  std::uint64_t id() const { return id_; }

  /// Number of links (frames), root included.
  std::size_t num_links() const { return link_names_.size(); }
  /// Every link name in tree order; position i is LinkIndex{i}.
  const std::vector<std::string>& link_names() const { return link_names_; }
  /// @pre link is valid for this model.
  const std::string& link_name(LinkIndex link) const { return link_names_[link.value]; }
  /// The root link, whose frame is the world frame.
  LinkIndex root_link() const { return LinkIndex{0}; }
  /// The parent of `link`, none for the root. @throws std::exception if `link` is out of range.
  std::optional<LinkIndex> parent_link(LinkIndex link) const;
  /// The joint between `link` and its parent. @throws std::exception if `link` is the root or out of range.
  const Joint& parent_joint(LinkIndex link) const;
  bool HasLink(std::string_view name) const;
  /// @throws std::exception naming the model's source and listing the links if there is no link `name`.
  LinkIndex FindLink(std::string_view name) const;

  /// Number of movable joints: the size nq of the configuration vector.
  std::size_t num_joints() const { return movable_.size(); }
  /// Movable joint names in q order.
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  /// The movable joint at position `index` of q. @throws std::exception if out of range.
  const Joint& joint(JointIndex index) const;
  bool HasJoint(std::string_view name) const;
  /// The movable joint `name`. @throws std::exception listing the movable joints if there is none (a fixed joint's
  /// name included: it has no place in q).
  JointIndex FindJoint(std::string_view name) const;
  /// Every joint, fixed ones included; all_joints()[k] has child link k + 1.
  const std::vector<Joint>& all_joints() const { return joints_; }

  /// The movable joints on the path from the root to `link`, root side first.
  /// @throws std::exception if `link` is out of range.
  std::vector<JointIndex> ChainJoints(LinkIndex link) const;

  /// Lower and upper position limits of the movable joints in q order (-inf/+inf for continuous joints).
  const Eigen::VectorXd& lower_limits() const { return lower_limits_; }  // (nq x 1)
  const Eigen::VectorXd& upper_limits() const { return upper_limits_; }  // (nq x 1)

 private:
  void CheckLink(LinkIndex link, const char* caller) const;

  std::string source_;
  std::uint64_t id_ = 0;
  std::vector<std::string> link_names_;
  std::vector<Joint> joints_;           // joints_[k] has child link k + 1
  std::vector<std::size_t> movable_;    // q index -> index into joints_
  std::vector<std::string> joint_names_;
  Eigen::VectorXd lower_limits_;
  Eigen::VectorXd upper_limits_;
};

}  // namespace tb::kin
