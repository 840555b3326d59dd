// Tests of tb::kinematics without MuJoCo: URDF loading (order, stored values, every error path), forward
// kinematics against closed forms and the SO-101 reference table, and Jacobians against finite differences.
// The cross-check against MuJoCo's own kinematics is in mujoco_crosscheck_test.cc.

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/kinematics/forward_kinematics.h"
#include "retarget/kinematics/model.h"

namespace tb::kin {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// Closed forms are exact up to round-off.
constexpr double kFkTolM = 1e-9;
constexpr double kFkTolRot = 1e-9;
// The SO-101 reference table below and upstream's test values are printed with 6 decimals.
constexpr double kReferenceTol = 1e-6;
// Central differences with step kFdStep: truncation ~ h^2 * |q'''| ~ 1e-13, round-off ~ 1e-16 / h ~ 1e-10.
constexpr double kFdStep = 1e-6;
constexpr double kJacobianTol = 1e-8;
constexpr unsigned kSeed = 20240611;  // fixed: the random configurations are the same on every run
constexpr int kRandomConfigurations = 200;

std::string DataFile(const std::string& name) { return std::string(TB_SOURCE_DIR) + "/tests/data/" + name; }
std::string LeaderScene() { return std::string(TB_SOURCE_DIR) + "/scenes/so101_leader.urdf"; }

// Writes `text` to a fresh file under the test temporary directory and returns its path.
std::string WriteTempFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "tb_kinematics_" + name;
  std::ofstream(path) << text;
  return path;
}

// A one-joint robot around `joint_xml`, for the error paths.
std::string OneJointUrdf(const std::string& joint_xml) {
  return R"(<?xml version="1.0"?>
<robot name="one_joint">
  <link name="world"/>
  <link name="body"/>
)" + joint_xml + "\n</robot>\n";
}

// Uniform samples within the joint limits; continuous joints get two full turns either way.
Eigen::VectorXd RandomConfiguration(const Model& model, std::mt19937& rng) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(model.num_joints()));
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    double lower = model.lower_limits()[i];
    double upper = model.upper_limits()[i];
    if (!std::isfinite(lower)) lower = -2.0 * std::numbers::pi;
    if (!std::isfinite(upper)) upper = 2.0 * std::numbers::pi;
    q[i] = std::uniform_real_distribution<double>(lower, upper)(rng);
  }
  return q;
}

Eigen::Matrix3d Rz(double angle) { return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d Ry(double angle) { return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

double MaxAbsDiff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).cwiseAbs().maxCoeff(); }

// A pose as an Eigen vector, to compare it like the rest.
Eigen::Map<const Eigen::Matrix<double, 7, 1>> AsVector(const Pose& pose) {
  return Eigen::Map<const Eigen::Matrix<double, 7, 1>>(pose.data());
}

// ---------------------------------------------------------------------------------------------------------------
// Loading

TEST(KinematicsModelTest, So101JointsAndLinksAreInTreeOrder) {
  const Model model = Model::FromUrdfFile(DataFile("so101_new_calib.urdf"));
  // The file lists joints from the gripper down to the base and urdfdom keeps them alphabetically; the model
  // walks the tree from base_link.
  EXPECT_THAT(model.joint_names(),
              ElementsAre("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll", "gripper"));
  // gripper_link's children in file order: gripper_frame_joint comes before gripper (urdfdom has them reversed).
  EXPECT_THAT(model.link_names(),
              ElementsAre("base_link", "shoulder_link", "upper_arm_link", "lower_arm_link", "wrist_link",
                          "gripper_link", "gripper_frame_link", "moving_jaw_so101_v1_link"));
  EXPECT_EQ(model.num_joints(), 6u);
  EXPECT_EQ(model.num_links(), 8u);
  EXPECT_EQ(model.all_joints().size(), 7u);
  EXPECT_EQ(model.source(), DataFile("so101_new_calib.urdf"));
  EXPECT_EQ(model.root_link(), model.FindLink("base_link"));
}

