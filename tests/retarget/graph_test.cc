// Graph composition, caching, optional inputs, connect-time checks and per-frame contracts. The scenarios follow
// upstream's test_retargeter_composition.py and test_retargeter_timing.py
// (NVIDIA/IsaacTeleop@eb2cbd57:src/core/retargeting_engine_tests/python/).

#include "retarget/graph/graph.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "tests/retarget/toy_nodes.h"

namespace tb::retarget {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using namespace tb::retarget::testing;  // NOLINT: the toy nodes

constexpr double kExact = 0.0;  // these graphs do exact small-integer arithmetic

// Feeds every ToySource leaf's dummy input and runs one frame.
void RunFrame(Graph& graph, const ComputeContext& context = {}) {
  for (std::size_t i = 0; i < graph.leaf_inputs().size(); ++i) {
    const Graph::LeafInput& leaf = graph.leaf_inputs()[i];
    if (leaf.input == "dummy") graph.leaf_input(LeafInputId{i}).set_float(0, 0.0);
  }
  graph.Compute(context);
}

double Value(const Graph& graph, std::string_view output) { return graph.output(output).float_at(0); }

TEST(GraphTest, SourceIntoDoubleAndTriple) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  NodeHandle twice = builder.Add<Scale>("double", 2.0);
  NodeHandle thrice = builder.Add<Scale>("triple", 3.0);
  twice.Connect({{"x", source.Output("value")}});
  thrice.Connect({{"x", twice.Output("value")}});
  Graph graph = std::move(builder).Build(OutputCombiner({{"doubled", twice.Output("value")},
                                                         {"tripled", thrice.Output("value")}}));
  RunFrame(graph);
  EXPECT_NEAR(Value(graph, "doubled"), 20.0, kExact);
  EXPECT_NEAR(Value(graph, "tripled"), 60.0, kExact);
  EXPECT_EQ(graph.output_node(graph.FindOutput("tripled")).name(), "triple");
  EXPECT_EQ(graph.output_port(graph.FindOutput("tripled")), 0u);
}

TEST(GraphTest, ConnectRejectsMissingExtraAndMistypedInputs) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  NodeHandle integer = builder.Add<IntSource>("integer");
  NodeHandle add = builder.Add<Add>("add");
  EXPECT_THAT([&] { add.Connect({{"a", source.Output("value")}}); },
              ThrowsMessage<Error>(HasSubstr("node 'add' (Add): missing required inputs [b]")));
  EXPECT_THAT([&] { add.Connect({{"a", source.Output("value")}, {"b", source.Output("value")},
                                 {"y", source.Output("value")}}); },
              ThrowsMessage<Error>(HasSubstr("unexpected input 'y'; its inputs are [a, b]")));
  EXPECT_THAT([&] { add.Connect({{"a", integer.Output("count")}, {"b", source.Output("value")}}); },
              ThrowsMessage<Error>(AllOf(HasSubstr("input 'a' cannot take output 'count' of node 'integer'"),
                                         HasSubstr("slot 0 type mismatch: expected float 'value', given int"))));
  EXPECT_THAT([&] { add.Connect({{"a", source.Output("value")}, {"a", source.Output("value")}}); },
              ThrowsMessage<Error>(HasSubstr("input 'a' is connected twice")));
  EXPECT_THAT([&] { (void)source.Output("nope"); },
              ThrowsMessage<Error>(HasSubstr("node 'source' (ToySource) has no output 'nope'; its outputs are [value]")));
}

TEST(GraphTest, AddCombinations) {
  GraphBuilder builder;
  NodeHandle first = builder.Add<ToySource>("first");
  NodeHandle second = builder.Add<ToySource>("second");
  NodeHandle twice = builder.Add<Scale>("double", 2.0);
  NodeHandle thrice = builder.Add<Scale>("triple", 3.0);
  NodeHandle two_sources = builder.Add<Add>("two_sources");
  NodeHandle same_twice = builder.Add<Add>("same_twice");
  NodeHandle diamond = builder.Add<Add>("diamond");
  two_sources.Connect({{"a", first.Output("value")}, {"b", second.Output("value")}});
  same_twice.Connect({{"a", first.Output("value")}, {"b", first.Output("value")}});
  twice.Connect({{"x", first.Output("value")}});
  thrice.Connect({{"x", first.Output("value")}});
  diamond.Connect({{"a", twice.Output("value")}, {"b", thrice.Output("value")}});
  Graph graph = std::move(builder).Build(OutputCombiner({{"two_sources", two_sources.Output("value")},
                                                         {"same_twice", same_twice.Output("value")},
                                                         {"diamond", diamond.Output("value")}}));
  RunFrame(graph);
  EXPECT_NEAR(Value(graph, "two_sources"), 20.0, kExact);
  EXPECT_NEAR(Value(graph, "same_twice"), 20.0, kExact);
  EXPECT_NEAR(Value(graph, "diamond"), 50.0, kExact);
}

