#include "devices/replay/synthetic_leader.h"

#include <array>
#include <cmath>
#include <numbers>
#include <string_view>

#include "retarget/core/error.h"

namespace tb::devices {
namespace {

constexpr std::array<std::string_view, 6> kJointNames = {"shoulder_pan", "shoulder_lift", "elbow_flex",
                                                         "wrist_flex",   "wrist_roll",    "gripper"};
constexpr double kUpstreamRateHz = 90.0;  // the signal's period is 90 frames, whatever the read rate

}  // namespace

SyntheticLeader::SyntheticLeader(SyntheticLeaderConfig config) : config_(std::move(config)) {
  TB_THROW_UNLESS(config_.rate_hz > 0.0 && std::isfinite(config_.rate_hz), "SyntheticLeader(): rate_hz must be > 0, got ",
                  config_.rate_hz);
}

void SyntheticLeader::Open() { set_state(LifecycleState::kInactive); }

void SyntheticLeader::Activate() {
  TB_THROW_UNLESS(state() == LifecycleState::kInactive, "SyntheticLeader::Activate(): device is ",
                  LifecycleStateName(state()), ", expected inactive");
  started_ = false;
  last_frame_ = -1;
  set_state(LifecycleState::kActive);
}

void SyntheticLeader::FillFrame(std::int64_t f, JointStateFrame& frame) {
  frame.joints.resize(kJointNames.size());
  const double phase = 2.0 * std::numbers::pi * static_cast<double>(f) / kUpstreamRateHz;
  for (std::size_t i = 0; i < kJointNames.size(); ++i) {
    JointSample& joint = frame.joints[i];
    joint.name.assign(kJointNames[i]);
    joint.position = i + 1 < kJointNames.size() ? 0.6 * std::sin(phase + 0.5 * static_cast<double>(i))
                                                : 0.5 * (1.0 + std::sin(phase));
    joint.velocity = 0.0;
    joint.effort = 0.0;
    joint.has_velocity = false;
    joint.has_effort = false;
    joint.valid = true;
  }
}

ReadStatus SyntheticLeader::Read(std::int64_t now_ns, JointStateFrame& frame) {
  TB_DEMAND(state() == LifecycleState::kActive);
  DeviceCounters& counters = mutable_counters();
  ++counters.reads;
  if (!started_) {
    started_ = true;
    origin_ns_ = now_ns;
  }
  const double elapsed_s = static_cast<double>(now_ns - origin_ns_) * 1e-9;
  // The small epsilon keeps a due time computed by the same rounding (as a loop at exactly rate_hz does) from
  // landing one frame late.
  const auto f = static_cast<std::int64_t>(std::floor(elapsed_s * config_.rate_hz + 1e-6));
  if (f <= last_frame_ || f < 0) {
    ++counters.failed_reads;
    return ReadStatus::kNoData;
  }
  last_frame_ = f;
  frame.device_id.assign(config_.device_id);
  FillFrame(f, frame);
  frame.sample_time_ns = origin_ns_ + std::llround(static_cast<double>(f) * 1e9 / config_.rate_hz);
  frame.arrival_time_ns = now_ns;
  ++counters.ok_reads;
  return ReadStatus::kOk;
}

void SyntheticLeader::Deactivate() { set_state(LifecycleState::kInactive); }
void SyntheticLeader::Close() { set_state(LifecycleState::kUnconfigured); }

}  // namespace tb::devices