TEST(KinematicsModelTest, So101StoresLimitsAxesAndOrigins) {
  const Model model = Model::FromUrdfFile(DataFile("so101_new_calib.urdf"));
  const Joint& wrist_roll = model.joint(model.FindJoint("wrist_roll"));
  EXPECT_EQ(wrist_roll.type, JointType::kRevolute);
  EXPECT_EQ(wrist_roll.lower, -2.74385);
  EXPECT_EQ(wrist_roll.upper, 2.84121);
  EXPECT_EQ(wrist_roll.velocity_limit, 10.0);
  EXPECT_EQ(wrist_roll.effort_limit, 10.0);
  EXPECT_EQ(wrist_roll.axis_J, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(wrist_roll.q_index, JointIndex{4});
  EXPECT_EQ(model.link_name(wrist_roll.parent), "wrist_link");
  EXPECT_EQ(model.link_name(wrist_roll.child), "gripper_link");
  EXPECT_LT(MaxAbsDiff(wrist_roll.X_PJ.translation(), Eigen::Vector3d(5.55112e-17, -0.0611, 0.0181)), 1e-15);
  // rpy = (r, p, y) means R = Rz(y) Ry(p) Rx(r).
  const Eigen::Matrix3d R_expected = (Eigen::AngleAxisd(3.14159, Eigen::Vector3d::UnitZ()) *
                                      Eigen::AngleAxisd(0.0486795, Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(1.5708, Eigen::Vector3d::UnitX()))
                                         .toRotationMatrix();
  EXPECT_LT(MaxAbsDiff(wrist_roll.X_PJ.linear(), R_expected), 1e-12);

  const Joint& frame_joint = model.parent_joint(model.FindLink("gripper_frame_link"));
  EXPECT_EQ(frame_joint.name, "gripper_frame_joint");
  EXPECT_EQ(frame_joint.type, JointType::kFixed);
  EXPECT_FALSE(frame_joint.q_index.has_value());
  EXPECT_EQ(frame_joint.axis_J, Eigen::Vector3d::Zero());
  EXPECT_LT(MaxAbsDiff(frame_joint.X_PJ.translation(), Eigen::Vector3d(-0.0079, -0.000218121, -0.0981274)), 1e-15);

  Eigen::VectorXd lower(6), upper(6);
  lower << -1.91986, -1.74533, -1.69, -1.65806, -2.74385, -0.174533;
  upper << 1.91986, 1.74533, 1.69, 1.65806, 2.84121, 1.74533;
  EXPECT_EQ(model.lower_limits(), lower);
  EXPECT_EQ(model.upper_limits(), upper);
}

TEST(KinematicsModelTest, LeaderSceneHasTheFollowerKinematics) {
  const Model follower = Model::FromUrdfFile(DataFile("so101_new_calib.urdf"));
  const Model leader = Model::FromUrdfFile(LeaderScene());
  EXPECT_EQ(leader.joint_names(), follower.joint_names());
  EXPECT_EQ(leader.link_names(), follower.link_names());
  ASSERT_EQ(leader.all_joints().size(), follower.all_joints().size());
  for (std::size_t k = 0; k < leader.all_joints().size(); ++k) {
    const Joint& a = leader.all_joints()[k];
    const Joint& b = follower.all_joints()[k];
    SCOPED_TRACE(a.name);
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.type, b.type);
    EXPECT_EQ(a.parent, b.parent);
    EXPECT_EQ(a.X_PJ.matrix(), b.X_PJ.matrix());  // the same numbers parse to the same bits
    EXPECT_EQ(a.axis_J, b.axis_J);
    EXPECT_EQ(a.lower, b.lower);
    EXPECT_EQ(a.upper, b.upper);
  }
  EXPECT_TRUE(leader.HasLink("gripper_frame_link"));
}

TEST(KinematicsModelTest, ChildrenAreVisitedInFileOrderNotAlphabetically) {
  const Model model = Model::FromUrdfFile(DataFile("branched_mixed.urdf"));
  EXPECT_THAT(model.joint_names(), ElementsAre("z_arm", "slide", "spin", "elbow_y", "a_side"));
  EXPECT_THAT(model.link_names(),
              ElementsAre("base", "arm", "carriage", "mount_link", "rotor", "forearm", "tool", "side_link"));
  EXPECT_EQ(model.joint(model.FindJoint("slide")).type, JointType::kPrismatic);
  EXPECT_EQ(model.joint(model.FindJoint("spin")).type, JointType::kContinuous);
  EXPECT_EQ(model.parent_joint(model.FindLink("mount_link")).type, JointType::kFixed);
}

TEST(KinematicsModelTest, AxesAreNormalisedAndContinuousJointsUnlimited) {
  const Model model = Model::FromUrdfFile(DataFile("branched_mixed.urdf"));
  const Joint& slide = model.joint(model.FindJoint("slide"));
  EXPECT_LT(MaxAbsDiff(slide.axis_J, Eigen::Vector3d(1.0, 1.0, 0.0) / std::sqrt(2.0)), 1e-15);
  EXPECT_EQ(slide.lower, -0.05);
  EXPECT_EQ(slide.upper, 0.2);
  EXPECT_EQ(slide.velocity_limit, 0.5);
  EXPECT_EQ(slide.effort_limit, 20.0);
  const Joint& spin = model.joint(model.FindJoint("spin"));
  EXPECT_NEAR(spin.axis_J.norm(), 1.0, 1e-15);
  EXPECT_EQ(spin.lower, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(spin.upper, std::numeric_limits<double>::infinity());
}

TEST(KinematicsModelTest, ChainsAndParents) {
  const Model model = Model::FromUrdfFile(DataFile("branched_mixed.urdf"));
  const auto names = [&](const std::vector<JointIndex>& chain) {
    std::vector<std::string> out;
    for (JointIndex j : chain) out.push_back(model.joint_names()[j.value]);
    return out;
  };
  EXPECT_THAT(names(model.ChainJoints(model.FindLink("rotor"))), ElementsAre("z_arm", "slide", "spin"));
  EXPECT_THAT(names(model.ChainJoints(model.FindLink("tool"))), ElementsAre("z_arm", "elbow_y"));
  EXPECT_THAT(names(model.ChainJoints(model.FindLink("side_link"))), ElementsAre("a_side"));
  EXPECT_TRUE(model.ChainJoints(model.root_link()).empty());
  EXPECT_EQ(model.parent_link(model.root_link()), std::nullopt);
  EXPECT_EQ(model.parent_link(model.FindLink("rotor")), model.FindLink("mount_link"));
  EXPECT_TRUE(model.HasJoint("spin"));
  EXPECT_FALSE(model.HasJoint("mount"));  // fixed: not in q
  EXPECT_FALSE(model.HasLink("nope"));
}

TEST(KinematicsModelTest, CopiesShareTheirIdentity) {
  const Model model = Model::FromUrdfFile(DataFile("mini_2dof.urdf"));
  const Model copy = model;  // NOLINT(performance-unnecessary-copy-initialization): the copy is the point
  EXPECT_EQ(copy.id(), model.id());
  Data data(model);
  ForwardKinematics(copy, data, Eigen::Vector2d(0.1, 0.2));
  EXPECT_TRUE(data.has_kinematics());
  EXPECT_NE(Model::FromUrdfFile(DataFile("mini_2dof.urdf")).id(), model.id());
}

TEST(KinematicsModelTest, FromUrdfStringMatchesFromUrdfFile) {
  std::ifstream in(DataFile("mini_2dof.urdf"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const Model model = Model::FromUrdfString(text, "inline mini");
  EXPECT_EQ(model.source(), "inline mini");
  EXPECT_THAT(model.joint_names(), ElementsAre("j1", "j2"));
  EXPECT_THAT(model.link_names(), ElementsAre("base", "l1", "tool"));
}

// ---------------------------------------------------------------------------------------------------------------
// Forward kinematics

TEST(ForwardKinematicsTest, Mini2DofMatchesClosedForm) {
  const Model model = Model::FromUrdfFile(DataFile("mini_2dof.urdf"));
  Data data(model);
  const LinkIndex tool = model.FindLink("tool");
  std::mt19937 rng(kSeed);
  for (int n = 0; n < kRandomConfigurations; ++n) {
    const Eigen::VectorXd q = RandomConfiguration(model, rng);
    ForwardKinematics(model, data, q);
    const Eigen::Isometry3d& X_WT = LinkTransform(model, data, tool);
    // The closed form of upstream's test_joint_state_retargeter.py URDF: tool = (0.2 cos j1, 0.2 sin j1, 0.1),
    // R = Rz(j1) Ry(j2).
    EXPECT_LT(MaxAbsDiff(X_WT.translation(), Eigen::Vector3d(0.2 * std::cos(q[0]), 0.2 * std::sin(q[0]), 0.1)),
              kFkTolM);
    EXPECT_LT(MaxAbsDiff(X_WT.linear(), Rz(q[0]) * Ry(q[1])), kFkTolRot);
  }
}

TEST(ForwardKinematicsTest, Mini2DofMatchesUpstreamTestValues) {
  const Model model = Model::FromUrdfFile(DataFile("mini_2dof.urdf"));
  Data data(model);
  const LinkIndex tool = model.FindLink("tool");
  ForwardKinematics(model, data, Eigen::Vector2d(0.0, 0.0));  // test_fk_unit_quaternion_and_shape
  EXPECT_LT(MaxAbsDiff(AsVector(LinkPose(model, data, tool)), AsVector({0.2, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0})),
            kReferenceTol);

  ForwardKinematics(model, data, Eigen::Vector2d(std::numbers::pi / 2, 0.0));  // test_fk_moves_with_joints
  EXPECT_LT(MaxAbsDiff(AsVector(LinkPose(model, data, tool)), AsVector({0.0, 0.2, 0.1, 0.0, 0.0, 0.707107, 0.707107})),
            kReferenceTol);

  ForwardKinematics(model, data, Eigen::Vector2d(0.2, -0.3));  // test_ee_pipeline_action_width
  EXPECT_LT(MaxAbsDiff(AsVector(LinkPose(model, data, tool)),
                       AsVector({0.196013, 0.039734, 0.1, 0.014919, -0.148692, 0.098712, 0.983831})),
            kReferenceTol);
}

struct ReferenceRow {
  double shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll;
  double x, y, z, qw, qx, qy, qz;
};

// gripper_frame_link of so101_new_calib in base_link; quaternion (w, x, y, z). Computed three independent ways that
// agree: a Python URDF FK, an Eigen chain, and MuJoCo 2.2.2's mj_kinematics on TRS' so101_new_calib.xml.
constexpr ReferenceRow kSo101Reference[] = {
    {0, 0, 0, 0, 0, 0.391361, -0.000009, 0.226470, 0.706900, 0.017206, 0.706894, 0.017214},
    {0.5, 0, 0, 0, 0, 0.348202, -0.169018, 0.226469, 0.689183, 0.191560, 0.680662, -0.158212},
    {0, 0.5, 0, 0, 0, 0.404602, -0.000009, 0.058584, 0.510036, 0.020929, 0.859809, 0.012421},
    {0, 0, 0.5, 0, 0, 0.354061, -0.000009, 0.085788, 0.510036, 0.020929, 0.859809, 0.012421},
    {0, 0, 0, 0.5, 0, 0.368082, -0.000009, 0.151099, 0.510036, 0.020929, 0.859809, 0.012421},
    {0, 0, 0, 0, 0.5, 0.391362, -0.003818, 0.227357, 0.689183, -0.158217, 0.689175, -0.158211},
    {0.3, -0.4, 0.6, -0.2, 1.0, 0.328054, -0.096515, 0.205075, 0.573169, -0.226230, 0.669938, -0.414102},
    {0, -1.5708, 1.5708, 0, 0, 0.250792, -0.000010, 0.141899, 0.706900, 0.017206, 0.706894, 0.017214},
};

// Rotations of more than 120° (trace <= 0), where the quaternion's sign is a convention. Upstream emits
// pinocchio::SE3ToXYZQUAT, i.e. Eigen's Quaternion(const Matrix3&): for trace <= 0 the component of the largest
// diagonal entry is the positive one, so qw may be negative. Values from a plain-Python URDF FK of so101_new_calib and
// that branch rule written out by hand (w, x, y, z as above).
constexpr ReferenceRow kSo101ReferenceBeyond120Degrees[] = {
    {0, 0, 0, 1.5, 2.7, 0.2504526, -0.0037037, 0.0760419, -0.0085932, 0.9694973, -0.2425332, 0.0343338},   // qw < 0
    {1.5, 0, 0, 0, 2.5, 0.0587472, -0.3519999, 0.2406004, 0.2785213, 0.3238055, -0.6286088, 0.6499437},     // qw > 0
    {-1.5, 0.5, 0.5, 1.0, -2.5, 0.0433258, 0.1257856, -0.0561998, 0.0933065, 0.4891554, 0.8457997, -0.1914255},
};

void ExpectSo101ReferenceTable(const std::string& path) {
  const Model model = Model::FromUrdfFile(path);
  Data data(model);
  const LinkIndex frame = model.FindLink("gripper_frame_link");
  std::vector<ReferenceRow> rows(std::begin(kSo101Reference), std::end(kSo101Reference));
  rows.insert(rows.end(), std::begin(kSo101ReferenceBeyond120Degrees), std::end(kSo101ReferenceBeyond120Degrees));
  for (const ReferenceRow& row : rows) {
    Eigen::VectorXd q(6);
    q << row.shoulder_pan, row.shoulder_lift, row.elbow_flex, row.wrist_flex, row.wrist_roll, 0.0;
    SCOPED_TRACE(::testing::Message() << "q = " << q.transpose());
    ForwardKinematics(model, data, q);
    const Pose expected = {row.x, row.y, row.z, row.qx, row.qy, row.qz, row.qw};  // our layout: scalar last
    const Pose actual = LinkPose(model, data, frame);
    EXPECT_LT(MaxAbsDiff(AsVector(actual), AsVector(expected)), kReferenceTol) << AsVector(actual).transpose();
  }
}

TEST(ForwardKinematicsTest, So101MatchesReferenceTable) { ExpectSo101ReferenceTable(DataFile("so101_new_calib.urdf")); }

TEST(ForwardKinematicsTest, LeaderSceneMatchesReferenceTable) { ExpectSo101ReferenceTable(LeaderScene()); }

TEST(ForwardKinematicsTest, So101IntermediateOriginsAtZero) {
  const Model model = Model::FromUrdfFile(DataFile("so101_new_calib.urdf"));
  Data data(model);
  ForwardKinematics(model, data, Eigen::VectorXd::Zero(6));
  const auto origin = [&](const char* link) { return LinkTransform(model, data, model.FindLink(link)).translation(); };
  // Intermediate link origins at q = 0, computed the same ways as the reference table.
  EXPECT_LT(MaxAbsDiff(origin("base_link"), Eigen::Vector3d::Zero()), kFkTolM);
  EXPECT_LT(MaxAbsDiff(origin("shoulder_link"), Eigen::Vector3d(0.038835, 0, 0.0624)), kReferenceTol);
  EXPECT_LT(MaxAbsDiff(origin("upper_arm_link"), Eigen::Vector3d(0.069235, -0.018278, 0.1166)), kReferenceTol);
  EXPECT_LT(MaxAbsDiff(origin("lower_arm_link"), Eigen::Vector3d(0.097234, -0.018278, 0.22917)), kReferenceTol);
  EXPECT_LT(MaxAbsDiff(origin("wrist_link"), Eigen::Vector3d(0.232134, -0.018277, 0.23437)), kReferenceTol);
  EXPECT_LT(MaxAbsDiff(origin("gripper_link"), Eigen::Vector3d(0.293234, -0.000177, 0.23437)), kReferenceTol);
}

TEST(ForwardKinematicsTest, PoseIsTheTransformAsScalarLastUnitQuaternion) {
  const Model model = Model::FromUrdfFile(DataFile("branched_mixed.urdf"));
  Data data(model);
  std::mt19937 rng(kSeed);
  bool saw_negative_w = false;
  for (int n = 0; n < kRandomConfigurations; ++n) {
    ForwardKinematics(model, data, RandomConfiguration(model, rng));
    for (std::size_t i = 0; i < model.num_links(); ++i) {
      const Eigen::Isometry3d& X_WB = LinkTransform(model, data, LinkIndex{i});
      const Pose pose = LinkPose(model, data, LinkIndex{i});
      EXPECT_LT(MaxAbsDiff(AsVector(pose).head<3>(), X_WB.translation()), kFkTolM);
      EXPECT_NEAR(AsVector(pose).tail<4>().norm(), 1.0, 1e-12);
      // Upstream's sign (Eigen's Quaternion(const Matrix3&)): qw > 0 when the trace is positive; otherwise the
      // component of the largest diagonal entry is positive and qw takes whichever sign follows.
      const Eigen::Matrix3d& R = X_WB.linear();
      if (R.trace() > 0.0) {
        EXPECT_GT(pose[6], 0.0);
      } else {
        Eigen::Index largest = 0;
        R.diagonal().maxCoeff(&largest);
        EXPECT_GT(pose[3 + static_cast<std::size_t>(largest)], 0.0);
        saw_negative_w = saw_negative_w || pose[6] < 0.0;
      }
      const Eigen::Quaterniond q_WB(pose[6], pose[3], pose[4], pose[5]);
      EXPECT_LT(MaxAbsDiff(q_WB.toRotationMatrix(), X_WB.linear()), kFkTolRot);
    }
  }
  EXPECT_TRUE(saw_negative_w) << "the random configurations never reached a pose whose upstream qw is negative";
}

TEST(ForwardKinematicsTest, PrismaticAndContinuousJointsMoveAsDefined) {
  const Model model = Model::FromUrdfFile(DataFile("branched_mixed.urdf"));
  Data data(model);
  const LinkIndex carriage = model.FindLink("carriage");
  const LinkIndex rotor = model.FindLink("rotor");
  const LinkIndex mount = model.FindLink("mount_link");
  Eigen::VectorXd q(5);
  q << 0.3, 0.02, 0.4, -0.5, 0.1;  // z_arm, slide, spin, elbow_y, a_side
  ForwardKinematics(model, data, q);
  const Eigen::Isometry3d X_WC0 = LinkTransform(model, data, carriage);
  const Eigen::Isometry3d X_WR0 = LinkTransform(model, data, rotor);
  const Eigen::Isometry3d X_WM = LinkTransform(model, data, mount);

  // The slide translates the carriage along its axis (in the carriage frame) without turning it.
  q[1] += 0.1;
  ForwardKinematics(model, data, q);
  const Eigen::Isometry3d& X_WC1 = LinkTransform(model, data, carriage);
  const Eigen::Vector3d axis_W = X_WC0.linear() * model.joint(model.FindJoint("slide")).axis_J;
  EXPECT_LT(MaxAbsDiff(X_WC1.translation(), X_WC0.translation() + 0.1 * axis_W), kFkTolM);
  EXPECT_LT(MaxAbsDiff(X_WC1.linear(), X_WC0.linear()), kFkTolRot);

  // The continuous joint spins the rotor about its axis through the joint origin, and is 2 pi periodic.
  q[1] -= 0.1;
  q[2] += 0.7;
  ForwardKinematics(model, data, q);
  const Joint& spin = model.joint(model.FindJoint("spin"));
  const Eigen::Matrix3d R_expected = X_WM.linear() * spin.X_PJ.linear() *
                                     Eigen::AngleAxisd(0.4 + 0.7, spin.axis_J).toRotationMatrix();
  EXPECT_LT(MaxAbsDiff(LinkTransform(model, data, rotor).linear(), R_expected), kFkTolRot);
  EXPECT_LT(MaxAbsDiff(LinkTransform(model, data, rotor).translation(), X_WR0.translation()), kFkTolM);
  q[2] += 2.0 * std::numbers::pi;
  ForwardKinematics(model, data, q);
  EXPECT_LT(MaxAbsDiff(LinkTransform(model, data, rotor).linear(), R_expected), kFkTolRot);
}

TEST(ForwardKinematicsTest, DataCopiesAreIndependentWorkspaces) {
  const Model model = Model::FromUrdfFile(DataFile("mini_2dof.urdf"));
  Data a(model);
  ForwardKinematics(model, a, Eigen::Vector2d(0.5, 0.0));
  Data b = a;
  ForwardKinematics(model, b, Eigen::Vector2d(-0.5, 0.0));
  EXPECT_NEAR(LinkTransform(model, a, LinkIndex{2}).translation().y(), 0.2 * std::sin(0.5), kFkTolM);
  EXPECT_NEAR(LinkTransform(model, b, LinkIndex{2}).translation().y(), -0.2 * std::sin(0.5), kFkTolM);
}

// ---------------------------------------------------------------------------------------------------------------
// Jacobians

// Central differences of every link's position and orientation: the linear rows against d p_WB / dq, the angular
// rows against the rotation vector of R_WB(q + h) R_WB(q - h)^T divided by 2h.
void ExpectJacobianMatchesFiniteDifferences(const std::string& path) {
  const Model model = Model::FromUrdfFile(path);
  Data data(model);
  Data plus(model);
  Data minus(model);
  const auto nq = static_cast<Eigen::Index>(model.num_joints());
  Eigen::MatrixXd J(6, nq);
  std::mt19937 rng(kSeed);
  for (int n = 0; n < kRandomConfigurations / 4; ++n) {
    const Eigen::VectorXd q = RandomConfiguration(model, rng);
    ForwardKinematics(model, data, q);
    for (std::size_t i = 0; i < model.num_links(); ++i) {
      const LinkIndex link{i};
      LinkJacobian(model, data, link, J);
      Eigen::MatrixXd J_fd(6, nq);
      for (Eigen::Index j = 0; j < nq; ++j) {
        Eigen::VectorXd q_plus = q, q_minus = q;
        q_plus[j] += kFdStep;
        q_minus[j] -= kFdStep;
        ForwardKinematics(model, plus, q_plus);
        ForwardKinematics(model, minus, q_minus);
        const Eigen::Isometry3d& X_plus = LinkTransform(model, plus, link);
        const Eigen::Isometry3d& X_minus = LinkTransform(model, minus, link);
        J_fd.block<3, 1>(0, j) = (X_plus.translation() - X_minus.translation()) / (2.0 * kFdStep);
        const Eigen::AngleAxisd turn(X_plus.linear() * X_minus.linear().transpose());
        J_fd.block<3, 1>(3, j) = turn.angle() * turn.axis() / (2.0 * kFdStep);
      }
      EXPECT_LT(MaxAbsDiff(J, J_fd), kJacobianTol) << model.link_name(link) << " at q = " << q.transpose() << "\n"
                                                   << J << "\nfinite differences:\n" << J_fd;
    }
  }
}

TEST(JacobianTest, So101MatchesFiniteDifferences) {
  ExpectJacobianMatchesFiniteDifferences(DataFile("so101_new_calib.urdf"));
}

TEST(JacobianTest, BranchedMixedMatchesFiniteDifferences) {
  ExpectJacobianMatchesFiniteDifferences(DataFile("branched_mixed.urdf"));
}

TEST(JacobianTest, Mini2DofMatchesClosedForm) {
  const Model model = Model::FromUrdfFile(DataFile("mini_2dof.urdf"));
  Data data(model);
  const double j1 = 0.7;
  ForwardKinematics(model, data, Eigen::Vector2d(j1, -0.4));
  Jacobian expected(6, 2);
  // d/dj1 of (0.2 cos j1, 0.2 sin j1, 0.1); j2 turns the tool about its own origin; axes z and Rz(j1) y.
  expected.col(0) << -0.2 * std::sin(j1), 0.2 * std::cos(j1), 0.0, 0.0, 0.0, 1.0;
  expected.col(1) << 0.0, 0.0, 0.0, -std::sin(j1), std::cos(j1), 0.0;
  EXPECT_LT(MaxAbsDiff(LinkJacobian(model, data, model.FindLink("tool")), expected), kFkTolM);
}

TEST(JacobianTest, ColumnsOffTheChainAreZero) {
  const Model model = Model::FromUrdfFile(DataFile("branched_mixed.urdf"));
  Data data(model);
  std::mt19937 rng(kSeed);
  ForwardKinematics(model, data, RandomConfiguration(model, rng));
  const Jacobian J_side = LinkJacobian(model, data, model.FindLink("side_link"));
  const Eigen::Index a_side = static_cast<Eigen::Index>(model.FindJoint("a_side").value);
  for (Eigen::Index j = 0; j < J_side.cols(); ++j) {
    if (j != a_side) {
      EXPECT_EQ(J_side.col(j).cwiseAbs().maxCoeff(), 0.0) << "column " << j;
    }
  }
  EXPECT_GT(J_side.col(a_side).norm(), 0.5);  // the unit axis at least
  EXPECT_EQ(LinkJacobian(model, data, model.root_link()), Jacobian::Zero(6, 5));
}

TEST(JacobianTest, PrismaticColumnIsTheWorldAxis) {
  const Model model = Model::FromUrdfFile(DataFile("branched_mixed.urdf"));
  Data data(model);
  std::mt19937 rng(kSeed);
  ForwardKinematics(model, data, RandomConfiguration(model, rng));
  const LinkIndex rotor = model.FindLink("rotor");
  const JointIndex slide = model.FindJoint("slide");
  const Jacobian J = LinkJacobian(model, data, rotor);
  const Eigen::Vector3d axis_W =
      LinkTransform(model, data, model.FindLink("carriage")).linear() * model.joint(slide).axis_J;
  const auto column = static_cast<Eigen::Index>(slide.value);
  EXPECT_LT(MaxAbsDiff(J.col(column).head<3>(), axis_W), kFkTolM);
  EXPECT_EQ(J.col(column).tail<3>(), Eigen::Vector3d::Zero());
}

// ---------------------------------------------------------------------------------------------------------------
// Errors: each message names the file (or model) and the element, and lists the choices where there are any.

TEST(KinematicsErrorTest, MissingFile) {
  const std::string path = ::testing::TempDir() + "tb_kinematics_does_not_exist.urdf";
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(HasSubstr("cannot read URDF file '" + path + "': no such file")));
}

TEST(KinematicsErrorTest, DirectoryIsNotAFile) {
  const std::string path = std::filesystem::path(::testing::TempDir()).string();
  EXPECT_THAT([&] { Model::FromUrdfFile(path); }, ThrowsMessage<tb::Error>(HasSubstr("it is a folder, not a file")));
}

TEST(KinematicsErrorTest, MalformedXml) {
  const std::string path = WriteTempFile("malformed.urdf", "<robot name=\"r\"><link name=\"a\"></robot>");
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(HasSubstr("URDF file '" + path + "': not well-formed XML (line 1")));
}

TEST(KinematicsErrorTest, XmlWithoutRobot) {
  const std::string path = WriteTempFile("no_robot.urdf", "<?xml version=\"1.0\"?>\n<model name=\"m\"/>\n");
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(HasSubstr("URDF file '" + path + "': not a URDF: there is no <robot> element")));
}

TEST(KinematicsErrorTest, UrdfdomRejectionCarriesItsReason) {
  const std::string path = WriteTempFile("bad_child.urdf", OneJointUrdf(R"(
  <joint name="j" type="revolute">
    <parent link="world"/><child link="missing_link"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>)"));
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("URDF file '" + path + "': not a valid URDF (urdfdom: "),
                                             HasSubstr("child link [missing_link] of joint [j] not found"))));
}

