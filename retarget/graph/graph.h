#pragma once

// Building and running a retargeting graph.
//
//   GraphBuilder builder;
//   NodeHandle source = builder.Add<JointStateSource>("leader", JointStateSourceConfig{...});
//   NodeHandle joints = builder.Add<JointStateRetargeter>("leader_joints", JointStateRetargeterConfig{...});
//   joints.Connect({{JointStateRetargeter::kJointsInput, source.Output(JointStateSource::kJointsOutput)}});
//   Graph graph = std::move(builder).Build(OutputCombiner({{"action", joints.Output("joint_targets")}}));
//
// Two phases (Drake style): the builder is mutable and checks every connection when it is made; Build() compiles a
// plan -- topological order, every buffer allocated once -- and the Graph then runs frames without allocating.
//
// A node that is never connected is a *leaf*: its inputs are fed from outside every frame through
// Graph::leaf_input(). Each node computes once per frame however many consumers it has.

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "retarget/graph/compute_context.h"
#include "retarget/graph/group_buffer.h"
#include "retarget/graph/node.h"

namespace tb::retarget {

class GraphBuilder;

/// Names one output of one node. Made by NodeHandle::Output (which checks the name) or OutputCombiner::Output.
struct OutputSelector {
  const GraphBuilder* builder = nullptr;
  std::size_t node = 0;
  std::size_t output = 0;
};

/// An input name and the output that feeds it.
struct Connection {
  Connection(std::string_view input_name, OutputSelector output) : input(input_name), source(output) {}
  std::string input;
  OutputSelector source;
};
using Connections = std::vector<Connection>;

/// A node inside a GraphBuilder.
class NodeHandle {
 public:
  NodeHandle(GraphBuilder* builder, std::size_t index) : builder_(builder), index_(index) {}

  /// @throws std::exception naming the node and listing its outputs if it has no output `name`.
  OutputSelector Output(std::string_view name) const;
  /// Wires this node's inputs; see GraphBuilder::Connect. Returns *this.
  NodeHandle Connect(const Connections& connections) const;

  const Node& node() const;
  Node& mutable_node() const;
  std::size_t index() const { return index_; }
  /// The builder the node is in (to add nodes next to it, as the XR sources' Transformed() do).
  GraphBuilder& builder() const { return *builder_; }

 private:
  GraphBuilder* builder_;
  std::size_t index_;
};

/// The named outputs of a graph ({"action": ...} by convention). Two names may select the same output; they then
/// share one buffer. A combiner's outputs can also feed another node's Connect.
class OutputCombiner {
 public:
  /// @throws std::exception if `outputs` is empty, a name repeats, or the selectors come from different builders.
  explicit OutputCombiner(std::vector<std::pair<std::string, OutputSelector>> outputs);

  /// @throws std::exception listing the combiner's names if there is none named `name`.
  OutputSelector Output(std::string_view name) const;
  const std::vector<std::pair<std::string, OutputSelector>>& outputs() const { return outputs_; }

 private:
  std::vector<std::pair<std::string, OutputSelector>> outputs_;
};

class Graph;

class GraphBuilder {
 public:
  GraphBuilder() = default;
  GraphBuilder(const GraphBuilder&) = delete;
  GraphBuilder& operator=(const GraphBuilder&) = delete;

  /// Takes ownership of a node. @throws std::exception if the name is empty or already used.
  NodeHandle Add(std::unique_ptr<Node> node);
  template <typename NodeT, typename... Args>
  NodeHandle Add(Args&&... args) {
    return Add(std::make_unique<NodeT>(std::forward<Args>(args)...));
  }

  /// Wires `target`'s inputs. Checked here, at connect time: unknown (extra) inputs, missing required inputs,
  /// inputs given twice, and each connection's type compatibility (see CheckCompatibility), including joint-name
  /// lists of named scalar groups. Optional inputs may be left out: they are absent every frame.
  /// A node is connected once. @throws std::exception naming the node, the input, and expected vs given.
  void Connect(NodeHandle target, const Connections& connections);

  /// Compiles the graph that computes `outputs`. @throws std::exception on a cycle, or if a node does not
  /// contribute to any output.
  Graph Build(const OutputCombiner& outputs) &&;

  std::size_t num_nodes() const { return nodes_.size(); }
  const Node& node(std::size_t index) const { return *nodes_[index].node; }
  Node& mutable_node(std::size_t index) { return *nodes_[index].node; }
  /// The handle of the node named `name`. @throws std::exception listing the node names if there is none.
  NodeHandle Find(std::string_view name);

