// The two angle conventions: LeRobot's three norm modes and their inverses against values LeRobot's formulas give
// (computed in Python, lerobot_normalize_reference.py), the isaac and lerobot rules on the same ticks, and the real
// driver reading an emulated arm back under both (the emulator inverts the driver's rule).

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/feetech/angle_convention.h"
#include "devices/feetech/calibration.h"
#include "devices/feetech/emulated_leader.h"
#include "devices/feetech/so101_leader.h"
#include "devices/replay/csv_trace.h"
#include "retarget/core/error.h"
#include "tests/devices/emulator_fixture.h"

namespace tb::feetech {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using testing::MonotonicNs;
using testing::ScratchDir;
using testing::StartEmulator;

constexpr double kIsaacTickRad = 2.0 * std::numbers::pi / 4096.0;
constexpr double kLeRobotTickRad = 2.0 * std::numbers::pi / 4095.0;
constexpr double kLeRobotTickDeg = 360.0 / 4095.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// The largest isaac - lerobot difference inside a range, measured over every tick of the ranges below: 360/4096 deg,
// at range_min of the full turn (the half-tick midpoint and the 4095/4096 scale add up there).
constexpr double kMeasuredInsideRangeMaxDeg = 0.087890625;
// Rounding in the comparisons of computed angles.
constexpr double kAngleRoundingDeg = 1e-9;
constexpr double kRoundingRad = 1e-12;

struct NormalizeCase {
  int calibration;
  LeRobotNormMode mode;
  int ticks;
  double expected;
};
struct UnnormalizeCase {
  int calibration;
  LeRobotNormMode mode;
  double value;
  int expected;
};
#include "tests/devices/lerobot_normalize_reference.inc"

// The calibrations of lerobot_normalize_reference.py's CALIBRATIONS, in its order.
MotorCalibration ReferenceMotor(int index) {
  struct Row {
    const char* name;
    int range_min, range_max, drive_mode;
  };
  static constexpr Row kRows[] = {{"shoulder_pan", 743, 3458, 0},      {"shoulder_pan_inverted", 743, 3458, 1},
                                  {"elbow_flex_inverted", 154, 2334, 1}, {"gripper", 1456, 2901, 0},
                                  {"gripper_inverted", 1456, 2901, 1},   {"full_turn", 0, 4095, 0}};
  const Row& row = kRows[index];
  MotorCalibration motor;
  motor.name = row.name;
  motor.range_min = row.range_min;
  motor.range_max = row.range_max;
  motor.drive_mode = row.drive_mode;
  return motor;
}

MotorCalibration Motor(int range_min, int range_max, int drive_mode = 0, int homing_offset = 0) {
  MotorCalibration motor;
  motor.name = "joint";
  motor.range_min = range_min;
  motor.range_max = range_max;
  motor.drive_mode = drive_mode;
  motor.homing_offset = homing_offset;
  return motor;
}

// ---- LeRobot's norm modes, bit for bit ----

TEST(LeRobotNormalizeTest, EveryModeMatchesLeRobotsFormulasBitForBit) {
  ASSERT_GT(std::size(kNormalizeCases), 250u);
  for (const NormalizeCase& c : kNormalizeCases) {
    EXPECT_EQ(LeRobotNormalize(c.ticks, ReferenceMotor(c.calibration), c.mode), c.expected)
        << ReferenceMotor(c.calibration).name << " mode " << static_cast<int>(c.mode) << " ticks " << c.ticks;
  }
}

TEST(LeRobotNormalizeTest, EveryInverseMatchesLeRobotsTruncation) {
  ASSERT_GT(std::size(kUnnormalizeCases), 150u);
  for (const UnnormalizeCase& c : kUnnormalizeCases) {
    EXPECT_EQ(LeRobotUnnormalize(c.value, ReferenceMotor(c.calibration), c.mode), c.expected)
        << ReferenceMotor(c.calibration).name << " mode " << static_cast<int>(c.mode) << " value " << c.value;
  }
}

TEST(LeRobotNormalizeTest, TheQuirksTheTableCovers) {
  const MotorCalibration pan = Motor(743, 3458);
  // DEGREES: no clamp, drive_mode ignored, float midpoint 2100.5.
  EXPECT_EQ(LeRobotNormalize(0, pan, LeRobotNormMode::kDegrees), -2100.5 * 360.0 / 4095.0);
  EXPECT_EQ(LeRobotNormalize(0, Motor(743, 3458, 1), LeRobotNormMode::kDegrees),
            LeRobotNormalize(0, pan, LeRobotNormMode::kDegrees));
  // The range modes clamp and honour drive_mode.
  EXPECT_EQ(LeRobotNormalize(0, pan, LeRobotNormMode::kRange0To100), 0.0);
  EXPECT_EQ(LeRobotNormalize(0, Motor(743, 3458, 1), LeRobotNormMode::kRange0To100), 100.0);
  EXPECT_EQ(LeRobotNormalize(4095, Motor(743, 3458, 1), LeRobotNormMode::kRangeM100To100), -100.0);
  // int() truncates toward zero: -0.05 deg is -0.57 ticks from the midpoint 2100.5 -> 2099.93 -> 2099.
  EXPECT_EQ(LeRobotUnnormalize(-0.05, pan, LeRobotNormMode::kDegrees), 2099);
  EXPECT_EQ(LeRobotUnnormalize(-100000.0, pan, LeRobotNormMode::kDegrees), -1135399);
}

TEST(LeRobotNormalizeTest, WhatLeRobotRaisesOnIsAnErrorNamingTheMotor) {
  EXPECT_THAT([] { LeRobotNormalize(100, Motor(500, 500), LeRobotNormMode::kDegrees); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("motor 'joint'"), HasSubstr("range_min == range_max (500)"))));
  EXPECT_THAT([] { LeRobotUnnormalize(std::nan(""), Motor(0, 10), LeRobotNormMode::kRange0To100); },
              ThrowsMessage<tb::Error>(HasSubstr("motor 'joint': value nan is not finite")));
  EXPECT_THAT([] { LeRobotUnnormalize(1e300, Motor(0, 10), LeRobotNormMode::kDegrees); },
              ThrowsMessage<tb::Error>(HasSubstr("gives ticks beyond int")));
}