TEST(KinematicsErrorTest, RevoluteWithoutLimits) {
  const std::string path = WriteTempFile("no_limit.urdf", OneJointUrdf(R"(
  <joint name="hinge" type="revolute"><parent link="world"/><child link="body"/></joint>)"));
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr(path), HasSubstr("Joint [hinge]"), HasSubstr("limits"))));
}

TEST(KinematicsErrorTest, FloatingJoint) {
  const std::string path = WriteTempFile("floating.urdf", OneJointUrdf(R"(
  <joint name="free" type="floating"><parent link="world"/><child link="body"/></joint>)"));
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(HasSubstr("URDF file '" + path +
                                                 "': joint 'free' (world -> body) is floating (6 DOF)")));
}

TEST(KinematicsErrorTest, PlanarJoint) {
  const std::string path = WriteTempFile("planar.urdf", OneJointUrdf(R"(
  <joint name="table" type="planar"><parent link="world"/><child link="body"/><axis xyz="0 0 1"/></joint>)"));
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("URDF file '" + path + "': joint 'table' (world -> body) "
                                                       "is planar (3 DOF)"),
                                             HasSubstr("multi-DOF joints are not supported"))));
}

TEST(KinematicsErrorTest, MultiDofJointType) {
  const std::string path = WriteTempFile("spherical.urdf", OneJointUrdf(R"(
  <joint name="ball" type="spherical"><parent link="world"/><child link="body"/></joint>)"));
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("URDF file '" + path + "': joint 'ball' (line 6) has type "
                                                       "'spherical'"),
                                             HasSubstr("multi-DOF joints are not supported"),
                                             HasSubstr("[revolute, continuous, prismatic, fixed]"))));
}

