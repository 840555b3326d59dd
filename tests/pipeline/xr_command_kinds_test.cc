// The pipeline-file kinds of the XR command retargeters (retarget/pipeline/xr_command_kinds.cc): each kind built
// from YAML with its defaults and with every key, unknown keys and bad values refused with the file, line and node.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <span>
#include <string>
#include <vector>

#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/nodes/gripper_retargeter.h"
#include "retarget/nodes/locomotion_retargeters.h"
#include "retarget/nodes/so101_gripper_retargeter.h"
#include "retarget/nodes/trihand_retargeter.h"
#include "retarget/pipeline/pipeline_file.h"

namespace tb::pipeline {
namespace {

using retarget::ComputeContext;
using retarget::ExecutionState;
using retarget::Graph;
using retarget::GroupBuffer;
using testing::ElementsAre;
using testing::HasSubstr;
using testing::ThrowsMessage;

constexpr double kExact = 0.0;        // defaults and values that pass through unchanged
constexpr double kFloat32Tol = 1e-7;  // float32 outputs of magnitude <= 1

template <typename NodeT>
const NodeT& NodeOf(Graph& graph, std::string_view id) {
  return dynamic_cast<const NodeT&>(graph.FindNode(id));
}

std::vector<double> Command(const GroupBuffer& group) {
  const std::span<const float> command = group.array<float>(0);
  return {command.begin(), command.end()};
}

std::vector<double> Floats(const GroupBuffer& group) {
  std::vector<double> values;
  for (std::size_t i = 0; i < group.type().size(); ++i) values.push_back(group.float_at(i));
  return values;
}

void SetTrigger(GroupBuffer& controller, double trigger, double stick_y = 0.0) {
  controller.set_float(retarget::kControllerTriggerValue, trigger);
  controller.set_float(retarget::kControllerSqueezeValue, 0.0);
  controller.set_float(retarget::kControllerThumbstickX, 0.0);
  controller.set_float(retarget::kControllerThumbstickY, stick_y);
}

void ExpectPipelineError(const std::string& text, const std::string& expected) {
  EXPECT_THAT([&] { ParsePipeline(text, "pipe.yaml"); }, ThrowsMessage<Error>(HasSubstr(expected))) << text;
}

// Every kind, with no config at all where upstream needs none.
constexpr const char* kDefaults = R"(nodes:
  - id: gripper
    kind: GripperRetargeter
  - id: hand
    kind: TriHandMotionControllerRetargeter
    config: {hand_joint_names: [t0, t1, t2, i0, i1, m0, m2]}
  - id: hands
    kind: TriHandBiManualMotionControllerRetargeter
    config:
      left_hand_joint_names: [l0, l1]
      right_hand_joint_names: [r0, r1]
      target_joint_names: [r1, l0]
  - id: stand
    kind: LocomotionFixedRootCmdRetargeter
  - id: walk
    kind: LocomotionRootCmdRetargeter
  - id: pedal
    kind: FootPedalRootCmdRetargeter
  - id: jaw
    kind: SO101GripperRetargeter
outputs:
  gripper: [gripper, gripper_command]
  hand: [hand, hand_joints]
  hands: [hands, hand_joints]
  stand: [stand, root_command]
  walk: [walk, root_command]
  pedal: [pedal, root_command]
  jaw: [jaw, gripper_command]
)";

TEST(XrCommandKindsTest, EveryKindWithItsDefaults) {
  Graph graph = ParsePipeline(kDefaults, "defaults.yaml");

  const auto& gripper = NodeOf<retarget::GripperRetargeter>(graph, "gripper");
  EXPECT_EQ(gripper.config().hand_side, "right");
  EXPECT_EQ(gripper.config().gripper_close_meters, 0.03);
  EXPECT_EQ(gripper.config().gripper_open_meters, 0.05);
  EXPECT_EQ(gripper.config().controller_threshold, 0.5);
  EXPECT_THAT(gripper.InputNames(), ElementsAre("hand_right", "controller_right"));

  const auto& hand = NodeOf<retarget::TriHandMotionControllerRetargeter>(graph, "hand");
  EXPECT_EQ(hand.controller_side(), "left");
  EXPECT_THAT(hand.InputNames(), ElementsAre("controller_left"));

  const auto& hands = NodeOf<retarget::TriHandBiManualMotionControllerRetargeter>(graph, "hands");
  EXPECT_THAT(hands.target_joint_names(), ElementsAre("r1", "l0"));
  EXPECT_EQ(hands.left().name(), "hands_left");

  EXPECT_EQ(NodeOf<retarget::LocomotionFixedRootCmdRetargeter>(graph, "stand").config().hip_height, 0.72);

  const auto& walk = NodeOf<retarget::LocomotionRootCmdRetargeter>(graph, "walk").config();
  EXPECT_EQ(walk.initial_hip_height, 0.72);
  EXPECT_EQ(walk.movement_scale, 0.5);
  EXPECT_EQ(walk.rotation_scale, 0.35);
  EXPECT_EQ(walk.dt, 1.0 / 60.0);

  const auto& pedal = NodeOf<retarget::FootPedalRootCmdRetargeter>(graph, "pedal").config();
  EXPECT_EQ(pedal.max_linear_vel_mps, 1.0);
  EXPECT_EQ(pedal.max_angular_vel_radps, 1.0);
  EXPECT_EQ(pedal.min_squat_pos, 0.4);
  EXPECT_EQ(pedal.max_squat_pos, 0.72);
  EXPECT_EQ(pedal.deadzone_threshold, 0.05);
  EXPECT_EQ(pedal.yaw_rudder_threshold, 0.1);
  EXPECT_EQ(pedal.strafe_rudder_threshold, 0.2);
  EXPECT_EQ(pedal.strafe_pedal_pressed_threshold, 0.1);
  EXPECT_EQ(pedal.mode, retarget::FootPedalMode::kHorizontal);

  EXPECT_EQ(NodeOf<retarget::SO101GripperRetargeter>(graph, "jaw").input_device(), "controller_right");

  // Every input optional and unfed: the defaults' outputs.
  graph.Compute(ComputeContext{});
  EXPECT_NEAR(graph.output("gripper").float_at(0), 1.0, kExact);
  EXPECT_THAT(Floats(graph.output("hand")), ElementsAre(0, 0, 0, 0, 0, 0, 0));
  EXPECT_THAT(Floats(graph.output("hands")), ElementsAre(0, 0));
  EXPECT_EQ(graph.output("stand").type().slot(0).DescribeType(), "float32[4]");
  for (const char* name : {"stand", "walk", "pedal"}) {
    const std::vector<double> command = Command(graph.output(name));
    EXPECT_THAT(command, ElementsAre(0, 0, 0, testing::DoubleNear(0.72, kFloat32Tol))) << name;
  }
  EXPECT_NEAR(graph.output("jaw").float_at(0), 0.0, kExact);

  // Fed: the trigger of the right controller closes the gripper and the jaw.
  SetTrigger(graph.leaf_input(graph.FindLeafInput("gripper", "controller_right")), 1.0);
  SetTrigger(graph.leaf_input(graph.FindLeafInput("jaw", "controller_right")), 1.0);
  SetTrigger(graph.leaf_input(graph.FindLeafInput("hands", "controller_right")), 1.0);
  graph.Compute(ComputeContext{});
  EXPECT_NEAR(graph.output("gripper").float_at(0), -1.0, kExact);
  EXPECT_NEAR(graph.output("jaw").float_at(0), 1.0, kExact);
  EXPECT_THAT(Floats(graph.output("hands")), ElementsAre(testing::DoubleNear(-0.4, kFloat32Tol), 0.0));
}

// Every key of every kind, none at its default.
constexpr const char* kEveryKey = R"(nodes:
  - id: gripper
    kind: GripperRetargeter
    config:
      hand_side: left
      gripper_close_meters: 0.01
      gripper_open_meters: 0.09
      controller_threshold: 0.25
  - id: ctl
    kind: ValueInput
    config: {type: ControllerInput, optional: true}
  - id: hand
    kind: TriHandMotionControllerRetargeter
    config: {hand_joint_names: [a, b, c], controller_side: Right}
    inputs: {controller_right: [ctl, value]}
  - id: hands
    kind: TriHandBiManualMotionControllerRetargeter
    config:
      left_hand_joint_names: [t0, t1, t2, i0, i1, m0, m1]
      right_hand_joint_names: [t0, t1, t2, i0, i1, m0, m1]
      target_joint_names: [i0]
  - id: stand
    kind: LocomotionFixedRootCmdRetargeter
    config: {hip_height: 0.6}
  - id: walk
    kind: LocomotionRootCmdRetargeter
    config: {initial_hip_height: 0.5, movement_scale: 2, rotation_scale: 3, dt: 0.01}
  - id: pedal
    kind: FootPedalRootCmdRetargeter
    config:
      max_linear_vel_mps: 2
      max_angular_vel_radps: 0.5
      min_squat_pos: 0.3
      max_squat_pos: 0.7
      deadzone_threshold: 0.2
      yaw_rudder_threshold: 0.3
      strafe_rudder_threshold: 0.4
      strafe_pedal_pressed_threshold: 0.25
      mode: vertical
  - id: jaw
    kind: SO101GripperRetargeter
    config: {input_device: controller_left}
outputs:
  gripper: [gripper, gripper_command]
  hand: [hand, hand_joints]
  hands: [hands, hand_joints]
  stand: [stand, root_command]
  walk: [walk, root_command]
  pedal: [pedal, root_command]
  jaw: [jaw, gripper_command]
)";

