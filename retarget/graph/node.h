#pragma once

// Node: the base class of every source, retargeter and utility in a retargeting graph (upstream's BaseRetargeter).

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/graph/compute_context.h"
#include "retarget/graph/group_buffer.h"
#include "retarget/graph/tensor_types.h"

namespace tb::retarget {

class ParameterState;  // retarget/graph/parameter_state.h: only the nodes that have parameters include it

/// The input groups of one Compute call, indexed like Node::inputs(). An unconnected optional input is an absent
/// group.
class NodeInputs {
 public:
  explicit NodeInputs(std::span<const GroupBuffer* const> groups) : groups_(groups) {}
  const GroupBuffer& operator[](std::size_t i) const { return *groups_[i]; }
  std::size_t size() const { return groups_.size(); }

 private:
  std::span<const GroupBuffer* const> groups_;
};

/// The output groups of one Compute call, indexed like Node::outputs(). They persist between frames, but the
/// graph marks every output absent before Compute: a node must write (or set_present()) each required output.
/// Reading an output's previous value is not part of the contract; keep state in the node.
class NodeOutputs {
 public:
  explicit NodeOutputs(std::span<GroupBuffer* const> groups) : groups_(groups) {}
  GroupBuffer& operator[](std::size_t i) const { return *groups_[i]; }
  std::size_t size() const { return groups_.size(); }

 private:
  std::span<GroupBuffer* const> groups_;
};

/// How one of a node's outputs follows one device joint when it is an affine copy of it:
/// output = offset + gain * device joint. A scorer uses it to put the leader in the follower's units.
struct DeviceJointAffine {
  std::string device_joint;
  double gain = 1.0;
  double offset = 0.0;
};

/// A graph node. A subclass declares its ports in its constructor (AddInput/AddOutput) and implements Compute.
///
/// Compute runs once per frame, in topological order, on the thread that calls Graph::Compute. It must not
/// allocate (the graph's per-frame path is allocation-free), must not throw for per-frame data problems (absent
/// inputs, NaNs: hold or emit absent instead), and must honour context.reset.
class Node {
 public:
  virtual ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  /// The node's unique id inside its graph.
  const std::string& name() const { return name_; }
  /// The node's type, as written in pipeline files ("JointStateRetargeter").
  virtual std::string_view kind() const = 0;

  const std::vector<PortSpec>& inputs() const { return inputs_; }
  const std::vector<PortSpec>& outputs() const { return outputs_; }
  std::optional<std::size_t> FindInput(std::string_view name) const;
  std::optional<std::size_t> FindOutput(std::string_view name) const;
  /// @throws std::exception naming this node and listing its outputs if there is none named `name`.
  std::size_t OutputIndex(std::string_view name) const;
  std::vector<std::string> InputNames() const;
  std::vector<std::string> OutputNames() const;

  /// The node's live-tunable parameters; nullptr if it has none.
  ParameterState* parameter_state() { return parameters_.get(); }
  const ParameterState* parameter_state() const { return parameters_.get(); }

  virtual void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) = 0;

  /// The label of each element of output `output` when it is one flat array whose elements have names (a
  /// TensorReorderer's action: its output_order); empty otherwise, the default. A consumer maps an action to
  /// actuators through it without knowing which kind of node made the action.
  virtual std::vector<std::string> OutputElementLabels(std::size_t output) const {
    (void)output;
    return {};
  }

  /// The affine map from a device joint to the output element labelled `label`, if this node emits that label as
  /// such a map (with its current parameters); nullopt otherwise, the default.
  virtual std::optional<DeviceJointAffine> DeviceJointAffineOf(std::string_view label) const {
    (void)label;
    return std::nullopt;
  }

 protected:
  explicit Node(std::string name);

  /// Declares an input; returns its index. Constructor only.
  std::size_t AddInput(std::string name, GroupType type, bool optional);
  /// Declares an output; returns its index. Constructor only.
  std::size_t AddOutput(std::string name, GroupType type, bool optional);
  /// Creates (on first use) and returns this node's ParameterState. Constructor only.
  ParameterState& parameters();

 private:
  std::string name_;
  std::vector<PortSpec> inputs_;
  std::vector<PortSpec> outputs_;
  std::unique_ptr<ParameterState> parameters_;
};

}  // namespace tb::retarget
