#pragma once

// Test rig for one XR node: a graph of that node alone, every input a leaf fed by the test, every output a graph
// output of the same name. Plus builders of controller and hand frames.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

#include <Eigen/Geometry>

#include "retarget/graph/graph.h"
#include "retarget/graph/standard_groups.h"

namespace tb::retarget::testing {

inline ComputeContext Running(bool reset = false, std::int64_t t_ns = 0) {
  return {GraphTime{t_ns, t_ns}, reset, ExecutionState::kRunning};
}
inline ComputeContext InState(ExecutionState state) { return {GraphTime{0, 0}, false, state}; }

template <typename NodeT>
class NodeRig {
 public:
  explicit NodeRig(std::unique_ptr<NodeT> node) {
    node_ = node.get();
    GraphBuilder builder;
    NodeHandle handle = builder.Add(std::move(node));
    std::vector<std::pair<std::string, OutputSelector>> outputs;
    for (const std::string& output : node_->OutputNames()) outputs.emplace_back(output, handle.Output(output));
    graph_ = std::make_unique<Graph>(std::move(builder).Build(OutputCombiner(std::move(outputs))));
  }
  /// The leaf input `input` for the next Run (absent again after it).
  GroupBuffer& in(std::string_view input) { return graph_->leaf_input(graph_->FindLeafInput(node_->name(), input)); }
  void Run(const ComputeContext& context = Running()) { graph_->Compute(context); }
  const GroupBuffer& out(std::string_view output) const { return graph_->output(output); }
  NodeT& node() { return *node_; }

 private:
  NodeT* node_;
  std::unique_ptr<Graph> graph_;
};

template <typename NodeT, typename... Args>
NodeRig<NodeT> MakeRig(Args&&... args) {
  return NodeRig<NodeT>(std::make_unique<NodeT>(std::forward<Args>(args)...));
}

inline Eigen::Quaterniond AxisAngle(double angle, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}
inline Eigen::Quaterniond Rx(double angle) { return AxisAngle(angle, Eigen::Vector3d::UnitX()); }
inline Eigen::Quaterniond Ry(double angle) { return AxisAngle(angle, Eigen::Vector3d::UnitY()); }
inline Eigen::Quaterniond Rz(double angle) { return AxisAngle(angle, Eigen::Vector3d::UnitZ()); }

/// One controller sample; the defaults are a valid controller at the origin, nothing pressed.
struct ControllerSample {
  Eigen::Vector3d grip_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond grip_rotation = Eigen::Quaterniond::Identity();
  bool grip_valid = true;
  Eigen::Vector3d aim_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond aim_rotation = Eigen::Quaterniond::Identity();
  bool aim_valid = true;
  double squeeze = 0.0;
  double trigger = 0.0;
  double thumbstick_x = 0.0;
  double thumbstick_y = 0.0;
};

inline void WritePose(GroupBuffer& group, std::size_t position_slot, std::size_t rotation_slot,
                      const Eigen::Vector3d& p, const Eigen::Quaterniond& q, std::size_t index = 0) {
  std::span<float> pos = group.mutable_array<float>(position_slot);
  std::span<float> rot = group.mutable_array<float>(rotation_slot);
  for (int k = 0; k < 3; ++k) pos[3 * index + static_cast<std::size_t>(k)] = static_cast<float>(p[k]);
  rot[4 * index + 0] = static_cast<float>(q.x());
  rot[4 * index + 1] = static_cast<float>(q.y());
  rot[4 * index + 2] = static_cast<float>(q.z());
  rot[4 * index + 3] = static_cast<float>(q.w());
}

inline void WriteController(GroupBuffer& group, const ControllerSample& s) {
  WritePose(group, kControllerGripPosition, kControllerGripOrientation, s.grip_position, s.grip_rotation);
  group.set_bool(kControllerGripIsValid, s.grip_valid);
  WritePose(group, kControllerAimPosition, kControllerAimOrientation, s.aim_position, s.aim_rotation);
  group.set_bool(kControllerAimIsValid, s.aim_valid);
  for (std::size_t slot : {kControllerPrimaryClick, kControllerSecondaryClick, kControllerThumbstickClick,
                           kControllerMenuClick}) {
    group.set_float(slot, 0.0);
  }
  group.set_float(kControllerThumbstickX, s.thumbstick_x);
  group.set_float(kControllerThumbstickY, s.thumbstick_y);
  group.set_float(kControllerSqueezeValue, s.squeeze);
  group.set_float(kControllerTriggerValue, s.trigger);
}

/// A hand with every joint at the origin, identity, radius 1 cm, and the given validity.
inline void WriteHand(GroupBuffer& group, bool all_valid) {
  for (std::size_t j = 0; j < kNumHandJoints; ++j) {
    WritePose(group, kHandJointPositions, kHandJointOrientations, Eigen::Vector3d::Zero(),
              Eigen::Quaterniond::Identity(), j);
    group.mutable_array<float>(kHandJointRadii)[j] = 0.01f;
    group.mutable_array<std::uint8_t>(kHandJointValid)[j] = all_valid ? 1 : 0;
  }
}
inline void WriteHandJoint(GroupBuffer& group, HandJoint joint, const Eigen::Vector3d& p,
                           const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity(), bool valid = true) {
  const auto j = static_cast<std::size_t>(joint);
  WritePose(group, kHandJointPositions, kHandJointOrientations, p, q, j);
  group.mutable_array<std::uint8_t>(kHandJointValid)[j] = valid ? 1 : 0;
}

/// The 7 floats of a pose output, as doubles.
inline std::array<double, 7> PoseOf(const GroupBuffer& group) {
  std::array<double, 7> pose{};
  const std::span<const float> v = group.array<float>(0);
  for (std::size_t i = 0; i < 7; ++i) pose[i] = static_cast<double>(v[i]);
  return pose;
}

inline Eigen::Quaterniond RotationOf(const std::array<double, 7>& pose) {
  return Eigen::Quaterniond(pose[6], pose[3], pose[4], pose[5]);
}

/// The sign-agnostic distance upstream's tests use: the Frobenius norm of the rotation matrices' difference.
inline double RotationDistance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return (a.normalized().toRotationMatrix() - b.normalized().toRotationMatrix()).norm();
}

}  // namespace tb::retarget::testing
