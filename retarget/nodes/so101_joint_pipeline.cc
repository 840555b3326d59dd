#include "retarget/nodes/so101_joint_pipeline.h"

#include "retarget/nodes/joint_state_retargeter.h"
#include "retarget/nodes/joint_state_source.h"
#include "retarget/nodes/tensor_reorderer.h"

namespace tb::retarget {

const std::vector<std::string>& So101JointNames() {
  static const std::vector<std::string> kNames = {"shoulder_pan", "shoulder_lift", "elbow_flex",
                                                  "wrist_flex",   "wrist_roll",    "gripper"};
  return kNames;
}

Graph BuildSo101JointPipeline() {
  const std::vector<std::string>& joints = So101JointNames();
  GraphBuilder builder;

  NodeHandle source = builder.Add<JointStateSource>(
      "leader", JointStateSourceConfig{.collection_id = "so101_leader", .joint_names = joints});
  NodeHandle retargeter = builder.Add<JointStateRetargeter>(
      "leader_joints", JointStateRetargeterMode::kJoint,
      JointStateRetargeterConfig{.device_joints = joints, .target_joints = joints});
  NodeHandle head = retargeter.Connect(
      {{JointStateRetargeter::kJointsInput, source.Output(JointStateSource::kJointsOutput)}});

  NodeHandle reorderer = builder.Add<TensorReorderer>(
      "action_reorderer",
      TensorReordererConfig{.inputs = {{.name = "joint_targets", .elements = joints,
                                        .type = TensorReordererInputType::kScalar}},
                            .output_order = joints});
  NodeHandle connected = reorderer.Connect({{"joint_targets", head.Output("joint_targets")}});

  return std::move(builder).Build(OutputCombiner({{"action", connected.Output("output")}}));
}

}  // namespace tb::retarget
