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
//   - "a nonexistent config file does not raise" and "load without a file returns False": our LoadFromFile throws
//     naming the file instead (tested below).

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

constexpr double kTol = 1e-12;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// What Validate says about `value`, or "valid".
std::string Verdict(const ParameterSpec& spec, const ParameterValue& value) {
  return spec.Validate(value).value_or("valid");
}

// The owner's members, written only by sync functions, i.e. only on the thread that calls Sync (and in Add).
struct Tunables {
  bool enabled = false;
  double alpha = -1.0;
  std::int64_t count = -1;
  std::vector<double> position;
  int enabled_syncs = 0;
  int alpha_syncs = 0;
  int count_syncs = 0;
  int position_syncs = 0;
};

// The four parameters the upstream save/load tests use, bound to `tunables`.
void AddStandardParameters(ParameterState& state, Tunables& tunables) {
  state.Add(ParameterSpec::Bool("enabled", "Enable the thing", false), [&tunables](const ParameterValue& value) {
    tunables.enabled = std::get<bool>(value);
    ++tunables.enabled_syncs;
  });
  state.Add(ParameterSpec::Float("alpha", "Blend factor", 0.5, 0.0, 1.0), [&tunables](const ParameterValue& value) {
    tunables.alpha = std::get<double>(value);
    ++tunables.alpha_syncs;
  });
  state.Add(ParameterSpec::Int("count", "How many", 10, 0, 100), [&tunables](const ParameterValue& value) {
    tunables.count = std::get<std::int64_t>(value);
    ++tunables.count_syncs;
  });
  state.Add(ParameterSpec::Vector("position", "Offset", {"x", "y", "z"}, {1.0, 2.0, 3.0}, -10.0, 10.0),
            [&tunables](const ParameterValue& value) {
              tunables.position = std::get<std::vector<double>>(value);
              ++tunables.position_syncs;
            });
}

