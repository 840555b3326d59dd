#pragma once

// Shared helpers of the sim tests: repository paths and a fixture that fails a test on any MuJoCo warning.

#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include "sim/mujoco/model.h"

namespace tb::sim::testing {

inline std::string Repo(const std::string& path) { return std::string(TB_SOURCE_DIR) + "/" + path; }

inline const std::string kSo101Scene = "scenes/so101_follower.xml";
inline const std::string kPandaScene = "scenes/panda_follower.xml";

/// Fails the test if MuJoCo's warning handler fired while it ran (MuJoCo's own test fixture does the same).
class SimTest : public ::testing::Test {
 protected:
  void SetUp() override {
    InstallMujocoHandlers();
    warnings_before_ = GlobalWarningCount();
  }
  void TearDown() override {
    EXPECT_EQ(GlobalWarningCount(), warnings_before_) << "MuJoCo warned: " << LastWarningMessage();
  }

 private:
  std::int64_t warnings_before_ = 0;
};

}  // namespace tb::sim::testing