TEST(AngleConventionTest, NamesParseAndABadOneListsTheValidOnes) {
  EXPECT_EQ(ParseAngleConvention("isaac"), AngleConvention::kIsaac);
  EXPECT_EQ(ParseAngleConvention("lerobot"), AngleConvention::kLeRobot);
  EXPECT_EQ(AngleConventionName(AngleConvention::kLeRobot), "lerobot");
  EXPECT_THAT([] { ParseAngleConvention("LeRobot"); },
              ThrowsMessage<tb::Error>(HasSubstr("unknown angle convention 'LeRobot'; valid: [isaac, lerobot]")));
}

// ---- isaac and lerobot on the same ticks ----

// The largest |isaac - lerobot| in degrees over the ticks inside [range_min, range_max].
double MaxInsideRangeDifferenceDeg(const MotorCalibration& motor) {
  const JointConversion isaac(motor, false, AngleConvention::kIsaac);
  const JointConversion lerobot(motor, false, AngleConvention::kLeRobot);
  double max_difference = 0.0;
  for (int t = motor.range_min; t <= motor.range_max; ++t) {
    max_difference = std::max(max_difference, std::abs(isaac.ToRadians(t) - lerobot.ToRadians(t)) * kRadToDeg);
  }
  return max_difference;
}

TEST(AngleConventionTest, InsideTheRangeTheyDifferByAtMostATenthOfADegree) {
  // LeRobot's fixture ranges (shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper), the full turn.
  double max_difference = 0.0;
  for (const auto& [low, high] : std::vector<std::pair<int, int>>{
           {743, 3458}, {915, 3273}, {154, 2334}, {805, 3142}, {66, 3894}, {1456, 2901}, {0, 4095}}) {
    const double difference = MaxInsideRangeDifferenceDeg(Motor(low, high));
    EXPECT_LE(difference, kMeasuredInsideRangeMaxDeg + kAngleRoundingDeg) << low << ".." << high;
    max_difference = std::max(max_difference, difference);
  }
  EXPECT_NEAR(max_difference, kMeasuredInsideRangeMaxDeg, kAngleRoundingDeg);
  // The lerobot body value is LeRobot's DEGREES value in radians.
  const MotorCalibration elbow = Motor(154, 2334);
  const JointConversion lerobot(elbow, false, AngleConvention::kLeRobot);
  for (int t : {0, 154, 1244, 2334, 4095}) {
    EXPECT_NEAR(lerobot.ToRadians(t), LeRobotNormalize(t, elbow, LeRobotNormMode::kDegrees) / kRadToDeg, kRoundingRad);
  }
}

