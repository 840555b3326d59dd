#include "retarget/graph/graph.h"

#include <algorithm>
#include <map>

#include "retarget/core/error.h"
#include "retarget/graph/parameter_state.h"

namespace tb::retarget {

// ---- NodeHandle, OutputCombiner ----

OutputSelector NodeHandle::Output(std::string_view name) const {
  return OutputSelector{builder_, index_, node().OutputIndex(name)};
}

NodeHandle NodeHandle::Connect(const Connections& connections) const {
  builder_->Connect(*this, connections);
  return *this;
}

const Node& NodeHandle::node() const { return builder_->node(index_); }
Node& NodeHandle::mutable_node() const { return builder_->mutable_node(index_); }

OutputCombiner::OutputCombiner(std::vector<std::pair<std::string, OutputSelector>> outputs)
    : outputs_(std::move(outputs)) {
  TB_THROW_UNLESS(!outputs_.empty(), "OutputCombiner(): must provide at least one output to combine");
  for (std::size_t i = 0; i < outputs_.size(); ++i) {
    TB_THROW_UNLESS(outputs_[i].second.builder != nullptr, "OutputCombiner(): output '", outputs_[i].first,
                    "' does not select a node output");
    TB_THROW_UNLESS(outputs_[i].second.builder == outputs_[0].second.builder, "OutputCombiner(): output '",
                    outputs_[i].first, "' selects a node of another GraphBuilder");
    for (std::size_t j = 0; j < i; ++j) {
      TB_THROW_UNLESS(outputs_[i].first != outputs_[j].first, "OutputCombiner(): output name '", outputs_[i].first,
                      "' is used twice");
    }
  }
}

OutputSelector OutputCombiner::Output(std::string_view name) const {
  std::vector<std::string> names;
  for (const auto& [output_name, selector] : outputs_) {
    if (output_name == name) return selector;
    names.push_back(output_name);
  }
  TB_THROW("OutputCombiner::Output(): no output '", name, "'; the outputs are ", FormatNameList(names));
}

// ---- GraphBuilder ----

NodeHandle GraphBuilder::Add(std::unique_ptr<Node> node) {
  TB_THROW_UNLESS(node != nullptr, "GraphBuilder::Add(): node is null");
  TB_THROW_UNLESS(!node->name().empty(), "GraphBuilder::Add(): a ", node->kind(), " node has an empty name");
  for (const Entry& entry : nodes_) {
    TB_THROW_UNLESS(entry.node->name() != node->name(), "GraphBuilder::Add(): node name '", node->name(),
                    "' is already used (by a ", entry.node->kind(), "); node names must be unique");
  }
  Entry entry;
  entry.sources.resize(node->inputs().size());
  entry.node = std::move(node);
  nodes_.push_back(std::move(entry));
  return NodeHandle(this, nodes_.size() - 1);
}

NodeHandle GraphBuilder::Find(std::string_view name) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (nodes_[i].node->name() == name) return NodeHandle(this, i);
    names.push_back(nodes_[i].node->name());
  }
  TB_THROW("GraphBuilder::Find(): no node named '", name, "'; the nodes are ", FormatNameList(names));
}

