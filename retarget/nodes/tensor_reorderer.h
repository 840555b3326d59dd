#pragma once

// TensorReorderer: flattens and reorders the outputs of several retargeters into one 1-D float32 action (as
// upstream's, documented in NVIDIA/IsaacTeleop@eb2cbd57:docs/source/references/retargeting/index.rst).
//
// Inputs: one per configured input, all required. A "scalar" input is a named scalar group whose slot names are
// its element labels (so connecting it checks the upstream joint names and their order); an "array" input is a
// group of one float32 array "array_input" of shape (number of elements,).
// Output "output": one float32 array "action_flat" of shape (output_order size,).
//
// Each output label takes its value from the first input (in configuration order) whose element list contains it,
// at the first occurrence in that list. Deviation from upstream, on purpose: a label found in no input is a
// construction error (upstream silently emits 0.0 there -- its docs warn that mismatches cause silent control
// errors), and an unknown input type is an error (upstream treats it as "scalar").

#include <string>
#include <string_view>
#include <vector>

#include "retarget/graph/node.h"

namespace tb::retarget {

enum class TensorReordererInputType { kScalar, kArray };

/// Parses "scalar" or "array". @throws std::exception otherwise.
TensorReordererInputType ParseTensorReordererInputType(std::string_view type);

struct TensorReordererInput {
  std::string name;
  std::vector<std::string> elements;
  TensorReordererInputType type = TensorReordererInputType::kScalar;
};

struct TensorReordererConfig {
  std::vector<TensorReordererInput> inputs;  ///< upstream's input_config + input_types, in order
  std::vector<std::string> output_order;
};

class TensorReorderer final : public Node {
 public:
  static constexpr std::string_view kKind = "TensorReorderer";
  static constexpr std::string_view kOutput = "output";
  static constexpr std::string_view kArrayInputSlot = "array_input";
  static constexpr std::string_view kActionSlot = "action_flat";

  /// @throws std::exception naming the node and the label if a label is in no input, or inputs repeat.
  TensorReorderer(std::string name, TensorReordererConfig config);

  std::string_view kind() const override { return kKind; }
  const TensorReordererConfig& config() const { return config_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

  /// The action's element labels: output_order.
  std::vector<std::string> OutputElementLabels(std::size_t output) const override {
    return output == 0 ? config_.output_order : std::vector<std::string>();
  }

 private:
  struct Source {
    std::size_t input;
    std::size_t element;
    bool from_array;
  };
  TensorReordererConfig config_;
  std::vector<Source> sources_;  // per output element
};

}  // namespace tb::retarget
