#pragma once

// Helpers shared by the joint-space tests.

#include <string>
#include <utility>
#include <vector>

#include "retarget/core/joint_state.h"

namespace tb::retarget::testing {

inline const std::vector<std::string> kSo101Joints = {"shoulder_pan", "shoulder_lift", "elbow_flex",
                                                      "wrist_flex",   "wrist_roll",    "gripper"};

/// Fills `frame` with (name, position) pairs, all valid.
inline void FillFrame(JointStateFrame& frame, const std::vector<std::pair<std::string, double>>& joints,
                      std::string device_id = "so101_leader") {
  frame.device_id = std::move(device_id);
  frame.joints.resize(joints.size());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    frame.joints[i] = JointSample{};
    frame.joints[i].name = joints[i].first;
    frame.joints[i].position = joints[i].second;
  }
}

}  // namespace tb::retarget::testing
