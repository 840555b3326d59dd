#include "sim/scoring/pose_metrics.h"

#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include "retarget/core/error.h"
#include "sim/scoring/time_series.h"

namespace tb::scoring {
namespace {

constexpr double kMmPerM = 1000.0;
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

Eigen::Quaterniond Orientation(const Pose& pose, const char* which) {
  const Eigen::Quaterniond q(pose[6], pose[3], pose[4], pose[5]);  // Eigen's constructor takes w first
  const double norm = q.norm();
  TB_THROW_UNLESS(std::isfinite(norm) && norm > 0.0, "OrientationErrorDeg(): the ", which,
                  " quaternion [qx, qy, qz, qw] = [", pose[3], ", ", pose[4], ", ", pose[5], ", ", pose[6],
                  "] has norm ", norm, "; expected a finite, non-zero quaternion");
  return q.normalized();
}

}  // namespace

double PositionErrorMm(const Pose& target, const Pose& achieved) {
  const double dx = target[0] - achieved[0];
  const double dy = target[1] - achieved[1];
  const double dz = target[2] - achieved[2];
  return kMmPerM * std::sqrt(dx * dx + dy * dy + dz * dz);
}

double OrientationErrorDeg(const Pose& target, const Pose& achieved) {
  const Eigen::Quaterniond relative = Orientation(target, "target").conjugate() * Orientation(achieved, "achieved");
  // |w| folds q and -q onto the same (shorter) rotation.
  return kDegPerRad * 2.0 * std::atan2(relative.vec().norm(), std::abs(relative.w()));
}

PoseErrorStats ComputePoseErrors(std::span<const Pose> target, std::span<const Pose> achieved) {
  constexpr std::string_view kCaller = "ComputePoseErrors";
  internal::CheckSameLength(kCaller, "target", target.size(), "achieved", achieved.size());
  internal::CheckNotEmpty(kCaller, "target", target.size());
  for (std::size_t k = 0; k < target.size(); ++k) {
    for (std::size_t i = 0; i < 7; ++i) {
      TB_THROW_UNLESS(std::isfinite(target[k][i]) && std::isfinite(achieved[k][i]), kCaller, "(): pose ", k,
                      " element ", i, " is not finite (target ", target[k][i], ", achieved ", achieved[k][i],
                      "); samples must be finite");
    }
  }
  std::vector<double> position(target.size());
  std::vector<double> orientation(target.size());
  for (std::size_t k = 0; k < target.size(); ++k) {
    position[k] = PositionErrorMm(target[k], achieved[k]);
    orientation[k] = OrientationErrorDeg(target[k], achieved[k]);
  }
  return {.position_mm = ComputeErrorStats(position), .orientation_deg = ComputeErrorStats(orientation)};
}

}  // namespace tb::scoring
