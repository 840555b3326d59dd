#include "retarget/nodes/gripper_retargeter.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"

namespace tb::retarget {
namespace {

// Port indices, in declaration order (upstream's input_spec order: hand, then controller).
constexpr std::size_t kHandPort = 0;
constexpr std::size_t kControllerPort = 1;

constexpr auto kThumbTip = static_cast<std::size_t>(HandJoint::kThumbTip);
constexpr auto kIndexTip = static_cast<std::size_t>(HandJoint::kIndexTip);

}  // namespace

GripperRetargeter::GripperRetargeter(std::string name, GripperRetargeterConfig config)
    : Node(std::move(name)), config_(std::move(config)) {
  const std::string prefix = "GripperRetargeter(): node '" + this->name() + "': ";
  const bool left = config_.hand_side == "left";
  TB_THROW_UNLESS(left || config_.hand_side == "right", prefix, "hand_side must be 'left' or 'right', got '",
                  config_.hand_side, "'");
  TB_THROW_UNLESS(std::isfinite(config_.gripper_close_meters), prefix, "gripper_close_meters must be finite, got ",
                  config_.gripper_close_meters);
  TB_THROW_UNLESS(std::isfinite(config_.gripper_open_meters), prefix, "gripper_open_meters must be finite, got ",
                  config_.gripper_open_meters);
  TB_THROW_UNLESS(std::isfinite(config_.controller_threshold), prefix, "controller_threshold must be finite, got ",
                  config_.controller_threshold);

  AddInput(std::string(left ? kHandLeftInput : kHandRightInput), HandInput(), /*optional=*/true);
  AddInput(std::string(left ? kControllerLeftInput : kControllerRightInput), ControllerInput(), /*optional=*/true);
  AddOutput(std::string(kGripperCommandOutput),
            GroupType(std::string(kGripperCommandOutput), {SlotType::Float(std::string(kCommandSlot))}),
            /*optional=*/false);
}

void GripperRetargeter::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) {
  if (context.reset) closed_ = false;
  GroupBuffer& command = outputs[0];

  const GroupBuffer& controller = inputs[kControllerPort];
  if (controller.present()) {
    closed_ = controller.float_at(kControllerTriggerValue) > config_.controller_threshold;
  } else {
    const GroupBuffer& hand = inputs[kHandPort];
    if (!hand.present()) {
      command.set_float(0, kOpenCommand);  // upstream's default: open, the state kept
      return;
    }
    const std::span<const std::uint8_t> valid = hand.array<std::uint8_t>(kHandJointValid);
    if (valid[kThumbTip] != 0 && valid[kIndexTip] != 0) {
      const std::span<const float> positions = hand.array<float>(kHandJointPositions);
      double squared = 0.0;
      for (std::size_t axis = 0; axis < 3; ++axis) {
        const double delta = static_cast<double>(positions[kThumbTip * 3 + axis]) -
                             static_cast<double>(positions[kIndexTip * 3 + axis]);
        squared += delta * delta;
      }
      const double distance = std::sqrt(squared);
      if (distance > config_.gripper_open_meters) {
        closed_ = false;
      } else if (distance < config_.gripper_close_meters) {
        closed_ = true;
      }  // in between (or NaN): hold
    }
  }
  command.set_float(0, closed_ ? kClosedCommand : kOpenCommand);
}

}  // namespace tb::retarget
