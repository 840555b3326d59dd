#include "retarget/nodes/so101_gripper_retargeter.h"

#include <utility>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"

namespace tb::retarget {
namespace {

constexpr double kOpenClosedness = 0.0;  // what a reset emits

}  // namespace

double So101TriggerToClosedness(double trigger) {
  const double closedness = (trigger - kSo101TriggerDeadzone) / (1.0 - kSo101TriggerDeadzone);
  if (!(closedness > 0.0)) return 0.0;  // also NaN: open
  if (closedness > 1.0) return 1.0;
  return closedness;
}

SO101GripperRetargeter::SO101GripperRetargeter(std::string name, std::string input_device)
    : Node(std::move(name)), input_device_(std::move(input_device)) {
  TB_THROW_UNLESS(!input_device_.empty(), "SO101GripperRetargeter(): node '", this->name(),
                  "': input_device is empty");
  AddInput(input_device_, ControllerInput(), /*optional=*/true);
  AddOutput(std::string(kGripperCommandOutput),
            GroupType(std::string(kGripperCommandOutput), {SlotType::Float(std::string(kGripperValueSlot))}),
            /*optional=*/false);
}

void SO101GripperRetargeter::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) {
  if (context.reset) last_closedness_ = kOpenClosedness;
  const GroupBuffer& controller = inputs[0];
  if (controller.present()) last_closedness_ = So101TriggerToClosedness(controller.float_at(kControllerTriggerValue));
  outputs[0].set_float(0, last_closedness_);
}

}  // namespace tb::retarget
