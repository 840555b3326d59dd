#include "retarget/nodes/xr_sources.h"

#include <Eigen/Geometry>

#include "retarget/graph/standard_groups.h"
#include "retarget/nodes/rotations.h"

namespace tb::retarget {
namespace {

// Moves `count` poses stored as float32 positions (count x 3) and xyzw quaternions (count x 4) in place. A
// quaternion that is zero or not finite (an untracked joint, an invalid grip) stays as it is: it carries no rotation
// to move, and its validity flag already says so.
void TransformPoses(const Eigen::Matrix3d& rotation, const Eigen::Quaterniond& rotation_q,
                    const Eigen::Vector3d& translation, std::span<float> positions, std::span<float> orientations,
                    std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) {
    const Eigen::Vector3d p = rotation * ReadVector3(positions.subspan(3 * i, 3)) + translation;
    for (int k = 0; k < 3; ++k) positions[3 * i + static_cast<std::size_t>(k)] = static_cast<float>(p[k]);
    const std::span<float> q = orientations.subspan(4 * i, 4);
    const Eigen::Quaterniond raw(static_cast<double>(q[3]), static_cast<double>(q[0]), static_cast<double>(q[1]),
                                 static_cast<double>(q[2]));
    if (!raw.coeffs().allFinite() || raw.norm() < kMinQuaternionNorm) continue;
    WriteQuaternion(rotation_q * raw, q);  // the product of the given (not renormalised) quaternion, as upstream
  }
}

GroupType TrackedGroup(XrTransformKind kind) {
  switch (kind) {
    case XrTransformKind::kHands: return HandInput();
    case XrTransformKind::kControllers: return ControllerInput();
    case XrTransformKind::kHead: return HeadInput();
  }
  return HeadInput();
}

}  // namespace

XrSource::XrSource(std::string name,
                   const std::vector<std::pair<std::string_view, std::string_view>>& input_to_output,
                   const GroupType& type)
    : Node(std::move(name)) {
  for (const auto& [input, output] : input_to_output) AddInput(std::string(input), type, /*optional=*/true);
  for (const auto& [input, output] : input_to_output) AddOutput(std::string(output), type, /*optional=*/true);
}

void XrSource::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& /*context*/) {
  for (std::size_t i = 0; i < inputs.size(); ++i) outputs[i].CopyFrom(inputs[i]);  // absence included
}

HeadSource::HeadSource(std::string name) : XrSource(std::move(name), {{kDeviceInput, kHead}}, HeadInput()) {}

HandsSource::HandsSource(std::string name)
    : XrSource(std::move(name), {{kDeviceLeft, kLeft}, {kDeviceRight, kRight}}, HandInput()) {}

ControllersSource::ControllersSource(std::string name)
    : XrSource(std::move(name), {{kDeviceLeft, kLeft}, {kDeviceRight, kRight}}, ControllerInput()) {}

Generic3AxisPedalSource::Generic3AxisPedalSource(std::string name, std::string collection_id)
    : XrSource(std::move(name), {{kDeviceInput, kPedals}}, Generic3AxisPedalInput()),
      collection_id_(std::move(collection_id)) {}

FullBodySource::FullBodySource(std::string name)
    : XrSource(std::move(name), {{kDeviceInput, kFullBody}}, FullBodyInput()) {}

namespace {

NodeHandle AddTransform(NodeHandle source, XrTransformKind kind, OutputSelector world_T_anchor) {
  GraphBuilder& builder = source.builder();
  NodeHandle transform = builder.Add<XrTransform>(source.node().name() + "_transformed", kind);
  Connections connections;
  for (const std::string& output : source.node().OutputNames()) connections.emplace_back(output, source.Output(output));
  connections.emplace_back(XrTransform::kTransformInput, world_T_anchor);
  transform.Connect(connections);
  return transform;
}

}  // namespace

NodeHandle HeadSource::Transformed(NodeHandle source, OutputSelector world_T_anchor) {
  return AddTransform(source, XrTransformKind::kHead, world_T_anchor);
}
NodeHandle HandsSource::Transformed(NodeHandle source, OutputSelector world_T_anchor) {
  return AddTransform(source, XrTransformKind::kHands, world_T_anchor);
}
NodeHandle ControllersSource::Transformed(NodeHandle source, OutputSelector world_T_anchor) {
  return AddTransform(source, XrTransformKind::kControllers, world_T_anchor);
}

XrTransform::XrTransform(std::string name, XrTransformKind transform_kind)
    : Node(std::move(name)), transform_kind_(transform_kind) {
  std::vector<std::string_view> tracked;
  switch (transform_kind) {
    case XrTransformKind::kHands: tracked = {HandsSource::kLeft, HandsSource::kRight}; break;
    case XrTransformKind::kControllers: tracked = {ControllersSource::kLeft, ControllersSource::kRight}; break;
    case XrTransformKind::kHead: tracked = {HeadSource::kHead}; break;
  }
  num_tracked_ = tracked.size();
  const GroupType type = TrackedGroup(transform_kind);
  for (std::string_view port : tracked) AddInput(std::string(port), type, /*optional=*/true);
  AddInput(std::string(kTransformInput), TransformMatrix(), /*optional=*/false);
  for (std::string_view port : tracked) AddOutput(std::string(port), type, /*optional=*/true);
}

std::string_view XrTransform::kind() const {
  switch (transform_kind_) {
    case XrTransformKind::kHands: return kHandKind;
    case XrTransformKind::kControllers: return kControllerKind;
    case XrTransformKind::kHead: return kHeadKind;
  }
  return kHeadKind;
}

void XrTransform::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& /*context*/) {
  const Eigen::Matrix4d transform = ReadTransform(inputs[num_tracked_].array<float>(0));
  const Eigen::Matrix3d rotation = transform.topLeftCorner<3, 3>();
  const Eigen::Vector3d translation = transform.topRightCorner<3, 1>();
  const Eigen::Quaterniond rotation_q = QuaternionFromMatrix(rotation);
  for (std::size_t i = 0; i < num_tracked_; ++i) {
    GroupBuffer& out = outputs[i];
    out.CopyFrom(inputs[i]);
    if (!out.present()) continue;
    switch (transform_kind_) {
      case XrTransformKind::kHands:
        TransformPoses(rotation, rotation_q, translation, out.mutable_array<float>(kHandJointPositions),
                       out.mutable_array<float>(kHandJointOrientations), kNumHandJoints);
        break;
      case XrTransformKind::kControllers:
        TransformPoses(rotation, rotation_q, translation, out.mutable_array<float>(kControllerGripPosition),
                       out.mutable_array<float>(kControllerGripOrientation), 1);
        TransformPoses(rotation, rotation_q, translation, out.mutable_array<float>(kControllerAimPosition),
                       out.mutable_array<float>(kControllerAimOrientation), 1);
        break;
      case XrTransformKind::kHead:
        TransformPoses(rotation, rotation_q, translation, out.mutable_array<float>(kHeadPosition),
                       out.mutable_array<float>(kHeadOrientation), 1);
        break;
    }
  }
}

}  // namespace tb::retarget