TEST(GraphTest, MultiOutputNode) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  NodeHandle multi = builder.Add<Multi>("multi");
  NodeHandle twice = builder.Add<Scale>("double", 2.0);
  NodeHandle thrice = builder.Add<Scale>("triple", 3.0);
  NodeHandle add = builder.Add<Add>("add");
  multi.Connect({{"x", source.Output("value")}});
  twice.Connect({{"x", multi.Output("doubled")}});
  thrice.Connect({{"x", multi.Output("tripled")}});
  add.Connect({{"a", twice.Output("value")}, {"b", thrice.Output("value")}});
  Graph graph = std::move(builder).Build(
      OutputCombiner({{"doubled_twice", twice.Output("value")}, {"sum", add.Output("value")}}));
  RunFrame(graph);
  EXPECT_NEAR(Value(graph, "doubled_twice"), 40.0, kExact);
  EXPECT_NEAR(Value(graph, "sum"), 130.0, kExact);
}

TEST(GraphTest, ChainOfFourDoublesAndRepeatedFrames) {
  GraphBuilder builder;
  NodeHandle previous = builder.Add<ToySource>("source");
  for (int i = 0; i < 4; ++i) {
    NodeHandle next = builder.Add<Scale>("double" + std::to_string(i), 2.0);
    next.Connect({{"x", previous.Output("value")}});
    previous = next;
  }
  Graph graph = std::move(builder).Build(OutputCombiner({{"out", previous.Output("value")}}));
  for (int frame = 0; frame < 3; ++frame) {
    RunFrame(graph);
    EXPECT_NEAR(Value(graph, "out"), 160.0, kExact) << "frame " << frame;
  }
}

TEST(GraphTest, SharedNodeComputesOncePerFrame) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  NodeHandle counter = builder.Add<Counter>("counter");
  NodeHandle twice = builder.Add<Scale>("double", 2.0);
  NodeHandle thrice = builder.Add<Scale>("triple", 3.0);
  NodeHandle diamond = builder.Add<Add>("diamond");
  counter.Connect({{"x", source.Output("value")}});
  twice.Connect({{"x", counter.Output("value")}});
  thrice.Connect({{"x", counter.Output("value")}});
  diamond.Connect({{"a", twice.Output("value")}, {"b", thrice.Output("value")}});
  const auto& counted = static_cast<const Counter&>(counter.node());
  // Two names on one output share one buffer, as upstream's combiner returns the identical group.
  Graph graph = std::move(builder).Build(OutputCombiner({{"sum", diamond.Output("value")},
                                                         {"also_sum", diamond.Output("value")},
                                                         {"counted", counter.Output("value")}}));
  RunFrame(graph);
  EXPECT_EQ(counted.calls, 1);
  EXPECT_NEAR(Value(graph, "sum"), 55.0, kExact);
  EXPECT_EQ(&graph.output("sum"), &graph.output("also_sum"));
  RunFrame(graph);
  EXPECT_EQ(counted.calls, 2);
}

TEST(GraphTest, CombinerOutputFeedsAnotherNode) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  NodeHandle twice = builder.Add<Scale>("double", 2.0);
  NodeHandle thrice = builder.Add<Scale>("triple", 3.0);
  twice.Connect({{"x", source.Output("value")}});
  thrice.Connect({{"x", source.Output("value")}});
  OutputCombiner inner({{"left", twice.Output("value")}, {"right", thrice.Output("value")}});
  NodeHandle add = builder.Add<Add>("add");
  add.Connect({{"a", inner.Output("left")}, {"b", inner.Output("right")}});
  Graph graph = std::move(builder).Build(OutputCombiner({{"sum", add.Output("value")}}));
  RunFrame(graph);
  EXPECT_NEAR(Value(graph, "sum"), 50.0, kExact);
}

TEST(GraphTest, OutputCombinerValidation) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  EXPECT_THAT([] { OutputCombiner combiner({}); }, ThrowsMessage<Error>(HasSubstr("at least one output")));
  EXPECT_THAT([&] { OutputCombiner combiner({{"a", source.Output("value")}, {"a", source.Output("value")}}); },
              ThrowsMessage<Error>(HasSubstr("output name 'a' is used twice")));
  OutputCombiner combiner({{"action", source.Output("value")}});
  EXPECT_THAT([&] { (void)combiner.Output("actoin"); },
              ThrowsMessage<Error>(HasSubstr("no output 'actoin'; the outputs are [action]")));
}

