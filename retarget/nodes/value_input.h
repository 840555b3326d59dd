#pragma once

// ValueInput: a leaf that passes an externally supplied group into the graph (upstream's ValueInput in
// NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeting_engine/interface/), for values such as a
// world_T_anchor transform.
//
// Input "value" and output "value" share one type. Declared optional, an unfed frame gives an absent output;
// declared required, it must be fed every frame (Graph::Compute throws otherwise). The value is copied, so
// consumers never alias the caller's buffer.

#include <string>
#include <string_view>

#include "retarget/graph/node.h"

namespace tb::retarget {

class ValueInput final : public Node {
 public:
  static constexpr std::string_view kKind = "ValueInput";
  static constexpr std::string_view kValue = "value";

  ValueInput(std::string name, GroupType type, bool optional);

  std::string_view kind() const override { return kKind; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;
};

}  // namespace tb::retarget
