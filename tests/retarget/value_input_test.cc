// ValueInput (upstream's ValueInput cases of test_retargeter_composition.py, in
// NVIDIA/IsaacTeleop@eb2cbd57:src/core/retargeting_engine_tests/python/): optional and required leaves, copy
// semantics.

#include "retarget/nodes/value_input.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/graph/standard_groups.h"

namespace tb::retarget {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

Graph MakeGraph(bool optional) {
  GraphBuilder builder;
  NodeHandle value = builder.Add<ValueInput>("world_T_anchor", TransformMatrix(), optional);
  return std::move(builder).Build(OutputCombiner({{"transform", value.Output("value")}}));
}

TEST(ValueInputTest, OptionalLeafIsAbsentWhenUnfedAndCopiesWhenFed) {
  Graph graph = MakeGraph(/*optional=*/true);
  graph.Compute({});
  EXPECT_FALSE(graph.output("transform").present());

  GroupBuffer& in = graph.leaf_input(graph.FindLeafInput("world_T_anchor", "value"));
  std::span<float> matrix = in.mutable_array<float>(0);
  for (std::size_t i = 0; i < matrix.size(); ++i) matrix[i] = static_cast<float>(i);
  graph.Compute({});
  ASSERT_TRUE(graph.output("transform").present());
  EXPECT_EQ(graph.output("transform").array<float>(0)[7], 7.0f);
  EXPECT_NE(graph.output("transform").array<float>(0).data(), matrix.data());  // a copy, not an alias

  graph.Compute({});  // not fed again: absent again
  EXPECT_FALSE(graph.output("transform").present());
}

TEST(ValueInputTest, RequiredLeafMustBeFedEveryFrame) {
  Graph graph = MakeGraph(/*optional=*/false);
  EXPECT_THAT([&] { graph.Compute({}); },
              ThrowsMessage<Error>(HasSubstr("required input 'value' of leaf node 'world_T_anchor' was not provided")));
}

}  // namespace
}  // namespace tb::retarget