TEST(XrCommandKindsTest, EveryKindWithEveryKey) {
  Graph graph = ParsePipeline(kEveryKey, "every.yaml");

  const auto& gripper = NodeOf<retarget::GripperRetargeter>(graph, "gripper");
  EXPECT_EQ(gripper.config().hand_side, "left");
  EXPECT_EQ(gripper.config().gripper_close_meters, 0.01);
  EXPECT_EQ(gripper.config().gripper_open_meters, 0.09);
  EXPECT_EQ(gripper.config().controller_threshold, 0.25);
  EXPECT_THAT(gripper.InputNames(), ElementsAre("hand_left", "controller_left"));

  const auto& hand = NodeOf<retarget::TriHandMotionControllerRetargeter>(graph, "hand");
  EXPECT_EQ(hand.controller_side(), "right") << "any case, as upstream";
  EXPECT_THAT(hand.hand_joint_names(), ElementsAre("a", "b", "c"));

  EXPECT_EQ(NodeOf<retarget::LocomotionFixedRootCmdRetargeter>(graph, "stand").config().hip_height, 0.6);
  const auto& walk = NodeOf<retarget::LocomotionRootCmdRetargeter>(graph, "walk").config();
  EXPECT_EQ(walk.initial_hip_height, 0.5);
  EXPECT_EQ(walk.movement_scale, 2.0);
  EXPECT_EQ(walk.rotation_scale, 3.0);
  EXPECT_EQ(walk.dt, 0.01);

  const auto& pedal = NodeOf<retarget::FootPedalRootCmdRetargeter>(graph, "pedal").config();
  EXPECT_EQ(pedal.max_linear_vel_mps, 2.0);
  EXPECT_EQ(pedal.max_angular_vel_radps, 0.5);
  EXPECT_EQ(pedal.min_squat_pos, 0.3);
  EXPECT_EQ(pedal.max_squat_pos, 0.7);
  EXPECT_EQ(pedal.deadzone_threshold, 0.2);
  EXPECT_EQ(pedal.yaw_rudder_threshold, 0.3);
  EXPECT_EQ(pedal.strafe_rudder_threshold, 0.4);
  EXPECT_EQ(pedal.strafe_pedal_pressed_threshold, 0.25);
  EXPECT_EQ(pedal.mode, retarget::FootPedalMode::kVertical);

  const auto& jaw = NodeOf<retarget::SO101GripperRetargeter>(graph, "jaw");
  EXPECT_EQ(jaw.input_device(), "controller_left");
  EXPECT_THAT(jaw.InputNames(), ElementsAre("controller_left"));

  SetTrigger(graph.leaf_input(graph.FindLeafInput("gripper", "controller_left")), 0.3);
  SetTrigger(graph.leaf_input(graph.FindLeafInput("ctl", "value")), 1.0);
  SetTrigger(graph.leaf_input(graph.FindLeafInput("walk", "controller_right")), 0.0, /*stick_y=*/1.0);
  GroupBuffer& pedals = graph.leaf_input(graph.FindLeafInput("pedal", "pedals"));
  pedals.set_float(retarget::kPedalLeftPedal, 0.5);
  pedals.set_float(retarget::kPedalRightPedal, 0.0);
  pedals.set_float(retarget::kPedalRudder, 0.0);
  SetTrigger(graph.leaf_input(graph.FindLeafInput("jaw", "controller_left")), 0.5);
  graph.Compute(ComputeContext{.execution_state = ExecutionState::kRunning});

  EXPECT_NEAR(graph.output("gripper").float_at(0), -1.0, kExact) << "0.3 is above the threshold 0.25";
  EXPECT_THAT(Floats(graph.output("hand")), ElementsAre(testing::DoubleNear(-0.5, kFloat32Tol),
                                                        testing::DoubleNear(-0.4, kFloat32Tol),
                                                        testing::DoubleNear(-0.7, kFloat32Tol)));
  EXPECT_THAT(Command(graph.output("stand")), ElementsAre(0, 0, 0, testing::DoubleNear(0.6, kFloat32Tol)));
  EXPECT_NEAR(Command(graph.output("walk"))[3], 0.53, kFloat32Tol) << "0.5 + 1 · 0.01 · 3";
  EXPECT_NEAR(Command(graph.output("pedal"))[3], 0.5, kFloat32Tol) << "0.7 - 0.5 · (0.7 - 0.3)";
  EXPECT_NEAR(graph.output("jaw").float_at(0), 0.45 / 0.95, 1e-12);
}

