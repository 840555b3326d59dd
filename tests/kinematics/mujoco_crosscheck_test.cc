// Cross-check of tb::kinematics against MuJoCo's own kinematics on the same URDF (one implementation checked
// against another, as Pinocchio's unit tests do).
//
// MuJoCo parses the URDF itself (mj_loadXML), so this compares two independent URDF readers and two independent
// kinematics implementations: body poses after mj_kinematics (xpos, xquat, xmat) and body Jacobians after
// mj_comPos (mj_jacBody), matched to our links by name, at kCrossCheckConfigurations seeded random
// configurations within the joint limits. MuJoCo merges bodies attached by fixed joints into their parent unless
// told otherwise, so each file is checked twice: as MuJoCo loads it by default (only links with a movable parent
// joint exist as bodies) and with fusestatic off (every link is a body).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iomanip>
#include <numbers>
#include <ostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include "tests/support/repo.h"
#include "retarget/kinematics/forward_kinematics.h"
#include "retarget/kinematics/model.h"
#include "tests/kinematics/mujoco_urdf.h"

namespace tb::kin {
namespace {

constexpr double kFkTolM = 1e-9;        // positions, m
constexpr double kFkTolRot = 1e-9;      // quaternion components and rotation-matrix entries
constexpr double kJacobianTol = 1e-9;   // m/rad and rad/rad
constexpr int kCrossCheckConfigurations = 1000;
constexpr unsigned kSeed = 31337;       // fixed: the same configurations on every run

struct CrossCheckCase {
  const char* label;
  const char* path;  // relative to the repository root
  bool keep_static_bodies;
};

// gtest prints a test parameter in failure messages and XML; the label says it all.
void PrintTo(const CrossCheckCase& param, std::ostream* out) { *out << param.label; }

std::string Scientific(double value) {
  std::ostringstream out;
  out << std::scientific << std::setprecision(2) << value;
  return out.str();
}

using tb::testing::Repo;

// The larger of two errors with their context, to report the worst case rather than a thousand failures.
struct WorstError {
  double value = 0.0;
  std::string where;
  void Update(double error, const std::string& context) {
    if (error > value) {
      value = error;
      where = context;
    }
  }
};

class MujocoCrossCheckTest : public ::testing::TestWithParam<CrossCheckCase> {
 protected:
  void SetUp() override {
    tb::testing::InstallMujocoHandlers();
    warnings_before_ = tb::testing::MujocoWarningCount().load();
  }
  void TearDown() override { EXPECT_EQ(tb::testing::MujocoWarningCount().load(), warnings_before_); }

