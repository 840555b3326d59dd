// Embeds the retargeting engine: builds the SO-101 joint pipeline with the C++ API, feeds it one leader frame and
// checks the action (the six joint targets, in servo-id order whatever order the device sent its joints in).
// Prints the action and exits 0, or prints what differs and exits 1.

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "retarget/core/joint_state.h"
#include "retarget/graph/compute_context.h"
#include "retarget/graph/graph.h"
#include "retarget/nodes/so101_pipelines.h"

namespace {

// The action is float32: a double joint position comes back to within float rounding.
constexpr double kFloat32ActionTol = 1e-6;

// One leader frame, deliberately not in servo-id order: the pipeline keys joints by name. rad.
const std::vector<std::pair<std::string, double>> kLeaderJoints = {
    {"gripper", 0.6},   {"wrist_roll", -0.5}, {"shoulder_pan", 0.1},
    {"elbow_flex", 0.3}, {"shoulder_lift", -0.2}, {"wrist_flex", 0.4}};

double LeaderPosition(const std::string& joint) {
  for (const auto& [name, position] : kLeaderJoints) {
    if (name == joint) return position;
  }
  return NAN;
}

int Run() {
  tb::retarget::Graph graph = tb::retarget::BuildSo101JointPipeline();
  const tb::retarget::LeafInputId device = graph.FindLeafInput("leader", "deviceio_joint_state");
  const tb::retarget::GraphOutputId action = graph.FindOutput("action");

  tb::JointStateFrame& frame = graph.leaf_input(device).mutable_joint_state(0);
  frame.device_id = "so101_leader";
  frame.joints.clear();
  for (const auto& [name, position] : kLeaderJoints) frame.joints.push_back({.name = name, .position = position});

  graph.Compute({tb::retarget::GraphTime{0, 0}, /*reset=*/false, tb::retarget::ExecutionState::kRunning});

  const std::span<const float> targets = graph.output(action).array<float>(0);
  const std::vector<std::string>& joints = tb::So101JointNames();
  if (targets.size() != joints.size()) {
    std::fprintf(stderr, "so101_joint_frame: action has %zu values, expected %zu\n", targets.size(), joints.size());
    return 1;
  }
  int mismatches = 0;
  std::printf("action:");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    std::printf(" %s=%.4f", joints[i].c_str(), targets[i]);
    if (!(std::abs(targets[i] - LeaderPosition(joints[i])) <= kFloat32ActionTol)) ++mismatches;
  }
  std::printf("\n");
  if (mismatches != 0) {
    std::fprintf(stderr, "so101_joint_frame: %d action value(s) differ from the leader's joints\n", mismatches);
    return 1;
  }
  return 0;
}

}  // namespace

int main() {
  try {
    return Run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "so101_joint_frame: %s\n", e.what());
    return 1;
  }
}