TEST(KinematicsErrorTest, MimicJoint) {
  const std::string path = WriteTempFile("mimic.urdf", R"(<?xml version="1.0"?>
<robot name="mimic">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="leader" type="revolute"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="follower" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="leader" multiplier="-1"/></joint>
</robot>
)");
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("URDF file '" + path + "': joint 'follower' (a -> b) mimics "
                                                       "joint 'leader'"),
                                             HasSubstr("mimic joints are not supported"))));
}

// With UrdfOptions::allow_mimic_joints the mimic joint stays a movable joint (pinocchio's view) and its coupling is
// recorded, URDF defaults included (multiplier 1, offset 0); forward kinematics does not apply it.
TEST(KinematicsModelTest, MimicJointsAreKeptWhenAllowed) {
  const std::string urdf = R"(<?xml version="1.0"?>
<robot name="mimic">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/>
  <joint name="leader" type="revolute"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="follower" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="leader" multiplier="-0.5" offset="0.25"/></joint>
  <joint name="plain" type="revolute"><parent link="b"/><child link="c"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="leader"/></joint>
</robot>
)";
  const Model model = Model::FromUrdfString(urdf, "mimic.urdf", UrdfOptions{.allow_mimic_joints = true});
  ASSERT_THAT(model.joint_names(), ElementsAre("leader", "follower", "plain"));
  EXPECT_FALSE(model.joint(JointIndex{0}).mimic.has_value());
  const std::optional<JointMimic>& follower = model.joint(JointIndex{1}).mimic;
  ASSERT_TRUE(follower.has_value());
  EXPECT_EQ(follower->joint, "leader");
  EXPECT_EQ(follower->multiplier, -0.5);
  EXPECT_EQ(follower->offset, 0.25);
  const std::optional<JointMimic>& plain = model.joint(JointIndex{2}).mimic;
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(plain->multiplier, 1.0);
  EXPECT_EQ(plain->offset, 0.0);
  // Without the option the same text is refused, as before.
  EXPECT_THAT([&] { Model::FromUrdfString(urdf, "mimic.urdf"); },
              ThrowsMessage<tb::Error>(HasSubstr("mimic joints are not supported")));
}

