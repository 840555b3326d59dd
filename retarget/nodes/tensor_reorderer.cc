#include "retarget/nodes/tensor_reorderer.h"

#include <algorithm>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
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
  // Every check below is linear (hash sets), so a hostile pipeline with huge lists cannot make loading quadratic.
  std::unordered_set<std::string_view> input_names;
  // Each element label -> where it comes from: the first input that lists it, as upstream's lookup finds it.
  std::unordered_map<std::string_view, Source> label_sources;
  for (std::size_t i = 0; i < config_.inputs.size(); ++i) {
    const TensorReordererInput& input = config_.inputs[i];
    TB_THROW_UNLESS(input_names.insert(input.name).second, "TensorReorderer(): node '", node, "': input '",
                    input.name, "' is configured twice");
    const bool is_array = input.type == TensorReordererInputType::kArray;
    for (std::size_t e = 0; e < input.elements.size(); ++e) {
      label_sources.try_emplace(input.elements[e], Source{i, e, is_array});
    }
    if (input.type == TensorReordererInputType::kArray) {
      GroupType group(input.name, {SlotType::Array(std::string(kArrayInputSlot), DType::kFloat32,
                                                   {static_cast<std::int64_t>(input.elements.size())})});
      AddInput(input.name, std::move(group), /*optional=*/false);
    } else {
      // Scalar elements are labels of a named group, so connecting checks the upstream names and their order.
      std::unordered_set<std::string_view> elements;
      for (const std::string& element : input.elements) {
        TB_THROW_UNLESS(elements.insert(element).second, "TensorReorderer(): node '", node, "': scalar input '",
                        input.name, "' lists element '", element, "' twice");
      }
      AddInput(input.name, GroupType::NamedScalars(input.name, input.elements), /*optional=*/false);
    }
  }

  sources_.reserve(config_.output_order.size());
  std::unordered_set<std::string_view> emitted;
  for (const std::string& label : config_.output_order) {
    // Upstream would emit the value twice; an action with two entries of one joint is a typo, not a design.
    TB_THROW_UNLESS(emitted.insert(label).second, "TensorReorderer(): node '", node, "': output_order lists label '",
                    label, "' twice; each action entry names its own element");
    const auto source = label_sources.find(label);
    if (source != label_sources.end()) {
      sources_.push_back(source->second);
    } else {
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
