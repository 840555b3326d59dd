// The action adapters: joint targets by name (mapping, clamping, the "lists both sides" error) and task space
// (X_FL and workspace scale, gripper mapping, IK tick on the follower).

#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "sim/mujoco/actuators.h"
#include "sim/mujoco/joint_action.h"
#include "sim/mujoco/model.h"
#include "sim/mujoco/task_action.h"
#include "tests/sim/sim_test_util.h"

namespace tb::sim {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::Repo;
using testing::SimTest;

using ActionTest = SimTest;

TEST_F(ActionTest, JointActionWritesCtrlByNameClamped) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  Data data(model);
  // Action order differs from the actuator order on purpose.
  const JointAction action(model, {"gripper", "shoulder_pan", "elbow_flex"});
  const ActuatorMap actuators(model);
  const std::array<double, 3> values = {0.5, 5.0, std::nan("")};
  const ActionApplyResult result = action.Apply(values, data);
  EXPECT_EQ(result.clamped, 1u);
  EXPECT_EQ(result.non_finite, 1u);
  EXPECT_EQ(data.ctrl(actuators.Get("gripper").actuator_id), 0.5);
  EXPECT_EQ(data.ctrl(actuators.Get("shoulder_pan").actuator_id), 1.91986);
  EXPECT_EQ(data.ctrl(actuators.Get("elbow_flex").actuator_id), 0.0);
  const std::array<double, 2> short_action = {0.0, 0.0};
  EXPECT_THAT([&] { (void)action.Apply(short_action, data); },
              ::testing::ThrowsMessage<tb::Error>(HasSubstr("expected 3, got 2")));
}

TEST_F(ActionTest, TypedAccessorsAddressTheSameElementsAsTheSpans) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  Data data(model);
  const ActuatorMap actuators(model);
  // elbow_flex is not the first actuator, so an offset mistake would show.
  const JointActuator& a = actuators.Get("elbow_flex");
  ASSERT_GT(a.actuator_id.value, 0);
  data.ctrl(a.actuator_id) = 0.25;
  data.qpos(a.qpos_address) = -0.5;
  data.qvel(a.dof_address) = 1.5;
  EXPECT_EQ(data.ctrl()[static_cast<std::size_t>(a.actuator_id.value)], 0.25);
  EXPECT_EQ(data.qpos()[static_cast<std::size_t>(a.qpos_address.value)], -0.5);
  EXPECT_EQ(data.qvel()[static_cast<std::size_t>(a.dof_address.value)], 1.5);
  const Data& view = data;
  EXPECT_EQ(view.ctrl(a.actuator_id), 0.25);
  EXPECT_EQ(view.qpos(a.qpos_address), -0.5);
  EXPECT_EQ(view.qvel(a.dof_address), 1.5);
  EXPECT_EQ(JointAction(model, {"elbow_flex"}).actuator_ids().front(), a.actuator_id);
}

TEST_F(ActionTest, UnmappedLabelsListBothSides) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  EXPECT_THAT([&] { JointAction(model, {"shoulder_pan", "elbow", "jaw"}); },
              ::testing::ThrowsMessage<tb::Error>(AllOf(HasSubstr("[elbow, jaw]"),
                                                        HasSubstr("action labels: [shoulder_pan, elbow, jaw]"),
                                                        HasSubstr("actuated joints: [shoulder_pan, shoulder_lift, "
                                                                  "elbow_flex, wrist_flex, wrist_roll, gripper]"))));
  EXPECT_THAT([&] { JointAction(model, {"gripper", "gripper"}); },
              ::testing::ThrowsMessage<tb::Error>(HasSubstr("twice")));
}

TEST_F(ActionTest, GripperMapsClosednessOntoTheCtrlRange) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  const TaskAction closedness(model, {});
  EXPECT_DOUBLE_EQ(closedness.MapGripper(0.0), 1.74533);    // open = upper end of the jaw's range
  EXPECT_DOUBLE_EQ(closedness.MapGripper(1.0), -0.174533);  // closed = lower end
  EXPECT_DOUBLE_EQ(closedness.MapGripper(0.5), 0.5 * (1.74533 - 0.174533));
  EXPECT_DOUBLE_EQ(closedness.MapGripper(7.0), -0.174533);  // clamped
  const TaskAction signed_input(model, {.gripper_input = GripperInput::kSigned, .gripper_open_at_upper = false});
  EXPECT_DOUBLE_EQ(signed_input.MapGripper(-1.0), -0.174533);
  EXPECT_DOUBLE_EQ(signed_input.MapGripper(1.0), 1.74533);
  EXPECT_DOUBLE_EQ(signed_input.MapGripper(0.0), 0.5 * (1.74533 - 0.174533));
  EXPECT_THAT([&] { TaskAction(model, {.gripper_joint = "claw"}); },
              ::testing::ThrowsMessage<tb::Error>(HasSubstr("claw")));
}

