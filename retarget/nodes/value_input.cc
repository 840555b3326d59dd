#include "retarget/nodes/value_input.h"

#include <utility>

namespace tb::retarget {

ValueInput::ValueInput(std::string name, GroupType type, bool optional) : Node(std::move(name)) {
  AddInput(std::string(kValue), type, optional);
  AddOutput(std::string(kValue), std::move(type), optional);
}

void ValueInput::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& /*context*/) {
  outputs[0].CopyFrom(inputs[0]);
}

}  // namespace tb::retarget
