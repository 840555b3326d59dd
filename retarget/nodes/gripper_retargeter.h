#pragma once

// GripperRetargeter: a binary open/close gripper command with hysteresis, from a controller's trigger or, when
// that controller is absent, from the pinch of a tracked hand (upstream's GripperRetargeter,
// NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/gripper_retargeter.py).
//
// Inputs (both optional, standard groups): "hand_<side>" (HandInput) and "controller_<side>" (ControllerInput),
// with <side> = config.hand_side. Output "gripper_command": group "gripper_command" with one float "command",
// -1 = closed, +1 = open. State: closed (false at start and after a reset).
//
// Per frame (after a reset has opened the state):
//   controller present (it wins even if the hand is present too): closed = trigger > controller_threshold
//   (strictly: a trigger at the threshold is open);
//   else hand present with the thumb tip and index tip both valid: d = |thumb_tip - index_tip|;
//     d > gripper_open_meters opens, d < gripper_close_meters closes, anything between holds (hysteresis);
//   else hand present with an invalid tip: hold;
//   then emit -1 if closed, else +1.
// Both inputs absent: emit +1 (open) but KEEP the state, as upstream does -- the next hand frame inside the
// hysteresis band still reads closed.
//
// The tip distance is computed in double from the float32 positions (upstream's norm is float32; the two differ
// only within ~1e-9 m of a threshold). Not upstream: numeric settings must be finite. NaN inputs follow the
// comparisons: a NaN trigger is not above the threshold (open); a NaN tip distance is neither above nor below a
// threshold (hold). No live parameters (upstream has none). Allocation-free per frame.

#include <string>
#include <string_view>

#include "retarget/graph/node.h"

namespace tb::retarget {

/// Upstream's GripperRetargeterConfig: every field and default.
struct GripperRetargeterConfig {
  std::string hand_side = "right";     ///< "left" or "right": which hand and controller are read
  double gripper_close_meters = 0.03;  ///< a pinch closer than this closes (m)
  double gripper_open_meters = 0.05;   ///< a pinch wider than this opens (m)
  double controller_threshold = 0.5;   ///< a trigger above this closes
};

class GripperRetargeter final : public Node {
 public:
  static constexpr std::string_view kKind = "GripperRetargeter";
  static constexpr std::string_view kHandLeftInput = "hand_left";
  static constexpr std::string_view kHandRightInput = "hand_right";
  static constexpr std::string_view kControllerLeftInput = "controller_left";
  static constexpr std::string_view kControllerRightInput = "controller_right";
  static constexpr std::string_view kGripperCommandOutput = "gripper_command";
  static constexpr std::string_view kCommandSlot = "command";
  static constexpr double kClosedCommand = -1.0;
  static constexpr double kOpenCommand = 1.0;

  /// @throws std::exception naming the node if hand_side is not "left" or "right" or a number is not finite.
  explicit GripperRetargeter(std::string name, GripperRetargeterConfig config = {});

  std::string_view kind() const override { return kKind; }
  const GripperRetargeterConfig& config() const { return config_; }
  /// The hysteresis state (true = closed); it survives frames where both inputs are absent.
  bool closed() const { return closed_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  GripperRetargeterConfig config_;
  bool closed_ = false;
};

}  // namespace tb::retarget