TEST(AngleConventionTest, BeyondTheRangeIsaacClampsAndLeRobotDoesNot) {
  // LeRobot's fixture elbow_flex, 154..2334: at tick 0, 154 ticks below its range, the two differ by 13.5 deg.
  const MotorCalibration elbow = Motor(154, 2334);
  const JointConversion isaac(elbow, false, AngleConvention::kIsaac);
  const JointConversion lerobot(elbow, false, AngleConvention::kLeRobot);
  const double at_zero_deg = std::abs(isaac.ToRadians(0) - lerobot.ToRadians(0)) * kRadToDeg;
  EXPECT_NEAR(at_zero_deg, 154 * kLeRobotTickDeg, kMeasuredInsideRangeMaxDeg);
  EXPECT_NEAR(at_zero_deg, 13.5, 0.1);
  for (int beyond : {1, 10, 154, 1000, 1761}) {
    EXPECT_DOUBLE_EQ(isaac.ToRadians(2334 + beyond), isaac.ToRadians(2334)) << "clamped";
    EXPECT_NEAR(std::abs(isaac.ToRadians(2334 + beyond) - lerobot.ToRadians(2334 + beyond)) * kRadToDeg,
                beyond * kLeRobotTickDeg, kMeasuredInsideRangeMaxDeg)
        << beyond << " ticks beyond";
  }
}

TEST(AngleConventionTest, DriveModeOneNegatesTheIsaacBodyValueOnly) {
  const MotorCalibration normal = Motor(743, 3458, 0);
  const MotorCalibration inverted = Motor(743, 3458, 1);
  for (int t : {0, 743, 2000, 2100, 3458, 4095}) {
    EXPECT_EQ(JointConversion(inverted, false, AngleConvention::kIsaac).ToRadians(t),
              -JointConversion(normal, false, AngleConvention::kIsaac).ToRadians(t));
    EXPECT_EQ(JointConversion(inverted, false, AngleConvention::kLeRobot).ToRadians(t),
              JointConversion(normal, false, AngleConvention::kLeRobot).ToRadians(t));
  }
}

TEST(AngleConventionTest, TheLeRobotGripperIsItsPercentAsAnAngleAboutTheRangesMiddle) {
  const MotorCalibration gripper = Motor(1456, 2901);
  const MotorCalibration inverted = Motor(1456, 2901, 1);
  const JointConversion lerobot(gripper, true, AngleConvention::kLeRobot);
  const JointConversion lerobot_inverted(inverted, true, AngleConvention::kLeRobot);
  const double span_rad = (2901 - 1456) * kLeRobotTickRad;
  for (int t = 0; t <= 4095; t += 7) {
    const double rad = lerobot.ToRadians(t);
    // The percent comes back exactly (what LeRobot reports: clamped, drive_mode honoured).
    EXPECT_NEAR(rad / span_rad * 100.0 + 50.0, LeRobotNormalize(t, gripper, LeRobotNormMode::kRange0To100), 1e-9);
    EXPECT_NEAR(lerobot_inverted.ToRadians(t) / span_rad * 100.0 + 50.0,
                LeRobotNormalize(t, inverted, LeRobotNormMode::kRange0To100), 1e-9);
    EXPECT_NEAR(lerobot_inverted.ToRadians(t), -rad, kRoundingRad);
    // Inside the range it is the DEGREES formula; beyond it, the range's end.
    const int clamped = std::clamp(t, 1456, 2901);
    EXPECT_NEAR(rad, LeRobotNormalize(clamped, gripper, LeRobotNormMode::kDegrees) / kRadToDeg, kRoundingRad) << t;
  }
  // And within 0.09 deg of the Isaac rule inside the range, so a pipeline's gripper endpoints carry over.
  const JointConversion isaac(gripper, true, AngleConvention::kIsaac);
  for (int t = 1456; t <= 2901; ++t) {
    EXPECT_LE(std::abs(isaac.ToRadians(t) - lerobot.ToRadians(t)) * kRadToDeg,
              kMeasuredInsideRangeMaxDeg + kAngleRoundingDeg);
  }
}

