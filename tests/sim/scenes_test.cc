// The scenes: both load on MuJoCo 2.2.2 without warnings; the SO-101 follower's "ee" site equals our URDF
// kinematics' gripper_frame_link; the gain presets set the actuator parameters of TRS' so101_new_calib.xml (before
// and after PR #141) and MuJoCo Menagerie's robotstudio_so101; kp998 holds a static target; the ghost leader
// follows the leader's joints and leaves the dynamics alone.

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include "retarget/kinematics/forward_kinematics.h"
#include "retarget/kinematics/model.h"
#include "sim/mujoco/actuators.h"
#include "sim/mujoco/ghost.h"
#include "sim/mujoco/ik.h"
#include "sim/mujoco/joint_action.h"
#include "sim/mujoco/model.h"
#include "retarget/core/error.h"
#include "tests/sim/sim_test_util.h"

namespace tb::sim {
namespace {

using testing::Repo;
using testing::SimTest;

constexpr double kSiteTolM = 1e-6;       // site position vs URDF FK, m
constexpr double kSiteTolQuat = 1e-6;    // quaternion components
constexpr int kConfigurations = 500;
constexpr unsigned kSeed = 4242;

const std::vector<std::string> kSo101Joints = {"shoulder_pan", "shoulder_lift", "elbow_flex",
                                               "wrist_flex",   "wrist_roll",    "gripper"};

using SceneTest = SimTest;

TEST_F(SceneTest, BothScenesLoadWithoutWarnings) {
  ASSERT_EQ(MujocoVersion(), 222);
  for (const std::string& scene : {testing::kSo101Scene, testing::kPandaScene}) {
    SCOPED_TRACE(scene);
    const Model model = Model::FromFile(Repo(scene));
    EXPECT_TRUE(model.load_warning().empty()) << model.load_warning();
    EXPECT_TRUE(model.FindId("site", "ee").has_value());
    for (const char* camera : {"front", "side", "top"}) EXPECT_TRUE(model.FindId("camera", camera).has_value());
    Data data(model);
    for (int i = 0; i < 200; ++i) Step(model, data);
    EXPECT_FALSE(TakeWarnings(data).any());
  }
  const Model panda = Model::FromFile(Repo(testing::kPandaScene));
  EXPECT_EQ(ActuatorMap(panda).size(), 8u);
  EXPECT_EQ(DifferentialIk(panda, {}).num_joints(), 7u);
}

TEST_F(SceneTest, So101SiteMatchesUrdfGripperFrame) {
  const kin::Model urdf = kin::Model::FromUrdfFile(Repo("scenes/so101_leader.urdf"));
  kin::Data fk(urdf);
  const kin::LinkIndex ee_link = urdf.FindLink("gripper_frame_link");
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  Data data(model);
  const mjModel* m = model.raw();
  mjData* d = data.raw();
  const int site = *model.FindId("site", "ee");

  // Joint limits are the URDF's too.
  const ActuatorMap actuators(model);
  for (const std::string& name : urdf.joint_names()) {
    const kin::Joint& joint = urdf.joint(urdf.FindJoint(name));
    const JointActuator& entry = actuators.Get(name);
    EXPECT_EQ(entry.joint_lower, joint.lower) << name;
    EXPECT_EQ(entry.joint_upper, joint.upper) << name;
    EXPECT_EQ(entry.ctrl_lower, joint.lower) << name;
    EXPECT_EQ(entry.ctrl_upper, joint.upper) << name;
  }

  std::mt19937 rng(kSeed);
  Eigen::VectorXd q(static_cast<Eigen::Index>(urdf.num_joints()));
  double worst_position = 0.0, worst_quat = 0.0;
  for (int n = 0; n < kConfigurations; ++n) {
    for (std::size_t i = 0; i < urdf.num_joints(); ++i) {
      const kin::Joint& joint = urdf.joint(kin::JointIndex{i});
      const double value = std::uniform_real_distribution<double>(joint.lower, joint.upper)(rng);
      q[static_cast<Eigen::Index>(i)] = value;
      d->qpos[actuators.Get(joint.name).qpos_address.value] = value;
    }
    kin::ForwardKinematics(urdf, fk, q);
    mj_kinematics(m, d);
    const kin::Pose pose = kin::LinkPose(urdf, fk, ee_link);  // x y z qx qy qz qw
    mjtNum quat[4];
    mju_mat2Quat(quat, d->site_xmat + 9 * site);
    for (int i = 0; i < 3; ++i) worst_position = std::max(worst_position, std::abs(pose[i] - d->site_xpos[3 * site + i]));
    const std::array<double, 4> ours = {pose[6], pose[3], pose[4], pose[5]};
    double plus = 0.0, minus = 0.0;
    for (int i = 0; i < 4; ++i) {
      plus = std::max(plus, std::abs(ours[static_cast<std::size_t>(i)] - quat[i]));
      minus = std::max(minus, std::abs(ours[static_cast<std::size_t>(i)] + quat[i]));
    }
    worst_quat = std::max(worst_quat, std::min(plus, minus));
  }
  EXPECT_LE(worst_position, kSiteTolM);
  EXPECT_LE(worst_quat, kSiteTolQuat);
  RecordProperty("worst_position_m", std::to_string(worst_position));
  RecordProperty("worst_quaternion", std::to_string(worst_quat));
}

TEST_F(SceneTest, GainPresetsFollowTheReferenceTable) {
  struct Expected {
    const char* preset;
    double kp, damping, kv, force_limit;
  };
  for (const Expected& expected :
       {Expected{"kp998_kv", 998.22, 0.6, 2.731, 3.35}, Expected{"menagerie", 998.22, 0.6, 2.731, 2.94},
        Expected{"kp998", 998.22, 0.6 + 2.731, 0.0, 3.35}, Expected{"kp17.8", 17.8, 0.6, 0.0, 3.35}}) {
    SCOPED_TRACE(expected.preset);
    const Model model = Model::FromFile(Repo(testing::kSo101Scene), {.gain_preset = expected.preset});
    const mjModel* m = model.raw();
    ASSERT_EQ(m->nu, 6);
    for (int a = 0; a < m->nu; ++a) {
      EXPECT_DOUBLE_EQ(m->actuator_gainprm[a * mjNGAIN], expected.kp);
      EXPECT_DOUBLE_EQ(m->actuator_biasprm[a * mjNBIAS + 1], -expected.kp);
      EXPECT_DOUBLE_EQ(m->actuator_biasprm[a * mjNBIAS + 2], -expected.kv);
      EXPECT_EQ(m->actuator_forcelimited[a], 1);
      EXPECT_DOUBLE_EQ(m->actuator_forcerange[2 * a], -expected.force_limit);
      EXPECT_DOUBLE_EQ(m->actuator_forcerange[2 * a + 1], expected.force_limit);
      const int dof = m->jnt_dofadr[m->actuator_trnid[2 * a]];
      EXPECT_DOUBLE_EQ(m->dof_damping[dof], expected.damping);
      EXPECT_DOUBLE_EQ(m->dof_armature[dof], 0.028);
      EXPECT_DOUBLE_EQ(m->dof_frictionloss[dof], 0.052);
    }
  }
  // Without a preset the file compiles with the kp998_kv numbers, the default preset's.
  const Model plain = Model::FromFile(Repo(testing::kSo101Scene));
  const mjModel* m = plain.raw();
  for (int a = 0; a < m->nu; ++a) {
    EXPECT_DOUBLE_EQ(m->actuator_gainprm[a * mjNGAIN], 998.22);
    EXPECT_DOUBLE_EQ(m->actuator_biasprm[a * mjNBIAS + 1], -998.22);
    EXPECT_DOUBLE_EQ(m->actuator_biasprm[a * mjNBIAS + 2], -2.731);
    EXPECT_DOUBLE_EQ(m->actuator_forcerange[2 * a + 1], 3.35);
    EXPECT_DOUBLE_EQ(m->dof_damping[m->jnt_dofadr[m->actuator_trnid[2 * a]]], 0.6);
  }
}

// kp 998.22 saturates at 3.35 N·m / 998.22 ≈ 3.4 mrad of error; gravity on the shoulder is well below 3.35 N·m, so
// after settling the static error is gravity torque / kp: well under a milliradian. 1.5 s settles it.
TEST_F(SceneTest, DefaultPresetHoldsAStaticTarget) {
  constexpr double kHoldTolRad = 2e-3;
  const Model model = Model::FromFile(Repo(testing::kSo101Scene), {.gain_preset = "kp998_kv"});
  Data data(model);
  const JointAction action(model, kSo101Joints);
  const std::array<double, 6> target = {0.3, -0.4, 0.6, -0.2, 1.0, 0.5};
  action.Apply(target, data);
  for (int i = 0; i < 750; ++i) Step(model, data);
  EXPECT_FALSE(TakeWarnings(data).any());
  const ActuatorMap actuators(model);
  for (std::size_t i = 0; i < kSo101Joints.size(); ++i) {
    const double q = data.qpos(actuators.Get(kSo101Joints[i]).qpos_address);
    EXPECT_NEAR(q, target[i], kHoldTolRad) << kSo101Joints[i];
  }
}

TEST_F(SceneTest, GhostFollowsTheLeaderAndLeavesDynamicsAlone) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  Data with_ghost(model);
  Data without_ghost(model);
  GhostPoser ghost(model, kSo101Joints);
  EXPECT_EQ(ghost.num_bodies(), 7u);
  const std::array<double, 6> leader = {0.5, 0.3, -0.4, 0.2, -1.0, 0.8};
  ghost.PoseGhost(leader, with_ghost);
  for (int i = 0; i < 100; ++i) {
    Step(model, with_ghost);
    Step(model, without_ghost);
  }
  for (std::size_t i = 0; i < with_ghost.qpos().size(); ++i) EXPECT_EQ(with_ghost.qpos()[i], without_ghost.qpos()[i]);

  // The ghost's gripper sits where the follower's gripper_link would be at the leader's joints.
  Data posed(model);
  const ActuatorMap actuators(model);
  for (std::size_t i = 0; i < kSo101Joints.size(); ++i) {
    posed.qpos(actuators.Get(kSo101Joints[i]).qpos_address) = leader[i];
  }
  Forward(model, posed);
  Forward(model, with_ghost);
  const int body = *model.FindId("body", "gripper_link");
  const int ghost_body = *model.FindId("body", "ghost_gripper_link");
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(with_ghost.raw()->xpos[3 * ghost_body + k], posed.raw()->xpos[3 * body + k], 1e-12);
  }
  EXPECT_THAT([&] { GhostPoser(model, {"shoulder_pan", "elbow"}); },
              ::testing::ThrowsMessage<tb::Error>(::testing::HasSubstr("elbow")));
}

}  // namespace
}  // namespace tb::sim
