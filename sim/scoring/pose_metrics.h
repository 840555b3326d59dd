#pragma once

// End-effector pose errors between a target and an achieved pose series: the distance between the positions and
// the geodesic angle between the orientations. A pose is tb::Pose, [x, y, z, qx, qy, qz, qw]; its quaternion may
// have any norm > 0 (it is normalised), and q and -q are the same rotation.

#include <span>

#include "retarget/core/pose.h"
#include "sim/scoring/error_stats.h"

namespace tb::scoring {

/// The distance between the positions of two poses, mm.
double PositionErrorMm(const Pose& target, const Pose& achieved);

/// The geodesic angle between the orientations of two poses, deg, in [0, 180]: the angle of the rotation taking one
/// to the other, 2 * atan2(|vec(q_t^* q_a)|, |w(q_t^* q_a)|). Equal to 2 * acos(|<q_t, q_a>|) but accurate near 0.
/// Sign-agnostic: q and -q give 0.
/// @throws std::exception if either quaternion has zero or non-finite norm.
double OrientationErrorDeg(const Pose& target, const Pose& achieved);

/// Position (mm) and orientation (deg) error statistics of a pose series.
struct PoseErrorStats {
  ErrorStats position_mm;      ///< of the per-sample distance, mm
  ErrorStats orientation_deg;  ///< of the per-sample geodesic angle, deg
};

/// The statistics of the per-sample PositionErrorMm and OrientationErrorDeg.
/// @throws std::exception if the lengths differ, the series are empty, a value is not finite or a quaternion is zero.
PoseErrorStats ComputePoseErrors(std::span<const Pose> target, std::span<const Pose> achieved);

}  // namespace tb::scoring