TEST(AngleConventionTest, ToTicksInvertsEveryRuleToTheTick) {
  MotorCalibration text = Motor(800, 3300, 1);
  text.home_ticks = 2000;  // a plain-text file's explicit home
  const std::vector<std::pair<MotorCalibration, bool>> motors = {
      {Motor(743, 3458), false}, {Motor(154, 2334, 1), false}, {Motor(1456, 2901), true},
      {Motor(1456, 2901, 1), true}, {Motor(0, 4095), false}};
  for (const AngleConvention convention : {AngleConvention::kIsaac, AngleConvention::kLeRobot}) {
    for (const auto& [motor, is_gripper] : motors) {
      const JointConversion conversion(motor, is_gripper, convention);
      for (int t = motor.range_min; t <= motor.range_max; ++t) {
        ASSERT_EQ(conversion.ToTicks(conversion.ToRadians(t)), t)
            << AngleConventionName(convention) << " " << motor.range_min << ".." << motor.range_max << " dm "
            << motor.drive_mode << (is_gripper ? " gripper" : "");
      }
    }
  }
  const JointConversion isaac_text(text, false, AngleConvention::kIsaac);
  EXPECT_EQ(isaac_text.home_ticks(), 2000);
  EXPECT_EQ(isaac_text.ToRadians(2100), -100 * kIsaacTickRad);
  for (int t = 800; t <= 3300; ++t) ASSERT_EQ(isaac_text.ToTicks(isaac_text.ToRadians(t)), t);
  // Beyond what the rule can reach: the range's end (isaac) or the encoder's (lerobot DEGREES).
  EXPECT_EQ(JointConversion(Motor(743, 3458), false, AngleConvention::kIsaac).ToTicks(10.0), 3458);
  EXPECT_EQ(JointConversion(Motor(743, 3458), false, AngleConvention::kLeRobot).ToTicks(10.0), 4095);
  EXPECT_EQ(JointConversion().ToTicks(std::nan("")), 2048);
}

TEST(AngleConventionTest, LeRobotsConventionRefusesAPlainTextMotor) {
  MotorCalibration text = Motor(800, 3300);
  text.name = "elbow_flex";
  text.home_ticks = 2048;
  EXPECT_THAT([&] { JointConversion(text, false, AngleConvention::kLeRobot); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("motor 'elbow_flex'"),
                                             HasSubstr("the lerobot convention needs a LeRobot calibration (JSON)"))));
}

// ---- the real driver on the emulated arm ----

// A LeRobot calibration with non-zero homing offsets and an inverted joint (LeRobot's fixture values).
Calibration FixtureCalibration() {
  Calibration calibration;
  calibration.source = "fixture.json";
  calibration.motors = {{"shoulder_pan", 1, 0, -33, 743, 3458},  {"shoulder_lift", 2, 1, -36, 915, 3273},
                        {"elbow_flex", 3, 0, 667, 154, 2334},   {"wrist_flex", 4, 0, -69, 805, 3142},
                        {"wrist_roll", 5, 0, 81, 66, 3894},     {"gripper", 6, 1, 63, 1456, 2901}};
  return calibration;
}

// A CSV recording whose every joint stays inside the fixture's ranges (radians, gripper included), 40 rows.
std::string WriteRoundTripCsv(const ScratchDir& dir, const Calibration& calibration) {
  const std::string path = dir.File("round_trip.csv");
  std::FILE* file = std::fopen(path.c_str(), "w");
  std::fprintf(file, "t_s,shoulder_pan,shoulder_lift,elbow_flex,wrist_flex,wrist_roll,gripper\n");
  for (int k = 0; k < 40; ++k) {
    std::fprintf(file, "%.6f", k * 0.01);
    for (std::size_t i = 0; i < 6; ++i) {
      const MotorCalibration& motor = calibration.motors[i];
      // Within the range, less 2 ticks each side, in angles about the middle.
      const double half_span = (motor.range_max - motor.range_min - 4) / 2.0 * kIsaacTickRad;
      std::fprintf(file, ",%.6f", half_span * std::sin(0.3 * k + static_cast<double>(i)));
    }
    std::fprintf(file, "\n");
  }
  std::fclose(file);
  return path;
}

void ExpectRoundTrip(AngleConvention convention) {
  ScratchDir dir;
  const Calibration calibration = FixtureCalibration();
  EmulatedSo101LeaderConfig config;
  config.bus.trace = devices::LoadCsvTrace(WriteRoundTripCsv(dir, calibration));
  config.bus.step_per_sync_read = true;  // read k sees row k
  config.bus.link_path = dir.File("so101");
  config.leader.calibration = calibration;
  config.leader.angle_convention = convention;
  config.leader.timing.reply_timeout_us = 250000;
  EmulatedSo101Leader leader(config);
  leader.Open();
  leader.Activate();
  // The emulated servos hold the file's homing offsets, as an arm LeRobot calibrated does.
  EXPECT_EQ(leader.bus().homing_offset(3), 667);
  const double tick_rad = convention == AngleConvention::kIsaac ? kIsaacTickRad : kLeRobotTickRad;
  JointStateFrame frame;
  for (std::size_t k = 0; k < config.bus.trace.frames.size(); ++k) {
    ASSERT_EQ(leader.Read(MonotonicNs(), frame), devices::ReadStatus::kOk) << "read " << k;
    for (std::size_t i = 0; i < 6; ++i) {
      const double recorded = config.bus.trace.frames[k].Find(kSo101JointNames[i])->position;
      EXPECT_NEAR(frame.joints[i].position, recorded, tick_rad)
          << AngleConventionName(convention) << " " << kSo101JointNames[i] << " row " << k;
    }
  }
}

