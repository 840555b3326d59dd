#include "retarget/nodes/tensor_reorderer.h"

#include <algorithm>
#include <utility>

#include "retarget/core/error.h"

namespace tb::retarget {

TensorReordererInputType ParseTensorReordererInputType(std::string_view type) {
  if (type == "scalar") return TensorReordererInputType::kScalar;
  if (type == "array") return TensorReordererInputType::kArray;
  TB_THROW("TensorReorderer: input type must be 'scalar' or 'array', got '", type, "'");
}

TensorReorderer::TensorReorderer(std::string name, TensorReordererConfig config)
    : Node(std::move(name)), config_(std::move(config)) {
  const std::string& node = this->name();
  for (std::size_t i = 0; i < config_.inputs.size(); ++i) {
    const TensorReordererInput& input = config_.inputs[i];
    for (std::size_t j = 0; j < i; ++j) {
      TB_THROW_UNLESS(config_.inputs[j].name != input.name, "TensorReorderer(): node '", node, "': input '",
                      input.name, "' is configured twice");
    }
    if (input.type == TensorReordererInputType::kArray) {
      GroupType group(input.name, {SlotType::Array(std::string(kArrayInputSlot), DType::kFloat32,
                                                   {static_cast<std::int64_t>(input.elements.size())})});
      AddInput(input.name, std::move(group), /*optional=*/false);
    } else {
      // Scalar elements are labels of a named group, so connecting checks the upstream names and their order.
      for (std::size_t a = 0; a < input.elements.size(); ++a) {
        for (std::size_t b = 0; b < a; ++b) {
          TB_THROW_UNLESS(input.elements[a] != input.elements[b], "TensorReorderer(): node '", node,
                          "': scalar input '", input.name, "' lists element '", input.elements[a], "' twice");
        }
      }
      AddInput(input.name, GroupType::NamedScalars(input.name, input.elements), /*optional=*/false);
    }
  }

  sources_.reserve(config_.output_order.size());
  for (const std::string& label : config_.output_order) {
    bool found = false;
    for (std::size_t i = 0; i < config_.inputs.size() && !found; ++i) {
      const std::vector<std::string>& elements = config_.inputs[i].elements;
      auto it = std::find(elements.begin(), elements.end(), label);
      if (it != elements.end()) {
        sources_.push_back(Source{i, static_cast<std::size_t>(it - elements.begin()),
                                  config_.inputs[i].type == TensorReordererInputType::kArray});
        found = true;
      }
    }
    if (!found) {
      std::vector<std::string> labels;
      for (const TensorReordererInput& input : config_.inputs) {
        labels.insert(labels.end(), input.elements.begin(), input.elements.end());
      }
      TB_THROW("TensorReorderer(): node '", node, "': output_order label '", label,
               "' is in no input (upstream would silently emit 0.0 there); the input elements are ",
               FormatNameList(labels));
    }
  }

  GroupType output("output", {SlotType::Array(std::string(kActionSlot), DType::kFloat32,
                                              {static_cast<std::int64_t>(config_.output_order.size())})});
  AddOutput(std::string(kOutput), std::move(output), /*optional=*/false);
}

void TensorReorderer::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& /*context*/) {
  std::span<float> action = outputs[0].mutable_array<float>(0);
  for (std::size_t k = 0; k < sources_.size(); ++k) {
    const Source& source = sources_[k];
    const GroupBuffer& group = inputs[source.input];
    action[k] = source.from_array ? group.array<float>(0)[source.element]
                                  : static_cast<float>(group.float_at(source.element));
  }
}

}  // namespace tb::retarget
