// DifferentialIk: reaches reachable targets (poses from FK of seeded random configurations) within 1 mm and 1°,
// on the SO-101 (5 arm joints) and the Panda (7), and reports unreachable ones; never touches the simulated data.

#include "sim/mujoco/ik.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/mujoco/model.h"
#include "retarget/core/error.h"
#include "tests/sim/sim_test_util.h"

namespace tb::sim {
namespace {

using testing::Repo;
using testing::SimTest;

constexpr double kReachTolM = 1e-3;                              // the 1 mm
constexpr double kReachTolRad = 1.0 * std::numbers::pi / 180.0;  // and 1°
constexpr int kTargets = 200;
constexpr double kSeedOffsetRad = 0.2;  // the solver starts this far (per joint, at most) from the target's q
constexpr unsigned kSeed = 20240;

struct IkCase {
  const char* label;
  std::string scene;
};

class IkReachTest : public SimTest, public ::testing::WithParamInterface<IkCase> {};

// Random configuration within the limits, kept 0.05 rad inside them.
std::vector<double> RandomConfiguration(const DifferentialIk& ik, std::mt19937& rng) {
  std::vector<double> q(ik.num_joints());
  for (std::size_t i = 0; i < q.size(); ++i) {
    q[i] = std::uniform_real_distribution<double>(ik.lower_limits()[i] + 0.05, ik.upper_limits()[i] - 0.05)(rng);
  }
  return q;
}

TEST_P(IkReachTest, ReachesTargetsFromFkOfRandomConfigurations) {
  const Model model = Model::FromFile(Repo(GetParam().scene));
  DifferentialIk ik(model, {});
  std::mt19937 rng(kSeed);
  int converged = 0;
  double worst_position = 0.0, worst_orientation = 0.0;
  for (int n = 0; n < kTargets; ++n) {
    const std::vector<double> q_target = RandomConfiguration(ik, rng);
    const Pose X_WT = ik.SitePose(q_target);
    std::vector<double> q = q_target;
    for (std::size_t i = 0; i < q.size(); ++i) {
      q[i] = std::clamp(q[i] + std::uniform_real_distribution<double>(-kSeedOffsetRad, kSeedOffsetRad)(rng),
                        ik.lower_limits()[i], ik.upper_limits()[i]);
    }
    const IkResult result = ik.Solve(X_WT, q);
    // Reached = within the 1 mm / 1°; the solver's own tolerances (10 µm, 1e-4 rad) are tighter, and a
    // target next to a joint limit may stop short of them after max_iterations while well within these.
    const bool reached = result.position_error_m <= kReachTolM && result.orientation_error_rad <= kReachTolRad;
    converged += reached ? 1 : 0;
    if (!reached) {
      ADD_FAILURE() << "target " << n << ": " << result.iterations << " iterations, residual "
                    << result.position_error_m << " m, " << result.orientation_error_rad << " rad";
    }
    worst_position = std::max(worst_position, result.position_error_m);
    worst_orientation = std::max(worst_orientation, result.orientation_error_rad);
    // The reported residual is the true one.
    const Pose X_WS = ik.SitePose(q);
    const double dx = X_WS[0] - X_WT[0], dy = X_WS[1] - X_WT[1], dz = X_WS[2] - X_WT[2];
    EXPECT_NEAR(std::sqrt(dx * dx + dy * dy + dz * dz), result.position_error_m, 1e-12);
  }
  EXPECT_EQ(converged, kTargets);
  EXPECT_LE(worst_position, kReachTolM);
  EXPECT_LE(worst_orientation, kReachTolRad);
  RecordProperty("worst_position_m", std::to_string(worst_position));
  RecordProperty("worst_orientation_rad", std::to_string(worst_orientation));
}

TEST_P(IkReachTest, ReportsUnreachableTargets) {
  const Model model = Model::FromFile(Repo(GetParam().scene));
  DifferentialIk ik(model, {});
  std::vector<double> q(ik.num_joints(), 0.0);
  for (std::size_t i = 0; i < q.size(); ++i) q[i] = std::clamp(0.0, ik.lower_limits()[i], ik.upper_limits()[i]);
  const IkResult result = ik.Solve({3.0, 0.0, 0.5, 0, 0, 0, 1}, q);  // 3 m away: beyond both arms
  EXPECT_EQ(result.status, IkStatus::kNotConverged);
  EXPECT_GT(result.position_error_m, 1.0);
  EXPECT_EQ(result.iterations, ik.config().max_iterations);
  for (std::size_t i = 0; i < q.size(); ++i) {
    EXPECT_GE(q[i], ik.lower_limits()[i]);
    EXPECT_LE(q[i], ik.upper_limits()[i]);
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, IkReachTest,
                         ::testing::Values(IkCase{"so101", testing::kSo101Scene},
                                           IkCase{"panda", testing::kPandaScene}),
                         [](const ::testing::TestParamInfo<IkCase>& case_info) {
                           return std::string(case_info.param.label);
                         });

using IkTest = SimTest;

TEST_F(IkTest, So101SolvesTheArmJointsOnly) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  const DifferentialIk ik(model, {});
  EXPECT_EQ(ik.joint_names(), (std::vector<std::string>{"shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex",
                                                         "wrist_roll"}));
}

TEST_F(IkTest, InvalidTargetsAndBadConfigs) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  DifferentialIk ik(model, {});
  std::vector<double> q(5, 0.1);
  EXPECT_EQ(ik.Solve({std::nan(""), 0, 0, 0, 0, 0, 1}, q).status, IkStatus::kInvalidTarget);
  EXPECT_EQ(ik.Solve({0.3, 0, 0.2, 0, 0, 0, 0}, q).status, IkStatus::kInvalidTarget);
  EXPECT_EQ(q, std::vector<double>(5, 0.1));
  EXPECT_THROW(DifferentialIk(model, {.site = "tool"}), tb::Error);
  EXPECT_THROW(DifferentialIk(model, {.damping = -1.0}), tb::Error);
  std::vector<double> wrong(4, 0.0);
  EXPECT_THROW((void)ik.Solve({0.3, 0, 0.2, 0, 0, 0, 1}, wrong), tb::Error);
}

TEST_F(IkTest, LeavesTheSimulatedDataAlone) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  Data data(model);
  DifferentialIk ik(model, {});
  ik.SetBackground(data);
  const std::vector<double> qpos_before(data.qpos().begin(), data.qpos().end());
  std::vector<double> q(5, 0.0);
  (void)ik.Solve({0.3, 0.1, 0.15, 0, 0.7071, 0, 0.7071}, q);
  EXPECT_EQ(std::vector<double>(data.qpos().begin(), data.qpos().end()), qpos_before);
}

}  // namespace
}  // namespace tb::sim