 private:
  int warnings_before_ = 0;
};

TEST_P(MujocoCrossCheckTest, PosesAndJacobiansMatchMujoco) {
  const CrossCheckCase& param = GetParam();
  const Model model = Model::FromUrdfFile(Repo(param.path));
  Data data(model);
  const tb::testing::MjModelPtr m = tb::testing::LoadUrdfIntoMujoco(
      Repo(param.path), param.keep_static_bodies,
      ::testing::TempDir() + "tb_kinematics_mujoco_" + param.label + ".urdf");
  const tb::testing::MjDataPtr d(mj_makeData(m.get()));
  ASSERT_NE(d, nullptr);

  // Joints by name: the same movable joints, possibly in another order.
  const std::size_t nq = model.num_joints();
  ASSERT_EQ(static_cast<std::size_t>(m->nq), nq);
  ASSERT_EQ(static_cast<std::size_t>(m->nv), nq);
  std::vector<int> qpos_address(nq), dof_address(nq);
  for (std::size_t i = 0; i < nq; ++i) {
    const int id = mj_name2id(m.get(), mjOBJ_JOINT, model.joint_names()[i].c_str());
    ASSERT_GE(id, 0) << "MuJoCo has no joint " << model.joint_names()[i];
    qpos_address[i] = m->jnt_qposadr[id];
    dof_address[i] = m->jnt_dofadr[id];
  }

  // Bodies by name: every MuJoCo body but the world is one of our links, and every link MuJoCo must keep is there.
  std::vector<std::pair<int, LinkIndex>> bodies;
  for (int b = 1; b < m->nbody; ++b) {
    const char* name = mj_id2name(m.get(), mjOBJ_BODY, b);
    ASSERT_NE(name, nullptr);
    ASSERT_TRUE(model.HasLink(name)) << "MuJoCo body " << name << " is not a link";
    bodies.emplace_back(b, model.FindLink(name));
  }
  std::size_t expected_bodies = param.keep_static_bodies ? model.num_links() : 0;
  if (!param.keep_static_bodies) {
    for (const Joint& joint : model.all_joints()) expected_bodies += joint.is_movable() ? 1 : 0;
  }
  ASSERT_EQ(bodies.size(), expected_bodies);

  const auto nv = static_cast<std::size_t>(m->nv);
  std::vector<mjtNum> jacp(3 * nv), jacr(3 * nv);
  Eigen::MatrixXd J(6, static_cast<Eigen::Index>(nq));
  Eigen::VectorXd q(static_cast<Eigen::Index>(nq));
  std::mt19937 rng(kSeed);
  WorstError position, quaternion, rotation, jacobian;
  for (int n = 0; n < kCrossCheckConfigurations; ++n) {
    for (std::size_t i = 0; i < nq; ++i) {
      const Joint& joint = model.joint(JointIndex{i});
      const double lower = std::isfinite(joint.lower) ? joint.lower : -2.0 * std::numbers::pi;
      const double upper = std::isfinite(joint.upper) ? joint.upper : 2.0 * std::numbers::pi;
      q[static_cast<Eigen::Index>(i)] = std::uniform_real_distribution<double>(lower, upper)(rng);
      d->qpos[qpos_address[i]] = q[static_cast<Eigen::Index>(i)];
    }
    ForwardKinematics(model, data, q);
    mj_kinematics(m.get(), d.get());
    mj_comPos(m.get(), d.get());  // mj_jacBody needs cdof and subtree_com

    for (const auto& [b, link] : bodies) {
      const std::string context = model.link_name(link) + " at configuration " + std::to_string(n);
      const Eigen::Isometry3d& X_WB = LinkTransform(model, data, link);
      const Eigen::Map<const Eigen::Vector3d> xpos(d->xpos + 3 * b);
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> xmat(d->xmat + 9 * b);
      const Eigen::Quaterniond mj_quat(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2],
                                       d->xquat[4 * b + 3]);
      const Eigen::Quaterniond our_quat(X_WB.linear());
      position.Update((X_WB.translation() - xpos).cwiseAbs().maxCoeff(), context);
      rotation.Update((X_WB.linear() - xmat).cwiseAbs().maxCoeff(), context);
      // q and -q are the same rotation.
      quaternion.Update(std::min((our_quat.coeffs() - mj_quat.coeffs()).cwiseAbs().maxCoeff(),
                                 (our_quat.coeffs() + mj_quat.coeffs()).cwiseAbs().maxCoeff()),
                        context);

      mj_jacBody(m.get(), d.get(), jacp.data(), jacr.data(), b);
      LinkJacobian(model, data, link, J);
      for (std::size_t j = 0; j < nq; ++j) {
        const auto column = static_cast<Eigen::Index>(j);
        for (int r = 0; r < 3; ++r) {
          const auto dof = static_cast<std::size_t>(dof_address[j]);
          jacobian.Update(std::abs(J(r, column) - jacp[static_cast<std::size_t>(r) * nv + dof]), context);
          jacobian.Update(std::abs(J(3 + r, column) - jacr[static_cast<std::size_t>(r) * nv + dof]), context);
        }
      }
    }
  }
  EXPECT_LE(position.value, kFkTolM) << "worst: " << position.where;
  EXPECT_LE(quaternion.value, kFkTolRot) << "worst: " << quaternion.where;
  EXPECT_LE(rotation.value, kFkTolRot) << "worst: " << rotation.where;
  EXPECT_LE(jacobian.value, kJacobianTol) << "worst: " << jacobian.where;
  RecordProperty("max_position_error_m", Scientific(position.value));
  RecordProperty("max_quaternion_error", Scientific(quaternion.value));
  RecordProperty("max_rotation_error", Scientific(rotation.value));
  RecordProperty("max_jacobian_error", Scientific(jacobian.value));
}

INSTANTIATE_TEST_SUITE_P(
    Urdfs, MujocoCrossCheckTest,
    ::testing::Values(CrossCheckCase{"so101_new_calib", "tests/data/so101_new_calib.urdf", false},
                      CrossCheckCase{"so101_new_calib_all_links", "tests/data/so101_new_calib.urdf", true},
                      CrossCheckCase{"so101_leader", "scenes/so101_leader.urdf", false},
                      CrossCheckCase{"so101_leader_all_links", "scenes/so101_leader.urdf", true},
                      CrossCheckCase{"branched_mixed", "tests/data/branched_mixed.urdf", false},
                      CrossCheckCase{"branched_mixed_all_links", "tests/data/branched_mixed.urdf", true}),
    [](const ::testing::TestParamInfo<CrossCheckCase>& case_info) { return std::string(case_info.param.label); });

// The joint data both readers take from the file agree too: limits and the hinge/slide split.
TEST(MujocoJointTableTest, So101JointsMatchMujoco) {
  tb::testing::InstallMujocoHandlers();
  const Model model = Model::FromUrdfFile(Repo("tests/data/so101_new_calib.urdf"));
  const tb::testing::MjModelPtr m = tb::testing::LoadUrdfIntoMujoco(
      Repo("tests/data/so101_new_calib.urdf"), false, ::testing::TempDir() + "tb_kinematics_mujoco_joints.urdf");
  for (std::size_t i = 0; i < model.num_joints(); ++i) {
    const Joint& joint = model.joint(JointIndex{i});
    SCOPED_TRACE(joint.name);
    const int id = mj_name2id(m.get(), mjOBJ_JOINT, joint.name.c_str());
    ASSERT_GE(id, 0);
    EXPECT_EQ(m->jnt_type[id], joint.type == JointType::kPrismatic ? mjJNT_SLIDE : mjJNT_HINGE);
    EXPECT_EQ(m->jnt_range[2 * id], joint.lower);
    EXPECT_EQ(m->jnt_range[2 * id + 1], joint.upper);
  }
}

}  // namespace
}  // namespace tb::kin