TEST_F(ActionTest, LeaderPoseGoesThroughXflAndScale) {
  const Model model = Model::FromFile(Repo(testing::kPandaScene));
  // L is F turned 90° about z and lifted 0.1 m; leader positions are doubled.
  const double s = std::sqrt(0.5);
  const TaskAction action(model, {.gripper_joint = "finger_joint1", .X_FL = {0.2, 0.0, 0.1, 0, 0, s, s},
                                  .workspace_scale = 2.0});
  const std::array<double, 7> X_LE = {0.1, 0.05, 0.2, 0, 0, 0, 1};
  const Pose X_FT = action.MapLeaderPose(X_LE);
  // p_FT = p_FL + 2 R_z(90°) (0.1, 0.05, 0.2) = (0.2 - 0.1, 0.2, 0.1 + 0.4)
  EXPECT_NEAR(X_FT[0], 0.1, 1e-12);
  EXPECT_NEAR(X_FT[1], 0.2, 1e-12);
  EXPECT_NEAR(X_FT[2], 0.5, 1e-12);
  EXPECT_NEAR(X_FT[5], s, 1e-12);
  EXPECT_NEAR(X_FT[6], s, 1e-12);
  EXPECT_THROW(TaskAction(model, {.gripper_joint = "", .workspace_scale = 0.0}), tb::Error);
}

TEST_F(ActionTest, TaskActionTracksAnEePoseOnTheFollower) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene), {.gain_preset = "kp998_kv"});
  Data data(model);
  TaskAction action(model, {});
  action.Seed(data);
  // A target from a known configuration: the "pan .3, lift -.4, elbow .6, wflex -.2, wroll 1.0" row of the SO-101
  // FK reference table (tests/kinematics/kinematics_test.cc).
  const std::vector<double> q_target = {0.3, -0.4, 0.6, -0.2, 1.0};
  DifferentialIk probe(model, {});
  const Pose X_WT = probe.SitePose(q_target);
  EXPECT_NEAR(X_WT[0], 0.328054, 2e-6);
  EXPECT_NEAR(X_WT[1], -0.096515, 2e-6);
  EXPECT_NEAR(X_WT[2], 0.205075, 2e-6);
  const std::array<double, 8> command = {X_WT[0], X_WT[1], X_WT[2], X_WT[3], X_WT[4], X_WT[5], X_WT[6], 0.25};
  const TaskActionResult result = action.Apply(command, data);
  EXPECT_EQ(result.ik.status, IkStatus::kConverged);
  EXPECT_LE(result.ik.position_error_m, 1e-3);
  EXPECT_LE(result.ik.orientation_error_rad, std::numbers::pi / 180.0);
  for (std::size_t i = 0; i < q_target.size(); ++i) EXPECT_NEAR(action.joint_solution()[i], q_target[i], 1e-3);
  EXPECT_DOUBLE_EQ(result.gripper_ctrl, action.MapGripper(0.25));
  // The follower gets there: 1.5 s of kp998_kv servoing.
  for (int i = 0; i < 750; ++i) Step(model, data);
  EXPECT_FALSE(TakeWarnings(data).any());
  const ActuatorMap actuators(model);
  EXPECT_NEAR(data.qpos(actuators.Get("elbow_flex").qpos_address), 0.6, 3e-3);

  // A non-finite pose holds the arm targets.
  const std::vector<double> ctrl_before(data.ctrl().begin(), data.ctrl().end());
  std::array<double, 8> bad = command;
  bad[0] = std::nan("");
  EXPECT_EQ(action.Apply(bad, data).ik.status, IkStatus::kInvalidTarget);
  EXPECT_EQ(std::vector<double>(data.ctrl().begin(), data.ctrl().end()), ctrl_before);
}

// A Data made for another Model is a bug, not input: one policy everywhere, demand-and-abort (model.h).
TEST(ActionDeathTest, DataOfAnotherModelAborts) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  const Model other = Model::FromFile(Repo(testing::kSo101Scene));
  Data foreign(other);
  const JointAction action(model, {"elbow_flex"});
  const std::array<double, 1> target = {0.1};
  EXPECT_DEATH(action.Apply(target, foreign), "TB_DEMAND\\(data.model_id\\(\\) == model_id_\\) failed");
  EXPECT_DEATH(Step(model, foreign), "TB_DEMAND\\(data.model_id\\(\\) == model.id\\(\\)\\) failed");
}

}  // namespace
}  // namespace tb::sim