void GraphBuilder::Connect(NodeHandle target, const Connections& connections) {
  TB_THROW_UNLESS(target.index() < nodes_.size() && &target.node() == nodes_[target.index()].node.get(),
                  "GraphBuilder::Connect(): the target node belongs to another GraphBuilder");
  Entry& entry = nodes_[target.index()];
  const Node& node = *entry.node;
  const std::string where = tb::internal::Concat("GraphBuilder::Connect(): node '", node.name(), "' (", node.kind(), ")");
  TB_THROW_UNLESS(!entry.connected, where, " is already connected; connect each node once");

  std::vector<std::optional<OutputSelector>> sources(node.inputs().size());
  for (const auto& [input_name, selector] : connections) {
    std::optional<std::size_t> input = node.FindInput(input_name);
    TB_THROW_UNLESS(input.has_value(), where, ": unexpected input '", input_name, "'; its inputs are ",
                    FormatNameList(node.InputNames()));
    TB_THROW_UNLESS(!sources[*input].has_value(), where, ": input '", input_name, "' is connected twice");
    TB_THROW_UNLESS(selector.builder == this && selector.node < nodes_.size(), where, ": input '", input_name,
                    "' is fed by a node of another GraphBuilder");
    const Node& source = *nodes_[selector.node].node;
    const PortSpec& expected = node.inputs()[*input];
    const PortSpec& given = source.outputs()[selector.output];
    if (std::optional<std::string> problem = CheckCompatibility(expected, given)) {
      TB_THROW(where, ": input '", input_name, "' cannot take output '", given.name, "' of node '", source.name(),
               "': ", *problem);
    }
    sources[*input] = selector;
  }
  std::vector<std::string> missing;
  for (std::size_t i = 0; i < sources.size(); ++i) {
    if (!sources[i] && !node.inputs()[i].optional) missing.push_back(node.inputs()[i].name);
  }
  TB_THROW_UNLESS(missing.empty(), where, ": missing required inputs ", FormatNameList(missing));
  entry.sources = std::move(sources);
  entry.connected = true;
}

Graph GraphBuilder::Build(const OutputCombiner& outputs) && {
  for (const auto& [name, selector] : outputs.outputs()) {
    TB_THROW_UNLESS(selector.builder == this, "GraphBuilder::Build(): output '", name,
                    "' selects a node of another GraphBuilder");
  }

  // Depth-first from each output, inputs in declaration order; a node is placed after everything it reads.
  enum class Mark : char { kNew, kVisiting, kDone };
  std::vector<Mark> marks(nodes_.size(), Mark::kNew);
  std::vector<std::size_t> order;
  std::vector<std::size_t> path;
  auto visit = [&](auto&& self, std::size_t index) -> void {
    if (marks[index] == Mark::kDone) return;
    if (marks[index] == Mark::kVisiting) {
      std::string cycle;
      auto start = std::find(path.begin(), path.end(), index);
      for (auto it = start; it != path.end(); ++it) cycle += nodes_[*it].node->name() + " -> ";
      TB_THROW("GraphBuilder::Build(): the graph has a cycle: ", cycle, nodes_[index].node->name());
    }
    marks[index] = Mark::kVisiting;
    path.push_back(index);
    for (const std::optional<OutputSelector>& source : nodes_[index].sources) {
      if (source) self(self, source->node);
    }
    path.pop_back();
    marks[index] = Mark::kDone;
    order.push_back(index);
  };
  for (const auto& [name, selector] : outputs.outputs()) visit(visit, selector.node);

  std::vector<std::string> unused;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (marks[i] != Mark::kDone) unused.push_back(nodes_[i].node->name());
  }
  TB_THROW_UNLESS(unused.empty(), "GraphBuilder::Build(): nodes ", FormatNameList(unused),
                  " do not feed any graph output; remove them or route them to an output");

  Graph graph;
  std::map<std::pair<std::size_t, std::size_t>, GroupBuffer*> output_buffers;  // (builder node, output) -> buffer
  auto make_buffer = [&graph](const GroupType& type) {
    graph.buffers_.push_back(std::make_unique<GroupBuffer>(type));
    return graph.buffers_.back().get();
  };

  for (std::size_t index : order) {
    Entry& entry = nodes_[index];
    Node& node = *entry.node;
    Graph::Step step{&node, graph.input_ptrs_.size(), node.inputs().size(), graph.output_ptrs_.size(),
                     node.outputs().size()};
    for (std::size_t i = 0; i < node.inputs().size(); ++i) {
      const PortSpec& spec = node.inputs()[i];
      if (!entry.connected) {  // a leaf: fed from outside every frame
        GroupBuffer* buffer = make_buffer(spec.type);
        graph.leaf_inputs_.push_back(Graph::LeafInput{node.name(), spec.name, &spec});
        graph.leaf_buffers_.push_back(buffer);
        if (!spec.optional) graph.required_leaf_inputs_.push_back(graph.leaf_buffers_.size() - 1);
        graph.input_ptrs_.push_back(buffer);
      } else if (entry.sources[i]) {
        graph.input_ptrs_.push_back(output_buffers.at({entry.sources[i]->node, entry.sources[i]->output}));
      } else {  // an optional input left unconnected: a group that stays absent
        graph.input_ptrs_.push_back(make_buffer(spec.type));
      }
    }
    for (std::size_t o = 0; o < node.outputs().size(); ++o) {
      GroupBuffer* buffer = make_buffer(node.outputs()[o].type);
      output_buffers[{index, o}] = buffer;
      graph.output_ptrs_.push_back(buffer);
    }
    graph.plan_.push_back(step);
    if (node.parameter_state() != nullptr) graph.parameter_states_.push_back(node.parameter_state());
  }
  for (const auto& [name, selector] : outputs.outputs()) {
    graph.outputs_.push_back(Graph::NamedOutput{name, output_buffers.at({selector.node, selector.output}),
                                                nodes_[selector.node].node.get(), selector.output});
  }
  for (std::size_t index : order) graph.nodes_.push_back(std::move(nodes_[index].node));
  nodes_.clear();
  return graph;
}

