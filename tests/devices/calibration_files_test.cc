// Isaac Teleop's plain-text calibration (.calib): upstream's rules, every error where upstream skips silently, the
// writer; the driver using its explicit home_ticks and sign; and LeRobot's calibration folder found by --id.

#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/feetech/calibration.h"
#include "devices/feetech/so101_leader.h"
#include "retarget/core/error.h"
#include "tests/devices/emulator_fixture.h"

namespace tb::feetech {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using testing::MonotonicNs;
using testing::ScratchDir;
using testing::StartEmulator;

constexpr double kTickRad = 2.0 * std::numbers::pi / 4096.0;

// ---- the plain-text format ----

TEST(CalibrationTextTest, ParsesUpstreamsFormat) {
  // Upstream README's example ranges, with comments, a CRLF line, a tab, a fractional sign and a joint left out.
  const std::string text =
      "# SO-101 leader calibration\n"
      "shoulder_pan   1  1    2048  800 3300   # pan\n"
      "shoulder_lift  2 -1    2048  900 3100\r\n"
      "\n"
      "   # an indented comment\n"
      "elbow_flex\t3  -0.5  2000  700 3400\n"
      "wrist_flex     4  +1   2048\n"
      "gripper        6  0    2048  2000 3000\n";
  const Calibration calibration = ParseCalibrationText(text, "arm.calib");
  EXPECT_EQ(calibration.format, CalibrationFormat::kIsaacText);
  EXPECT_EQ(calibration.source, "arm.calib");
  EXPECT_TRUE(calibration.warnings.empty());
  ASSERT_EQ(calibration.motors.size(), 6u);
  const MotorCalibration& pan = *calibration.Find("shoulder_pan");
  EXPECT_EQ(pan.id, 1);
  EXPECT_EQ(pan.drive_mode, 0);
  EXPECT_EQ(pan.home_ticks, 2048);
  EXPECT_EQ(pan.range_min, 800);
  EXPECT_EQ(pan.range_max, 3300);
  EXPECT_EQ(calibration.Find("shoulder_lift")->drive_mode, 1);
  EXPECT_EQ(calibration.Find("shoulder_lift")->range_max, 3100);  // the '\r' is whitespace
  const MotorCalibration& elbow = *calibration.Find("elbow_flex");
  EXPECT_EQ(elbow.drive_mode, 1);  // upstream: any sign below 0 is -1
  EXPECT_EQ(elbow.home_ticks, 2000);
  const MotorCalibration& wrist_flex = *calibration.Find("wrist_flex");
  EXPECT_EQ(wrist_flex.range_min, 0);  // no range columns: the full turn
  EXPECT_EQ(wrist_flex.range_max, 4095);
  EXPECT_EQ(calibration.Find("gripper")->drive_mode, 0);  // sign 0 is +1, as upstream
  // Not in the file: upstream's defaults, id = index + 1, home 2048, the full turn.
  const MotorCalibration& roll = *calibration.Find("wrist_roll");
  EXPECT_EQ(roll.id, 5);
  EXPECT_EQ(roll.drive_mode, 0);
  EXPECT_EQ(roll.home_ticks, 2048);
  EXPECT_EQ(roll.range_min, 0);
  EXPECT_EQ(roll.range_max, 4095);
  EXPECT_EQ(roll.homing_offset, 0);
}

// calibration_text_fuzz (tests/fuzz/) starts from this hand-made file: it must be accepted, so that the fuzzer's
// mutations begin past the parser's checks.
TEST(CalibrationTextTest, TheFuzzSeedIsAnAcceptedFile) {
  const Calibration calibration =
      LoadCalibrationFile(std::string(TB_SOURCE_DIR) + "/tests/fuzz/seeds/calibration_text_fuzz/so101_leader.calib");
  EXPECT_TRUE(calibration.warnings.empty());
  EXPECT_EQ(calibration.Find("shoulder_lift")->drive_mode, 1);
  EXPECT_EQ(calibration.Find("wrist_roll")->home_ticks, 2047);  // before a trailing comment
  EXPECT_EQ(calibration.Find("gripper")->drive_mode, 1);
  EXPECT_EQ(calibration.Find("gripper")->range_min, 2000);
}

TEST(CalibrationTextTest, AnUnknownJointIsAWarningAndSkippedAsUpstream) {
  const Calibration calibration =
      ParseCalibrationText("shoulder_pan 1 1 2048\nelbow 3 1 2048\ngripper 6 1 2100\n", "arm.calib");
  EXPECT_THAT(calibration.warnings,
              ElementsAre("arm.calib:2: unknown joint 'elbow' skipped; the SO-101 joints are [shoulder_pan, "
                          "shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]"));
  EXPECT_EQ(calibration.Find("elbow_flex")->home_ticks, 2048);  // kept its default
  EXPECT_EQ(calibration.Find("gripper")->home_ticks, 2100);
}

// Every line upstream skips silently (or whose bad value it replaces) is an error naming the file and line.
TEST(CalibrationTextTest, WhatUpstreamSkipsSilentlyIsAnErrorNamingFileAndLine) {
  const auto error_of = [](const std::string& line) {
    try {
      ParseCalibrationText("shoulder_pan 1 1 2048\n" + line + "\n", "arm.calib");
    } catch (const tb::Error& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  constexpr const char* kExpected = "expected 'name servo_id sign home_ticks [range_min range_max]'";
  EXPECT_EQ(error_of("gripper 6 1"), std::string("ParseCalibrationText(): arm.calib:2: ") + kExpected +
                                         ", got 3 columns");
  EXPECT_EQ(error_of("gripper"), std::string("ParseCalibrationText(): arm.calib:2: ") + kExpected + ", got 1 column");
  EXPECT_THAT(error_of("gripper 6 1 2048 2000"),
              HasSubstr("arm.calib:2: " + std::string(kExpected) +
                        ", got 5 columns (a range needs both range_min and range_max)"));
  EXPECT_THAT(error_of("gripper 6 1 2048 2000 3000 7"), HasSubstr("arm.calib:2: " + std::string(kExpected) +
                                                                  ", got 7 columns"));
  EXPECT_THAT(error_of("gripper six 1 2048"),
              HasSubstr("arm.calib:2: servo_id 'six' is not an integer in [0, 252]"));
  EXPECT_THAT(error_of("gripper 6.5 1 2048"), HasSubstr("arm.calib:2: servo_id '6.5' is not an integer"));
  EXPECT_THAT(error_of("gripper 254 1 2048"), HasSubstr("arm.calib:2: servo_id '254' is not an integer in [0, 252]"));
  EXPECT_THAT(error_of("gripper 6 minus 2048"),
              HasSubstr("arm.calib:2: sign 'minus' is not a number (negative: inverted)"));
  EXPECT_THAT(error_of("gripper 6 nan 2048"), HasSubstr("arm.calib:2: sign 'nan' is not a number"));
  EXPECT_THAT(error_of("gripper 6 1 2048x"), HasSubstr("arm.calib:2: home_ticks '2048x' is not an integer in [0, 4095]"));
  EXPECT_THAT(error_of("gripper 6 1 4096"), HasSubstr("arm.calib:2: home_ticks '4096' is not an integer in [0, 4095]"));
  EXPECT_THAT(error_of("gripper 6 1 2048 low 3000"), HasSubstr("arm.calib:2: range 'low 3000' is not two integers"));
  EXPECT_THAT(error_of("gripper 6 1 2048 3000 2000"),
              HasSubstr("arm.calib:2: range [3000, 2000] is not an increasing range inside [0, 4095]"));
  EXPECT_THAT(error_of("gripper 6 1 2048 -1 3000"), HasSubstr("arm.calib:2: range [-1, 3000] is not an increasing"));
  EXPECT_THAT(error_of("gripper 6 1 2048 2000 4096"), HasSubstr("arm.calib:2: range [2000, 4096] is not an increasing"));
  EXPECT_THAT(error_of("shoulder_pan 1 1 2000"),
              HasSubstr("arm.calib:2: joint 'shoulder_pan' is already calibrated on line 1"));
  EXPECT_THAT(error_of("gripper 1 1 2048"),
              HasSubstr("arm.calib:2: servo id 1 is both 'shoulder_pan''s (line 1) and 'gripper''s (line 2); every "
                        "servo on a bus has its own id"));
  // A default id counts too: shoulder_lift, not in the file, is servo 2.
  EXPECT_THAT(error_of("gripper 2 1 2048"),
              HasSubstr("servo id 2 is both 'shoulder_lift''s (its default: index + 1) and 'gripper''s (line 2)"));
  EXPECT_THAT([] { ParseCalibrationText("# nothing here\n\n", "empty.calib"); },
              ThrowsMessage<tb::Error>(HasSubstr("ParseCalibrationText(): empty.calib: names no joint; expected lines "
                                                 "'name servo_id sign home_ticks [range_min range_max]'")));
  EXPECT_THAT([] { ParseCalibrationText("elbow 3 1 2048\n", "unknown.calib"); },
              ThrowsMessage<tb::Error>(HasSubstr("unknown.calib: names no joint")));
}

TEST(CalibrationTextTest, TheWriterRoundTripsAndFilesAreReadByTheirExtension) {
  ScratchDir dir;
  Calibration calibration = ParseCalibrationText(
      "shoulder_pan 1 -1 2000 800 3300\ngripper 6 1 2500 2000 3000\n", "arm.calib");
  const std::string text = CalibrationToText(calibration);
  EXPECT_THAT(text, HasSubstr("shoulder_pan  1  -1  2000  800  3300\n"));
  const Calibration again = ParseCalibrationText(text, "again.calib");
  EXPECT_EQ(CalibrationToText(again), text);

  // A LeRobot file written as text: its zero (the range's middle by integer division) becomes home_ticks.
  Calibration json = DefaultSo101Calibration();
  json.motors[2].range_min = 154;
  json.motors[2].range_max = 2335;
  EXPECT_THAT(CalibrationToText(json), HasSubstr("elbow_flex    3  1  1244  154  2335\n"));

  SaveCalibrationFile(calibration, dir.File("arm.calib"));
  SaveCalibrationFile(calibration, dir.File("arm.json"));
  const Calibration from_text = LoadCalibrationFile(dir.File("arm.calib"));
  EXPECT_EQ(from_text.format, CalibrationFormat::kIsaacText);
  EXPECT_EQ(from_text.source, dir.File("arm.calib"));
  EXPECT_EQ(from_text.Find("gripper")->home_ticks, 2500);
  const Calibration from_json = LoadCalibrationFile(dir.File("arm.json"));
  EXPECT_EQ(from_json.format, CalibrationFormat::kLeRobotJson);
  EXPECT_EQ(from_json.Find("shoulder_pan")->drive_mode, 1);
  EXPECT_FALSE(from_json.Find("shoulder_pan")->home_ticks.has_value());  // JSON has no home: the range's middle
  // Any path not ending in .json is plain text, as upstream decides (a .txt, no extension).
  std::ofstream(dir.File("arm")) << "gripper 6 1 2100\n";
  EXPECT_EQ(LoadCalibrationFile(dir.File("arm")).Find("gripper")->home_ticks, 2100);
  std::ofstream(dir.File("bad.txt")) << "gripper 6\n";
  EXPECT_THAT([&] { LoadCalibrationFile(dir.File("bad.txt")); },
              ThrowsMessage<tb::Error>(HasSubstr(dir.File("bad.txt") + ":1: expected")));
}

// The driver on the emulator's fixed mapping (arm joint ticks = 2048 + rad / tick): a plain-text calibration's
// home_ticks and sign, not the range's middle, make the angle; and its (absent) homing offset is not compensated.
TEST(CalibrationTextTest, TheIsaacRuleUsesTheFilesHomeTicksAndSign) {
  ScratchDir dir;
  auto emulator = StartEmulator(dir, EmulatedBusConfig{.step_per_sync_read = true});
  std::ofstream(dir.File("arm.calib")) << "shoulder_pan 1 -1 2100 1000 3000\nshoulder_lift 2 1 1900 1000 3000\n";
  So101LeaderConfig config;
  config.port = emulator->link_path();
  config.timing.reply_timeout_us = 250000;
  config.calibration = LoadCalibrationFile(dir.File("arm.calib"));
  So101Leader leader(config);
  leader.Open();
  leader.Activate();
  JointStateFrame frame;
  for (int k = 0; k < 30; ++k) {
    ASSERT_EQ(leader.Read(MonotonicNs(), frame), devices::ReadStatus::kOk);
    const auto joints = SyntheticLeaderJoints(k);
    EXPECT_NEAR(frame.joints[0].position, -(EmulatedActualTicks(0, joints[0]) - 2100) * kTickRad, 1e-12);
    EXPECT_NEAR(frame.joints[1].position, (EmulatedActualTicks(1, joints[1]) - 1900) * kTickRad, 1e-12);
    // Not in the file: upstream's default home 2048 (not LeRobot's 2047 of 0..4095).
    EXPECT_NEAR(frame.joints[2].position, (EmulatedActualTicks(2, joints[2]) - 2048) * kTickRad, 1e-12);
  }
}

// ---- LeRobot's calibration folder, by --id ----

// Sets (or unsets, nullopt) an environment variable for the scope, restoring it after.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, std::optional<std::string> value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) {
      ::setenv(name, value->c_str(), 1);
    } else {
      ::unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (old_) {
      ::setenv(name_, old_->c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

// Every variable the lookup reads, set for the test: unset unless given.
struct LookupEnv {
  explicit LookupEnv(std::optional<std::string> calibration = std::nullopt,
                     std::optional<std::string> lerobot_home = std::nullopt,
                     std::optional<std::string> hf_home = std::nullopt,
                     std::optional<std::string> xdg_cache = std::nullopt, std::optional<std::string> home = std::nullopt)
      : calibration_env("HF_LEROBOT_CALIBRATION", std::move(calibration)),
        lerobot_home_env("HF_LEROBOT_HOME", std::move(lerobot_home)),
        hf_home_env("HF_HOME", std::move(hf_home)),
        xdg_env("XDG_CACHE_HOME", std::move(xdg_cache)),
        home_env("HOME", home ? std::move(home) : std::optional<std::string>("/home/tester")) {}
  ScopedEnv calibration_env, lerobot_home_env, hf_home_env, xdg_env, home_env;
};

void WriteLeRobotFile(const std::filesystem::path& path) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << R"({"gripper": {"id": 6, "drive_mode": 0, "homing_offset": 0, "range_min": 1, "range_max": 9}})";
}

TEST(LeRobotCalibrationLookupTest, TheRootFollowsLeRobotsEnvironmentVariablesInOrder) {
  {
    const LookupEnv env("/calib", "/lerobot", "/hf", "/xdg");
    EXPECT_THAT(LeRobotCalibrationCandidates("arm"),
                ElementsAre("/calib/teleoperators/so_leader/arm.json", "/calib/teleoperators/so101_leader/arm.json"));
  }
  {
    const LookupEnv env(std::nullopt, "/lerobot", "/hf", "/xdg");
    EXPECT_EQ(LeRobotCalibrationCandidates("arm")[0], "/lerobot/calibration/teleoperators/so_leader/arm.json");
  }
  {
    const LookupEnv env(std::nullopt, std::nullopt, "/hf", "/xdg");
    EXPECT_EQ(LeRobotCalibrationCandidates("arm")[0], "/hf/lerobot/calibration/teleoperators/so_leader/arm.json");
  }
  {
    const LookupEnv env(std::nullopt, std::nullopt, std::nullopt, "/xdg");
    EXPECT_EQ(LeRobotCalibrationCandidates("arm")[0],
              "/xdg/huggingface/lerobot/calibration/teleoperators/so_leader/arm.json");
  }
  {
    const LookupEnv env;  // LeRobot's documented default
    EXPECT_EQ(LeRobotCalibrationCandidates("arm")[0],
              "/home/tester/.cache/huggingface/lerobot/calibration/teleoperators/so_leader/arm.json");
  }
  {
    const LookupEnv env("~/calib", "");  // expanduser; an empty variable counts as unset
    EXPECT_EQ(LeRobotCalibrationCandidates("arm")[1], "/home/tester/calib/teleoperators/so101_leader/arm.json");
  }
  {
    const LookupEnv env(std::nullopt, std::nullopt, std::nullopt, std::nullopt, "");
    EXPECT_THAT([] { LeRobotCalibrationCandidates("arm"); },
                ThrowsMessage<tb::Error>(HasSubstr("'~/.cache' starts with ~ but HOME is not set")));
  }
}

TEST(LeRobotCalibrationLookupTest, FindsTheFileInTheCurrentFolderThenTheOlderOne) {
  ScratchDir dir;
  const LookupEnv env(std::nullopt, std::nullopt, dir.File("hf"));
  const std::filesystem::path root = dir / "hf" / "lerobot" / "calibration" / "teleoperators";
  WriteLeRobotFile(root / "so101_leader" / "old_arm.json");
  EXPECT_EQ(FindLeRobotCalibration("old_arm"), (root / "so101_leader" / "old_arm.json").string());
  WriteLeRobotFile(root / "so_leader" / "old_arm.json");  // the current folder wins
  EXPECT_EQ(FindLeRobotCalibration("old_arm"), (root / "so_leader" / "old_arm.json").string());
  EXPECT_EQ(LoadCalibrationFile(FindLeRobotCalibration("old_arm")).Find("gripper")->range_max, 9);
}

TEST(LeRobotCalibrationLookupTest, NotFoundNamesEveryPathTried) {
  ScratchDir dir;
  const LookupEnv env(dir.File("calibration"));
  const std::string so_leader = dir.File("calibration") + "/teleoperators/so_leader/my_leader.json";
  const std::string so101_leader = dir.File("calibration") + "/teleoperators/so101_leader/my_leader.json";
  EXPECT_THAT([] { FindLeRobotCalibration("my_leader"); },
              ThrowsMessage<tb::Error>(AllOf(
                  HasSubstr("no LeRobot calibration for id 'my_leader': tried [" + so_leader + ", " + so101_leader +
                            "]"),
                  HasSubstr("the root is $HF_LEROBOT_CALIBRATION, else $HF_LEROBOT_HOME/calibration"))));
}

TEST(LeRobotCalibrationLookupTest, AnIdIsANameNotAPath) {
  const LookupEnv env("/calib");
  for (const char* id : {"", ".", "..", "../arm", "a/b"}) {
    EXPECT_THAT([&] { LeRobotCalibrationCandidates(id); },
                ThrowsMessage<tb::Error>(AllOf(HasSubstr(std::string("calibration id '") + id + "' is not a name"),
                                               HasSubstr("give its path as the calibration instead"))))
        << id;
  }
}

}  // namespace
}  // namespace tb::feetech
