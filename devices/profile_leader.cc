#include "devices/profile_leader.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <utility>

#include "retarget/core/error.h"

namespace tb::devices {
namespace {

constexpr std::array<std::pair<LeaderProfile, std::string_view>, 4> kProfileNames{{
    {LeaderProfile::kUpstream, "upstream"},
    {LeaderProfile::kStep, "step"},
    {LeaderProfile::kChirp, "chirp"},
    {LeaderProfile::kSweep, "sweep"},
}};

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// The profile's swing of joint `index` about its centre (for the gripper, its value).
double ProfileSwing(const ProfileLeaderConfig& config, std::size_t index, double t_s, bool gripper) {
  const double i = static_cast<double>(index);
  switch (config.profile) {
    case LeaderProfile::kUpstream: {
      const double f = std::floor(t_s * config.rate_hz + 1e-9);  // the frame counter of upstream's plugin
      const double phase = kTwoPi * f / 90.0;
      return gripper ? 0.5 * (1.0 + std::sin(phase)) : 0.6 * std::sin(phase + 0.5 * i);
    }
    case LeaderProfile::kStep:
      return t_s < config.step_time_s ? 0.0 : (gripper ? 1.0 : config.amplitude);
    case LeaderProfile::kChirp: {
      const double t = std::min(t_s, config.duration_s);
      const double f0 = config.chirp_start_hz;
      const double f1 = config.chirp_end_hz;
      const double s = std::sin(kTwoPi * (f0 * t + (f1 - f0) * t * t / (2.0 * config.duration_s)));
      return gripper ? 0.5 * (1.0 + s) : config.amplitude * s;
    }
    case LeaderProfile::kSweep: {
      const double slot = config.duration_s / static_cast<double>(config.joint_names.size());
      const double t = std::min(t_s, config.duration_s);
      const auto active = std::min(static_cast<std::size_t>(t / slot), config.joint_names.size() - 1);
      if (active != index) return 0.0;
      return config.amplitude * std::sin(kTwoPi * (t - slot * static_cast<double>(active)) / slot);
    }
  }
  return 0.0;
}

}  // namespace

LeaderProfile ParseLeaderProfile(std::string_view name) {
  for (const auto& [profile, known] : kProfileNames) {
    if (known == name) return profile;
  }
  TB_THROW("ParseLeaderProfile(): unknown profile '", name, "'; expected one of [upstream, step, chirp, sweep]");
}

std::string_view LeaderProfileName(LeaderProfile profile) {
  for (const auto& [value, name] : kProfileNames) {
    if (value == profile) return name;
  }
  return "unknown";
}

double ProfileValue(const ProfileLeaderConfig& config, std::size_t index, double t_s) {
  const bool gripper = index + 1 == config.joint_names.size();
  const double center = gripper || config.center.empty() ? 0.0 : config.center[index];
  return center + ProfileSwing(config, index, t_s, gripper);
}

ProfileLeader::ProfileLeader(ProfileLeaderConfig config) : config_(std::move(config)) {
  TB_THROW_UNLESS(std::isfinite(config_.rate_hz) && config_.rate_hz > 0, "ProfileLeader(): rate_hz must be > 0, got ",
                  config_.rate_hz);
  TB_THROW_UNLESS(std::isfinite(config_.duration_s) && config_.duration_s > 0,
                  "ProfileLeader(): duration_s must be > 0, got ", config_.duration_s);
  TB_THROW_UNLESS(!config_.joint_names.empty(), "ProfileLeader(): joint_names is empty");
  const std::size_t arm_joints = config_.joint_names.size() - 1;
  TB_THROW_UNLESS(config_.center.empty() || config_.center.size() == arm_joints, "ProfileLeader(): center has ",
                  config_.center.size(), " values; expected none or one per arm joint (", arm_joints, ")");
  for (std::size_t i = 0; i < config_.center.size(); ++i) {
    TB_THROW_UNLESS(std::isfinite(config_.center[i]), "ProfileLeader(): center of '", config_.joint_names[i],
                    "' is ", config_.center[i], "; expected a finite angle");
  }
}

void ProfileLeader::OnActivate() {
  started_ = false;
  next_sample_ = 0;
}

ReadStatus ProfileLeader::OnRead(std::int64_t now_ns, JointStateFrame& frame) {
  if (!started_) {
    started_ = true;
    origin_ns_ = now_ns;
  }
  // Sample k is due at k / rate: the newest due sample, once (a slow caller skips samples, as with a device). The
  // index comes from the rate, not from a rounded period, so long runs do not drift; the epsilon keeps a caller
  // that computes the due time by the same rounding from landing one sample late.
  const double elapsed_s = static_cast<double>(now_ns - origin_ns_) * 1e-9;
  const auto k = static_cast<std::int64_t>(std::floor(elapsed_s * config_.rate_hz + 1e-6));
  if (k < next_sample_) return ReadStatus::kNoData;
  next_sample_ = k + 1;
  const double t_s = static_cast<double>(k) / config_.rate_hz;
  frame.device_id.assign(config_.device_id);
  frame.sample_time_ns = origin_ns_ + std::llround(t_s * 1e9);
  frame.arrival_time_ns = now_ns;
  frame.joints.resize(config_.joint_names.size());
  for (std::size_t i = 0; i < config_.joint_names.size(); ++i) {
    JointSample& joint = frame.joints[i];
    joint.name = config_.joint_names[i];
    joint.position = ProfileValue(config_, i, t_s);
    joint.valid = true;
    joint.has_velocity = false;
    joint.has_effort = false;
  }
  return ReadStatus::kOk;
}

}  // namespace tb::devices
