// teleopbench_bench: speed of tb::kinematics against MuJoCo's kinematics on the same URDF, in the same run.
//
// Both sides load tests/data/so101_new_calib.urdf; MuJoCo gets it without its mesh elements (the meshes are not in
// the repository) and as it loads URDFs by default, merging the fixed gripper_frame_link into gripper_link. Every
// iteration changes q, so nothing can be hoisted out of the loop.
//   BM_Kinematics_Ours     ForwardKinematics + the [x, y, z, qx, qy, qz, qw] pose of gripper_frame_link
//   BM_Kinematics_MuJoCo   mj_kinematics + reading xpos/xquat of gripper_link
//   BM_Jacobian_Ours       ForwardKinematics + the 6 x 6 Jacobian of gripper_frame_link
//   BM_Jacobian_MuJoCo     mj_kinematics + mj_comPos (which mj_jac needs) + mj_jacBody of gripper_link
// Target (issue 3): ours <= 0.5x MuJoCo's time for the kinematics.

#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include "retarget/kinematics/forward_kinematics.h"
#include "retarget/kinematics/model.h"
#include "tests/kinematics/mujoco_urdf.h"
#include "tests/bench/bench_support.h"

namespace tb::kin {
namespace {

// A configuration inside the SO-101 limits that moves a little every iteration.
constexpr double kBase[6] = {0.3, -0.4, 0.6, -0.2, 1.0, 0.5};
constexpr double kStep = 1e-4;
constexpr double kSpan = 0.1;  // q wraps back after moving this far

std::string So101Path() { return std::string(TB_SOURCE_DIR) + "/tests/data/so101_new_calib.urdf"; }

using tb::testing::AllocationCounter;

double NextPhase(double phase) { return phase + kStep > kSpan ? 0.0 : phase + kStep; }

tb::testing::MjModelPtr LoadSo101IntoMujoco() {
  tb::testing::InstallMujocoHandlers();
  const std::string temp = (std::filesystem::temp_directory_path() / "tb_kinematics_bench_so101.urdf").string();
  return tb::testing::LoadUrdfIntoMujoco(So101Path(), /*keep_static_bodies=*/false, temp);
}

// MuJoCo's qpos addresses of our joints, in our q order.
std::vector<int> QposAddresses(const Model& model, const mjModel* m) {
  std::vector<int> addresses;
  for (const std::string& name : model.joint_names()) {
    addresses.push_back(m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, name.c_str())]);
  }
  return addresses;
}

void BM_Kinematics_Ours(benchmark::State& state) {
  const Model model = Model::FromUrdfFile(So101Path());
  Data data(model);
  const LinkIndex ee = model.FindLink("gripper_frame_link");
  Eigen::VectorXd q(6);
  double phase = 0.0;
  AllocationCounter allocations(state);
  for (auto _ : state) {
    phase = NextPhase(phase);
    for (Eigen::Index i = 0; i < 6; ++i) q[i] = kBase[i] + phase;
    ForwardKinematics(model, data, q);
    const Pose pose = LinkPose(model, data, ee);
    benchmark::DoNotOptimize(pose.data());
  }
}
BENCHMARK(BM_Kinematics_Ours);

void BM_Kinematics_MuJoCo(benchmark::State& state) {
  const Model model = Model::FromUrdfFile(So101Path());  // only for the joint order
  const tb::testing::MjModelPtr m = LoadSo101IntoMujoco();
  const tb::testing::MjDataPtr d(mj_makeData(m.get()));
  const std::vector<int> qpos = QposAddresses(model, m.get());
  const int gripper = mj_name2id(m.get(), mjOBJ_BODY, "gripper_link");
  double phase = 0.0;
  AllocationCounter allocations(state);
  for (auto _ : state) {
    phase = NextPhase(phase);
    for (std::size_t i = 0; i < 6; ++i) d->qpos[qpos[i]] = kBase[i] + phase;
    mj_kinematics(m.get(), d.get());
    benchmark::DoNotOptimize(d->xpos[3 * gripper]);
    benchmark::DoNotOptimize(d->xquat[4 * gripper]);
  }
}
BENCHMARK(BM_Kinematics_MuJoCo);

void BM_Jacobian_Ours(benchmark::State& state) {
  const Model model = Model::FromUrdfFile(So101Path());
  Data data(model);
  const LinkIndex ee = model.FindLink("gripper_frame_link");
  Eigen::VectorXd q(6);
  Jacobian J(6, 6);
  double phase = 0.0;
  AllocationCounter allocations(state);
  for (auto _ : state) {
    phase = NextPhase(phase);
    for (Eigen::Index i = 0; i < 6; ++i) q[i] = kBase[i] + phase;
    ForwardKinematics(model, data, q);
    LinkJacobian(model, data, ee, J);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_Jacobian_Ours);

void BM_Jacobian_MuJoCo(benchmark::State& state) {
  const Model model = Model::FromUrdfFile(So101Path());
  const tb::testing::MjModelPtr m = LoadSo101IntoMujoco();
  const tb::testing::MjDataPtr d(mj_makeData(m.get()));
  const std::vector<int> qpos = QposAddresses(model, m.get());
  const int gripper = mj_name2id(m.get(), mjOBJ_BODY, "gripper_link");
  std::vector<mjtNum> jacp(3 * static_cast<std::size_t>(m->nv)), jacr(3 * static_cast<std::size_t>(m->nv));
  double phase = 0.0;
  AllocationCounter allocations(state);
  for (auto _ : state) {
    phase = NextPhase(phase);
    for (std::size_t i = 0; i < 6; ++i) d->qpos[qpos[i]] = kBase[i] + phase;
    mj_kinematics(m.get(), d.get());
    mj_comPos(m.get(), d.get());
    mj_jacBody(m.get(), d.get(), jacp.data(), jacr.data(), gripper);
    benchmark::DoNotOptimize(jacp.data());
  }
}
BENCHMARK(BM_Jacobian_MuJoCo);

// Loading the URDF into a Model: a set-up cost, for reference.
void BM_Kinematics_LoadUrdf(benchmark::State& state) {
  for (auto _ : state) {
    const Model model = Model::FromUrdfFile(So101Path());
    benchmark::DoNotOptimize(&model);
  }
}
BENCHMARK(BM_Kinematics_LoadUrdf);

}  // namespace
}  // namespace tb::kin
