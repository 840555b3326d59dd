#include "sim/loop/closed_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "retarget/core/error.h"
#include "retarget/nodes/tensor_reorderer.h"
#include "sim/mujoco/actuators.h"
#include "sim/mujoco/ghost.h"
#include "sim/mujoco/ik.h"

namespace tb::loop {
namespace {

constexpr std::int64_t kNsPerSecond = 1'000'000'000;

std::int64_t IndexIn(const std::vector<std::string>& names, const std::string& name) {
  auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<std::int64_t>(it - names.begin());
}

bool Contains(const std::vector<std::string>& names, const std::string& name) { return IndexIn(names, name) >= 0; }

// Samples a delay line can hold: the longest configured latency at the faster of the device and control rates,
// with margin. Samples beyond it are counted as overflowed, never silently lost.
std::size_t LinkCapacity(const FaultConfig& faults, double rate_hz) {
  const double in_flight = (faults.delay_s + faults.jitter_s) * rate_hz;
  return static_cast<std::size_t>(std::ceil(in_flight)) * 4 + 16;
}

}  // namespace

ActionMode ParseActionMode(std::string_view name) {
  if (name == "joint") return ActionMode::kJoint;
  if (name == "task") return ActionMode::kTask;
  TB_THROW("ParseActionMode(): action must be 'joint' or 'task', got '", name, "'");
}

// The ghost poser and the leader joints it takes, in its order.
struct ClosedLoop::Ghost {
  sim::GhostPoser poser;
  std::vector<int> leader_index;  // per ghost joint: index into leader_joints_
  std::vector<double> q;
};

ClosedLoop::ClosedLoop(ClosedLoopConfig config, devices::LeaderDevice& device, retarget::Graph& graph,
                       const sim::Model& model)
    : config_(std::move(config)), device_(device), graph_(graph), model_(model), data_(model) {
  TB_THROW_UNLESS(std::isfinite(config_.control_rate_hz) && config_.control_rate_hz > 0,
                  "ClosedLoop(): control_rate_hz must be > 0, got ", config_.control_rate_hz);
  TB_THROW_UNLESS(std::isfinite(config_.duration_s) && config_.duration_s > 0,
                  "ClosedLoop(): duration_s must be > 0, got ", config_.duration_s);
  period_ns_ = static_cast<std::int64_t>(std::llround(1e9 / config_.control_rate_hz));
  stats_.timestep_s = model_.timestep();
  stats_.substeps = config_.substeps > 0
                        ? config_.substeps
                        : std::max(1, static_cast<int>(std::lround(1.0 / config_.control_rate_hz / model_.timestep())));

  // The graph's ends: the device leaf and the action.
  leaf_ = graph_.FindLeafInput(config_.leader_node, config_.leader_input);
  action_id_ = graph_.FindOutput(config_.action_output);
  const retarget::GroupType& action_type = graph_.output(action_id_).type();
  TB_THROW_UNLESS(action_type.size() == 1 && action_type.slot(0).kind() == retarget::SlotKind::kArray &&
                      action_type.slot(0).dtype() == retarget::DType::kFloat32 && action_type.slot(0).shape().size() == 1,
                  "ClosedLoop(): graph output '", config_.action_output, "' must be one 1-D float32 array (a ",
                  "TensorReorderer's output), got ", action_type.Describe());
  const std::size_t action_size = static_cast<std::size_t>(action_type.slot(0).num_elements());

  action_labels_ = config_.action_labels;
  if (action_labels_.empty()) {
    const retarget::Node& producer = graph_.output_node(action_id_);
    if (producer.kind() == retarget::TensorReorderer::kKind) {
      action_labels_ = static_cast<const retarget::TensorReorderer&>(producer).config().output_order;
    }
  }

  sim::IkConfig site_config = config_.task.ik;
  site_ = std::make_unique<sim::DifferentialIk>(model_, site_config);
  if (config_.action_mode == ActionMode::kJoint) {
    TB_THROW_UNLESS(!action_labels_.empty(), "ClosedLoop(): joint mode needs the action's labels; graph output '",
                    config_.action_output, "' is not a TensorReorderer's, so give them explicitly");
    TB_THROW_UNLESS(action_labels_.size() == action_size, "ClosedLoop(): graph output '", config_.action_output,
                    "' has ", action_size, " values but ", action_labels_.size(), " labels ",
                    FormatNameList(action_labels_));
    joint_action_.emplace(model_, action_labels_);  // throws listing both sides if a label has no actuator
  } else {
    task_action_.emplace(model_, config_.task);
    TB_THROW_UNLESS(task_action_->action_size() == action_size, "ClosedLoop(): task mode expects graph output '",
                    config_.action_output, "' to hold ", task_action_->action_size(),
                    " values [x, y, z, qx, qy, qz, qw, gripper], got ", action_size);
  }

  // The leader's joints: the graph's JointStateSource names, in its order (what the device link carries).
  const retarget::Node& source = graph_.FindNode(config_.leader_node);
  for (const retarget::PortSpec& output : source.outputs()) {
    if (output.type.has_named_slots()) leader_joints_ = output.type.SlotNames();
  }
  TB_THROW_UNLESS(!leader_joints_.empty(), "ClosedLoop(): leaf node '", config_.leader_node,
                  "' has no named joint output; expected a JointStateSource");

  // Scored joints: every actuated follower joint that the action drives.
  const sim::ActuatorMap actuators(model_);
  for (const sim::JointActuator& actuator : actuators.actuators()) {
    const bool driven = config_.action_mode == ActionMode::kJoint
                            ? Contains(action_labels_, actuator.joint_name)
                            : Contains(site_->joint_names(), actuator.joint_name) ||
                                  actuator.joint_name == config_.task.gripper_joint;
    if (!driven) continue;
    scored_joints_.push_back(actuator.joint_name);
    scored_actuator_.push_back(actuator.actuator_id);
    scored_qpos_.push_back(actuator.qpos_address);
    scored_leader_.push_back(static_cast<int>(IndexIn(leader_joints_, actuator.joint_name)));
  }
  for (const std::string& joint : site_->joint_names()) {
    ik_leader_.push_back(static_cast<int>(IndexIn(leader_joints_, joint)));
  }
  const bool leader_comparable =
      std::all_of(scored_leader_.begin(), scored_leader_.end(), [](int index) { return index >= 0; });

  if (config_.pose_ghost && model_.FindId("body", "ghost_base_link")) {
    std::vector<std::string> ghost_joints;
    std::vector<int> leader_index;
    for (std::size_t i = 0; i < leader_joints_.size(); ++i) {
      if (model_.FindId("joint", leader_joints_[i])) {
        ghost_joints.push_back(leader_joints_[i]);
        leader_index.push_back(static_cast<int>(i));
      }
    }
    const std::size_t n = ghost_joints.size();
    ghost_ = std::make_unique<Ghost>(Ghost{sim::GhostPoser(model_, std::move(ghost_joints)), std::move(leader_index),
                                           std::vector<double>(n, 0.0)});
  }

  // The links are made per run (Run); made here once too, so a bad fault config fails at construction.
  actuator_link_channels_ = action_labels_.empty() ? std::vector<std::string>(action_size, "") : action_labels_;
  device_link_ = std::make_unique<FaultyLink>(config_.device_faults, leader_joints_,
                                              LinkCapacity(config_.device_faults, 1000.0));
  actuator_link_ = std::make_unique<FaultyLink>(config_.actuator_faults, actuator_link_channels_,
                                                LinkCapacity(config_.actuator_faults, config_.control_rate_hz));

  const std::int64_t ticks = static_cast<std::int64_t>(std::floor(config_.duration_s * config_.control_rate_hz)) + 1;
  scoring::RecorderConfig recorder;
  for (const std::string& joint : scored_joints_) {
    recorder.joints.push_back(scoring::JointSpec{joint, true, !Contains(config_.unaggregated_joints, joint)});
  }
  recorder.capacity_ticks = static_cast<std::size_t>(ticks);
  recorder.nominal_period_s = 1.0 / config_.control_rate_hz;
  recorder.record_leader = leader_comparable;
  recorder.record_ee_pose = true;
  recorder_ = std::make_unique<scoring::Recorder>(std::move(recorder));
  ik_position_residual_.assign(static_cast<std::size_t>(ticks), 0.0);
  ik_orientation_residual_.assign(static_cast<std::size_t>(ticks), 0.0);

  leader_values_.assign(leader_joints_.size(), 0.0);
  leader_valid_.assign(leader_joints_.size(), 0);
  link_values_.assign(leader_joints_.size(), 0.0);
  link_valid_.assign(leader_joints_.size(), 1);
  action_values_.assign(action_size, 0.0);
  applied_action_.assign(action_size, 0.0);
  action_valid_.assign(action_size, 1);
  command_.assign(scored_joints_.size(), 0.0);
  follower_.assign(scored_joints_.size(), 0.0);
  leader_scored_.assign(scored_joints_.size(), 0.0);
  ik_q_.assign(site_->num_joints(), 0.0);
  // The device writes its frame in place: sized with the leader's names now, its first read does not allocate.
  device_frame_.joints.resize(leader_joints_.size());
  for (std::size_t i = 0; i < leader_joints_.size(); ++i) device_frame_.joints[i].name = leader_joints_[i];
  device_frame_.device_id = device_.device_id();
  // The graph's device frame keeps the leader's joint names; each tick only rewrites positions and flags.
  JointStateFrame& frame = graph_.leaf_input(leaf_).mutable_joint_state(0);
  frame.device_id = device_.device_id();
  frame.joints.resize(leader_joints_.size());
  for (std::size_t i = 0; i < leader_joints_.size(); ++i) frame.joints[i].name = leader_joints_[i];
  graph_.leaf_input(leaf_).set_absent();
}

ClosedLoop::~ClosedLoop() = default;

void ClosedLoop::Run() {
  // Every run starts afresh: the device restarts its stream (re-activated), the links are new (with their seeds),
  // and the graph is reset on the first tick.
  if (device_.state() == devices::LifecycleState::kUnconfigured) device_.Open();
  if (device_.state() == devices::LifecycleState::kActive) device_.Deactivate();
  device_.Activate();
  device_link_ = std::make_unique<FaultyLink>(config_.device_faults, leader_joints_,
                                              LinkCapacity(config_.device_faults, 1000.0));
  actuator_link_ = std::make_unique<FaultyLink>(config_.actuator_faults, actuator_link_channels_,
                                                LinkCapacity(config_.actuator_faults, config_.control_rate_hz));
  std::fill(leader_values_.begin(), leader_values_.end(), 0.0);
  std::fill(ik_position_residual_.begin(), ik_position_residual_.end(), 0.0);
  std::fill(ik_orientation_residual_.begin(), ik_orientation_residual_.end(), 0.0);
  tick_count_ = 0;
  has_ee_target_ = false;
  sim::Reset(model_, data_, model_.FindId("key", "home") ? "home" : "");
  if (task_action_) task_action_->Seed(data_);
  recorder_->Clear();
  stats_ = ClosedLoopStats{.substeps = stats_.substeps, .timestep_s = stats_.timestep_s};
  const std::int64_t ticks = static_cast<std::int64_t>(recorder_->capacity());
  const auto wall_start = std::chrono::steady_clock::now();
  for (std::int64_t k = 0; k < ticks; ++k) Tick(k * period_ns_);
  stats_.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  stats_.device = device_.counters();
  stats_.device_link = device_link_->counters();
  stats_.actuator_link = actuator_link_->counters();
}

void ClosedLoop::Tick(std::int64_t t_ns) {
  ++stats_.ticks;
  // 1. The device. Its frame is matched to the leader joints by name (a handful of joints: a scan is cheapest).
  const devices::ReadStatus status = device_.Read(t_ns, device_frame_);
  ++stats_.device_statuses[static_cast<int>(status)];
  if (status == devices::ReadStatus::kOk || status == devices::ReadStatus::kPartial) {
    for (std::size_t i = 0; i < leader_joints_.size(); ++i) {
      const JointSample* sample = device_frame_.Find(leader_joints_[i]);
      leader_valid_[i] = sample != nullptr && sample->valid ? 1 : 0;
      if (sample != nullptr && sample->valid) leader_values_[i] = sample->position;
    }
    device_link_->Push(device_frame_.sample_time_ns, leader_values_, leader_valid_);
  }

  // 2. The device -> graph link, then 3. the graph.
  std::int64_t sample_ns = 0;
  if (device_link_->Pop(t_ns, link_values_, link_valid_, sample_ns)) {
    JointStateFrame& frame = graph_.leaf_input(leaf_).mutable_joint_state(0);
    frame.sample_time_ns = sample_ns;
    frame.arrival_time_ns = t_ns;
    for (std::size_t i = 0; i < leader_joints_.size(); ++i) {
      frame.joints[i].position = link_values_[i];
      frame.joints[i].valid = link_valid_[i] != 0;
    }
    ++stats_.frames_to_graph;
  }
  const retarget::ComputeContext context{retarget::GraphTime{t_ns, t_ns}, /*reset=*/t_ns == 0,
                                         retarget::ExecutionState::kRunning};
  graph_.Compute(context);

  // 4. The graph -> actuator link, then the action adapter.
  std::span<const float> action = graph_.output(action_id_).array<float>(0);
  for (std::size_t i = 0; i < action.size(); ++i) action_values_[i] = static_cast<double>(action[i]);
  actuator_link_->Push(t_ns, action_values_);
  if (actuator_link_->Pop(t_ns, applied_action_, action_valid_, sample_ns)) {
    ++stats_.actions_applied;
    if (joint_action_) {
      const sim::ActionApplyResult applied = joint_action_->Apply(applied_action_, data_);
      stats_.clamped_targets += static_cast<std::int64_t>(applied.clamped);
      stats_.non_finite_targets += static_cast<std::int64_t>(applied.non_finite);
    } else {
      const sim::TaskActionResult result = task_action_->Apply(applied_action_, data_);
      stats_.clamped_targets += static_cast<std::int64_t>(result.apply.clamped);
      stats_.non_finite_targets += static_cast<std::int64_t>(result.apply.non_finite);
      if (result.ik.status != sim::IkStatus::kConverged) ++stats_.ik_not_converged;
      ik_position_residual_[tick_count_] = result.ik.position_error_m;
      ik_orientation_residual_[tick_count_] = result.ik.orientation_error_rad;
      stats_.ik_max_position_error_m = std::max(stats_.ik_max_position_error_m, result.ik.position_error_m);
      stats_.ik_max_orientation_error_rad =
          std::max(stats_.ik_max_orientation_error_rad, result.ik.orientation_error_rad);
      ee_target_ = result.X_FT;
      has_ee_target_ = true;
    }
  }

  // 5. The ghost and the physics.
  if (ghost_) {
    for (std::size_t i = 0; i < ghost_->q.size(); ++i) ghost_->q[i] = leader_values_[ghost_->leader_index[i]];
    ghost_->poser.PoseGhost(ghost_->q, data_);
  }
  for (int s = 0; s < stats_.substeps; ++s) {
    sim::Step(model_, data_);
    const sim::StepWarnings warnings = sim::TakeWarnings(data_);
    for (std::size_t w = 0; w < warnings.counts.size(); ++w) stats_.mujoco_warnings[w] += warnings.counts[w];
  }

  // 6. The record. The end-effector target is the commanded pose (task mode) or, in joint mode, where the site
  // would be at the leader's joints; the achieved pose is the site at the follower's joints.
  std::span<const double> ctrl = data_.ctrl();
  std::span<const double> qpos = data_.qpos();
  for (std::size_t j = 0; j < scored_joints_.size(); ++j) {
    command_[j] = ctrl[static_cast<std::size_t>(scored_actuator_[j])];
    follower_[j] = qpos[static_cast<std::size_t>(scored_qpos_[j])];
    if (scored_leader_[j] >= 0) leader_scored_[j] = leader_values_[static_cast<std::size_t>(scored_leader_[j])];
  }
  const std::vector<int>& ik_qpos = site_->qpos_addresses();
  for (std::size_t i = 0; i < ik_q_.size(); ++i) ik_q_[i] = qpos[static_cast<std::size_t>(ik_qpos[i])];
  site_->SetBackground(data_);
  ee_achieved_ = site_->SitePose(ik_q_);
  if (!task_action_) {
    for (std::size_t i = 0; i < ik_q_.size(); ++i) {
      if (ik_leader_[i] >= 0) ik_q_[i] = leader_values_[static_cast<std::size_t>(ik_leader_[i])];
    }
    ee_target_ = site_->SitePose(ik_q_);
  } else if (!has_ee_target_) {
    ee_target_ = ee_achieved_;
  }
  recorder_->Record(scoring::TickRecord{.t_ns = t_ns,
                                        .command = command_,
                                        .follower = follower_,
                                        .leader = recorder_->config().record_leader ? std::span<const double>(leader_scored_)
                                                                                    : std::span<const double>(),
                                        .ee_target = ee_target_,
                                        .ee_achieved = ee_achieved_});
  ++tick_count_;
}

}  // namespace tb::loop