TEST(GraphTest, OptionalInputs) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  NodeHandle optional_source = builder.Add<OptionalSource>("optional_source");
  NodeHandle unconnected_b = builder.Add<Add>("unconnected_b", /*b_optional=*/true);
  NodeHandle connected_b = builder.Add<Add>("connected_b", /*b_optional=*/true);
  NodeHandle maybe_b = builder.Add<Add>("maybe_b", /*b_optional=*/true);
  unconnected_b.Connect({{"a", source.Output("value")}});
  connected_b.Connect({{"a", source.Output("value")}, {"b", source.Output("value")}});
  maybe_b.Connect({{"a", source.Output("value")}, {"b", optional_source.Output("value")}});
  EXPECT_THAT([&] { builder.Add<Add>("no_a", true).Connect({{"b", source.Output("value")}}); },
              ThrowsMessage<Error>(HasSubstr("missing required inputs [a]")));
  EXPECT_THAT([&] { builder.Add<Scale>("strict", 1.0).Connect({{"x", optional_source.Output("value")}}); },
              ThrowsMessage<Error>(HasSubstr("cannot connect optional output 'value' to required input 'x'")));
  // The two failed nodes above were added but never connected; drop them by building from a fresh builder.
  GraphBuilder clean;
  NodeHandle s = clean.Add<ToySource>("source");
  NodeHandle o = clean.Add<OptionalSource>("optional_source");
  NodeHandle u = clean.Add<Add>("unconnected_b", true);
  NodeHandle c = clean.Add<Add>("connected_b", true);
  NodeHandle m = clean.Add<Add>("maybe_b", true);
  u.Connect({{"a", s.Output("value")}});
  c.Connect({{"a", s.Output("value")}, {"b", s.Output("value")}});
  m.Connect({{"a", s.Output("value")}, {"b", o.Output("value")}});
  Graph graph = std::move(clean).Build(OutputCombiner(
      {{"unconnected", u.Output("value")}, {"connected", c.Output("value")}, {"maybe", m.Output("value")}}));
  const LeafInputId active = graph.FindLeafInput("optional_source", "active");
  for (bool on : {true, false, true}) {
    graph.leaf_input(active).set_bool(0, on);
    RunFrame(graph);
    EXPECT_NEAR(Value(graph, "unconnected"), 10.0, kExact);
    EXPECT_NEAR(Value(graph, "connected"), 20.0, kExact);
    EXPECT_NEAR(Value(graph, "maybe"), on ? 52.0 : 10.0, kExact);
  }
}

TEST(GraphTest, NamedScalarGroupsMustAgreeOnNamesAndOrder) {
  // Upstream's docs promise this check (docs/source/references/retargeting/joint_space.rst); its code accepts both.
  class Named final : public Node {
   public:
    Named(std::string name, std::vector<std::string> in, std::vector<std::string> out) : Node(std::move(name)) {
      if (!in.empty()) AddInput("joints", GroupType::NamedScalars("joints", in), false);
      AddOutput("joints", GroupType::NamedScalars("joints", out), false);
    }
    std::string_view kind() const override { return "Named"; }
    void Compute(const NodeInputs&, NodeOutputs& outputs, const ComputeContext&) override { outputs[0].set_present(); }
  };
  GraphBuilder builder;
  NodeHandle source = builder.Add<Named>("source", std::vector<std::string>{}, std::vector<std::string>{"a", "b"});
  NodeHandle reordered = builder.Add<Named>("reordered", std::vector<std::string>{"b", "a"},
                                            std::vector<std::string>{"z"});
  NodeHandle renamed = builder.Add<Named>("renamed", std::vector<std::string>{"x", "y"}, std::vector<std::string>{"z"});
  EXPECT_THAT([&] { reordered.Connect({{"joints", source.Output("joints")}}); },
              ThrowsMessage<Error>(AllOf(HasSubstr("node 'reordered'"), HasSubstr("input 'joints'"),
                                         HasSubstr("expected [b, a], given [a, b]"))));
  EXPECT_THAT([&] { renamed.Connect({{"joints", source.Output("joints")}}); },
              ThrowsMessage<Error>(HasSubstr("expected [x, y], given [a, b]")));
}

TEST(GraphTest, EveryNodeSeesTheSameContext) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  NodeHandle first = builder.Add<ContextProbe>("first");
  NodeHandle second = builder.Add<ContextProbe>("second");
  first.Connect({{"x", source.Output("value")}});
  second.Connect({{"x", first.Output("value")}});
  const auto& probe1 = static_cast<const ContextProbe&>(first.node());
  const auto& probe2 = static_cast<const ContextProbe&>(second.node());
  Graph graph = std::move(builder).Build(OutputCombiner({{"out", second.Output("value")}}));
  ComputeContext context{GraphTime{123, 456}, /*reset=*/true, ExecutionState::kPaused};
  RunFrame(graph, context);
  EXPECT_EQ(probe1.seen, &context);
  EXPECT_EQ(probe2.seen, &context);
  EXPECT_EQ(probe2.seen_time, (GraphTime{123, 456}));
}

