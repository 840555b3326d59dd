#include "retarget/nodes/xr_pipelines.h"

#include <string>
#include <vector>

#include "retarget/graph/standard_groups.h"
#include "retarget/nodes/gripper_retargeter.h"
#include "retarget/nodes/se3_retargeters.h"
#include "retarget/nodes/tensor_reorderer.h"
#include "retarget/nodes/value_input.h"
#include "retarget/nodes/xr_sources.h"

namespace tb::retarget {

Graph BuildFrankaStackPipeline() {
  GraphBuilder builder;
  // 1. Input sources.
  NodeHandle controllers = builder.Add<ControllersSource>("controllers");
  NodeHandle hands = builder.Add<HandsSource>("hands");

  // 2. The coordinate-frame transform (world_T_anchor, fed every frame).
  NodeHandle transform_input = builder.Add<ValueInput>("world_T_anchor", TransformMatrix(), /*optional=*/false);
  NodeHandle transformed_controllers =
      ControllersSource::Transformed(controllers, transform_input.Output(ValueInput::kValue));

  // 3. The retargeters.
  Se3RetargeterConfig se3_cfg;
  se3_cfg.input_device = std::string(ControllersSource::kRight);
  se3_cfg.target_offset_roll = 90.0;
  NodeHandle se3 = builder.Add<Se3AbsRetargeter>(se3_cfg, "ee_pose");
  se3.Connect({{ControllersSource::kRight, transformed_controllers.Output(ControllersSource::kRight)}});

  NodeHandle gripper = builder.Add<GripperRetargeter>("gripper", GripperRetargeterConfig{.hand_side = "right"});
  gripper.Connect({{ControllersSource::kRight, transformed_controllers.Output(ControllersSource::kRight)},
                   {HandsSource::kRight, hands.Output(HandsSource::kRight)}});

  // 4. One action tensor.
  const std::vector<std::string> ee_elements = {"pos_x", "pos_y", "pos_z", "quat_x", "quat_y", "quat_z", "quat_w"};
  std::vector<std::string> output_order = ee_elements;
  output_order.emplace_back("gripper_value");
  NodeHandle reorderer = builder.Add<TensorReorderer>(
      "action_reorderer",
      TensorReordererConfig{.inputs = {{.name = "ee_pose", .elements = ee_elements,
                                        .type = TensorReordererInputType::kArray},
                                       {.name = "gripper_command", .elements = {"gripper_value"},
                                        .type = TensorReordererInputType::kScalar}},
                            .output_order = output_order});
  reorderer.Connect({{"ee_pose", se3.Output(Se3AbsRetargeter::kEePoseOutput)},
                     {"gripper_command", gripper.Output(GripperRetargeter::kGripperCommandOutput)}});

  // 5. The OutputCombiner with its "action" key.
  return std::move(builder).Build(OutputCombiner({{"action", reorderer.Output(TensorReorderer::kOutput)}}));
}

}  // namespace tb::retarget