// A one-node pipeline of `kind` with `config` (YAML lines at 6 spaces).
std::string OneNode(const std::string& kind, const std::string& config, const std::string& output) {
  return "nodes:\n  - id: n\n    kind: " + kind + "\n    config:\n" + config + "outputs: {out: [n, " + output +
         "]}\n";
}

TEST(XrCommandKindsTest, UnknownKeysAreNamedWithTheExpectedOnes) {
  struct Case {
    const char* kind;
    const char* output;
    const char* expected_keys;
  };
  const Case cases[] = {
      {"GripperRetargeter", "gripper_command",
       "[hand_side, gripper_close_meters, gripper_open_meters, controller_threshold]"},
      {"TriHandMotionControllerRetargeter", "hand_joints", "[hand_joint_names, controller_side]"},
      {"TriHandBiManualMotionControllerRetargeter", "hand_joints",
       "[left_hand_joint_names, right_hand_joint_names, target_joint_names]"},
      {"LocomotionFixedRootCmdRetargeter", "root_command", "[hip_height]"},
      {"LocomotionRootCmdRetargeter", "root_command", "[initial_hip_height, movement_scale, rotation_scale, dt]"},
      {"FootPedalRootCmdRetargeter", "root_command",
       "[max_linear_vel_mps, max_angular_vel_radps, min_squat_pos, max_squat_pos, deadzone_threshold, "
       "yaw_rudder_threshold, strafe_rudder_threshold, strafe_pedal_pressed_threshold, mode]"},
      {"SO101GripperRetargeter", "gripper_command", "[input_device]"},
  };
  for (const Case& c : cases) {
    ExpectPipelineError(OneNode(c.kind, "      hand_sde: left\n", c.output),
                        std::string("pipe.yaml:5: node 'n': config key 'hand_sde' is unknown; expected one of ") +
                            c.expected_keys);
  }
}

