#include "retarget/nodes/xr_sources.h"

#include <Eigen/Geometry>

#include "retarget/core/error.h"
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

}  // namespace

// One row per transform kind: what it is called, which tracked ports it moves (each an input and the output of the
// same name, of one group type) and which poses of that group it moves.
struct XrTransformRow {
  struct Poses {
    std::size_t positions;     // a float32 (count x 3) slot
    std::size_t orientations;  // a float32 (count x 4) slot, xyzw
    std::size_t count;
  };
  XrTransformKind transform_kind;
  std::string_view kind;
  GroupType (*group)();
  std::vector<std::string_view> ports;
  std::vector<Poses> poses;
};

namespace {

const XrTransformRow& TransformRow(XrTransformKind transform_kind) {
  static const std::vector<XrTransformRow> rows = {
      {XrTransformKind::kHands, XrTransform::kHandKind, &HandInput, {HandsSource::kLeft, HandsSource::kRight},
       {{kHandJointPositions, kHandJointOrientations, kNumHandJoints}}},
      {XrTransformKind::kControllers, XrTransform::kControllerKind, &ControllerInput,
       {ControllersSource::kLeft, ControllersSource::kRight},
       {{kControllerGripPosition, kControllerGripOrientation, 1},
        {kControllerAimPosition, kControllerAimOrientation, 1}}},
      {XrTransformKind::kHead, XrTransform::kHeadKind, &HeadInput, {HeadSource::kHead},
       {{kHeadPosition, kHeadOrientation, 1}}},
  };
  for (const XrTransformRow& row : rows) {
    if (row.transform_kind == transform_kind) return row;
  }
  TB_THROW("XrTransform(): unknown transform kind ", static_cast<int>(transform_kind));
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
    : Node(std::move(name)), row_(TransformRow(transform_kind)) {
  const GroupType type = row_.group();
  for (std::string_view port : row_.ports) AddInput(std::string(port), type, /*optional=*/true);
  AddInput(std::string(kTransformInput), TransformMatrix(), /*optional=*/false);
  for (std::string_view port : row_.ports) AddOutput(std::string(port), type, /*optional=*/true);
}

std::string_view XrTransform::kind() const { return row_.kind; }

void XrTransform::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& /*context*/) {
  const std::size_t num_tracked = row_.ports.size();  // the inputs before "transform"
  const Eigen::Matrix4d transform = ReadTransform(inputs[num_tracked].array<float>(0));
  const Eigen::Matrix3d rotation = transform.topLeftCorner<3, 3>();
  const Eigen::Vector3d translation = transform.topRightCorner<3, 1>();
  const Eigen::Quaterniond rotation_q = QuaternionFromMatrix(rotation);
  for (std::size_t i = 0; i < num_tracked; ++i) {
    GroupBuffer& out = outputs[i];
    out.CopyFrom(inputs[i]);
    if (!out.present()) continue;
    for (const XrTransformRow::Poses& poses : row_.poses) {
      TransformPoses(rotation, rotation_q, translation, out.mutable_array<float>(poses.positions),
                     out.mutable_array<float>(poses.orientations), poses.count);
    }
  }
}

}  // namespace tb::retarget