 private:
  struct Entry {
    std::unique_ptr<Node> node;
    bool connected = false;
    std::vector<std::optional<OutputSelector>> sources;  // per input
  };
  std::vector<Entry> nodes_;
  friend class Graph;
};

/// Identifies one external input of a leaf node (resolved once by name, then used every frame).
struct LeafInputId {
  std::size_t index = 0;
};

/// Identifies one named output of a graph.
struct GraphOutputId {
  std::size_t index = 0;
};

/// A compiled retargeting graph: its nodes (which own their per-run state), its buffers and its plan.
/// Not thread-safe: one thread computes it; other threads may only tune parameters (ParameterState).
class Graph {
 public:
  Graph(Graph&&) noexcept;
  Graph& operator=(Graph&&) noexcept;
  ~Graph();

  struct LeafInput {
    std::string node;
    std::string input;
    const PortSpec* spec;
  };
  /// Every external input, in node order: the inputs of the leaf nodes.
  const std::vector<LeafInput>& leaf_inputs() const { return leaf_inputs_; }
  /// @throws std::exception listing the leaf inputs if (node, input) is not one.
  LeafInputId FindLeafInput(std::string_view node, std::string_view input) const;
  /// The buffer to fill before Compute. It is absent at the start of every frame: write it to make it present.
  GroupBuffer& leaf_input(LeafInputId id) { return *leaf_buffers_[id.index]; }

  /// Runs one frame: syncs every node's parameters, then computes each node once in topological order. Afterwards
  /// every leaf input is absent again.
  /// @throws std::exception if a required leaf input was not provided, or a node left a required output unset
  /// (a node bug); the message names the node and the port.
  void Compute(const ComputeContext& context);
  /// Applies every node's requested parameter changes now, as Compute does first: for a caller that reads the
  /// values a set-up step requested before the first frame. Call it from the thread that computes the graph.
  void SyncParameters();

  std::size_t num_outputs() const { return outputs_.size(); }
  const std::string& output_name(GraphOutputId id) const { return outputs_[id.index].name; }
  /// @throws std::exception listing the output names if there is none named `name`.
  GraphOutputId FindOutput(std::string_view name) const;
  /// The value of a graph output after the last Compute.
  const GroupBuffer& output(GraphOutputId id) const { return *outputs_[id.index].buffer; }
  const GroupBuffer& output(std::string_view name) const { return output(FindOutput(name)); }
  /// The node whose output a graph output is, and that output's index among the node's outputs (for example to
  /// read the element labels of the TensorReorderer that produces the action).
  const Node& output_node(GraphOutputId id) const { return *outputs_[id.index].node; }
  std::size_t output_port(GraphOutputId id) const { return outputs_[id.index].port; }

  std::size_t num_nodes() const { return nodes_.size(); }
  /// The nodes in the order they compute.
  const Node& node(std::size_t plan_index) const { return *nodes_[plan_index]; }
  /// @throws std::exception listing the node names if there is none named `name`.
  Node& FindNode(std::string_view name);

 private:
  Graph() = default;
  friend class GraphBuilder;

  struct Step {
    Node* node;
    std::size_t first_input;   // into input_ptrs_
    std::size_t num_inputs;
    std::size_t first_output;  // into output_ptrs_
    std::size_t num_outputs;
  };
  struct NamedOutput {
    std::string name;
    const GroupBuffer* buffer;
    const Node* node;
    std::size_t port;
  };
  struct RequiredLeafInput {
    std::size_t leaf_index;
  };

  [[noreturn]] void ThrowMissingLeafInput(std::size_t leaf_index) const;
  [[noreturn]] void ThrowUnsetOutput(const Step& step, std::size_t output) const;

  std::vector<std::unique_ptr<Node>> nodes_;         // in plan order
  std::vector<std::unique_ptr<GroupBuffer>> buffers_;  // every node output, leaf input and absent placeholder
  std::vector<Step> plan_;
  std::vector<const GroupBuffer*> input_ptrs_;
  std::vector<GroupBuffer*> output_ptrs_;
  std::vector<LeafInput> leaf_inputs_;
  std::vector<GroupBuffer*> leaf_buffers_;
  std::vector<std::size_t> required_leaf_inputs_;
  std::vector<NamedOutput> outputs_;
  std::vector<ParameterState*> parameter_states_;
};

}  // namespace tb::retarget
