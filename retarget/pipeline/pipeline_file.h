#pragma once

// Pipeline files: a retargeting graph declared in YAML or JSON (JSON is read as YAML, so both give line numbers).
//
// Format
// ------
//   nodes:                         # required, a non-empty list; any order (inputs may name later nodes)
//     - id: leader                 # required, unique, non-empty
//       kind: JointStateSource     # required, a kind registered in the NodeRegistry
//       config:                    # optional (default {}); the keys depend on the kind; unknown keys are errors
//         collection_id: so101_leader
//         joint_names: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
//     - id: leader_joints
//       kind: JointStateRetargeter
//       config: {mode: joint, device_joints: [...]}
//       inputs:                    # input name -> [node id, output name]
//         joints: [leader, joints]
//     - id: action_reorderer
//       kind: TensorReorderer
//       config:
//         inputs:
//           - {name: joint_targets, type: scalar, elements: [...]}
//         output_order: [...]
//       inputs: {joint_targets: [leader_joints, joint_targets]}
//   outputs:                       # required, non-empty: graph output name -> [node id, output name]
//     action: [action_reorderer, output]
//
// A node without an `inputs` key is a *leaf*: its inputs are fed from outside every frame (see frames_jsonl.h).
// A node with `inputs` is connected with exactly those inputs; optional inputs may be left out (they are then
// absent every frame), so `inputs: {}` makes a node with only optional inputs a non-leaf that is never fed.
// Every node must feed some graph output.
//
// Config keys of the built-in kinds (required unless a default is given):
//   JointStateSource      collection_id: string; joint_names: [string]
//   JointStateRetargeter  mode: joint | ee_pose; device_joints: [string]; target_joints: [string] (default
//                         device_joints); joint_map: {device joint: target joint} (in order, the first entry for
//                         a target wins); scale, offset, sign: {target joint: number} (defaults 1, 0, +1);
//                         ee_pose mode only: urdf_path, ee_link, gripper_joint (default gripper): string;
//                         gripper_open, gripper_close: number; clutch: bool (default false)
//   TensorReorderer       inputs: [{name: string, type: scalar | array (default scalar), elements: [string]}]
//                         (ordered: upstream's input_config + input_types); output_order: [string]
//   ValueInput            either type: HandInput | HeadInput | ControllerInput | FullBodyInput | TransformMatrix |
//                         Generic3AxisPedalInput, or joints: [string] (a named scalar group "joints");
//                         optional: bool (default false: the value must be fed every frame)
//   EePoseRateLimiter     max_linear_velocity (default 0.25 m/s), max_angular_velocity (default 1.5 rad/s),
//                         reject_linear_velocity, reject_angular_velocity (default unset: no rejection): number
//   JointRateLimiter      joint_names: [string]; max_joint_velocity (default 1.5): number; joint_velocity_overrides:
//                         {joint: number} (default {}); reject_joint_velocity (default unset): number
//   both rate limiters    nominal_dt (default 1/60 s), max_dt (default 0.1 s), min_dt (default 1e-4 s): number;
//                         max_consecutive_rejections: whole number (default 30; 0 refuses for ever)
//   the XR kinds          Isaac Teleop's sources, transforms and retargeters under upstream's names and config
//                         fields: listed with their defaults at the top of xr_pose_kinds.cc (sources, transforms,
//                         Se3Abs/Se3Rel, SO101Clutch) and xr_command_kinds.cc (gripper, TriHand, locomotion,
//                         foot pedal, SO101Gripper)
//
// Errors
// ------
// Every problem throws tb::Error with a one-line message `<file>:<line>: node '<id>': <what was expected>`
// (lines 1-based; the node part only when a node is concerned), e.g.
//   pipe.yaml:7: node 'leader': config key 'joint_name' is unknown; expected one of [collection_id, joint_names]
// Errors thrown by node constructors and by GraphBuilder::Connect/Build are re-thrown with the location of the
// node (or of `outputs`) prefixed.

#include <filesystem>
#include <string_view>

#include "retarget/graph/graph.h"
#include "retarget/pipeline/node_registry.h"

namespace tb::pipeline {

/// Reads the pipeline file at `path` and builds its graph. Messages name the file as `path` is spelt.
/// @throws std::exception if the file cannot be read, is not valid YAML, does not follow the format, or
/// describes an invalid graph; see the errors above.
retarget::Graph LoadPipelineFile(const std::filesystem::path& path,
                                 const NodeRegistry& registry = NodeRegistry::Global());

/// Builds the graph described by `text` (YAML or JSON). `source_name` stands for the file name in messages.
/// @throws std::exception as LoadPipelineFile.
retarget::Graph ParsePipeline(std::string_view text, std::string_view source_name,
                              const NodeRegistry& registry = NodeRegistry::Global());

}  // namespace tb::pipeline
