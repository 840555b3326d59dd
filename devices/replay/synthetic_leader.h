#pragma once

// Isaac Teleop's synthetic SO-101 leader (the plugin's signal when no serial device is connected; team reference
// retargeting-behaviour.md §2.7): frame counter f at 90 Hz, arm joint i = 0.6·sin(2πf/90 + 0.5i) rad for
// shoulder_pan … wrist_roll, gripper = 0.5·(1 + sin(2πf/90)) in [0, 1]. Every joint valid, no velocity or effort.

#include <cstdint>
#include <string>

#include "devices/leader_device.h"

namespace tb::devices {

struct SyntheticLeaderConfig {
  std::string device_id = "so101_leader";
  double rate_hz = 90.0;  ///< frame f is due at f / rate_hz seconds after the first Read
};

class SyntheticLeader final : public LeaderDevice {
 public:
  explicit SyntheticLeader(SyntheticLeaderConfig config = {});

  const std::string& device_id() const override { return config_.device_id; }
  void Open() override;
  void Activate() override;
  /// Returns the newest frame due at `now_ns` (kOk), or kNoData if it was already returned. The first Read
  /// defines t = 0. sample_time_ns = the frame's due time; arrival_time_ns = now_ns.
  ReadStatus Read(std::int64_t now_ns, JointStateFrame& frame) override;
  void Deactivate() override;
  void Close() override;

  /// The signal of frame `f` (no timing), for tests and the recordings/ generator.
  static void FillFrame(std::int64_t f, JointStateFrame& frame);

 private:
  SyntheticLeaderConfig config_;
  bool started_ = false;
  std::int64_t origin_ns_ = 0;
  std::int64_t last_frame_ = -1;
};

}  // namespace tb::devices