TEST(AngleConventionRoundTripTest, AnEmulatedCsvComesBackWithinATickUnderIsaac) {
  ExpectRoundTrip(AngleConvention::kIsaac);
}

TEST(AngleConventionRoundTripTest, AnEmulatedCsvComesBackWithinATickUnderLeRobot) {
  ExpectRoundTrip(AngleConvention::kLeRobot);
}

// The real driver on servos whose ticks the test knows (the emulator's fixed mapping of the synthetic leader, homing
// offsets 0), with a calibration whose offsets are 25 ticks off the servos' (as after a re-homing): each convention
// reports its own rule's value for the ticks moved into the file's frame, written out here from the formulas.
TEST(AngleConventionRoundTripTest, TheDriverReportsEachRulesValueForTheTicksItReads) {
  ScratchDir dir;
  auto emulator = StartEmulator(dir, EmulatedBusConfig{.step_per_sync_read = true});
  constexpr int kFileOffset = 25;
  Calibration calibration = FixtureCalibration();
  for (MotorCalibration& motor : calibration.motors) motor.homing_offset = kFileOffset;
  for (const AngleConvention convention : {AngleConvention::kIsaac, AngleConvention::kLeRobot}) {
    So101LeaderConfig config;
    config.port = emulator->link_path();
    config.timing.reply_timeout_us = 250000;
    config.calibration = calibration;
    config.angle_convention = convention;
    So101Leader leader(config);
    leader.Open();
    leader.Activate();
    JointStateFrame frame;
    for (int k = 0; k < 45; ++k) {
      ASSERT_EQ(leader.Read(MonotonicNs(), frame), devices::ReadStatus::kOk);
      // The n-th SYNC READ on the bus (over both leaders; no faults, so no retries) sees synthetic frame n.
      const std::int64_t bus_frame = emulator->counters().sync_reads.load() - 1;
      const auto joints = SyntheticLeaderJoints(bus_frame);
      for (std::size_t i = 0; i < 6; ++i) {
        const MotorCalibration& motor = calibration.motors[i];
        // Present = Actual - 0 (the live offset); the file's frame is 25 ticks below.
        const int ticks = EmulatedActualTicks(i, joints[i]) - kFileOffset;
        double expected = 0.0;
        if (convention == AngleConvention::kIsaac) {
          const int home = (motor.range_min + motor.range_max) / 2;
          expected = (motor.drive_mode != 0 ? -1 : 1) * (std::clamp(ticks, motor.range_min, motor.range_max) - home) *
                     kIsaacTickRad;
        } else if (i < 5) {
          expected = (ticks - (motor.range_min + motor.range_max) / 2.0) * 360.0 / 4095.0 / kRadToDeg;
        } else {
          const double percent = LeRobotNormalize(ticks, motor, LeRobotNormMode::kRange0To100);
          expected = (percent / 100.0 - 0.5) * (motor.range_max - motor.range_min) * kLeRobotTickRad;
        }
        EXPECT_NEAR(frame.joints[i].position, expected, kRoundingRad)
            << AngleConventionName(convention) << " " << motor.name << " frame " << bus_frame;
      }
    }
  }
}

TEST(AngleConventionRoundTripTest, LeRobotsConventionNeedsALeRobotCalibration) {
  So101LeaderConfig config;
  config.port = "/dev/null";
  config.angle_convention = AngleConvention::kLeRobot;
  EXPECT_THAT([&] { So101Leader leader(config); },
              ThrowsMessage<tb::Error>(HasSubstr("the lerobot angle convention needs a LeRobot calibration (JSON)")));
  Calibration text = DefaultSo101Calibration();
  text.format = CalibrationFormat::kIsaacText;
  text.source = "arm.calib";
  for (MotorCalibration& motor : text.motors) motor.home_ticks = 2048;
  config.calibration = text;
  EXPECT_THAT([&] { So101Leader leader(config); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("'arm.calib' is Isaac Teleop's plain-text calibration"),
                                             HasSubstr("needs a LeRobot calibration (JSON)"))));
}

}  // namespace
}  // namespace tb::feetech