TEST(XrCommandKindsTest, BadValuesNameTheFileLineAndNode) {
  ExpectPipelineError(OneNode("GripperRetargeter", "      controller_threshold: 0.5\n      hand_side: middle\n",
                              "gripper_command"),
                      "pipe.yaml:6: node 'n': config key 'hand_side': expected one of [left, right], got 'middle'");
  ExpectPipelineError(OneNode("FootPedalRootCmdRetargeter", "      mode: diagonal\n", "root_command"),
                      "pipe.yaml:5: node 'n': config key 'mode': expected one of [horizontal, vertical], got "
                      "'diagonal'");
  ExpectPipelineError(OneNode("LocomotionRootCmdRetargeter", "      dt: fast\n", "root_command"),
                      "pipe.yaml:5: node 'n': config key 'dt': expected a finite number");
  ExpectPipelineError(OneNode("LocomotionFixedRootCmdRetargeter", "      hip_height: .nan\n", "root_command"),
                      "pipe.yaml:5: node 'n': config key 'hip_height': expected a finite number");
  ExpectPipelineError(OneNode("SO101GripperRetargeter", "      input_device: [controller_left]\n", "gripper_command"),
                      "pipe.yaml:5: node 'n': config key 'input_device': expected a string");
  // Constructor errors get the node's line.
  ExpectPipelineError(OneNode("TriHandMotionControllerRetargeter",
                              "      hand_joint_names: [a]\n      controller_side: middle\n", "hand_joints"),
                      "pipe.yaml:2: node 'n': TriHandMotionControllerRetargeter(): node 'n': controller_side must be "
                      "'left' or 'right', got 'middle'");
  ExpectPipelineError(OneNode("TriHandMotionControllerRetargeter",
                              "      hand_joint_names: [a, b, c, d, e, f, g, h, i]\n", "hand_joints"),
                      "pipe.yaml:2: node 'n': TriHandMotionControllerRetargeter(): node 'n': hand_joint_names has 9 "
                      "names but the TriHand has 7 DOFs; these would never be set: [h, i]");
  ExpectPipelineError(OneNode("TriHandBiManualMotionControllerRetargeter",
                              "      left_hand_joint_names: [a]\n      right_hand_joint_names: [b]\n"
                              "      target_joint_names: [b, c]\n",
                              "hand_joints"),
                      "pipe.yaml:2: node 'n': TriHandBiManualMotionControllerRetargeter(): node 'n': "
                      "target_joint_names [c] are in neither the left nor the right hand_joint_names");
}

TEST(XrCommandKindsTest, RequiredKeysAreRequired) {
  ExpectPipelineError(OneNode("TriHandMotionControllerRetargeter", "      controller_side: left\n", "hand_joints"),
                      "pipe.yaml:5: node 'n': config key 'hand_joint_names' is missing; expected a list of strings");
  ExpectPipelineError(OneNode("TriHandBiManualMotionControllerRetargeter",
                              "      left_hand_joint_names: [a]\n      right_hand_joint_names: [b]\n",
                              "hand_joints"),
                      "node 'n': config key 'target_joint_names' is missing; expected a list of strings");
}

}  // namespace
}  // namespace tb::pipeline
