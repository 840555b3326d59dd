// The robot hand as dex-retargeting sees it (retarget/dexhand/hand_kinematics.h) on the shipped LEAP Hand: pinocchio's
// dof order, the FK check table and the Jacobian check values (computed independently, from the URDF XML with
// numpy), Jacobians against finite differences, mimic joints and the dummy free joint.

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/dexhand/hand_kinematics.h"
#include "tests/retarget/dex_test_util.h"

namespace tb::dex {
namespace {

using ::testing::ElementsAre;
using ::testing::ElementsAreArray;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using namespace testing;  // NOLINT: the LEAP fixtures

// The check table is printed with 6 decimals.
constexpr double kTablePositionTol = 1e-6;
// Its Jacobian entries are central differences printed with 6 decimals.
constexpr double kTableJacobianTol = 1e-5;
// Our analytic Jacobian against our own central differences (step 1e-6: truncation ~1e-13, round-off ~1e-10).
constexpr double kFdStep = 1e-6;
constexpr double kFdTol = 1e-8;
constexpr unsigned kSeed = 16;

struct TipRow {
  const ByJointName* q;
  const char* link;
  double x, y, z;
};

// Right hand, base frame, m.
const TipRow kRightTips[] = {
    {&kC0, "thumb_tip_head", 0.021900, 0.174700, 0.015700},   {&kC0, "index_tip_head", 0.019501, 0.045600, 0.228200},
    {&kC0, "middle_tip_head", 0.019501, 0.000200, 0.228100},  {&kC0, "ring_tip_head", 0.019501, -0.045200, 0.228100},
    {&kC1, "thumb_tip_head", 0.143875, 0.083854, 0.043495},   {&kC1, "index_tip_head", 0.127873, 0.045600, 0.080085},
    {&kC1, "middle_tip_head", 0.127873, 0.000200, 0.079985},  {&kC1, "ring_tip_head", 0.127863, -0.045200, 0.079996},
    {&kC2, "thumb_tip_head", 0.132407, 0.061598, 0.072178},   {&kC2, "index_tip_head", 0.104441, 0.045600, 0.040730},
    {&kC2, "middle_tip_head", 0.104441, 0.000200, 0.040630},  {&kC2, "ring_tip_head", 0.104433, -0.045200, 0.040646},
    {&kC3, "thumb_tip_head", 0.108400, 0.040854, 0.083718},   {&kC3, "index_tip_head", 0.066825, 0.036260, 0.216360},
    {&kC3, "middle_tip_head", 0.105690, -0.023380, 0.180709}, {&kC3, "ring_tip_head", 0.122763, -0.073817, 0.132975},
    {&kC4, "thumb_tip_head", 0.055225, 0.047674, -0.053163},  {&kC4, "index_tip_head", -0.056108, 0.113120, 0.148317},
    {&kC4, "middle_tip_head", -0.056108, 0.067720, 0.148217}, {&kC4, "ring_tip_head", -0.056102, 0.022312, 0.148225},
    {&kC0, "thumb_dip", 0.007100, 0.068100, 0.015700},        {&kC0, "dip", 0.019500, 0.060800, 0.144100},
    {&kC0, "dip_2", 0.019500, 0.015400, 0.144000},            {&kC0, "dip_3", 0.019500, -0.030000, 0.144010},
    {&kC3, "thumb_dip", 0.033649, 0.067574, 0.025584},        {&kC3, "dip", 0.027628, 0.059231, 0.144721},
    {&kC3, "dip_2", 0.038879, 0.010329, 0.143847},            {&kC3, "dip_3", 0.049760, -0.038942, 0.140040},
};

// Left hand: mirrored thumb limits, so C1-C3 have mirrored thumb values.
constexpr ByJointName kC1Left = {0,     0.958, 0.6895, 0.838, 0,       0.958,   0.6895, 0.838,
                                 0,     0.958, 0.6895, 0.838, -0.8725, -0.9865, 0.35,   0.27};
constexpr ByJointName kC2Left = {0, 1.2, 1.0, 0.8, 0, 1.2, 1.0, 0.8, 0, 1.2, 1.0, 0.8, -1.0, -0.6, 0.4, 0.6};
constexpr ByJointName kC3Left = {0.10, 0.15, 0.20, 0.25, 0.30, 0.35, 0.40, 0.45,
                                 0.50, 0.55, 0.60, 0.65, -0.70, -0.75, 0.80, 0.85};

const TipRow kLeftTips[] = {
    {&kC0, "thumb_tip_head", 0.009801, -0.172900, 0.012200},     {&kC0, "index_tip_head", 0.008001, -0.046100, 0.224700},
    {&kC0, "middle_tip_head", 0.008001, -0.000700, 0.224700},    {&kC0, "ring_tip_head", 0.008001, 0.044700, 0.224690},
    {&kC1Left, "thumb_tip_head", 0.132163, -0.082307, 0.040494}, {&kC1Left, "index_tip_head", 0.116372, -0.046100, 0.076585},
    {&kC1Left, "middle_tip_head", 0.116372, -0.000700, 0.076585}, {&kC1Left, "ring_tip_head", 0.116362, 0.044700, 0.076586},
    {&kC2Left, "thumb_tip_head", 0.120639, -0.060214, 0.069016}, {&kC2Left, "index_tip_head", 0.092940, -0.046100, 0.037231},
    {&kC2Left, "middle_tip_head", 0.092940, -0.000700, 0.037231}, {&kC2Left, "ring_tip_head", 0.092932, 0.044700, 0.037236},
    {&kC3Left, "thumb_tip_head", 0.096563, -0.039337, 0.080627}, {&kC3Left, "index_tip_head", 0.055325, -0.055440, 0.212860},
    {&kC3Left, "middle_tip_head", 0.094189, -0.024280, 0.177309}, {&kC3Left, "ring_tip_head", 0.111263, 0.016083, 0.129565},
};

void ExpectTable(HandKinematics& hand, const std::vector<TipRow>& rows) {
  for (const TipRow& row : rows) {
    hand.ForwardKinematics(InDofOrder(hand, *row.q));
    const Eigen::Vector3d p = hand.LinkPosition(hand.FindLink(row.link, "test"));
    EXPECT_NEAR(p.x(), row.x, kTablePositionTol) << row.link;
    EXPECT_NEAR(p.y(), row.y, kTablePositionTol) << row.link;
    EXPECT_NEAR(p.z(), row.z, kTablePositionTol) << row.link;
  }
}

TEST(DexHandKinematicsTest, LeapDofOrderIsPinocchios) {
  for (const char* file : {"leap_hand_right.urdf", "leap_hand_left.urdf"}) {
    const HandKinematics hand = HandKinematics::FromUrdfFile(LeapFile(file), /*add_dummy_free_joint=*/false);
    EXPECT_THAT(hand.dof_names(), ElementsAreArray(LeapDofOrder())) << file;
    // kin::Model keeps file order (palm children 1, 5, 9, 12): the mapping is not the identity.
    EXPECT_NE(hand.model().joint_names(), hand.dof_names());
  }
}

TEST(DexHandKinematicsTest, LeapLimitsInDofOrder) {
  const HandKinematics hand = HandKinematics::FromUrdfFile(LeapFile("leap_hand_right.urdf"), false);
  EXPECT_NEAR(hand.lower_limits()[0], -0.314, kTablePositionTol);  // joint 1
  EXPECT_NEAR(hand.upper_limits()[0], 2.23, kTablePositionTol);
  EXPECT_NEAR(hand.lower_limits()[4], -0.349, kTablePositionTol);  // joint 12
  EXPECT_NEAR(hand.upper_limits()[5], 2.443, kTablePositionTol);   // joint 13
  const Eigen::VectorXd midpoints = 0.5 * (hand.lower_limits() + hand.upper_limits());
  const Eigen::VectorXd c1 = InDofOrder(hand, kC1);
  for (Eigen::Index d = 0; d < c1.size(); ++d) EXPECT_NEAR(midpoints[d], c1[d], 1e-12) << hand.dof_names()[d];
}

TEST(DexHandKinematicsTest, RightHandFkTable) {
  HandKinematics hand = HandKinematics::FromUrdfFile(LeapFile("leap_hand_right.urdf"), false);
  ExpectTable(hand, std::vector<TipRow>(std::begin(kRightTips), std::end(kRightTips)));
}

TEST(DexHandKinematicsTest, LeftHandFkTable) {
  HandKinematics hand = HandKinematics::FromUrdfFile(LeapFile("leap_hand_left.urdf"), false);
  ExpectTable(hand, std::vector<TipRow>(std::begin(kLeftTips), std::end(kLeftTips)));
}

TEST(DexHandKinematicsTest, JacobianCheckValuesAtC3) {
  HandKinematics hand = HandKinematics::FromUrdfFile(LeapFile("leap_hand_right.urdf"), false);
  hand.ForwardKinematics(InDofOrder(hand, kC3));
  Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, 16);
  struct Column {
    const char* link;
    const char* joint;
    double x, y, z;
  };
  const Column columns[] = {
      {"index_tip_head", "1", 0.125360, 0, -0.048125},         {"index_tip_head", "0", -0.001530, -0.093044, -0.010125},
      {"index_tip_head", "2", 0.073548, 0.002801, -0.039344},  {"index_tip_head", "3", 0.039631, 0.002085, -0.027000},
      {"thumb_tip_head", "12", 0.004054, -0.086800, 0},        {"thumb_tip_head", "13", 0.052023, -0.043819, -0.063776},
      {"thumb_tip_head", "14", -0.045616, -0.083487, 0.020281}, {"thumb_tip_head", "15", -0.041007, -0.043662, -0.003474},
  };
  for (const Column& c : columns) {
    hand.LinkPositionJacobian(hand.FindLink(c.link, "test"), J);
    const auto d = static_cast<Eigen::Index>(*hand.FindDof(c.joint));
    EXPECT_NEAR(J(0, d), c.x, kTableJacobianTol) << c.link << " / " << c.joint;
    EXPECT_NEAR(J(1, d), c.y, kTableJacobianTol) << c.link << " / " << c.joint;
    EXPECT_NEAR(J(2, d), c.z, kTableJacobianTol) << c.link << " / " << c.joint;
  }
  // Only joints 1, 0, 2, 3 move index_tip_head.
  hand.LinkPositionJacobian(hand.FindLink("index_tip_head", "test"), J);
  for (Eigen::Index d = 4; d < 16; ++d) EXPECT_EQ(J.col(d).norm(), 0.0) << hand.dof_names()[d];
}

TEST(DexHandKinematicsTest, JacobiansMatchFiniteDifferences) {
  HandKinematics hand = HandKinematics::FromUrdfFile(LeapFile("leap_hand_right.urdf"), /*add_dummy_free_joint=*/true);
  std::mt19937 random(kSeed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto n = static_cast<Eigen::Index>(hand.num_dofs());
  Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, n);
  for (int sample = 0; sample < 20; ++sample) {
    Eigen::VectorXd q(n);
    for (Eigen::Index d = 0; d < n; ++d) {
      q[d] = hand.lower_limits()[d] + unit(random) * (hand.upper_limits()[d] - hand.lower_limits()[d]);
    }
    for (const char* link : {"thumb_tip_head", "ring_tip_head", "dip_2", "base"}) {
      const kin::LinkIndex index = hand.FindLink(link, "test");
      hand.ForwardKinematics(q);
      hand.LinkPositionJacobian(index, J);
      for (Eigen::Index d = 0; d < n; ++d) {
        Eigen::VectorXd step = q;
        step[d] += kFdStep;
        hand.ForwardKinematics(step);
        const Eigen::Vector3d plus = hand.LinkPosition(index);
        step[d] -= 2 * kFdStep;
        hand.ForwardKinematics(step);
        const Eigen::Vector3d minus = hand.LinkPosition(index);
        EXPECT_LT(((plus - minus) / (2 * kFdStep) - J.col(d)).norm(), kFdTol) << link << " / " << hand.dof_names()[d];
      }
    }
  }
}

TEST(DexHandKinematicsTest, DummyFreeJointComesFirst) {
  const HandKinematics plain = HandKinematics::FromUrdfFile(LeapFile("leap_hand_right.urdf"), false);
  HandKinematics dummy = HandKinematics::FromUrdfFile(LeapFile("leap_hand_right.urdf"), true);
  ASSERT_EQ(dummy.num_dofs(), plain.num_dofs() + 6);
  EXPECT_THAT(std::vector<std::string>(dummy.dof_names().begin(), dummy.dof_names().begin() + 6),
              ElementsAre("dummy_x_translation_joint", "dummy_y_translation_joint", "dummy_z_translation_joint",
                          "dummy_x_rotation_joint", "dummy_y_rotation_joint", "dummy_z_rotation_joint"));
  EXPECT_THAT(std::vector<std::string>(dummy.dof_names().begin() + 6, dummy.dof_names().end()),
              ElementsAreArray(LeapDofOrder()));
  EXPECT_NEAR(dummy.upper_limits()[0], 5.0, 0.0);
  EXPECT_NEAR(dummy.upper_limits()[3], 2 * std::numbers::pi, 0.0);
  EXPECT_EQ(dummy.model().link_name(dummy.model().root_link()), "dummy_root_link");

  // Translation (0.1, 0.2, 0.3), then a quarter turn about z: the hand's base moves and turns with it.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(22);
  q.head<3>() = Eigen::Vector3d(0.1, 0.2, 0.3);
  q[5] = std::numbers::pi / 2;
  dummy.ForwardKinematics(q);
  const Eigen::Vector3d tip = dummy.LinkPosition(dummy.FindLink("index_tip_head", "test"));
  // C0's index tip (0.019501, 0.0456, 0.2282) turned by +90 deg about z: (-y, x, z).
  EXPECT_NEAR(tip.x(), 0.1 - 0.045600, kTablePositionTol);
  EXPECT_NEAR(tip.y(), 0.2 + 0.019501, kTablePositionTol);
  EXPECT_NEAR(tip.z(), 0.3 + 0.228200, kTablePositionTol);
}

TEST(DexHandKinematicsTest, MimicJointsInDofIndices) {
  const HandKinematics hand = LeapRightWithMimicsKinematics();
  ASSERT_EQ(hand.mimic_joints().size(), 3u);
  const MimicDof& first = hand.mimic_joints()[0];  // dof order: 3 comes before 7 and 11
  EXPECT_EQ(hand.dof_names()[first.dof], "3");
  EXPECT_EQ(hand.dof_names()[first.source_dof], "2");
  EXPECT_EQ(first.multiplier, 0.8);
  EXPECT_EQ(first.offset, 0.05);
  EXPECT_EQ(hand.dof_names()[hand.mimic_joints()[1].dof], "7");
  EXPECT_EQ(hand.dof_names()[hand.mimic_joints()[2].source_dof], "10");
}

TEST(DexHandKinematicsErrorTest, LinkNamesNotJoints) {
  const HandKinematics hand = HandKinematics::FromUrdfFile(LeapFile("leap_hand_right.urdf"), false);
  EXPECT_THAT([&] { hand.FindLink("thumb_tip", "finger_tip_link_names"); },
              ThrowsMessage<Error>(HasSubstr("finger_tip_link_names: 'thumb_tip' is a joint of '" +
                                             LeapFile("leap_hand_right.urdf") +
                                             "', not a link; use the link it leads to, 'thumb_tip_head'")));
  EXPECT_THAT([&] { hand.FindLink("pinky_tip", "wrist_link_name"); },
              ThrowsMessage<Error>(HasSubstr("wrist_link_name: there is no link 'pinky_tip' in")));
}

TEST(DexHandKinematicsErrorTest, ContinuousJointIsRefused) {
  const std::string urdf = R"(<?xml version="1.0"?>
<robot name="spinner">
  <link name="base"/><link name="wheel"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="wheel"/><axis xyz="0 0 1"/></joint>
</robot>
)";
  EXPECT_THAT([&] { HandKinematics(kin::Model::FromUrdfString(urdf, "spinner.urdf")); },
              ThrowsMessage<Error>(HasSubstr("URDF 'spinner.urdf': joint 'spin' is continuous; dex-retargeting "
                                             "(pinocchio) supports only revolute and prismatic joints")));
}

}  // namespace
}  // namespace tb::dex
