#pragma once

// The one pose type that crosses module boundaries: the end-effector pose a JointStateRetargeter emits, the
// kinematics computes, the follower's IK takes and the scorer compares.

#include <array>

namespace tb {

/// A pose [x, y, z, qx, qy, qz, qw]: position in metres, then a unit quaternion with the scalar last (the layout of
/// Isaac Teleop's ee_pose output and of ROS/Foxglove poses).
using Pose = std::array<double, 7>;

}  // namespace tb
