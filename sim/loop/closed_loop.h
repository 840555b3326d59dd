#pragma once

// The closed loop (issue 4): a leader device feeds the retargeting graph; its action drives the MuJoCo follower;
// the run is recorded and scored.
//
// One control tick at sim time t (the master clock: tick k is at k / control_rate_hz):
//   1. device.Read(t)                      -> leader frame (a status, never an exception)
//   2. device -> graph link (FaultyLink)   -> the graph's JointStateSource input, or nothing this tick
//   3. graph.Compute(t)                    -> the "action" output
//   4. graph -> actuator link (FaultyLink) -> JointAction (joint targets) or TaskAction (IK) writes ctrl
//   5. the ghost leader is posed from the leader's joints; `substeps` mj_step calls; warnings collected
//   6. the recorder stores t, leader, command (ctrl) and follower (qpos) per joint, and end-effector poses
//
// Deterministic: the same inputs and seeds give bit-identical series and scores. Nothing allocates per tick once
// the loop is built (the recorder, links and adapters preallocate for the whole run).

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "devices/leader_device.h"
#include "retarget/graph/graph.h"
#include "sim/loop/faults.h"
#include "sim/mujoco/joint_action.h"
#include "sim/mujoco/model.h"
#include "sim/mujoco/task_action.h"
#include "sim/scoring/recorder.h"

namespace tb::loop {

enum class ActionMode { kJoint, kTask };

/// Parses "joint" or "task". @throws std::exception otherwise.
ActionMode ParseActionMode(std::string_view name);

struct ClosedLoopConfig {
  double duration_s = 10.0;          ///< sim time to run
  double control_rate_hz = 100.0;    ///< graph and ctrl updates per second of sim time
  /// mj_step calls per control tick; 0 derives it from the model: round(control period / timestep).
  int substeps = 0;
  ActionMode action_mode = ActionMode::kJoint;
  std::string action_output = "action";  ///< the graph output that drives the follower
  /// Joint mode: the action's labels. Empty: the output_order of the TensorReorderer producing the action.
  std::vector<std::string> action_labels;
  sim::TaskActionConfig task;        ///< task mode: IK, gripper mapping, X_FL and workspace scale
  std::string leader_node = "leader";              ///< the graph's leaf that takes device frames
  std::string leader_input = "deviceio_joint_state";
  FaultConfig device_faults;         ///< between the device and the graph
  FaultConfig actuator_faults;       ///< between the graph and the actuators
  /// Pose the scene's ghost leader (if it has one) from the leader's joints, for a video overlay. Off by default:
  /// nothing renders it yet, and it costs about 1% of a tick.
  bool pose_ghost = false;
  /// Joints whose units differ between leader and follower (e.g. a gripper in [0, 1] vs rad): scored per joint
  /// but left out of the aggregate.
  std::vector<std::string> unaggregated_joints = {"gripper"};
};

/// What happened during a run besides the scores.
struct ClosedLoopStats {
  std::int64_t ticks = 0;
  int substeps = 0;
  double timestep_s = 0.0;
  devices::DeviceCounters device;
  std::int64_t device_statuses[5] = {};  ///< per ReadStatus
  FaultCounters device_link;
  FaultCounters actuator_link;
  std::int64_t frames_to_graph = 0;      ///< ticks on which the graph got a new leader frame
  std::int64_t actions_applied = 0;      ///< ticks on which a new action reached the actuators
  std::int64_t clamped_targets = 0;      ///< action entries clamped to a ctrlrange
  std::int64_t non_finite_targets = 0;   ///< action entries ignored because not finite
  std::int64_t ik_not_converged = 0;     ///< task mode
  double ik_max_position_error_m = 0.0;  ///< task mode
  double ik_max_orientation_error_rad = 0.0;
  std::array<std::int64_t, sim::kNumWarningKinds> mujoco_warnings{};
  double wall_time_s = 0.0;              ///< not deterministic: for speed reports only
};

class ClosedLoop {
 public:
  /// Resolves everything once: the leaf input, the action output and its labels, the actuators, the scored joints.
  /// The graph, device and model must outlive the loop.
  /// @throws std::exception naming what does not match: an action label without an actuator (listing both
  ///         sides), a wrong action width, a missing leaf or output.
  ClosedLoop(ClosedLoopConfig config, devices::LeaderDevice& device, retarget::Graph& graph, const sim::Model& model);
  ~ClosedLoop();

  /// Runs the whole duration from the model's initial state (keyframe "home" if the scene has one). Opens the
  /// device if needed and (re-)activates it, so that every run replays its stream from the start; the fault links
  /// restart from their seeds. Device counters in stats() are the device's lifetime counters.
  void Run();

  const ClosedLoopConfig& config() const { return config_; }
  const ClosedLoopStats& stats() const { return stats_; }
  const scoring::Recorder& recorder() const { return *recorder_; }
  /// Task mode: the IK residual of each tick's solve (position m, orientation rad; 0 on ticks with no new action).
  std::span<const double> ik_position_residual_m() const { return {ik_position_residual_.data(), tick_count_}; }
  std::span<const double> ik_orientation_residual_rad() const {
    return {ik_orientation_residual_.data(), tick_count_};
  }
  /// The scored joints, in recorder order.
  const std::vector<std::string>& scored_joints() const { return scored_joints_; }
  const std::vector<std::string>& action_labels() const { return action_labels_; }

 private:
  void Tick(std::int64_t t_ns);

  ClosedLoopConfig config_;
  devices::LeaderDevice& device_;
  retarget::Graph& graph_;
  const sim::Model& model_;
  sim::Data data_;
  retarget::LeafInputId leaf_;
  retarget::GraphOutputId action_id_;
  std::vector<std::string> action_labels_;
  std::optional<sim::JointAction> joint_action_;
  std::optional<sim::TaskAction> task_action_;
  std::unique_ptr<sim::DifferentialIk> site_;  // end-effector poses for scoring (joint mode too)
  struct Ghost;
  std::unique_ptr<Ghost> ghost_;
  std::unique_ptr<FaultyLink> device_link_;
  std::unique_ptr<FaultyLink> actuator_link_;
  std::vector<std::string> actuator_link_channels_;
  std::unique_ptr<scoring::Recorder> recorder_;
  std::vector<std::string> leader_joints_;  // device joints, in the order of the device link
  std::vector<std::string> scored_joints_;
  std::vector<int> scored_actuator_;        // per scored joint: actuator id
  std::vector<int> scored_qpos_;            // per scored joint: qpos address
  std::vector<int> scored_leader_;          // per scored joint: index into leader_joints_, or -1
  std::vector<int> ik_leader_;              // per IK joint: index into leader_joints_, or -1
  ClosedLoopStats stats_;
  // Per-tick scratch, sized once.
  JointStateFrame device_frame_;
  std::vector<double> leader_values_;
  std::vector<std::uint8_t> leader_valid_;
  std::vector<double> link_values_;
  std::vector<std::uint8_t> link_valid_;
  std::vector<double> action_values_;
  std::vector<double> applied_action_;
  std::vector<std::uint8_t> action_valid_;
  std::vector<double> command_;
  std::vector<double> follower_;
  std::vector<double> leader_scored_;
  std::vector<double> ik_q_;
  std::array<double, 7> ee_target_{};
  std::array<double, 7> ee_achieved_{};
  bool has_ee_target_ = false;
  std::vector<double> ik_position_residual_;     // per tick, sized for the whole run
  std::vector<double> ik_orientation_residual_;
  std::size_t tick_count_ = 0;
  std::int64_t period_ns_ = 0;
};

}  // namespace tb::loop
