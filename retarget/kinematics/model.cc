#include "retarget/kinematics/model.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <utility>

#include "retarget/core/error.h"

namespace tb::kin {
namespace {

// Tolerances for accepting hand-built or parsed geometry: URDF values are printed with ~6 significant digits, but
// quaternions and axes reach us normalised, so anything beyond round-off is a real error.
constexpr double kUnitAxisTol = 1e-9;
constexpr double kRotationTol = 1e-9;

std::uint64_t NextModelId() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

template <typename Names>
std::size_t IndexOf(const Names& names, std::string_view name) {
  return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}

}  // namespace

std::string_view ToString(JointType type) {
  switch (type) {
    case JointType::kFixed: return "fixed";
    case JointType::kRevolute: return "revolute";
    case JointType::kContinuous: return "continuous";
    case JointType::kPrismatic: return "prismatic";
  }
  return "unknown";
}

Model::Model(std::string source, std::vector<std::string> link_names, std::vector<Joint> joints)
    : source_(std::move(source)), id_(NextModelId()), link_names_(std::move(link_names)), joints_(std::move(joints)) {
  const char* const where = "kin::Model(): ";
  TB_THROW_UNLESS(!link_names_.empty(), where, "model '", source_, "' has no links");
  for (std::size_t i = 0; i < link_names_.size(); ++i) {
    TB_THROW_UNLESS(!link_names_[i].empty(), where, "model '", source_, "': link ", i, " has an empty name");
    TB_THROW_UNLESS(IndexOf(link_names_, link_names_[i]) == i, where, "model '", source_, "': link '",
                    link_names_[i], "' appears twice");
  }
  TB_THROW_UNLESS(joints_.size() + 1 == link_names_.size(), where, "model '", source_, "': expected ",
                  link_names_.size() - 1, " joints (one per non-root link), got ", joints_.size());

  std::vector<std::string> all_joint_names;
  for (std::size_t k = 0; k < joints_.size(); ++k) {
    Joint& joint = joints_[k];
    TB_THROW_UNLESS(!joint.name.empty(), where, "model '", source_, "': joint ", k, " has an empty name");
    TB_THROW_UNLESS(IndexOf(all_joint_names, joint.name) == all_joint_names.size(), where, "model '", source_,
                    "': joint '", joint.name, "' appears twice");
    all_joint_names.push_back(joint.name);
    TB_THROW_UNLESS(joint.child.value == k + 1, where, "model '", source_, "': joint '", joint.name,
                    "' must have child link ", k + 1, " ('", link_names_[k + 1], "'), got ", joint.child.value);
    TB_THROW_UNLESS(joint.parent.value <= k, where, "model '", source_, "': joint '", joint.name,
                    "' has parent link ", joint.parent.value, ", which does not come before its child ", k + 1,
                    " (links must be in tree order)");
    const Eigen::Matrix3d& R_PJ = joint.X_PJ.linear();
    TB_THROW_UNLESS((R_PJ.transpose() * R_PJ - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= kRotationTol &&
                        R_PJ.determinant() > 0.0 && joint.X_PJ.matrix().allFinite(),
                    where, "model '", source_, "': joint '", joint.name, "' has an origin that is not a rigid transform");
    if (joint.is_movable()) {
      TB_THROW_UNLESS(std::abs(joint.axis_J.norm() - 1.0) <= kUnitAxisTol, where, "model '", source_, "': joint '",
                      joint.name, "' needs a unit axis, got norm ", joint.axis_J.norm());
      TB_THROW_UNLESS(joint.lower <= joint.upper, where, "model '", source_, "': joint '", joint.name,
                      "' has lower limit ", joint.lower, " > upper limit ", joint.upper);
      joint.q_index = JointIndex{movable_.size()};
      movable_.push_back(k);
      joint_names_.push_back(joint.name);
    } else {
      TB_THROW_UNLESS(!joint.mimic, where, "model '", source_, "': fixed joint '", joint.name, "' has a mimic");
      joint.axis_J.setZero();
      joint.q_index.reset();
    }
  }
  for (const Joint& joint : joints_) {
    if (!joint.mimic) continue;
    const JointMimic& mimic = *joint.mimic;
    const bool source_movable = IndexOf(joint_names_, mimic.joint) < joint_names_.size();
    TB_THROW_UNLESS(source_movable && mimic.joint != joint.name, where, "model '", source_, "': joint '", joint.name,
                    "' mimics '", mimic.joint, "', which is not another movable joint of the model; its movable "
                    "joints are ", FormatNameList(joint_names_));
    TB_THROW_UNLESS(std::isfinite(mimic.multiplier) && std::isfinite(mimic.offset), where, "model '", source_,
                    "': joint '", joint.name, "' has a mimic multiplier or offset that is not finite");
  }

  lower_limits_.resize(static_cast<Eigen::Index>(movable_.size()));
  upper_limits_.resize(static_cast<Eigen::Index>(movable_.size()));
  for (std::size_t i = 0; i < movable_.size(); ++i) {
    lower_limits_[static_cast<Eigen::Index>(i)] = joints_[movable_[i]].lower;
    upper_limits_[static_cast<Eigen::Index>(i)] = joints_[movable_[i]].upper;
  }
}

void Model::CheckLink(LinkIndex link, const char* caller) const {
  TB_THROW_UNLESS(link.value < link_names_.size(), caller, "(): link index ", link.value, " is out of range for '",
                  source_, "', which has ", link_names_.size(), " links");
}

std::optional<LinkIndex> Model::parent_link(LinkIndex link) const {
  CheckLink(link, "kin::Model::parent_link");
  if (link.value == 0) return std::nullopt;
  return joints_[link.value - 1].parent;
}

const Joint& Model::parent_joint(LinkIndex link) const {
  CheckLink(link, "kin::Model::parent_joint");
  TB_THROW_UNLESS(link.value != 0, "kin::Model::parent_joint(): link '", link_names_[0],
                  "' is the root of '", source_, "' and has no parent joint");
  return joints_[link.value - 1];
}

bool Model::HasLink(std::string_view name) const { return IndexOf(link_names_, name) < link_names_.size(); }

LinkIndex Model::FindLink(std::string_view name) const {
  const std::size_t index = IndexOf(link_names_, name);
  TB_THROW_UNLESS(index < link_names_.size(), "kin::Model::FindLink(): there is no link named '", name, "' in '",
                  source_, "'; its links are ", FormatNameList(link_names_));
  return LinkIndex{index};
}

const Joint& Model::joint(JointIndex index) const {
  TB_THROW_UNLESS(index.value < movable_.size(), "kin::Model::joint(): joint index ", index.value,
                  " is out of range for '", source_, "', which has ", movable_.size(), " movable joints");
  return joints_[movable_[index.value]];
}

bool Model::HasJoint(std::string_view name) const { return IndexOf(joint_names_, name) < joint_names_.size(); }

JointIndex Model::FindJoint(std::string_view name) const {
  const std::size_t index = IndexOf(joint_names_, name);
  if (index < joint_names_.size()) return JointIndex{index};
  const bool is_fixed =
      std::any_of(joints_.begin(), joints_.end(), [&](const Joint& joint) { return joint.name == name; });
  TB_THROW("kin::Model::FindJoint(): there is no movable joint named '", name, "' in '", source_, "'",
           is_fixed ? " (it is a fixed joint, which has no position in q)" : "", "; its movable joints are ",
           FormatNameList(joint_names_));
}

std::vector<JointIndex> Model::ChainJoints(LinkIndex link) const {
  CheckLink(link, "kin::Model::ChainJoints");
  std::vector<JointIndex> chain;
  for (std::size_t k = link.value; k != 0; k = joints_[k - 1].parent.value) {
    const Joint& joint = joints_[k - 1];
    if (joint.q_index) chain.push_back(*joint.q_index);
  }
  std::reverse(chain.begin(), chain.end());
  return chain;
}

}  // namespace tb::kin
