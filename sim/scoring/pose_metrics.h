#pragma once

// End-effector pose errors between a target and an achieved pose series (so101-model-and-metrics.md §5).
// A pose is [x, y, z, qx, qy, qz, qw]: position in m, orientation as a quaternion (any norm > 0; it is normalised,
// and q and -q are the same rotation).

#include <array>
#include <span>

#include "sim/scoring/error_stats.h"

namespace tb::scoring {

/// [x, y, z, qx, qy, qz, qw]: position, m; unit quaternion, scalar last (the ee_pose layout of the retargeter).
using Pose = std::array<double, 7>;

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
