#pragma once

// From OpenXR hand tracking to dex-retargeting's human keypoints, as Isaac Teleop's DexHandRetargeter does it
// (NVIDIA/IsaacTeleop@eb2cbd57: src/python/isaacteleop/retargeters/dex_hand_retargeter.py, _compute_hand).
//
// dex-retargeting expects MediaPipe's 21 keypoints (0 wrist; thumb 1-4 CMC, MCP, IP, tip; then index, middle, ring,
// little: MCP, PIP, DIP, tip). Isaac Teleop picks them from OpenXR's 26 joints (XR_HAND_JOINT_*), dropping the palm
// and the four non-thumb metacarpals. A keypoint p is then put in the wrist frame and remapped by the configured 3x3
// T (handtracking_to_baselink_frame_transform):
//
//   upstream, row vectors:   target = (p - p_wrist) . R_wrist . T
//   the same, columns:       target = T^T R_wrist^T (p - p_wrist)
//
// with R_wrist the OpenXR wrist joint's rotation. So T maps wrist-frame coordinates to the robot hand's base frame
// as robot = T^T wrist_local. For a URDF in dex-retargeting's operator frame (+X out of the palm, +Z toward the
// fingertips, +Y toward the thumb on a right hand) T = (0, -1, 0, -1, 0, 0, 0, 0, -1) for both hands (OpenXR's
// joint frames have +Y out of the back of the hand and +Z toward the wrist).
//
// Upstream keeps T as the tunable Euler angles of scipy's as_euler("xyz", degrees=True) -- lowercase: extrinsic
// x, then y, then z, R = Rz(yaw) Ry(pitch) Rx(roll) -- and rebuilds it with from_euler every frame.

#include <array>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tb::dex {

inline constexpr std::size_t kNumKeypoints = 21;

/// The OpenXR joint (XR_HAND_JOINT_* index) of each MediaPipe keypoint, Isaac Teleop's selection.
inline constexpr std::array<std::size_t, kNumKeypoints> kOpenXrJointOfKeypoint = {
    1, 2, 3, 4, 5, 7, 8, 9, 10, 12, 13, 14, 15, 17, 18, 19, 20, 22, 23, 24, 25};

/// scipy's Rotation.from_euler("xyz", [roll, pitch, yaw], degrees=True).as_matrix(): Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d RotationFromExtrinsicXyzDegrees(double roll_deg, double pitch_deg, double yaw_deg);

/// The inverse: roll, pitch, yaw in degrees, pitch in [-90, 90], roll and yaw in [-180, 180]. At gimbal lock
/// (|pitch| = 90 deg) roll is 0 and yaw carries the rest (scipy also zeroes one angle there; RotationFrom... of the
/// result is the same matrix either way).
/// @pre `rotation` is a rotation matrix.
Eigen::Vector3d ExtrinsicXyzDegreesFromRotation(const Eigen::Matrix3d& rotation);

/// Whether `m` is a proper rotation: orthonormal within `tolerance` (max entry of M^T M - I) with determinant > 0.
bool IsRotation(const Eigen::Matrix3d& m, double tolerance);

/// One keypoint in the robot hand's base frame: T^T R_wrist^T (p - p_wrist).
inline Eigen::Vector3d KeypointInBaseFrame(const Eigen::Vector3d& p, const Eigen::Vector3d& p_wrist,
                                           const Eigen::Matrix3d& R_wrist, const Eigen::Matrix3d& T) {
  return T.transpose() * (R_wrist.transpose() * (p - p_wrist));
}

}  // namespace tb::dex
