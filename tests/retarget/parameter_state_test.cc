#include "retarget/graph/parameter_state.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "retarget/core/error.h"
#include "tests/retarget/parameter_test_util.h"

// Tests of ParameterSpec and ParameterState: the upstream scenarios of test_tunable_parameter.py and
// test_parameter_state.py that apply to C++, plus our deliberate deviations (see parameter_state.h).
//
// Upstream scenarios left out on purpose:
//   - "ParameterState requires at least one parameter": our state is filled by Add(); a node without parameters
//     simply has no ParameterState.
//   - string values ("true", "0.5") and numpy scalars: a ParameterValue cannot hold them. Strings are still covered
//     where they can occur, in loaded files.
//   - VectorParameter without a default (zeros): our factory takes the default explicitly.
//   - step sizes, get_default_value copies, serialize/deserialize: no such API; the JSON round trip covers
//     serialisation.
// Saving and loading parameter files: tests/pipeline/parameter_file_test.cc.

namespace tb::retarget {
namespace {

using ::testing::DoubleEq;
using ::testing::DoubleNear;
using ::testing::ElementsAre;
using ::testing::Eq;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::Optional;
using ::testing::Pair;
using ::testing::ThrowsMessage;
using ::testing::VariantWith;
using testing::AddStandardParameters;
using testing::Tunables;

constexpr double kTol = 1e-12;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// What Validate says about `value`, or "valid".
std::string Verdict(const ParameterSpec& spec, const ParameterValue& value) {
  return spec.Validate(value).value_or("valid");
}

// ---------------------------------------------------------------------------------------------------------------
// ParameterSpec (upstream test_tunable_parameter.py)

TEST(BoolSpecTest, DefaultsAndValidate) {
  const ParameterSpec off = ParameterSpec::Bool("flag", "A flag", false);
  EXPECT_EQ(off.name, "flag");
  EXPECT_EQ(off.description, "A flag");
  EXPECT_EQ(off.kind, ParameterKind::kBool);
  EXPECT_THAT(off.default_value, VariantWith<bool>(false));
  EXPECT_TRUE(off.saveable);
  EXPECT_THAT(ParameterSpec::Bool("flag", "", true).default_value, VariantWith<bool>(true));

  EXPECT_EQ(off.Validate(true), std::nullopt);
  EXPECT_EQ(off.Validate(false), std::nullopt);
  EXPECT_EQ(Verdict(off, std::int64_t{1}), "expected a bool, got 1");
  EXPECT_EQ(Verdict(off, 1.0), "expected a bool, got 1");
  EXPECT_EQ(Verdict(off, std::vector<double>{1.0}), "expected a bool, got [1]");
}

TEST(FloatSpecTest, DefaultBoundsAreInfinite) {
  const ParameterSpec spec = ParameterSpec::Float("x", "", 0.0);
  EXPECT_EQ(spec.kind, ParameterKind::kFloat);
  EXPECT_THAT(spec.default_value, VariantWith<double>(DoubleEq(0.0)));
  EXPECT_EQ(spec.min_float, -kInf);
  EXPECT_EQ(spec.max_float, kInf);
}

TEST(FloatSpecTest, KeepsBounds) {
  const ParameterSpec spec = ParameterSpec::Float("x", "", 0.5, 0.0, 1.0);
  EXPECT_THAT(spec.default_value, VariantWith<double>(DoubleEq(0.5)));
  EXPECT_EQ(spec.min_float, 0.0);
  EXPECT_EQ(spec.max_float, 1.0);
}

TEST(FloatSpecTest, RejectsMinNotLessThanMax) {
  EXPECT_THAT([] { ParameterSpec::Float("x", "", 0.5, 1.0, 0.0); },
              ThrowsMessage<tb::Error>(HasSubstr("ParameterSpec::Float(): parameter 'x': min must be less than max")));
  EXPECT_THAT([] { ParameterSpec::Float("x", "", 1.0, 1.0, 1.0); },
              ThrowsMessage<tb::Error>(HasSubstr("min must be less than max")));
  EXPECT_THAT([] { ParameterSpec::Float("x", "", 0.0, kNaN, 1.0); },
              ThrowsMessage<tb::Error>(HasSubstr("min must be less than max")));
}

TEST(FloatSpecTest, RejectsDefaultOutsideBounds) {
  EXPECT_THAT([] { ParameterSpec::Float("x", "", 1.5, 0.0, 1.0); },
              ThrowsMessage<tb::Error>(
                  HasSubstr("ParameterSpec::Float(): parameter 'x': invalid default: 1.5 is above the maximum 1")));
  EXPECT_THAT([] { ParameterSpec::Float("x", "", kNaN); },
              ThrowsMessage<tb::Error>(HasSubstr("invalid default: nan is not a finite number")));
}

TEST(FloatSpecTest, ValidateBoundsAreInclusive) {
  const ParameterSpec spec = ParameterSpec::Float("x", "", 0.5, 0.0, 1.0);
  EXPECT_EQ(spec.Validate(0.5), std::nullopt);
  EXPECT_EQ(spec.Validate(0.0), std::nullopt);
  EXPECT_EQ(spec.Validate(1.0), std::nullopt);
  EXPECT_EQ(Verdict(spec, -0.1), "-0.1 is below the minimum 0");
  EXPECT_EQ(Verdict(spec, 1.1), "1.1 is above the maximum 1");
  // Shortest round-trip formatting: a value just past the bound never prints as the bound itself.
  EXPECT_EQ(Verdict(spec, std::nextafter(1.0, 2.0)), "1.0000000000000002 is above the maximum 1");
}

TEST(FloatSpecTest, RejectsBool) {  // deviation: upstream accepts True as a float
  const ParameterSpec spec = ParameterSpec::Float("x", "", 0.5, 0.0, 1.0);
  EXPECT_EQ(Verdict(spec, true), "expected a number, got true");
  EXPECT_EQ(Verdict(spec, false), "expected a number, got false");
}

TEST(FloatSpecTest, AcceptsAnInteger) {
  const ParameterSpec spec = ParameterSpec::Float("x", "", 0.5, 0.0, 1.0);
  EXPECT_EQ(spec.Validate(std::int64_t{1}), std::nullopt);
  EXPECT_EQ(Verdict(spec, std::int64_t{2}), "2 is above the maximum 1");
}

TEST(FloatSpecTest, RejectsNaNAndInfinity) {
  const ParameterSpec bounded = ParameterSpec::Float("x", "", 0.5, 0.0, 1.0);
  const ParameterSpec unbounded = ParameterSpec::Float("y", "", 0.0);
  EXPECT_EQ(Verdict(bounded, kNaN), "nan is not a finite number");
  EXPECT_EQ(Verdict(unbounded, kNaN), "nan is not a finite number");
  EXPECT_EQ(Verdict(unbounded, kInf), "inf is not a finite number");
  EXPECT_EQ(Verdict(unbounded, -kInf), "-inf is not a finite number");
  EXPECT_EQ(Verdict(bounded, std::vector<double>{0.5}), "expected a number, got [0.5]");
}

TEST(IntSpecTest, Defaults) {
  const ParameterSpec spec = ParameterSpec::Int("n", "", 0);
  EXPECT_EQ(spec.kind, ParameterKind::kInt);
  EXPECT_THAT(spec.default_value, VariantWith<std::int64_t>(0));
  EXPECT_EQ(spec.min_int, -2147483648);
  EXPECT_EQ(spec.max_int, 2147483647);
}

TEST(IntSpecTest, KeepsBoundsAndValidatesInclusively) {
  const ParameterSpec spec = ParameterSpec::Int("n", "", 5, 1, 10);
  EXPECT_THAT(spec.default_value, VariantWith<std::int64_t>(5));
  EXPECT_EQ(spec.min_int, 1);
  EXPECT_EQ(spec.max_int, 10);
  EXPECT_EQ(spec.Validate(std::int64_t{5}), std::nullopt);
  EXPECT_EQ(spec.Validate(std::int64_t{1}), std::nullopt);
  EXPECT_EQ(spec.Validate(std::int64_t{10}), std::nullopt);
  EXPECT_EQ(Verdict(spec, std::int64_t{0}), "0 is below the minimum 1");
  EXPECT_EQ(Verdict(spec, std::int64_t{11}), "11 is above the maximum 10");
  EXPECT_EQ(Verdict(spec, 5.5), "expected an integer, got 5.5");  // deviation: a fraction is never an integer
}

TEST(IntSpecTest, RejectsBool) {  // deviation: upstream accepts True as an int
  const ParameterSpec spec = ParameterSpec::Int("n", "", 1, 0, 10);
  EXPECT_EQ(Verdict(spec, true), "expected an integer, got true");
}

TEST(IntSpecTest, AcceptsAnIntegralDouble) {
  const ParameterSpec spec = ParameterSpec::Int("n", "", 5, 1, 10);
  EXPECT_EQ(spec.Validate(5.0), std::nullopt);
  EXPECT_EQ(Verdict(spec, 11.0), "11 is above the maximum 10");
  EXPECT_EQ(Verdict(spec, kNaN), "expected an integer, got nan");
  EXPECT_EQ(Verdict(spec, 1e300), "expected an integer, got 1e+300");  // beyond int64: no overflow
}

TEST(IntSpecTest, RejectsMinNotLessThanMaxAndDefaultOutsideBounds) {
  EXPECT_THAT([] { ParameterSpec::Int("n", "", 5, 10, 1); },
              ThrowsMessage<tb::Error>(HasSubstr("ParameterSpec::Int(): parameter 'n': min must be less than max")));
  EXPECT_THAT([] { ParameterSpec::Int("n", "", 0, 1, 10); },
              ThrowsMessage<tb::Error>(HasSubstr("invalid default: 0 is below the minimum 1")));
}

TEST(VectorSpecTest, KeepsElementsDefaultAndBroadcastBounds) {
  const ParameterSpec spec = ParameterSpec::Vector("p", "", {"x", "y", "z"}, {1.0, 2.0, 3.0}, -5.0, 5.0);
  EXPECT_EQ(spec.kind, ParameterKind::kVector);
  EXPECT_THAT(spec.element_names, ElementsAre("x", "y", "z"));
  EXPECT_THAT(spec.default_value, VariantWith<std::vector<double>>(ElementsAre(1.0, 2.0, 3.0)));
  EXPECT_THAT(spec.min_elements, ElementsAre(-5.0, -5.0, -5.0));
  EXPECT_THAT(spec.max_elements, ElementsAre(5.0, 5.0, 5.0));
}

TEST(VectorSpecTest, RejectsDefaultOfWrongLength) {
  EXPECT_THAT([] { ParameterSpec::Vector("p", "", {"x", "y", "z"}, {1.0, 2.0}); },
              ThrowsMessage<tb::Error>(HasSubstr("ParameterSpec::Vector(): parameter 'p': the default has 2 elements, "
                                                 "which doesn't match the 3 element names [x, y, z]")));
}

TEST(VectorSpecTest, RejectsEmptyElementNames) {
  EXPECT_THAT([] { ParameterSpec::Vector("p", "", {}, {}); },
              ThrowsMessage<tb::Error>(HasSubstr("needs at least one element name")));
}

TEST(VectorSpecTest, RejectsMinNotLessThanMaxAndDefaultOutsideBounds) {
  EXPECT_THAT([] { ParameterSpec::Vector("p", "", {"x"}, {0.5}, 1.0, 0.0); },
              ThrowsMessage<tb::Error>(HasSubstr("element 'x': min must be less than max")));
  EXPECT_THAT([] { ParameterSpec::Vector("p", "", {"x", "y"}, {0.5, 2.0}, 0.0, 1.0); },
              ThrowsMessage<tb::Error>(HasSubstr("invalid default: element 'y': 2 is above the maximum 1")));
}

TEST(VectorSpecTest, ValidatesLengthAndElementWiseBounds) {
  const ParameterSpec spec = ParameterSpec::Vector("p", "", {"x", "y", "z"}, {0.5, 0.5, 0.5}, 0.0, 1.0);
  EXPECT_EQ(spec.Validate(std::vector<double>{0.5, 0.5, 0.5}), std::nullopt);
  EXPECT_EQ(spec.Validate(std::vector<double>{0.0, 0.0, 0.0}), std::nullopt);
  EXPECT_EQ(spec.Validate(std::vector<double>{1.0, 1.0, 1.0}), std::nullopt);
  EXPECT_EQ(Verdict(spec, std::vector<double>{-0.1, 0.5, 0.5}), "element 'x': -0.1 is below the minimum 0");
  EXPECT_EQ(Verdict(spec, std::vector<double>{0.5, 1.1, 0.5}), "element 'y': 1.1 is above the maximum 1");
  EXPECT_EQ(Verdict(spec, std::vector<double>{0.5, 0.5, kNaN}), "element 'z': nan is not a finite number");
  EXPECT_EQ(Verdict(spec, std::vector<double>{0.5, 0.5}), "expected 3 numbers [x, y, z], got [0.5, 0.5]");
  EXPECT_EQ(Verdict(spec, 0.5), "expected 3 numbers [x, y, z], got 0.5");
}

TEST(VectorSpecTest, HandWrittenSpecWithPerElementBounds) {
  ParameterSpec spec;
  spec.name = "gains";
  spec.kind = ParameterKind::kVector;
  spec.element_names = {"kp", "kd"};
  spec.default_value = std::vector<double>{1.0, 0.0};
  spec.min_elements = {0.0, -1.0};
  spec.max_elements = {10.0, 1.0};
  EXPECT_EQ(spec.Validate(std::vector<double>{10.0, -1.0}), std::nullopt);
  EXPECT_EQ(Verdict(spec, std::vector<double>{-0.5, 0.0}), "element 'kp': -0.5 is below the minimum 0");
  EXPECT_EQ(Verdict(spec, std::vector<double>{1.0, 1.5}), "element 'kd': 1.5 is above the maximum 1");

  ParameterState state("node");
  state.Add(spec, nullptr);  // Add checks hand-written specs the way the factories do
  EXPECT_THAT(state.Get("gains"), VariantWith<std::vector<double>>(ElementsAre(1.0, 0.0)));
}

// ---------------------------------------------------------------------------------------------------------------
// ParameterState registration (upstream test_parameter_state.py)

TEST(ParameterStateTest, NewStateHasNoParameters) {
  ParameterState state("node");
  EXPECT_EQ(state.name(), "node");
  EXPECT_TRUE(state.specs().empty());
  EXPECT_TRUE(state.GetAll().empty());
  state.Sync();  // nothing to do, and nothing to trip over
}

TEST(ParameterStateTest, RegistersSpecsInOrder) {
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  ASSERT_EQ(state.specs().size(), 4u);
  EXPECT_EQ(state.specs()[0].name, "enabled");
  EXPECT_EQ(state.specs()[1].name, "alpha");
  EXPECT_EQ(state.specs()[2].name, "count");
  EXPECT_EQ(state.specs()[3].name, "position");

  const ParameterSpec& alpha = state.spec("alpha");
  EXPECT_EQ(&alpha, &state.specs()[1]);
  EXPECT_EQ(alpha.description, "Blend factor");
  EXPECT_EQ(alpha.kind, ParameterKind::kFloat);
  EXPECT_EQ(alpha.min_float, 0.0);
  EXPECT_EQ(alpha.max_float, 1.0);
  EXPECT_THAT(alpha.default_value, VariantWith<double>(DoubleEq(0.5)));
  EXPECT_THAT(state.spec("position").element_names, ElementsAre("x", "y", "z"));
}

TEST(ParameterStateTest, SpecOfUnknownNameListsTheParameters) {
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  EXPECT_THAT([&] { state.spec("beta"); },
              ThrowsMessage<tb::Error>(HasSubstr("ParameterState::spec(): node 'node': unknown parameter 'beta'; "
                                                 "the parameters are [enabled, alpha, count, position]")));
}

TEST(ParameterStateTest, AddCallsSyncWithTheDefaultAtOnce) {
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  // The owner's members are initialised before Add returns, without any Sync.
  EXPECT_FALSE(tunables.enabled);
  EXPECT_EQ(tunables.alpha, 0.5);
  EXPECT_EQ(tunables.count, 10);
  EXPECT_THAT(tunables.position, ElementsAre(1.0, 2.0, 3.0));
  EXPECT_EQ(tunables.enabled_syncs, 1);
  EXPECT_EQ(tunables.alpha_syncs, 1);
  EXPECT_EQ(tunables.count_syncs, 1);
  EXPECT_EQ(tunables.position_syncs, 1);
}

TEST(ParameterStateTest, AddAcceptsAnEmptySyncFunction) {
  ParameterState state("node");
  state.Add(ParameterSpec::Float("gain", "", 2.0), nullptr);
  state.Set("gain", 3.0);
  state.Sync();
  EXPECT_THAT(state.Get("gain"), VariantWith<double>(DoubleEq(3.0)));
}

TEST(ParameterStateTest, AddRejectsDuplicateNameAndChangesNothing) {
  ParameterState state("node");
  state.Add(ParameterSpec::Float("gain", "", 2.0), nullptr);
  int calls = 0;
  EXPECT_THAT([&] { state.Add(ParameterSpec::Int("gain", "", 1), [&calls](const ParameterValue&) { ++calls; }); },
              ThrowsMessage<tb::Error>(
                  HasSubstr("ParameterState::Add(): node 'node': parameter 'gain' is registered twice")));
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(state.specs().size(), 1u);
  EXPECT_EQ(state.GetAll().size(), 1u);
}

TEST(ParameterStateTest, AddChecksHandWrittenSpecs) {
  ParameterState state("node");
  ParameterSpec wrong_kind;
  wrong_kind.name = "flag";
  wrong_kind.kind = ParameterKind::kBool;  // but default_value is still the struct's 0.0
  EXPECT_THAT([&] { state.Add(wrong_kind, nullptr); },
              ThrowsMessage<tb::Error>(HasSubstr(
                  "ParameterState::Add(): node 'node': parameter 'flag': invalid default: expected a bool, got 0")));

  ParameterSpec bad_bounds;
  bad_bounds.name = "p";
  bad_bounds.kind = ParameterKind::kVector;
  bad_bounds.element_names = {"x", "y"};
  bad_bounds.default_value = std::vector<double>{0.0, 0.0};
  bad_bounds.min_elements = {0.0};
  EXPECT_THAT([&] { state.Add(bad_bounds, nullptr); },
              ThrowsMessage<tb::Error>(HasSubstr("min_elements has 1 entries, which doesn't match the 2 element")));

  ParameterSpec nameless = ParameterSpec::Float("x", "", 0.0);
  nameless.name.clear();
  EXPECT_THAT([&] { state.Add(nameless, nullptr); }, ThrowsMessage<tb::Error>(HasSubstr("needs a name")));
  EXPECT_TRUE(state.specs().empty());
}

TEST(ParameterStateTest, AddStoresAnIntegerDefaultOfAFloatAsDouble) {
  ParameterSpec spec;
  spec.name = "gain";
  spec.kind = ParameterKind::kFloat;
  spec.default_value = std::int64_t{2};
  ParameterState state("node");
  ParameterValue seen;
  state.Add(spec, [&seen](const ParameterValue& value) { seen = value; });
  EXPECT_THAT(seen, VariantWith<double>(DoubleEq(2.0)));
  EXPECT_THAT(state.spec("gain").default_value, VariantWith<double>(DoubleEq(2.0)));
  EXPECT_THAT(state.Get("gain"), VariantWith<double>(DoubleEq(2.0)));
}

// ---------------------------------------------------------------------------------------------------------------
// Set / Get / Reset

TEST(ParameterStateTest, SetThenGet) {
  ParameterState state("node");
  state.Add(ParameterSpec::Float("value", "", 3.14), nullptr);
  EXPECT_THAT(state.Get("value"), VariantWith<double>(DoubleNear(3.14, kTol)));
  state.Set("value", 5.0);
  EXPECT_THAT(state.Get("value"), VariantWith<double>(DoubleNear(5.0, kTol)));
  EXPECT_THAT(state.GetAll(), ElementsAre(Pair("value", VariantWith<double>(DoubleNear(5.0, kTol)))));
}

TEST(ParameterStateTest, SetUnknownNameListsTheParameters) {
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  EXPECT_THAT([&] { state.Set("beta", 0.5); },
              ThrowsMessage<tb::Error>(HasSubstr("ParameterState::Set(): node 'node': unknown parameter 'beta'; "
                                                 "the parameters are [enabled, alpha, count, position]")));
  for (const auto& [name, value] : state.GetAll()) EXPECT_NE(name, "beta");
}

TEST(ParameterStateTest, SetInvalidValueNamesTheParameterAndChangesNothing) {
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  EXPECT_THAT([&] { state.Set("alpha", 1.5); },
              ThrowsMessage<tb::Error>(HasSubstr("ParameterState::Set(): node 'node': invalid value for parameter "
                                                 "'alpha': 1.5 is above the maximum 1")));
  EXPECT_THAT([&] { state.Set("alpha", true); },
              ThrowsMessage<tb::Error>(HasSubstr("parameter 'alpha': expected a number, got true")));
  EXPECT_THAT([&] { state.Set("count", 5.5); },
              ThrowsMessage<tb::Error>(HasSubstr("parameter 'count': expected an integer, got 5.5")));
  EXPECT_THAT([&] { state.Set("count", true); },
              ThrowsMessage<tb::Error>(HasSubstr("parameter 'count': expected an integer, got true")));
  EXPECT_THAT([&] { state.Set("enabled", 1); },
              ThrowsMessage<tb::Error>(HasSubstr("parameter 'enabled': expected a bool, got 1")));
  EXPECT_THAT([&] { state.Set("position", std::vector<double>{1.0, 2.0}); },
              ThrowsMessage<tb::Error>(HasSubstr("parameter 'position': expected 3 numbers [x, y, z], got [1, 2]")));
  EXPECT_THAT(state.Get("alpha"), VariantWith<double>(DoubleEq(0.5)));
  EXPECT_THAT(state.Get("count"), VariantWith<std::int64_t>(10));
  state.Sync();
  EXPECT_EQ(tunables.alpha_syncs, 1);
  EXPECT_EQ(tunables.count_syncs, 1);
}

TEST(ParameterStateTest, GetUnknownNameThrows) {
  ParameterState state("node");
  state.Add(ParameterSpec::Int("count", "", 1), nullptr);
  EXPECT_THAT([&] { state.Get("beta"); },
              ThrowsMessage<tb::Error>(HasSubstr(
                  "ParameterState::Get(): node 'node': unknown parameter 'beta'; the parameters are [count]")));
}

TEST(ParameterStateTest, SetConvertsToTheParameterKind) {
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  state.Set("alpha", 1);      // an int for a float parameter
  state.Set("count", 42.0);   // an integral double for an int parameter
  EXPECT_THAT(state.Get("alpha"), VariantWith<double>(DoubleEq(1.0)));
  EXPECT_THAT(state.Get("count"), VariantWith<std::int64_t>(42));
  state.Sync();  // the sync functions' std::get would throw on the wrong alternative
  EXPECT_EQ(tunables.alpha, 1.0);
  EXPECT_EQ(tunables.count, 42);
}

TEST(ParameterStateTest, RequestedValuesTakeEffectOnlyAtSync) {
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  state.Set("alpha", 0.9);
  state.Set("position", std::vector<double>{4.0, 5.0, 6.0});
  // Get reports the request at once; the owner's members wait for the frame boundary.
  EXPECT_THAT(state.Get("alpha"), VariantWith<double>(DoubleEq(0.9)));
  EXPECT_EQ(tunables.alpha, 0.5);
  EXPECT_THAT(tunables.position, ElementsAre(1.0, 2.0, 3.0));
  state.Sync();
  EXPECT_EQ(tunables.alpha, 0.9);
  EXPECT_THAT(tunables.position, ElementsAre(4.0, 5.0, 6.0));
}

TEST(ParameterStateTest, SyncCallsSyncFunctionsOnlyForChangedParameters) {  // deviation: upstream syncs every frame
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  state.Sync();
  state.Sync();
  EXPECT_EQ(tunables.alpha_syncs, 1);  // registration only
  EXPECT_EQ(tunables.count_syncs, 1);

  state.Set("alpha", 0.9);
  state.Sync();
  EXPECT_EQ(tunables.alpha_syncs, 2);
  EXPECT_EQ(tunables.count_syncs, 1);
  EXPECT_EQ(tunables.enabled_syncs, 1);
  EXPECT_EQ(tunables.position_syncs, 1);
  state.Sync();
  EXPECT_EQ(tunables.alpha_syncs, 2);

  state.Set("alpha", 0.9);  // the value it already has
  state.Sync();
  EXPECT_EQ(tunables.alpha_syncs, 2);

  state.Set("alpha", 0.7);  // changed and changed back before the next frame
  state.Set("alpha", 0.9);
  state.Sync();
  EXPECT_EQ(tunables.alpha_syncs, 2);

  state.Set("alpha", 0.1);  // several changes within one frame: one call with the last value
  state.Set("alpha", 0.2);
  state.Sync();
  EXPECT_EQ(tunables.alpha_syncs, 3);
  EXPECT_EQ(tunables.alpha, 0.2);
}

TEST(ParameterStateTest, SyncFunctionMayCallGetAndSet) {
  ParameterState state("node");
  double seen = 0.0;
  state.Add(ParameterSpec::Float("a", "", 1.0), nullptr);
  state.Add(ParameterSpec::Float("b", "", 1.0), [&](const ParameterValue& value) {
    seen = std::get<double>(state.Get("a")) + std::get<double>(value);
    if (std::get<double>(value) > 5.0) state.Set("a", 0.0);  // takes effect at the next Sync
  });
  state.Set("b", 10.0);
  state.Sync();  // would deadlock if sync functions ran under the lock
  EXPECT_EQ(seen, 11.0);
  EXPECT_THAT(state.Get("a"), VariantWith<double>(DoubleEq(0.0)));
}

TEST(ParameterStateTest, SyncReusesVectorStorage) {
  // Sync must not allocate: copying a vector into one of the same length keeps the destination's buffer.
  ParameterState state("node");
  std::vector<const double*> buffers;
  state.Add(ParameterSpec::Vector("p", "", {"x", "y", "z"}, {0.0, 0.0, 0.0}),
            [&buffers](const ParameterValue& value) {
              buffers.push_back(std::get<std::vector<double>>(value).data());
            });
  for (int frame = 1; frame <= 3; ++frame) {
    const double v = frame;
    state.Set("p", std::vector<double>{v, v, v});
    state.Sync();
  }
  ASSERT_EQ(buffers.size(), 4u);  // registration + three changes
  EXPECT_EQ(buffers[1], buffers[2]);
  EXPECT_EQ(buffers[2], buffers[3]);
}

TEST(ParameterStateTest, ResetToDefaults) {
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  state.Set("alpha", 0.9);
  state.Set("count", 50);
  state.Sync();
  EXPECT_EQ(tunables.alpha, 0.9);
  EXPECT_EQ(tunables.count, 50);

  state.ResetToDefaults();
  EXPECT_THAT(state.Get("alpha"), VariantWith<double>(DoubleEq(0.5)));
  EXPECT_THAT(state.Get("count"), VariantWith<std::int64_t>(10));
  EXPECT_EQ(tunables.alpha, 0.9);  // the members update at the next Sync
  state.Sync();
  EXPECT_EQ(tunables.alpha, 0.5);
  EXPECT_EQ(tunables.count, 10);
  EXPECT_EQ(tunables.enabled_syncs, 1);  // untouched parameters are not re-synced
}

TEST(ParameterStateTest, MixedTypes) {
  ParameterState state("node");
  state.Add(ParameterSpec::Bool("flag", "", true), nullptr);
  state.Add(ParameterSpec::Float("scale", "", 1.0), nullptr);
  state.Add(ParameterSpec::Int("level", "", 5), nullptr);
  state.Add(ParameterSpec::Vector("color", "", {"r", "g", "b"}, {1.0, 0.0, 0.0}), nullptr);
  EXPECT_THAT(state.GetAll(),
              ElementsAre(Pair("flag", VariantWith<bool>(true)), Pair("scale", VariantWith<double>(DoubleEq(1.0))),
                          Pair("level", VariantWith<std::int64_t>(5)),
                          Pair("color", VariantWith<std::vector<double>>(ElementsAre(1.0, 0.0, 0.0)))));
}

TEST(ParameterStateTest, GetSeveralNames) {
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  EXPECT_THAT(state.Get("enabled"), VariantWith<bool>(false));
  EXPECT_THAT(state.Get("count"), VariantWith<std::int64_t>(10));
}

TEST(ParameterStateTest, BatchSetAndPartialSet) {
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  state.Set({{"enabled", true}, {"alpha", 0.8}, {"count", 25}});
  EXPECT_THAT(state.Get("enabled"), VariantWith<bool>(true));
  EXPECT_THAT(state.Get("alpha"), VariantWith<double>(DoubleEq(0.8)));
  EXPECT_THAT(state.Get("count"), VariantWith<std::int64_t>(25));

  state.Set({{"alpha", 0.9}});
  EXPECT_THAT(state.Get("enabled"), VariantWith<bool>(true));
  EXPECT_THAT(state.Get("alpha"), VariantWith<double>(DoubleEq(0.9)));
  EXPECT_THAT(state.Get("count"), VariantWith<std::int64_t>(25));
}

TEST(ParameterStateTest, BatchSetIsAllOrNothing) {  // deviation: upstream keeps the keys before the failing one
  ParameterState state("node");
  Tunables tunables;
  AddStandardParameters(state, tunables);
  EXPECT_THAT([&] { state.Set({{"alpha", 0.7}, {"count", 5.5}, {"enabled", true}}); },
              ThrowsMessage<tb::Error>(HasSubstr(
                  "ParameterState::Set(): node 'node': invalid value for parameter 'count': expected an integer, "
                  "got 5.5")));
  EXPECT_THAT([&] { state.Set({{"alpha", 0.7}, {"beta", 1.0}}); },
              ThrowsMessage<tb::Error>(HasSubstr("unknown parameter 'beta'")));
  EXPECT_THAT(state.Get("alpha"), VariantWith<double>(DoubleEq(0.5)));
  EXPECT_THAT(state.Get("enabled"), VariantWith<bool>(false));
  state.Sync();
  EXPECT_EQ(tunables.alpha_syncs, 1);
  EXPECT_EQ(tunables.enabled_syncs, 1);
}

// ---------------------------------------------------------------------------------------------------------------
// Threading: Set from any thread, values change on the compute thread only at Sync().

TEST(ParameterStateThreadTest, ValuesSeenByTheComputeThreadChangeOnlyAtSync) {
  ParameterState state("node");
  // Written by the sync functions, i.e. on this (the compute) thread only.
  double a = 0.0;
  double b = 0.0;
  state.Add(ParameterSpec::Float("a", "", 0.0), [&a](const ParameterValue& value) { a = std::get<double>(value); });
  state.Add(ParameterSpec::Float("b", "", 0.0), [&b](const ParameterValue& value) { b = std::get<double>(value); });

  constexpr int kWrites = 2000;
  // The writer waits for a new frame after every kBurst writes: the two threads overlap for the whole run, however
  // the scheduler places them, so the checks below are made on frames that raced with writes (not vacuously).
  constexpr int kBurst = 50;
  std::atomic<bool> writer_done{false};
  std::atomic<bool> first_frame_started{false};
  std::atomic<int> frames_started{0};
  std::thread writer([&] {
    while (!first_frame_started.load()) std::this_thread::yield();
    for (int i = 1; i <= kWrites; ++i) {
      const double v = i;
      state.Set({{"a", v}, {"b", -v}});  // one batch: a frame sees both halves of it or neither
      if (i % kBurst == 0) {
        const int seen = frames_started.load();
        while (frames_started.load() == seen) std::this_thread::yield();
      }
    }
    writer_done.store(true);
  });

  int frames = 0;
  int frames_with_new_values = 0;
  int changed_within_frame = 0;
  int inconsistent_frames = 0;
  int went_backwards = 0;
  double previous_a = 0.0;
  do {
    state.Sync();  // frame start
    ++frames;
    frames_started.fetch_add(1);
    first_frame_started.store(true);
    if (a != previous_a) ++frames_with_new_values;
    const double a_at_start = a;
    const double b_at_start = b;
    // "Work" during which the writer keeps setting values.
    for (int spin = 0; spin < 100; ++spin) std::this_thread::yield();
    if (a != a_at_start || b != b_at_start) ++changed_within_frame;
    if (a != -b) ++inconsistent_frames;
    if (a < previous_a) ++went_backwards;
    previous_a = a;
  } while (!writer_done.load());
  writer.join();
  // At least one frame per burst, and the frames saw the values move: the checks ran on racing frames.
  EXPECT_GE(frames, kWrites / kBurst);
  EXPECT_GE(frames_with_new_values, kWrites / kBurst - 1);
  EXPECT_EQ(changed_within_frame, 0);
  EXPECT_EQ(inconsistent_frames, 0);
  EXPECT_EQ(went_backwards, 0);

  // After the writer has finished, the next frame sees its last values.
  state.Sync();
  EXPECT_EQ(a, kWrites);
  EXPECT_EQ(b, -kWrites);
}

// Port of upstream's "5 threads x 100 get+set increments -> 500". Get-then-Set is not atomic, so upstream's version
// only passes by GIL timing. Here each thread increments its own parameter (no lost updates possible), and a shared
// total is incremented under a mutex outside ParameterState, which is how a caller makes a read-modify-write atomic.
TEST(ParameterStateThreadTest, ConcurrentIncrements) {
  constexpr int kThreads = 5;
  constexpr int kIncrements = 100;
  ParameterState state("node");
  std::array<std::int64_t, kThreads> seen{};
  std::int64_t total_seen = 0;
  for (int t = 0; t < kThreads; ++t) {
    state.Add(ParameterSpec::Int("count" + std::to_string(t), "", 0, 0, 1000),
              [&seen, t](const ParameterValue& value) { seen[t] = std::get<std::int64_t>(value); });
  }
  state.Add(ParameterSpec::Int("total", "", 0, 0, 1000),
            [&total_seen](const ParameterValue& value) { total_seen = std::get<std::int64_t>(value); });

  std::mutex total_mutex;
  std::atomic<int> finished{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      const std::string name = "count" + std::to_string(t);
      for (int i = 0; i < kIncrements; ++i) {
        state.Set(name, std::get<std::int64_t>(state.Get(name)) + 1);
        std::lock_guard<std::mutex> lock(total_mutex);
        state.Set("total", std::get<std::int64_t>(state.Get("total")) + 1);
      }
      finished.fetch_add(1);
    });
  }
  while (finished.load() < kThreads) state.Sync();  // the compute thread keeps running frames meanwhile
  for (std::thread& thread : threads) thread.join();
  state.Sync();

  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(seen[t], kIncrements) << "count" << t;
  EXPECT_EQ(total_seen, kThreads * kIncrements);
  EXPECT_THAT(state.Get("total"), VariantWith<std::int64_t>(kThreads * kIncrements));
}

}  // namespace
}  // namespace tb::retarget
