// Parameter files: a ParameterState saved as JSON {name: value} and loaded back, all-or-nothing, with every error
// naming the file and the parameter (upstream's test_parameter_state.py save/load scenarios, and our deviations:
// a missing file is an error, and loaded values are validated).

#include "retarget/pipeline/parameter_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "retarget/core/error.h"
#include "tests/retarget/parameter_test_util.h"
#include "tests/support/scratch_dir.h"

namespace tb::pipeline {
namespace {

using retarget::ParameterSpec;
using retarget::ParameterState;
using retarget::ParameterValue;
using retarget::testing::AddStandardParameters;
using retarget::testing::Tunables;
using ::testing::DoubleEq;
using ::testing::DoubleNear;
using ::testing::Eq;
using ::testing::Optional;
using ::testing::Pair;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::ThrowsMessage;
using ::testing::VariantWith;

constexpr double kTol = 1e-12;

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
// Save / load

class ParameterFileTest : public ::testing::Test {
 protected:
  ParameterFileTest() { AddStandardParameters(state_, tunables_); }

  tb::testing::ScratchDir dir_;
  ParameterState state_{"node"};
  Tunables tunables_;
};

TEST_F(ParameterFileTest, SaveAndLoadRoundTrip) {
  const std::filesystem::path file = dir_.path() / "params.json";
  state_.Set({{"enabled", true}, {"alpha", 0.8}, {"count", 25}, {"position", std::vector<double>{4.0, 5.0, 6.0}}});
  SaveParameterFile(state_, file);
  EXPECT_TRUE(std::filesystem::is_regular_file(file));

  ParameterState loaded("node");
  Tunables loaded_tunables;
  AddStandardParameters(loaded, loaded_tunables);
  LoadParameterFile(loaded, file);
  EXPECT_THAT(loaded.Get("enabled"), VariantWith<bool>(true));  // a bool stays a bool
  EXPECT_THAT(loaded.Get("alpha"), VariantWith<double>(DoubleNear(0.8, kTol)));
  EXPECT_THAT(loaded.Get("count"), VariantWith<std::int64_t>(25));
  EXPECT_THAT(loaded.Get("position"), VariantWith<std::vector<double>>(ElementsAre(
                                          DoubleNear(4.0, kTol), DoubleNear(5.0, kTol), DoubleNear(6.0, kTol))));
  loaded.Sync();
  EXPECT_TRUE(loaded_tunables.enabled);
  EXPECT_EQ(loaded_tunables.count, 25);
}

TEST_F(ParameterFileTest, RoundTripIsExact) {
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
  SaveParameterFile(state, file);
  state.ResetToDefaults();
  LoadParameterFile(state, file);
  // Exact equality on purpose: the JSON text must carry every bit of a double.
  EXPECT_THAT(state.Get("third"), VariantWith<double>(Eq(1.0 / 3.0)));
  EXPECT_THAT(state.Get("tiny"), VariantWith<double>(Eq(1e-300)));
  EXPECT_THAT(state.Get("big"), VariantWith<std::int64_t>(std::numeric_limits<std::int64_t>::max()));
  EXPECT_THAT(state.Get("v"), VariantWith<std::vector<double>>(ElementsAre(0.1, -2.5e10)));
}

TEST_F(ParameterFileTest, SaveWritesIndentedJsonOfSaveableParametersOnly) {
  ParameterSpec secret = ParameterSpec::Float("secret", "", 7.0);
  secret.saveable = false;
  state_.Add(secret, nullptr);
  const std::filesystem::path file = dir_.path() / "params.json";
  SaveParameterFile(state_, file);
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

TEST_F(ParameterFileTest, SaveCreatesParentDirectories) {
  const std::filesystem::path file = dir_.path() / "a" / "b" / "params.json";
  SaveParameterFile(state_, file);
  EXPECT_TRUE(std::filesystem::is_regular_file(file));
}

TEST_F(ParameterFileTest, SaveReplacesTheFileAndLeavesNoTemporaryFiles) {
  const std::filesystem::path file = dir_.path() / "params.json";
  SaveParameterFile(state_, file);
  state_.Set("count", 77);
  SaveParameterFile(state_, file);
  EXPECT_THAT(ReadText(file), HasSubstr("\"count\": 77"));
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
    names.push_back(entry.path().filename().string());
  }
  EXPECT_THAT(names, ElementsAre("params.json"));
}

TEST_F(ParameterFileTest, SaveFailureNamesTheFile) {
  const std::filesystem::path blocker = dir_.path() / "not_a_dir";
  WriteText(blocker, "x");
  const std::filesystem::path file = blocker / "params.json";
  EXPECT_THAT([&] { SaveParameterFile(state_, file); },
              ThrowsMessage<tb::Error>(HasSubstr("SaveParameterFile(): " + file.string() + ": ")));
}

TEST_F(ParameterFileTest, LoadRestoresSavedValues) {
  const std::filesystem::path file = dir_.path() / "params.json";
  state_.Set("alpha", 0.8);
  SaveParameterFile(state_, file);
  state_.Set("alpha", 0.9);
  LoadParameterFile(state_, file);
  EXPECT_THAT(state_.Get("alpha"), VariantWith<double>(DoubleNear(0.8, kTol)));
  EXPECT_EQ(tunables_.alpha, 0.5);  // loaded values are requests too: they take effect at Sync
  state_.Sync();
  EXPECT_NEAR(tunables_.alpha, 0.8, kTol);
}

TEST_F(ParameterFileTest, LoadMissingFileNamesIt) {  // upstream returns False / never raises
  const std::filesystem::path file = dir_.path() / "missing.json";
  EXPECT_THAT([&] { LoadParameterFile(state_, file); },
              ThrowsMessage<tb::Error>(
                  HasSubstr("LoadParameterFile(): cannot read parameter file '" + file.string() + "': no such file")));
  EXPECT_THAT([&] { LoadParameterFile(state_, dir_.path()); },
              ThrowsMessage<tb::Error>(HasSubstr("it is a folder, not a file")));
}

TEST_F(ParameterFileTest, LoadMalformedFileNamesIt) {
  const std::filesystem::path file = dir_.path() / "bad.json";
  WriteText(file, "{\"alpha\": 0.7,");
  EXPECT_THAT([&] { LoadParameterFile(state_, file); },
              ThrowsMessage<tb::Error>(
                  HasSubstr("LoadParameterFile(): " + file.string() + ": not valid JSON")));
  WriteText(file, "[0.7]");
  EXPECT_THAT([&] { LoadParameterFile(state_, file); },
              ThrowsMessage<tb::Error>(HasSubstr(file.string() + ": expected a JSON object {name: value}, got array")));
  EXPECT_THAT(state_.Get("alpha"), VariantWith<double>(DoubleEq(0.5)));
}

TEST_F(ParameterFileTest, LoadUnknownNameIsAnErrorAndChangesNothing) {
  const std::filesystem::path file = dir_.path() / "params.json";
  WriteText(file, R"({"alpha": 0.7, "beta": 1.0})");
  EXPECT_THAT([&] { LoadParameterFile(state_, file); },
              ThrowsMessage<tb::Error>(HasSubstr(
                  "LoadParameterFile(): " + file.string() +
                  ": unknown parameter 'beta' for node 'node'; the parameters are [enabled, alpha, count, position]")));
  EXPECT_THAT(state_.Get("alpha"), VariantWith<double>(DoubleEq(0.5)));
}

TEST_F(ParameterFileTest, LoadValidatesEveryValueAllOrNothing) {  // deviation: upstream loads unvalidated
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
    EXPECT_THAT([&] { LoadParameterFile(state_, file); },
                ThrowsMessage<tb::Error>(HasSubstr("LoadParameterFile(): " + file.string() + c.message)));
    EXPECT_THAT(state_.Get("alpha"), VariantWith<double>(DoubleEq(0.5)));  // the valid alpha was not applied
  }
  state_.Sync();
  EXPECT_EQ(tunables_.alpha_syncs, 1);
}

TEST_F(ParameterFileTest, LoadPartialFileLeavesOthersUnchanged) {
  const std::filesystem::path file = dir_.path() / "params.json";
  state_.Set("count", 42);
  WriteText(file, R"({"alpha": 1, "position": [0, -1.5, 2]})");  // JSON integers for float parameters are fine
  LoadParameterFile(state_, file);
  EXPECT_THAT(state_.Get("alpha"), VariantWith<double>(DoubleEq(1.0)));
  EXPECT_THAT(state_.Get("position"), VariantWith<std::vector<double>>(ElementsAre(0.0, -1.5, 2.0)));
  EXPECT_THAT(state_.Get("count"), VariantWith<std::int64_t>(42));
  EXPECT_THAT(state_.Get("enabled"), VariantWith<bool>(false));

  WriteText(file, R"({"count": 7.0})");  // an integral float for an int parameter is fine too
  LoadParameterFile(state_, file);
  EXPECT_THAT(state_.Get("count"), VariantWith<std::int64_t>(7));
}

TEST_F(ParameterFileTest, ConcurrentSavesNeverLeaveAHalfWrittenFile) {
  const std::filesystem::path file = dir_.path() / "params.json";
  SaveParameterFile(state_, file);
  constexpr int kSaves = 50;
  std::atomic<int> writers_done{0};
  std::vector<std::thread> writers;
  for (int w = 0; w < 2; ++w) {
    writers.emplace_back([&, w] {
      for (int i = 0; i < kSaves; ++i) {
        state_.Set("count", w * kSaves + i);
        SaveParameterFile(state_, file);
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
      LoadParameterFile(reader, file);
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

}  // namespace
}  // namespace tb::pipeline