TEST(KinematicsErrorTest, MimicOfAnUnknownJoint) {
  const std::string urdf = R"(<?xml version="1.0"?>
<robot name="mimic">
  <link name="base"/><link name="a"/>
  <joint name="follower" type="revolute"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="nobody"/></joint>
</robot>
)";
  EXPECT_THAT([&] { Model::FromUrdfString(urdf, "mimic.urdf", UrdfOptions{.allow_mimic_joints = true}); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("model 'mimic.urdf': joint 'follower' mimics 'nobody', which "
                                                       "is not another movable joint"),
                                             HasSubstr("[follower]"))));
}

TEST(KinematicsErrorTest, ZeroAxis) {
  const std::string path = WriteTempFile("zero_axis.urdf", OneJointUrdf(R"(
  <joint name="slider" type="prismatic"><parent link="world"/><child link="body"/>
    <axis xyz="0 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>)"));
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(HasSubstr("URDF file '" + path + "': joint 'slider' (world -> body) is "
                                                 "prismatic but its <axis> is zero")));
}

TEST(KinematicsErrorTest, LowerLimitAboveUpper) {
  const std::string path = WriteTempFile("inverted_limits.urdf", OneJointUrdf(R"(
  <joint name="hinge" type="revolute"><parent link="world"/><child link="body"/>
    <axis xyz="0 1 0"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>)"));
  EXPECT_THAT([&] { Model::FromUrdfFile(path); },
              ThrowsMessage<tb::Error>(HasSubstr("URDF file '" + path + "': joint 'hinge' (world -> body) has "
                                                 "lower limit 1 > upper limit -1")));
}

TEST(KinematicsErrorTest, UnknownLinkListsTheLinks) {
  const std::string path = DataFile("so101_new_calib.urdf");
  const Model model = Model::FromUrdfFile(path);
  EXPECT_THAT([&] { model.FindLink("gripper_frame"); },
              ThrowsMessage<tb::Error>(HasSubstr(
                  "kin::Model::FindLink(): there is no link named 'gripper_frame' in '" + path +
                  "'; its links are [base_link, shoulder_link, upper_arm_link, lower_arm_link, wrist_link, "
                  "gripper_link, gripper_frame_link, moving_jaw_so101_v1_link]")));
}

TEST(KinematicsErrorTest, UnknownJointListsTheMovableJoints) {
  const Model model = Model::FromUrdfFile(DataFile("so101_new_calib.urdf"));
  EXPECT_THAT([&] { model.FindJoint("elbow"); },
              ThrowsMessage<tb::Error>(HasSubstr("no movable joint named 'elbow' in '" + model.source() +
                                                 "'; its movable joints are [shoulder_pan, shoulder_lift, "
                                                 "elbow_flex, wrist_flex, wrist_roll, gripper]")));
  EXPECT_THAT([&] { model.FindJoint("gripper_frame_joint"); },
              ThrowsMessage<tb::Error>(HasSubstr("(it is a fixed joint, which has no position in q)")));
}

TEST(KinematicsErrorTest, OutOfRangeIndices) {
  const Model model = Model::FromUrdfFile(DataFile("mini_2dof.urdf"));
  EXPECT_THAT([&] { model.joint(JointIndex{2}); },
              ThrowsMessage<tb::Error>(HasSubstr("joint index 2 is out of range")));
  EXPECT_THAT([&] { model.parent_link(LinkIndex{3}); },
              ThrowsMessage<tb::Error>(HasSubstr("link index 3 is out of range")));
  EXPECT_THAT([&] { model.parent_joint(model.root_link()); },
              ThrowsMessage<tb::Error>(HasSubstr("link 'base' is the root")));
  Data data(model);
  ForwardKinematics(model, data, Eigen::Vector2d::Zero());
  EXPECT_THAT([&] { LinkPose(model, data, LinkIndex{3}); },
              ThrowsMessage<tb::Error>(HasSubstr("kin::LinkTransform(): link index 3 is out of range")));
}

TEST(KinematicsErrorTest, WrongConfigurationSize) {
  const Model model = Model::FromUrdfFile(DataFile("so101_new_calib.urdf"));
  Data data(model);
  EXPECT_THAT([&] { ForwardKinematics(model, data, Eigen::VectorXd::Zero(5)); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("kin::ForwardKinematics(): q has the wrong size: expected 6, "
                                                       "got 5"),
                                             HasSubstr("[shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, "
                                                       "wrist_roll, gripper]"))));
}

