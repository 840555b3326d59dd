#pragma once

// Shared helpers of the sim tests: repository paths and a fixture that fails a test on any MuJoCo warning.

#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include "sim/mujoco/model.h"
#include "tests/support/repo.h"

namespace tb::sim::testing {

using tb::testing::Repo;
inline const std::string kSo101Scene(tb::testing::kSo101Scene);
inline const std::string kPandaScene(tb::testing::kPandaScene);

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
