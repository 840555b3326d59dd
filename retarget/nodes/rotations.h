#pragma once

// Rotation helpers for the XR retargeters, written to give the same quaternions -- sign included -- as the scipy and
// numpy code of Isaac Teleop's retargeters (NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/).
//
// Quaternions are Eigen's (Hamilton product, the same composition as scipy's Rotation.__mul__); the engine's wire
// layout is [x, y, z, w] (ReadQuaternion / WriteQuaternion). Nothing here canonicalises a sign: where upstream's
// value has w < 0, so does ours.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace tb::retarget {

/// A quaternion whose norm is below this (or not finite) is degenerate -- dividing by it would amplify noise into an
/// arbitrary orientation -- so the nodes hold instead of using it.
inline constexpr double kMinQuaternionNorm = 1e-6;

/// The unit quaternion of a rotation matrix by Shepperd's method: the branch of the largest of (trace, m00, m11,
/// m22) -- tested in that order: trace > 0, then m00 the largest diagonal entry, then m11 > m22, else m22 -- makes
/// its component positive. Normalised.
Eigen::Quaterniond QuaternionFromMatrix(const Eigen::Matrix3d& rotation);

/// scipy's Rotation.from_euler("XYZ", [roll, pitch, yaw], degrees=True): intrinsic X, then Y, then Z, composed from
/// the three elementary quaternions (each with w = cos(angle / 2) >= 0 for |angle| <= 180 deg).
Eigen::Quaterniond QuaternionFromIntrinsicXyzDegrees(double roll_deg, double pitch_deg, double yaw_deg);

/// The first angle of scipy's as_euler("ZYX") (intrinsic Z-Y-X): the heading. At gimbal lock (pitch +-90 deg)
/// scipy sets the last angle to zero, so the heading then carries the whole rotation about the vertical.
double IntrinsicZyxYaw(const Eigen::Quaterniond& rotation);

/// The elementary rotation about z by `angle` (rad): [0, 0, sin(angle / 2), cos(angle / 2)].
Eigen::Quaterniond ElementaryZ(double angle);
/// The elementary rotation about x by `angle` (rad).
Eigen::Quaterniond ElementaryX(double angle);

/// scipy's Slerp of two key rotations at `t`: from * exp(t * log(from^-1 * to)), the log taken on the shorter arc.
Eigen::Quaterniond Slerp(const Eigen::Quaterniond& from, const Eigen::Quaterniond& to, double t);

/// scipy's as_rotvec: the rotation vector (axis * angle, angle in [0, pi]) of a unit quaternion, either sign.
Eigen::Vector3d RotationVector(const Eigen::Quaterniond& rotation);

/// `xyzw` (4 elements, [x, y, z, w]) as a unit quaternion, or std::nullopt if it is not finite or its norm is below
/// kMinQuaternionNorm. Like scipy's Rotation.from_quat, it normalises.
std::optional<Eigen::Quaterniond> ReadQuaternion(std::span<const float> xyzw);
/// Writes [x, y, z, w] as float32.
void WriteQuaternion(const Eigen::Quaterniond& rotation, std::span<float> xyzw);

/// A 4x4 homogeneous transform from 16 elements in row-major order -- element 4 * row + col, so the translation is
/// elements 3, 7 and 11 -- the layout of a TransformMatrix slot (retarget/graph/standard_groups.h) and of upstream's
/// numpy (4, 4) arrays. All 16 are read, the bottom row included; nothing is checked (a caller that needs a rigid
/// transform validates it). @throws tb::Error if the span does not hold 16 elements.
Eigen::Matrix4d ReadTransform(std::span<const float> row_major);
Eigen::Matrix4d ReadTransform(std::span<const double> row_major);
/// Writes `transform` as 16 float32 elements in ReadTransform's row-major order. @throws tb::Error as ReadTransform.
void WriteTransform(const Eigen::Matrix4d& transform, std::span<float> row_major);

/// An end-effector pose is 7 float32 [x, y, z, qx, qy, qz, qw] (upstream's ee_pose layout, scalar last): what
/// Se3AbsRetargeter, SO101ClutchRetargeter and EePoseRateLimiter emit. These are its element labels, in order.
inline constexpr std::size_t kPoseElements = 7;
inline const std::vector<std::string> kPoseLabels = {"pos_x",  "pos_y",  "pos_z", "quat_x",
                                                     "quat_y", "quat_z", "quat_w"};
/// Writes `position` and `rotation` as float32 [x, y, z, qx, qy, qz, qw] into the first kPoseElements of `pose`.
void WritePose(const Eigen::Vector3d& position, const Eigen::Quaterniond& rotation, std::span<float> pose);

/// The first three elements as a vector (float32 to double).
Eigen::Vector3d ReadVector3(std::span<const float> xyz);
/// Whether all three are finite.
bool AllFinite(const Eigen::Vector3d& v);

}  // namespace tb::retarget
