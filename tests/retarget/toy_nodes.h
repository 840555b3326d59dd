#pragma once

// Small nodes for graph tests, modelled on the toys of upstream's test_retargeter_composition.py
// (NVIDIA/IsaacTeleop@eb2cbd57:src/core/retargeting_engine_tests/python/): each carries one float in a group
// {"value"}.

#include <string>
#include <utility>

#include "retarget/graph/node.h"
#include "retarget/graph/parameter_state.h"

namespace tb::retarget::testing {

inline GroupType ValueGroup() { return GroupType("value", {SlotType::Float("value")}); }
inline GroupType IntGroup() { return GroupType("count", {SlotType::Int("count")}); }

/// Requires a dummy input (fed from outside) and always outputs 10.
class ToySource final : public Node {
 public:
  explicit ToySource(std::string name) : Node(std::move(name)) {
    AddInput("dummy", ValueGroup(), /*optional=*/false);
    AddOutput("value", ValueGroup(), /*optional=*/false);
  }
  std::string_view kind() const override { return "ToySource"; }
  void Compute(const NodeInputs&, NodeOutputs& outputs, const ComputeContext&) override { outputs[0].set_float(0, 10.0); }
};

/// Multiplies its input "x" by a factor and counts its Compute calls.
class Scale final : public Node {
 public:
  Scale(std::string name, double factor) : Node(std::move(name)), factor_(factor) {
    AddInput("x", ValueGroup(), /*optional=*/false);
    AddOutput("value", ValueGroup(), /*optional=*/false);
  }
  std::string_view kind() const override { return "Scale"; }
  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext&) override {
    ++calls;
    outputs[0].set_float(0, factor_ * inputs[0].float_at(0));
  }
  int calls = 0;

 private:
  double factor_;
};

/// a + b, where b is optional when `b_optional`.
class Add final : public Node {
 public:
  explicit Add(std::string name, bool b_optional = false) : Node(std::move(name)) {
    AddInput("a", ValueGroup(), /*optional=*/false);
    AddInput("b", ValueGroup(), b_optional);
    AddOutput("value", ValueGroup(), /*optional=*/false);
  }
  std::string_view kind() const override { return "Add"; }
  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext&) override {
    const double b = inputs[1].present() ? inputs[1].float_at(0) : 0.0;
    outputs[0].set_float(0, inputs[0].float_at(0) + b);
  }
};

/// Two outputs: "doubled" and "tripled".
class Multi final : public Node {
 public:
  explicit Multi(std::string name) : Node(std::move(name)) {
    AddInput("x", ValueGroup(), /*optional=*/false);
    AddOutput("doubled", ValueGroup(), /*optional=*/false);
    AddOutput("tripled", ValueGroup(), /*optional=*/false);
  }
  std::string_view kind() const override { return "Multi"; }
  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext&) override {
    outputs[0].set_float(0, 2.0 * inputs[0].float_at(0));
    outputs[1].set_float(0, 3.0 * inputs[0].float_at(0));
  }
};

/// Outputs 42 when its optional "active" input says so, else an absent group.
class OptionalSource final : public Node {
 public:
  explicit OptionalSource(std::string name) : Node(std::move(name)) {
    AddInput("active", GroupType("active", {SlotType::Bool("active")}), /*optional=*/false);
    AddOutput("value", ValueGroup(), /*optional=*/true);
  }
  std::string_view kind() const override { return "OptionalSource"; }
  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext&) override {
    if (inputs[0].bool_at(0)) outputs[0].set_float(0, 42.0);
  }
};

/// Outputs an int (to test kind mismatches).
class IntSource final : public Node {
 public:
  explicit IntSource(std::string name) : Node(std::move(name)) { AddOutput("count", IntGroup(), false); }
  std::string_view kind() const override { return "IntSource"; }
  void Compute(const NodeInputs&, NodeOutputs& outputs, const ComputeContext&) override { outputs[0].set_int(0, 1); }
};

/// Records the context it was given; forgets to write its output when `forget` is set.
class ContextProbe final : public Node {
 public:
  explicit ContextProbe(std::string name) : Node(std::move(name)) {
    AddInput("x", ValueGroup(), /*optional=*/false);
    AddOutput("value", ValueGroup(), /*optional=*/false);
  }
  std::string_view kind() const override { return "ContextProbe"; }
  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override {
    seen = &context;
    seen_time = context.graph_time;
    if (!forget) outputs[0].set_float(0, inputs[0].float_at(0));
  }
  const ComputeContext* seen = nullptr;
  GraphTime seen_time;
  bool forget = false;
};

}  // namespace tb::retarget::testing

namespace tb::retarget::testing {

/// x + 1, counting its Compute calls.
class Counter final : public Node {
 public:
  explicit Counter(std::string name) : Node(std::move(name)) {
    AddInput("x", ValueGroup(), /*optional=*/false);
    AddOutput("value", ValueGroup(), /*optional=*/false);
  }
  std::string_view kind() const override { return "Counter"; }
  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext&) override {
    ++calls;
    outputs[0].set_float(0, inputs[0].float_at(0) + 1.0);
  }
  int calls = 0;
};

/// Emits its tunable "gain" parameter times its input; on each Compute it may also tune another node's "gain",
/// which stands in for a tuning thread that writes in the middle of a frame.
class Tunable final : public Node {
 public:
  explicit Tunable(std::string name) : Node(std::move(name)) {
    AddInput("x", ValueGroup(), /*optional=*/false);
    AddOutput("value", ValueGroup(), /*optional=*/false);
    parameters().Add(ParameterSpec::Float("gain", "output = gain * x", 1.0, -10.0, 10.0),
                     [this](const ParameterValue& v) { gain_ = std::get<double>(v); });
  }
  std::string_view kind() const override { return "Tunable"; }
  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext&) override {
    if (tune_during_compute != nullptr) tune_during_compute->Set("gain", ParameterValue{tune_to});
    outputs[0].set_float(0, gain_ * inputs[0].float_at(0));
  }
  double applied_gain() const { return gain_; }
  ParameterState* tune_during_compute = nullptr;
  double tune_to = 0.0;

 private:
  double gain_ = 0.0;
};

}  // namespace tb::retarget::testing
