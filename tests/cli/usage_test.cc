// The command line's shared value parsers: JOINT=VALUE items as run's --*-offset and render's --joint take them.

#include "sim/cli/usage.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tb::cli {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using JointValues = std::vector<std::pair<std::string, double>>;

TEST(ParseJointValuesTest, KeepsTheOrderAndTheExactValues) {
  EXPECT_EQ(ParseJointValues({"elbow_flex=0.1", "wrist_roll=-2.5e-3", "gripper=+1"}, "run: --x", "a=1"),
            (JointValues{{"elbow_flex", 0.1}, {"wrist_roll", -2.5e-3}, {"gripper", 1.0}}));
  EXPECT_TRUE(ParseJointValues({}, "run: --x", "a=1").empty());
}

TEST(ParseJointValuesTest, RefusesWhatIsNotJointEqualsOneFiniteNumber) {
  EXPECT_THAT([] { ParseJointValues({"elbow_flex"}, "render: --joint", "shoulder_pan=0.5"); },
              ThrowsMessage<UsageError>(
                  HasSubstr("render: --joint 'elbow_flex': expected JOINT=VALUE, e.g. shoulder_pan=0.5")));
  EXPECT_THAT([] { ParseJointValues({"=0.5"}, "render: --joint", "shoulder_pan=0.5"); },
              ThrowsMessage<UsageError>(HasSubstr("'=0.5': expected JOINT=VALUE")));
  for (const char* bad : {"a=", "a=0.1x", "a=nan", "a=inf", "a=1e999", "a=++1", "a=+-1", "a= 1"}) {
    EXPECT_THAT([bad] { ParseJointValues({bad}, "run: --device-offset", "elbow_flex=0.1"); },
                ThrowsMessage<UsageError>(HasSubstr("run: --device-offset '" + std::string(bad) + "': '")))
        << bad;
  }
}

}  // namespace
}  // namespace tb::cli
