#include "retarget/dexhand/hand_kinematics.h"

#include <algorithm>
#include <array>
#include <numbers>
#include <utility>

#include "retarget/core/error.h"

namespace tb::dex {
namespace {

// dex-retargeting's dummy free joint (RobotWrapper / yourdfpy): translation limits in m, rotation limits in rad.
constexpr double kDummyTranslationLimit = 5.0;
constexpr double kDummyRotationLimit = 2.0 * std::numbers::pi;

// Movable joints in pinocchio's order: depth first from the root, each link's child joints by name.
std::vector<std::size_t> PinocchioJointOrder(const kin::Model& model) {
  const std::vector<kin::Joint>& joints = model.all_joints();
  std::vector<std::vector<std::size_t>> children(model.num_links());  // per link: indices into all_joints()
  for (std::size_t k = 0; k < joints.size(); ++k) children[joints[k].parent.value].push_back(k);
  for (std::vector<std::size_t>& list : children) {
    std::sort(list.begin(), list.end(), [&](std::size_t a, std::size_t b) { return joints[a].name < joints[b].name; });
  }
  std::vector<std::size_t> order;  // q indices of kin::Model
  std::vector<std::size_t> stack(children[0].rbegin(), children[0].rend());
  while (!stack.empty()) {
    const std::size_t k = stack.back();
    stack.pop_back();
    if (joints[k].q_index) order.push_back(joints[k].q_index->value);
    const std::vector<std::size_t>& next = children[joints[k].child.value];
    stack.insert(stack.end(), next.rbegin(), next.rend());
  }
  return order;
}

}  // namespace

kin::Model AddDummyFreeJoint(const kin::Model& model) {
  static constexpr std::array<const char*, 6> kNames = {"dummy_x_translation", "dummy_y_translation",
                                                        "dummy_z_translation", "dummy_x_rotation",
                                                        "dummy_y_rotation",    "dummy_z_rotation"};
  constexpr std::size_t kAdded = kNames.size();
  std::vector<std::string> links = {"dummy_root_link"};
  std::vector<kin::Joint> joints;
  for (std::size_t i = 0; i < kAdded; ++i) {
    kin::Joint joint;
    joint.name = std::string(kNames[i]) + "_joint";
    const bool translation = i < 3;
    joint.type = translation ? kin::JointType::kPrismatic : kin::JointType::kRevolute;
    joint.parent = kin::LinkIndex{i};
    joint.child = kin::LinkIndex{i + 1};
    joint.axis_J = Eigen::Vector3d::Unit(static_cast<Eigen::Index>(i % 3));
    const double limit = translation ? kDummyTranslationLimit : kDummyRotationLimit;
    joint.lower = -limit;
    joint.upper = limit;
    joints.push_back(std::move(joint));
    // The last dummy joint's child is the URDF's own root link.
    if (i + 1 < kAdded) links.push_back(std::string(kNames[i]) + "_link");
  }
  for (const std::string& name : model.link_names()) links.push_back(name);
  for (kin::Joint joint : model.all_joints()) {
    joint.parent.value += kAdded;
    joint.child.value += kAdded;
    joints.push_back(std::move(joint));
  }
  return kin::Model(model.source(), std::move(links), std::move(joints));
}

HandKinematics HandKinematics::FromUrdfFile(const std::string& urdf_path, bool add_dummy_free_joint) {
  kin::Model model = kin::Model::FromUrdfFile(urdf_path, kin::UrdfOptions{.allow_mimic_joints = true});
  return HandKinematics(add_dummy_free_joint ? AddDummyFreeJoint(model) : std::move(model));
}

HandKinematics::HandKinematics(kin::Model model) : model_(std::move(model)), data_(model_) {
  const std::size_t n = model_.num_joints();
  for (std::size_t q = 0; q < n; ++q) {
    const kin::Joint& joint = model_.joint(kin::JointIndex{q});
    TB_THROW_UNLESS(joint.type != kin::JointType::kContinuous, "dex::HandKinematics(): URDF '", model_.source(),
                    "': joint '", joint.name, "' is continuous; dex-retargeting (pinocchio) supports only revolute "
                    "and prismatic joints: give it a <limit> and make it revolute");
  }
  q_of_dof_ = PinocchioJointOrder(model_);
  TB_DEMAND(q_of_dof_.size() == n);
  dof_of_q_.assign(n, 0);
  lower_.resize(static_cast<Eigen::Index>(n));
  upper_.resize(static_cast<Eigen::Index>(n));
  for (std::size_t d = 0; d < n; ++d) {
    const std::size_t q = q_of_dof_[d];
    dof_of_q_[q] = d;
    dof_names_.push_back(model_.joint_names()[q]);
    lower_[static_cast<Eigen::Index>(d)] = model_.lower_limits()[static_cast<Eigen::Index>(q)];
    upper_[static_cast<Eigen::Index>(d)] = model_.upper_limits()[static_cast<Eigen::Index>(q)];
  }
  for (std::size_t d = 0; d < n; ++d) {
    const kin::Joint& joint = model_.joint(kin::JointIndex{q_of_dof_[d]});
    if (!joint.mimic) continue;
    const std::size_t source_q = model_.FindJoint(joint.mimic->joint).value;
    mimic_.push_back({d, dof_of_q_[source_q], joint.mimic->multiplier, joint.mimic->offset});
  }
  q_kin_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
}

std::optional<std::size_t> HandKinematics::FindDof(std::string_view name) const {
  const auto it = std::find(dof_names_.begin(), dof_names_.end(), name);
  if (it == dof_names_.end()) return std::nullopt;
  return static_cast<std::size_t>(it - dof_names_.begin());
}

kin::LinkIndex HandKinematics::FindLink(std::string_view name, std::string_view what) const {
  if (model_.HasLink(name)) return model_.FindLink(name);
  const std::vector<kin::Joint>& joints = model_.all_joints();
  const auto joint = std::find_if(joints.begin(), joints.end(), [&](const kin::Joint& j) { return j.name == name; });
  TB_THROW_UNLESS(joint == joints.end(), what, ": '", name, "' is a joint of '", model_.source(),
                  "', not a link; use the link it leads to, '", model_.link_name(joint->child), "'");
  TB_THROW(what, ": there is no link '", name, "' in '", model_.source(), "'; its links are ",
           FormatNameList(model_.link_names()));
}

void HandKinematics::ForwardKinematics(const Eigen::Ref<const Eigen::VectorXd>& q) {
  for (std::size_t d = 0; d < q_of_dof_.size(); ++d) {
    q_kin_[static_cast<Eigen::Index>(q_of_dof_[d])] = q[static_cast<Eigen::Index>(d)];
  }
  kin::ForwardKinematics(model_, data_, q_kin_);
}

Eigen::Vector3d HandKinematics::LinkPosition(kin::LinkIndex link) const {
  return kin::LinkTransform(model_, data_, link).translation();
}

void HandKinematics::LinkPositionJacobian(kin::LinkIndex link,
                                          Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> J) const {
  TB_DEMAND(static_cast<std::size_t>(J.cols()) == num_dofs());
  J.setZero();
  const Eigen::Vector3d p = LinkPosition(link);
  const std::vector<kin::Joint>& joints = model_.all_joints();
  // Up the chain from the link: a joint's child frame C has the joint's axis and, for a revolute joint, its pivot.
  for (std::size_t c = link.value; c != 0; c = joints[c - 1].parent.value) {
    const kin::Joint& joint = joints[c - 1];
    if (!joint.q_index) continue;
    const Eigen::Isometry3d& X_WC = kin::LinkTransform(model_, data_, kin::LinkIndex{c});
    const Eigen::Vector3d axis_W = X_WC.linear() * joint.axis_J;
    const auto column = static_cast<Eigen::Index>(dof_of_q_[joint.q_index->value]);
    J.col(column) = joint.type == kin::JointType::kPrismatic ? axis_W : axis_W.cross(p - X_WC.translation());
  }
}

}  // namespace tb::dex
