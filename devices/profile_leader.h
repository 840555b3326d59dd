#pragma once

// ProfileLeader: a synthetic SO-101 leader that follows a test profile, so the closed loop and `teleopbench record`
// can run without a device or a recording. Sampled at its own rate on the caller's clock, like a real device; the
// first Read after Activate is t = 0.
//
// Profiles, for joint i of the first five (the arm) and the gripper (the sixth joint), t in seconds:
//   upstream  Isaac Teleop's synthetic leader, frame counter f = floor(t * rate):
//             arm: 0.6 sin(2 pi f / 90 + 0.5 i); gripper: 0.5 (1 + sin(2 pi f / 90))
//   step      every joint steps from 0 to `amplitude` at t = `step_time_s` (gripper: to 1)
//   chirp     arm: amplitude * sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T))), a linear sweep f0 -> f1 Hz over T s;
//             gripper: 0.5 (1 + the same)
//   sweep     one joint at a time, for T / 6 s each: amplitude * sin(2 pi t' / (T / 6)) on that joint, the others 0
// `amplitude` (rad) defaults to 0.6, as upstream's. Each arm joint swings about `center` (rad; default all 0, which
// gives upstream's values exactly). About 0 the SO-101 arm reaches into its table on a good part of every cycle, so
// `teleopbench run` centres the profiles on the follower scene's "home" keyframe, a raised pose they all clear.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "devices/leader_device.h"

namespace tb::devices {

enum class LeaderProfile : std::uint8_t { kUpstream, kStep, kChirp, kSweep };

/// Parses "upstream", "step", "chirp" or "sweep". @throws std::exception listing them otherwise.
LeaderProfile ParseLeaderProfile(std::string_view name);
std::string_view LeaderProfileName(LeaderProfile profile);

struct ProfileLeaderConfig {
  LeaderProfile profile = LeaderProfile::kUpstream;
  double rate_hz = 90.0;         ///< samples per second (upstream's synthetic leader runs at about 90 Hz)
  double amplitude = 0.6;        ///< rad
  double step_time_s = 0.5;      ///< step: when the step happens
  double chirp_start_hz = 0.1;   ///< chirp: f0
  double chirp_end_hz = 2.0;     ///< chirp: f1
  double duration_s = 12.0;      ///< chirp and sweep: T; after it the profile holds its last value
  /// Per arm joint (every joint but the last): the pose the profile swings about, rad. Empty: all 0. The gripper
  /// (the last joint) has no centre.
  std::vector<double> center;
  std::vector<std::string> joint_names = So101JointNames();
  std::string device_id = "so101_leader";
};

/// The profile's value for joint `index` at time `t_s` (rad; the last joint is the gripper, in [0, 1] for
/// upstream and chirp). A free function so tests and scoring can compute the reference exactly.
double ProfileValue(const ProfileLeaderConfig& config, std::size_t index, double t_s);

class ProfileLeader final : public LeaderDevice {
 public:
  /// @throws std::exception if the rate or a duration is not positive and finite, or `center` is neither empty nor
  ///         one finite value per arm joint.
  explicit ProfileLeader(ProfileLeaderConfig config);

  const std::string& device_id() const override { return config_.device_id; }
  std::vector<std::string> joint_names() const override { return config_.joint_names; }

 protected:
  void OnOpen() override {}
  void OnActivate() override;
  /// The newest sample due at `now_ns` (kOk), or kNoData if it was already returned. A slow caller skips samples,
  /// as it would with a real device. sample_time_ns is the sample's due time; arrival_time_ns is now_ns.
  ReadStatus OnRead(std::int64_t now_ns, JointStateFrame& frame) override;

 private:
  ProfileLeaderConfig config_;
  bool started_ = false;
  std::int64_t origin_ns_ = 0;    // the caller's clock at t = 0
  std::int64_t next_sample_ = 0;  // index of the first sample not returned yet
};

}  // namespace tb::devices