// A fresh directory under the system temporary directory, removed with everything in it at the end of the test.
class TempDir {
 public:
  TempDir() {
    const std::string test_name = testing::UnitTest::GetInstance()->current_test_info()->name();
    const auto stamp = std::chrono::system_clock::now().time_since_epoch().count();
    for (int attempt = 0;; ++attempt) {
      path_ = std::filesystem::temp_directory_path() /
              ("teleopbench_parameter_state_test_" + test_name + "_" + std::to_string(stamp) + "_" +
               std::to_string(attempt));
      // create_directory is false when the directory already exists, so a collision just tries the next name.
      if (std::filesystem::create_directory(path_)) break;
    }
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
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
// Save / load

class ParameterStateFileTest : public testing::Test {
 protected:
  ParameterStateFileTest() { AddStandardParameters(state_, tunables_); }

  TempDir dir_;
  ParameterState state_{"node"};
  Tunables tunables_;
};

TEST_F(ParameterStateFileTest, SaveAndLoadRoundTrip) {
  const std::filesystem::path file = dir_.path() / "params.json";
  state_.Set({{"enabled", true}, {"alpha", 0.8}, {"count", 25}, {"position", std::vector<double>{4.0, 5.0, 6.0}}});
  state_.SaveToFile(file);
  EXPECT_TRUE(std::filesystem::is_regular_file(file));

  ParameterState loaded("node");
  Tunables loaded_tunables;
  AddStandardParameters(loaded, loaded_tunables);
  loaded.LoadFromFile(file);
  EXPECT_THAT(loaded.Get("enabled"), VariantWith<bool>(true));  // a bool stays a bool
  EXPECT_THAT(loaded.Get("alpha"), VariantWith<double>(DoubleNear(0.8, kTol)));
  EXPECT_THAT(loaded.Get("count"), VariantWith<std::int64_t>(25));
  EXPECT_THAT(loaded.Get("position"), VariantWith<std::vector<double>>(ElementsAre(
                                          DoubleNear(4.0, kTol), DoubleNear(5.0, kTol), DoubleNear(6.0, kTol))));
  loaded.Sync();
  EXPECT_TRUE(loaded_tunables.enabled);
  EXPECT_EQ(loaded_tunables.count, 25);
}

TEST_F(ParameterStateFileTest, RoundTripIsExact) {
  ParameterState state("node");
  state.Add(ParameterSpec::Float("third", "", 0.0), nullptr);
  state.Add(ParameterSpec::Float("tiny", "", 0.0), nullptr);
  state.Add(ParameterSpec::Int("big", "", 0, std::numeric_limits<std::int64_t>::min(),
                               std::numeric_limits<std::int64_t>::max()),
            nullptr);
  state.Add(ParameterSpec::Vector("v", "", {"a", "b"}, {0.0, 0.0}), nullptr);
  state.Set({{"third", 1.0 / 3.0},
             {"tiny", 1e-300},
             {"big", std::numeric_limits<std::int64_t>::max()},
             {"v", std::vector<double>{0.1, -2.5e10}}});
  const std::filesystem::path file = dir_.path() / "exact.json";
  state.SaveToFile(file);
  state.ResetToDefaults();
  state.LoadFromFile(file);
  // Exact equality on purpose: the JSON text must carry every bit of a double.
  EXPECT_THAT(state.Get("third"), VariantWith<double>(Eq(1.0 / 3.0)));
  EXPECT_THAT(state.Get("tiny"), VariantWith<double>(Eq(1e-300)));
  EXPECT_THAT(state.Get("big"), VariantWith<std::int64_t>(std::numeric_limits<std::int64_t>::max()));
  EXPECT_THAT(state.Get("v"), VariantWith<std::vector<double>>(ElementsAre(0.1, -2.5e10)));
}

TEST_F(ParameterStateFileTest, SaveWritesIndentedJsonOfSaveableParametersOnly) {
  ParameterSpec secret = ParameterSpec::Float("secret", "", 7.0);
  secret.saveable = false;
  state_.Add(secret, nullptr);
  const std::filesystem::path file = dir_.path() / "params.json";
  state_.SaveToFile(file);
  const std::string text = ReadText(file);
  EXPECT_EQ(text.substr(0, 2), "{\n");
  EXPECT_THAT(text, HasSubstr("\n  \"enabled\": false,\n"));
  EXPECT_THAT(text, HasSubstr("\n  \"alpha\": 0.5,\n"));
  EXPECT_THAT(text, HasSubstr("\n  \"count\": 10,\n"));
  EXPECT_THAT(text, HasSubstr("\n  \"position\": [\n    1.0,\n    2.0,\n    3.0\n  ]\n"));
  EXPECT_THAT(text, Not(HasSubstr("secret")));
  EXPECT_EQ(text.back(), '\n');
  // Registration order, not alphabetical.
  EXPECT_LT(text.find("enabled"), text.find("alpha"));
  EXPECT_LT(text.find("count"), text.find("position"));
}

TEST_F(ParameterStateFileTest, SaveCreatesParentDirectories) {
  const std::filesystem::path file = dir_.path() / "a" / "b" / "params.json";
  state_.SaveToFile(file);
  EXPECT_TRUE(std::filesystem::is_regular_file(file));
}

TEST_F(ParameterStateFileTest, SaveReplacesTheFileAndLeavesNoTemporaryFiles) {
  const std::filesystem::path file = dir_.path() / "params.json";
  state_.SaveToFile(file);
  state_.Set("count", 77);
  state_.SaveToFile(file);
  EXPECT_THAT(ReadText(file), HasSubstr("\"count\": 77"));
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
    names.push_back(entry.path().filename().string());
  }
  EXPECT_THAT(names, ElementsAre("params.json"));
}

TEST_F(ParameterStateFileTest, SaveFailureNamesTheFile) {
  const std::filesystem::path blocker = dir_.path() / "not_a_dir";
  WriteText(blocker, "x");
  const std::filesystem::path file = blocker / "params.json";
  EXPECT_THAT([&] { state_.SaveToFile(file); },
              ThrowsMessage<tb::Error>(HasSubstr("ParameterState::SaveToFile(): " + file.string() + ": ")));
}

TEST_F(ParameterStateFileTest, LoadRestoresSavedValues) {
  const std::filesystem::path file = dir_.path() / "params.json";
  state_.Set("alpha", 0.8);
  state_.SaveToFile(file);
  state_.Set("alpha", 0.9);
  state_.LoadFromFile(file);
  EXPECT_THAT(state_.Get("alpha"), VariantWith<double>(DoubleNear(0.8, kTol)));
  EXPECT_EQ(tunables_.alpha, 0.5);  // loaded values are requests too: they take effect at Sync
  state_.Sync();
  EXPECT_NEAR(tunables_.alpha, 0.8, kTol);
}

TEST_F(ParameterStateFileTest, LoadMissingFileNamesIt) {  // upstream returns False / never raises
  const std::filesystem::path file = dir_.path() / "missing.json";
  EXPECT_THAT([&] { state_.LoadFromFile(file); },
              ThrowsMessage<tb::Error>(
                  HasSubstr("ParameterState::LoadFromFile(): " + file.string() + ": no such file")));
  EXPECT_THAT([&] { state_.LoadFromFile(dir_.path()); },
              ThrowsMessage<tb::Error>(HasSubstr("is a directory")));
}

TEST_F(ParameterStateFileTest, LoadMalformedFileNamesIt) {
  const std::filesystem::path file = dir_.path() / "bad.json";
  WriteText(file, "{\"alpha\": 0.7,");
  EXPECT_THAT([&] { state_.LoadFromFile(file); },
              ThrowsMessage<tb::Error>(
                  HasSubstr("ParameterState::LoadFromFile(): " + file.string() + ": not valid JSON")));
  WriteText(file, "[0.7]");
  EXPECT_THAT([&] { state_.LoadFromFile(file); },
              ThrowsMessage<tb::Error>(HasSubstr(file.string() + ": expected a JSON object {name: value}, got array")));
  EXPECT_THAT(state_.Get("alpha"), VariantWith<double>(DoubleEq(0.5)));
}

TEST_F(ParameterStateFileTest, LoadUnknownNameIsAnErrorAndChangesNothing) {
  const std::filesystem::path file = dir_.path() / "params.json";
  WriteText(file, R"({"alpha": 0.7, "beta": 1.0})");
  EXPECT_THAT([&] { state_.LoadFromFile(file); },
              ThrowsMessage<tb::Error>(HasSubstr(
                  "ParameterState::LoadFromFile(): " + file.string() +
                  ": unknown parameter 'beta' for node 'node'; the parameters are [enabled, alpha, count, position]")));
  EXPECT_THAT(state_.Get("alpha"), VariantWith<double>(DoubleEq(0.5)));
}

TEST_F(ParameterStateFileTest, LoadValidatesEveryValueAllOrNothing) {  // deviation: upstream loads unvalidated
  const std::filesystem::path file = dir_.path() / "params.json";
  struct Case {
    std::string json;
    std::string message;
  };
  const std::vector<Case> cases = {
      {R"({"alpha": 0.7, "count": 5.5})", ": parameter 'count': expected an integer, got 5.5"},
      {R"({"alpha": 1.5})", ": parameter 'alpha': 1.5 is above the maximum 1"},
      {R"({"alpha": 0.7, "count": 101})", ": parameter 'count': 101 is above the maximum 100"},
      {R"({"alpha": 0.7, "count": true})", ": parameter 'count': expected an integer, got true"},
      {R"({"alpha": true})", ": parameter 'alpha': expected a number, got true"},
      {R"({"alpha": "0.7"})", ": parameter 'alpha': expected a number, got \"0.7\""},
      {R"({"alpha": null})", ": parameter 'alpha': expected a number, got null"},
      {R"({"alpha": 0.7, "enabled": 1})", ": parameter 'enabled': expected a bool, got 1"},
      {R"({"alpha": 0.7, "position": [1, 2]})", ": parameter 'position': expected 3 numbers [x, y, z], got [1, 2]"},
      {R"({"alpha": 0.7, "position": [1, "2", 3]})",
       ": parameter 'position': expected 3 numbers [x, y, z], got [1,\"2\",3]"},
      {R"({"alpha": 0.7, "position": [1, 2, 30]})", ": parameter 'position': element 'z': 30 is above the maximum 10"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.json);
    WriteText(file, c.json);
    EXPECT_THAT([&] { state_.LoadFromFile(file); },
                ThrowsMessage<tb::Error>(HasSubstr("ParameterState::LoadFromFile(): " + file.string() + c.message)));
    EXPECT_THAT(state_.Get("alpha"), VariantWith<double>(DoubleEq(0.5)));  // the valid alpha was not applied
  }
  state_.Sync();
  EXPECT_EQ(tunables_.alpha_syncs, 1);
}

TEST_F(ParameterStateFileTest, LoadPartialFileLeavesOthersUnchanged) {
  const std::filesystem::path file = dir_.path() / "params.json";
  state_.Set("count", 42);
  WriteText(file, R"({"alpha": 1, "position": [0, -1.5, 2]})");  // JSON integers for float parameters are fine
  state_.LoadFromFile(file);
  EXPECT_THAT(state_.Get("alpha"), VariantWith<double>(DoubleEq(1.0)));
  EXPECT_THAT(state_.Get("position"), VariantWith<std::vector<double>>(ElementsAre(0.0, -1.5, 2.0)));
  EXPECT_THAT(state_.Get("count"), VariantWith<std::int64_t>(42));
  EXPECT_THAT(state_.Get("enabled"), VariantWith<bool>(false));

  WriteText(file, R"({"count": 7.0})");  // an integral float for an int parameter is fine too
  state_.LoadFromFile(file);
  EXPECT_THAT(state_.Get("count"), VariantWith<std::int64_t>(7));
}

TEST_F(ParameterStateFileTest, ConcurrentSavesNeverLeaveAHalfWrittenFile) {
  const std::filesystem::path file = dir_.path() / "params.json";
  state_.SaveToFile(file);
  constexpr int kSaves = 50;
  std::atomic<int> writers_done{0};
  std::vector<std::thread> writers;
  for (int w = 0; w < 2; ++w) {
    writers.emplace_back([&, w] {
      for (int i = 0; i < kSaves; ++i) {
        state_.Set("count", w * kSaves + i);
        state_.SaveToFile(file);
      }
      writers_done.fetch_add(1);
    });
  }
  // The reader: every load sees a complete file (either the old or the new one), so none throws.
  ParameterState reader("node");
  Tunables reader_tunables;
  AddStandardParameters(reader, reader_tunables);
  int loads = 0;
  int failures = 0;
  while (writers_done.load() < 2 || loads == 0) {
    try {
      reader.LoadFromFile(file);
    } catch (const tb::Error& e) {
      ++failures;
      ADD_FAILURE() << e.what();
    }
    ++loads;
    if (failures > 3) break;
  }
  for (std::thread& writer : writers) writer.join();
  EXPECT_EQ(failures, 0);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir_.path())) ++files;
  EXPECT_EQ(files, 1u);  // no temporary file left behind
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
