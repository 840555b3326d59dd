#pragma once

// SO101GripperRetargeter: a proportional SO-101 jaw closedness from one controller's analog trigger (upstream's
// SO101GripperRetargeter, NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/SO101/gripper_retargeter.py).
//
// Input `input_device` (default "controller_right"; ControllerInput, optional). Output "gripper_command": group
// "gripper_command" with one float "gripper_value", the closedness c: 0 = fully open, 1 = fully closed.
//
//   c = clamp((trigger − 0.05) / (1 − 0.05), 0, 1)      (a released-end deadzone of 0.05, then rescaled)
//
// State: the last closedness, 0 at start and after a reset (the reset frame is still processed). An absent input
// emits the last closedness (hold). The execution state is ignored: it tracks the trigger while stopped too.
// Downstream, the action applies joint = open_angle + (close_angle − open_angle) · c.
//
// Not upstream: a NaN trigger gives 0 (open), where upstream's clamp would pass NaN through. No live parameters
// (upstream has none). Allocation-free per frame.

#include <string>
#include <string_view>

#include "retarget/graph/node.h"

namespace tb::retarget {

/// Upstream's _TRIGGER_DEADZONE: a trigger at or below this reads fully open.
inline constexpr double kSo101TriggerDeadzone = 0.05;

/// Upstream's _trigger_to_closedness: clamp((trigger − deadzone) / (1 − deadzone), 0, 1); NaN gives 0.
double So101TriggerToClosedness(double trigger);

class SO101GripperRetargeter final : public Node {
 public:
  static constexpr std::string_view kKind = "SO101GripperRetargeter";
  static constexpr std::string_view kDefaultInputDevice = "controller_right";
  static constexpr std::string_view kGripperCommandOutput = "gripper_command";
  static constexpr std::string_view kGripperValueSlot = "gripper_value";

  /// `input_device` names the input (upstream's ControllersSource key, "controller_left" or "controller_right").
  /// @throws std::exception naming the node if input_device is empty.
  explicit SO101GripperRetargeter(std::string name, std::string input_device = std::string(kDefaultInputDevice));

  std::string_view kind() const override { return kKind; }
  const std::string& input_device() const { return input_device_; }
  /// The closedness held for absent frames.
  double last_closedness() const { return last_closedness_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  std::string input_device_;
  double last_closedness_ = 0.0;
};

}  // namespace tb::retarget