// ---- Graph ----

Graph::Graph(Graph&&) noexcept = default;
Graph& Graph::operator=(Graph&&) noexcept = default;
Graph::~Graph() = default;

LeafInputId Graph::FindLeafInput(std::string_view node, std::string_view input) const {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < leaf_inputs_.size(); ++i) {
    if (leaf_inputs_[i].node == node && leaf_inputs_[i].input == input) return LeafInputId{i};
    names.push_back(leaf_inputs_[i].node + "." + leaf_inputs_[i].input);
  }
  TB_THROW("Graph::FindLeafInput(): '", node, ".", input, "' is not an external input; the external inputs are ",
           FormatNameList(names));
}

GraphOutputId Graph::FindOutput(std::string_view name) const {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < outputs_.size(); ++i) {
    if (outputs_[i].name == name) return GraphOutputId{i};
    names.push_back(outputs_[i].name);
  }
  TB_THROW("Graph::FindOutput(): no output '", name, "'; the outputs are ", FormatNameList(names));
}

Node& Graph::FindNode(std::string_view name) {
  std::vector<std::string> names;
  for (const std::unique_ptr<Node>& node : nodes_) {
    if (node->name() == name) return *node;
    names.push_back(node->name());
  }
  TB_THROW("Graph::FindNode(): no node named '", name, "'; the nodes are ", FormatNameList(names));
}

void Graph::SyncParameters() {
  for (ParameterState* parameters : parameter_states_) parameters->Sync();
}

void Graph::Compute(const ComputeContext& context) {
  SyncParameters();  // first, for every node, so that a whole frame sees one set of values
  for (std::size_t leaf : required_leaf_inputs_) {
    if (!leaf_buffers_[leaf]->present()) ThrowMissingLeafInput(leaf);
  }
  for (const Step& step : plan_) {
    std::span<GroupBuffer* const> outputs(output_ptrs_.data() + step.first_output, step.num_outputs);
    for (GroupBuffer* output : outputs) output->set_absent();
    NodeInputs node_inputs(std::span<const GroupBuffer* const>(input_ptrs_.data() + step.first_input, step.num_inputs));
    NodeOutputs node_outputs(outputs);
    step.node->Compute(node_inputs, node_outputs, context);
    for (std::size_t o = 0; o < step.num_outputs; ++o) {
      if (!outputs[o]->present() && !step.node->outputs()[o].optional) ThrowUnsetOutput(step, o);
    }
  }
  for (GroupBuffer* leaf : leaf_buffers_) leaf->set_absent();
}

void Graph::ThrowMissingLeafInput(std::size_t leaf_index) const {
  const LeafInput& leaf = leaf_inputs_[leaf_index];
  TB_THROW("Graph::Compute(): required input '", leaf.input, "' of leaf node '", leaf.node,
           "' was not provided for this frame (expected ", leaf.spec->type.Describe(), ")");
}

void Graph::ThrowUnsetOutput(const Step& step, std::size_t output) const {
  TB_THROW("Graph::Compute(): node '", step.node->name(), "' (", step.node->kind(), ") left its required output '",
           step.node->outputs()[output].name, "' unset");
}

}  // namespace tb::retarget
