// Embeds the engine and the MuJoCo follower: one leader frame through the SO-101 joint pipeline, its action written
// to the follower's position servos (tb::sim::JointAction), then one second of simulation. Checks that every
// servo got its target and that the arm closed most of the distance to it.
//
//   so101_follower_step <share/teleopbench/scenes/so101_follower.xml>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <span>
#include <string>
#include <vector>

#include "retarget/core/joint_state.h"
#include "retarget/graph/compute_context.h"
#include "retarget/graph/graph.h"
#include "retarget/nodes/so101_pipelines.h"
#include "sim/mujoco/joint_action.h"
#include "sim/mujoco/model.h"

namespace {

// Targets inside every joint's range (scenes/so101_follower.xml), so none is clamped. rad, in servo-id order.
const std::vector<double> kTargets = {0.3, -0.4, 0.5, 0.2, -0.3, 0.6};
constexpr double kSimulatedSeconds = 1.0;
// The servos are stiff (kp ~ 1000 N.m/rad): after a second the arm is far closer than half the initial distance.
constexpr double kMaxRemainingFraction = 0.5;
constexpr double kCtrlTol = 1e-6;  // the action is float32

int Run(const std::string& scene) {
  const std::vector<std::string>& joints = tb::So101JointNames();
  tb::retarget::Graph graph = tb::retarget::BuildSo101JointPipeline();
  tb::JointStateFrame& frame =
      graph.leaf_input(graph.FindLeafInput("leader", "deviceio_joint_state")).mutable_joint_state(0);
  frame.device_id = "so101_leader";
  frame.joints.clear();
  for (std::size_t i = 0; i < joints.size(); ++i) frame.joints.push_back({.name = joints[i], .position = kTargets[i]});
  graph.Compute({tb::retarget::GraphTime{0, 0}, /*reset=*/false, tb::retarget::ExecutionState::kRunning});
  const std::span<const float> action_f = graph.output("action").array<float>(0);
  const std::vector<double> action(action_f.begin(), action_f.end());

  const tb::sim::Model model = tb::sim::Model::FromFile(scene);
  tb::sim::Data data(model);
  const tb::sim::JointAction adapter(model, joints);
  std::vector<tb::sim::QposAddress> qpos;
  for (const std::string& joint : joints) qpos.push_back(model.JointQposAddress(joint).value());

  const tb::sim::ActionApplyResult applied = adapter.Apply(action, data);
  int failures = 0;
  if (applied.clamped != 0 || applied.non_finite != 0) {
    std::fprintf(stderr, "so101_follower_step: %zu target(s) clamped, %zu not finite\n", applied.clamped,
                 applied.non_finite);
    ++failures;
  }
  std::vector<double> start(joints.size());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    start[i] = data.qpos(qpos[i]);
    if (!(std::abs(data.ctrl(adapter.actuator_ids()[i]) - kTargets[i]) <= kCtrlTol)) {
      std::fprintf(stderr, "so101_follower_step: %s servo target %.6f, expected %.6f\n", joints[i].c_str(),
                   data.ctrl(adapter.actuator_ids()[i]), kTargets[i]);
      ++failures;
    }
  }

  const int steps = static_cast<int>(std::lround(kSimulatedSeconds / model.timestep()));
  for (int s = 0; s < steps; ++s) tb::sim::Step(model, data);

  std::printf("after %.1f s:", data.time());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const double remaining = std::abs(kTargets[i] - data.qpos(qpos[i]));
    const double initial = std::abs(kTargets[i] - start[i]);
    std::printf(" %s=%.4f (target %.4f)", joints[i].c_str(), data.qpos(qpos[i]), kTargets[i]);
    if (!(remaining <= kMaxRemainingFraction * initial)) {
      std::fprintf(stderr, "\nso101_follower_step: %s is still %.4f rad from its target (started %.4f away)",
                   joints[i].c_str(), remaining, initial);
      ++failures;
    }
  }
  std::printf("\n");
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: so101_follower_step <so101_follower.xml>\n");
    return 2;
  }
  try {
    return Run(argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "so101_follower_step: %s\n", e.what());
    return 1;
  }
}