TEST(GraphTest, FrameContractViolationsNameTheNodeAndPort) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  NodeHandle probe = builder.Add<ContextProbe>("forgetful");
  probe.Connect({{"x", source.Output("value")}});
  auto& forgetful = static_cast<ContextProbe&>(probe.mutable_node());
  Graph graph = std::move(builder).Build(OutputCombiner({{"out", probe.Output("value")}}));
  EXPECT_THAT([&] { graph.Compute({}); },
              ThrowsMessage<Error>(HasSubstr("required input 'dummy' of leaf node 'source' was not provided")));
  forgetful.forget = true;
  EXPECT_THAT([&] { RunFrame(graph); },
              ThrowsMessage<Error>(HasSubstr("node 'forgetful' (ContextProbe) left its required output 'value' unset")));
  // Leaf inputs must be fed again every frame.
  forgetful.forget = false;
  RunFrame(graph);
  EXPECT_THAT([&] { graph.Compute({}); }, ThrowsMessage<Error>(HasSubstr("was not provided for this frame")));
}

TEST(GraphTest, BuildRejectsCyclesUnusedNodesAndReconnection) {
  {
    GraphBuilder builder;
    NodeHandle a = builder.Add<Scale>("a", 1.0);
    NodeHandle b = builder.Add<Scale>("b", 1.0);
    a.Connect({{"x", b.Output("value")}});
    b.Connect({{"x", a.Output("value")}});
    EXPECT_THAT([&] { (void)std::move(builder).Build(OutputCombiner({{"out", a.Output("value")}})); },
                ThrowsMessage<Error>(HasSubstr("the graph has a cycle: a -> b -> a")));
  }
  {
    GraphBuilder builder;
    NodeHandle source = builder.Add<ToySource>("source");
    builder.Add<ToySource>("stray");
    EXPECT_THAT([&] { (void)std::move(builder).Build(OutputCombiner({{"out", source.Output("value")}})); },
                ThrowsMessage<Error>(HasSubstr("nodes [stray] do not feed any graph output")));
  }
  {
    GraphBuilder builder;
    NodeHandle source = builder.Add<ToySource>("source");
    NodeHandle twice = builder.Add<Scale>("double", 2.0);
    twice.Connect({{"x", source.Output("value")}});
    EXPECT_THAT([&] { twice.Connect({{"x", source.Output("value")}}); },
                ThrowsMessage<Error>(HasSubstr("node 'double' (Scale) is already connected")));
    EXPECT_THAT([&] { builder.Add<ToySource>("source"); },
                ThrowsMessage<Error>(HasSubstr("node name 'source' is already used")));
  }
}

TEST(GraphTest, ParameterChangesTakeEffectAtTheNextFrameOnly) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  NodeHandle tuner = builder.Add<Tunable>("tuner");
  NodeHandle tuned = builder.Add<Tunable>("tuned");
  tuner.Connect({{"x", source.Output("value")}});
  tuned.Connect({{"x", tuner.Output("value")}});
  auto& tuner_node = static_cast<Tunable&>(tuner.mutable_node());
  tuner_node.tune_during_compute = tuned.mutable_node().parameter_state();
  tuner_node.tune_to = 3.0;
  Graph graph = std::move(builder).Build(OutputCombiner({{"out", tuned.Output("value")}}));
  // "tuner" computes first and sets "tuned"'s gain mid-frame: "tuned" still computes with gain 1 in this frame.
  RunFrame(graph);
  EXPECT_NEAR(Value(graph, "out"), 10.0, kExact);
  RunFrame(graph);
  EXPECT_NEAR(Value(graph, "out"), 30.0, kExact);
}

TEST(GraphTest, SyncParametersAppliesTheRequestsBeforeAnyFrame) {
  GraphBuilder builder;
  NodeHandle source = builder.Add<ToySource>("source");
  NodeHandle tuned = builder.Add<Tunable>("tuned");
  tuned.Connect({{"x", source.Output("value")}});
  auto& tuned_node = static_cast<Tunable&>(tuned.mutable_node());
  Graph graph = std::move(builder).Build(OutputCombiner({{"out", tuned.Output("value")}}));
  tuned_node.parameter_state()->Set("gain", ParameterValue{3.0});
  EXPECT_EQ(tuned_node.applied_gain(), 1.0);  // requested only
  graph.SyncParameters();
  EXPECT_EQ(tuned_node.applied_gain(), 3.0);
}

}  // namespace
}  // namespace tb::retarget