TEST(KinematicsErrorTest, NonFiniteConfiguration) {
  const Model model = Model::FromUrdfFile(DataFile("so101_new_calib.urdf"));
  Data data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  q[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { ForwardKinematics(model, data, q); },
              ThrowsMessage<tb::Error>(HasSubstr("q[2] (joint 'elbow_flex') is nan; expected a finite value")));
  EXPECT_FALSE(data.has_kinematics());
}

TEST(KinematicsErrorTest, DataFromAnotherModel) {
  const Model model = Model::FromUrdfFile(DataFile("mini_2dof.urdf"));
  const Model other = Model::FromUrdfFile(DataFile("mini_2dof.urdf"));
  Data data(other);
  EXPECT_THAT([&] { ForwardKinematics(model, data, Eigen::Vector2d::Zero()); },
              ThrowsMessage<tb::Error>(HasSubstr("kin::ForwardKinematics(): this kin::Data was made for a different "
                                                 "model than '" + model.source() + "'")));
  ForwardKinematics(other, data, Eigen::Vector2d::Zero());
  EXPECT_THAT([&] { LinkJacobian(model, data, LinkIndex{2}); },
              ThrowsMessage<tb::Error>(HasSubstr("kin::LinkJacobian(): this kin::Data was made for a different")));
}

