#include "retarget/nodes/joint_lead_compensator.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "retarget/core/error.h"
#include "retarget/graph/parameter_state.h"

namespace tb::retarget {
namespace {

constexpr double kMaxLeadS = 1.0;
constexpr double kMaxCutoffHz = 1000.0;
constexpr double kSmallestPositive = 1e-9;

}  // namespace

JointLeadCompensator::JointLeadCompensator(std::string name, std::vector<std::string> joint_names,
                                           JointLeadCompensatorConfig config)
    : Node(std::move(name)), joint_names_(std::move(joint_names)), config_(config) {
  const std::string prefix = "JointLeadCompensator(): node '" + this->name() + "': ";
  TB_THROW_UNLESS(!joint_names_.empty(), prefix, "joint_names is empty");
  std::vector<std::string> sorted = joint_names_;
  std::sort(sorted.begin(), sorted.end());
  const auto repeated = std::adjacent_find(sorted.begin(), sorted.end());
  TB_THROW_UNLESS(repeated == sorted.end(), prefix, "joint '", repeated == sorted.end() ? "" : *repeated,
                  "' is listed twice in joint_names");
  TB_THROW_UNLESS(config_.lead_s >= 0 && config_.lead_s <= kMaxLeadS, prefix, "lead_s must be in [0, ", kMaxLeadS,
                  "] s, got ", config_.lead_s);
  TB_THROW_UNLESS(config_.velocity_cutoff_hz > 0 && config_.velocity_cutoff_hz <= kMaxCutoffHz, prefix,
                  "velocity_cutoff_hz must be in (0, ", kMaxCutoffHz, "], got ", config_.velocity_cutoff_hz);
  TB_THROW_UNLESS(config_.max_hold_s > 0 && std::isfinite(config_.max_hold_s), prefix,
                  "max_hold_s must be > 0 and finite, got ", config_.max_hold_s);
  last_input_.assign(joint_names_.size(), 0.0);
  velocity_.assign(joint_names_.size(), 0.0);

  const GroupType targets = GroupType::NamedScalars("joint_targets", joint_names_);
  AddInput(std::string(kJointTargetsInput), targets, /*optional=*/false);
  AddOutput(std::string(kJointTargetsOutput), targets, /*optional=*/false);

  ParameterState& parameters = this->parameters();
  parameters.Add(ParameterSpec::Float("lead_s", "how far ahead each joint is predicted (s)", config_.lead_s, 0.0,
                                      kMaxLeadS),
                 [this](const ParameterValue& v) { config_.lead_s = std::get<double>(v); });
  parameters.Add(ParameterSpec::Float("velocity_cutoff_hz", "cut-off of the velocity's low-pass filter (Hz)",
                                      config_.velocity_cutoff_hz, kSmallestPositive, kMaxCutoffHz),
                 [this](const ParameterValue& v) { config_.velocity_cutoff_hz = std::get<double>(v); });
}

void JointLeadCompensator::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) {
  const GroupBuffer& input = inputs[0];
  GroupBuffer& output = outputs[0];
  const std::int64_t now_ns = context.graph_time.sim_time_ns;
  const std::size_t n = joint_names_.size();
  if (context.reset || !latched_) {
    for (std::size_t i = 0; i < n; ++i) last_input_[i] = input.float_at(i);
    std::fill(velocity_.begin(), velocity_.end(), 0.0);
    last_change_ns_ = now_ns;
    latched_ = true;
  } else {
    bool changed = false;
    for (std::size_t i = 0; i < n && !changed; ++i) changed = input.float_at(i) != last_input_[i];
    const double dt = static_cast<double>(now_ns - last_change_ns_) * 1e-9;
    if (changed && dt > 0) {
      const double beta = 1.0 - std::exp(-2.0 * std::numbers::pi * config_.velocity_cutoff_hz * dt);
      for (std::size_t i = 0; i < n; ++i) {
        const double q = input.float_at(i);
        const double raw = (q - last_input_[i]) / dt;
        // A non-finite input poisons nothing: its joint's estimate restarts from rest.
        velocity_[i] = std::isfinite(raw) ? velocity_[i] + beta * (raw - velocity_[i]) : 0.0;
        last_input_[i] = q;
      }
      last_change_ns_ = now_ns;
    } else if (dt > config_.max_hold_s) {
      std::fill(velocity_.begin(), velocity_.end(), 0.0);  // no new value for a while: the arm is still
    }
  }
  for (std::size_t i = 0; i < n; ++i) output.set_float(i, input.float_at(i) + config_.lead_s * velocity_[i]);
}

}  // namespace tb::retarget
