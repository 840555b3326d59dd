#pragma once

// The XR source nodes and their frame transforms, after Isaac Teleop's
// (NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeting_engine/deviceio_source_nodes/).
//
// A source turns one device's tracked record into the standard group retargeters read (retarget/graph/
// standard_groups.h). In teleopbench the record arrives already in the standard group's slot layout -- from a
// frames line (`teleopbench retarget`), an MCAP channel or a synthetic generator -- so a source passes it through:
// present in, present out; absent (the device produced nothing this frame) in, absent out. Validity flags travel
// with the data: every consumer gates on them (a present controller may have an invalid grip with a zero
// quaternion).
//
//   kind                       inputs (optional)                             outputs (optional)
//   HeadSource                 deviceio_head                                 head
//   HandsSource                deviceio_hand_left, deviceio_hand_right       hand_left, hand_right
//   ControllersSource          deviceio_controller_left, ..._right           controller_left, controller_right
//   Generic3AxisPedalSource    deviceio_pedals                               pedals
//   FullBodySource             deviceio_full_body                            full_body
//
// The transforms put tracked poses into another frame (world_T_anchor, typically): p' = R p + t and
// q' = quat(R) * q for every pose, everything else copied, absence propagated. Their "transform" input
// (TransformMatrix, row-major 4x4) is required: a ValueInput feeding it must be fed every frame.
//
//   HandTransform        hand_left, hand_right, transform             -> hand_left, hand_right
//   ControllerTransform  controller_left, controller_right, transform -> controller_left, controller_right
//   HeadTransform        head, transform                              -> head
//
// Each source's Transformed() adds the matching transform next to it (upstream's source.transformed(...)).

#include <string>
#include <string_view>
#include <vector>

#include "retarget/graph/graph.h"
#include "retarget/graph/node.h"

namespace tb::retarget {

/// A source that copies each `deviceio_*` input to its output (see the file comment).
class XrSource : public Node {
 public:
  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 protected:
  /// Declares one optional input -> output pair per entry.
  XrSource(std::string name, const std::vector<std::pair<std::string_view, std::string_view>>& input_to_output,
           const GroupType& type);
};

class HeadSource final : public XrSource {
 public:
  static constexpr std::string_view kKind = "HeadSource";
  static constexpr std::string_view kDeviceInput = "deviceio_head";
  static constexpr std::string_view kHead = "head";
  explicit HeadSource(std::string name);
  std::string_view kind() const override { return kKind; }
  /// Adds a HeadTransform named `<source>_transformed` fed by `source`'s output and `world_T_anchor`.
  static NodeHandle Transformed(NodeHandle source, OutputSelector world_T_anchor);
};

class HandsSource final : public XrSource {
 public:
  static constexpr std::string_view kKind = "HandsSource";
  static constexpr std::string_view kLeft = "hand_left";
  static constexpr std::string_view kRight = "hand_right";
  static constexpr std::string_view kDeviceLeft = "deviceio_hand_left";
  static constexpr std::string_view kDeviceRight = "deviceio_hand_right";
  explicit HandsSource(std::string name);
  std::string_view kind() const override { return kKind; }
  /// Adds a HandTransform named `<source>_transformed` fed by both hands and `world_T_anchor`.
  static NodeHandle Transformed(NodeHandle source, OutputSelector world_T_anchor);
};

class ControllersSource final : public XrSource {
 public:
  static constexpr std::string_view kKind = "ControllersSource";
  static constexpr std::string_view kLeft = "controller_left";
  static constexpr std::string_view kRight = "controller_right";
  static constexpr std::string_view kDeviceLeft = "deviceio_controller_left";
  static constexpr std::string_view kDeviceRight = "deviceio_controller_right";
  explicit ControllersSource(std::string name);
  std::string_view kind() const override { return kKind; }
  /// Adds a ControllerTransform named `<source>_transformed` fed by both controllers and `world_T_anchor`.
  static NodeHandle Transformed(NodeHandle source, OutputSelector world_T_anchor);
};

class Generic3AxisPedalSource final : public XrSource {
 public:
  static constexpr std::string_view kKind = "Generic3AxisPedalSource";
  static constexpr std::string_view kDeviceInput = "deviceio_pedals";
  static constexpr std::string_view kPedals = "pedals";
  /// `collection_id`: the device stream (upstream's; informational for the graph).
  explicit Generic3AxisPedalSource(std::string name, std::string collection_id = "generic_3axis_pedal");
  std::string_view kind() const override { return kKind; }
  const std::string& collection_id() const { return collection_id_; }

 private:
  std::string collection_id_;
};

class FullBodySource final : public XrSource {
 public:
  static constexpr std::string_view kKind = "FullBodySource";
  static constexpr std::string_view kDeviceInput = "deviceio_full_body";
  static constexpr std::string_view kFullBody = "full_body";
  explicit FullBodySource(std::string name);
  std::string_view kind() const override { return kKind; }
};

/// What a transform node moves: the pose slots of its group (the rest is copied).
enum class XrTransformKind { kHands, kControllers, kHead };
/// A kind's ports, group type and pose slots: one row of xr_sources.cc's table per XrTransformKind.
struct XrTransformRow;

/// HandTransform, ControllerTransform or HeadTransform (see the file comment).
class XrTransform final : public Node {
 public:
  static constexpr std::string_view kHandKind = "HandTransform";
  static constexpr std::string_view kControllerKind = "ControllerTransform";
  static constexpr std::string_view kHeadKind = "HeadTransform";
  static constexpr std::string_view kTransformInput = "transform";

  XrTransform(std::string name, XrTransformKind transform_kind);
  std::string_view kind() const override;

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  const XrTransformRow& row_;  // what this kind is called and moves
};

}  // namespace tb::retarget