TEST(KinematicsErrorTest, QueryBeforeForwardKinematics) {
  const Model model = Model::FromUrdfFile(DataFile("mini_2dof.urdf"));
  const Data data(model);
  EXPECT_THAT([&] { LinkPose(model, data, LinkIndex{2}); },
              ThrowsMessage<tb::Error>(HasSubstr("kin::LinkTransform(): call ForwardKinematics(model, data, q) first")));
}

TEST(KinematicsErrorTest, WrongJacobianSize) {
  const Model model = Model::FromUrdfFile(DataFile("so101_new_calib.urdf"));
  Data data(model);
  ForwardKinematics(model, data, Eigen::VectorXd::Zero(6));
  Eigen::MatrixXd J(6, 5);
  EXPECT_THAT([&] { LinkJacobian(model, data, LinkIndex{6}, J); },
              ThrowsMessage<tb::Error>(HasSubstr("kin::LinkJacobian(): the Jacobian has the wrong size: expected "
                                                 "6 x 6, got 6 x 5")));
}

TEST(KinematicsErrorTest, HandBuiltModelIsValidated) {
  Joint joint;
  joint.name = "j";
  joint.type = JointType::kRevolute;
  joint.parent = LinkIndex{0};
  joint.child = LinkIndex{1};
  joint.axis_J = Eigen::Vector3d(0.0, 0.0, 2.0);
  EXPECT_THAT([&] { Model("hand-built", {"a", "b"}, {joint}); },
              ThrowsMessage<tb::Error>(HasSubstr("model 'hand-built': joint 'j' needs a unit axis, got norm 2")));
  joint.axis_J = Eigen::Vector3d::UnitZ();
  EXPECT_THAT([&] { Model("hand-built", {"a", "a"}, {joint}); },
              ThrowsMessage<tb::Error>(HasSubstr("link 'a' appears twice")));
  EXPECT_THAT([&] { Model("hand-built", {"a", "b", "c"}, {joint}); },
              ThrowsMessage<tb::Error>(HasSubstr("expected 2 joints (one per non-root link), got 1")));
  joint.child = LinkIndex{2};
  EXPECT_THAT([&] { Model("hand-built", {"a", "b"}, {joint}); },
              ThrowsMessage<tb::Error>(HasSubstr("joint 'j' must have child link 1 ('b'), got 2")));
  joint.child = LinkIndex{1};
  joint.X_PJ.linear() *= 2.0;
  EXPECT_THAT([&] { Model("hand-built", {"a", "b"}, {joint}); },
              ThrowsMessage<tb::Error>(HasSubstr("joint 'j' has an origin that is not a rigid transform")));
  joint.X_PJ.setIdentity();
  joint.lower = -1.0;
  joint.upper = 1.0;
  const Model model("hand-built", {"a", "b"}, {joint});
  EXPECT_EQ(model.joint(JointIndex{0}).q_index, JointIndex{0});
}

}  // namespace
}  // namespace tb::kin
