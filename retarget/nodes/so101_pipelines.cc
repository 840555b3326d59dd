#include "retarget/nodes/so101_pipelines.h"

#include "retarget/nodes/joint_state_retargeter.h"
#include "retarget/nodes/joint_state_source.h"
#include "retarget/nodes/tensor_reorderer.h"

namespace tb::retarget {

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

Graph BuildSo101EePosePipeline(const std::string& urdf_path) {
  const std::vector<std::string>& joints = So101JointNames();
  const std::vector<std::string> ee = {"pos_x", "pos_y", "pos_z", "quat_x", "quat_y", "quat_z", "quat_w"};
  std::vector<std::string> order = ee;
  order.push_back("gripper_value");
  GraphBuilder builder;

  NodeHandle source = builder.Add<JointStateSource>(
      "leader", JointStateSourceConfig{.collection_id = "so101_leader", .joint_names = joints});
  JointStateRetargeterConfig config{.device_joints = joints};
  config.urdf_path = urdf_path;
  config.ee_link = "gripper_frame_link";
  config.gripper_open = kSo101LeaderGripperOpenRad;
  config.gripper_close = kSo101LeaderGripperClosedRad;
  NodeHandle retargeter = builder.Add<JointStateRetargeter>("leader_ee", JointStateRetargeterMode::kEePose, config);
  retargeter.Connect({{JointStateRetargeter::kJointsInput, source.Output(JointStateSource::kJointsOutput)}});

  NodeHandle reorderer = builder.Add<TensorReorderer>(
      "action_reorderer",
      TensorReordererConfig{.inputs = {{"ee_pose", ee, TensorReordererInputType::kArray},
                                       {"gripper_command", {"gripper_value"}, TensorReordererInputType::kScalar}},
                            .output_order = order});
  reorderer.Connect({{"ee_pose", retargeter.Output(JointStateRetargeter::kEePoseOutput)},
                     {"gripper_command", retargeter.Output(JointStateRetargeter::kGripperCommandOutput)}});
  return std::move(builder).Build(OutputCombiner({{"action", reorderer.Output("output")}}));
}

}  // namespace tb::retarget
