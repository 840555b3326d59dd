#include "retarget/dexhand/hand_frames.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace tb::dex {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
// |sin(pitch)| above this is gimbal lock: roll and yaw turn about the same axis.
constexpr double kGimbalLockSin = 1.0 - 1e-12;

}  // namespace

Eigen::Matrix3d RotationFromExtrinsicXyzDegrees(double roll_deg, double pitch_deg, double yaw_deg) {
  const double to_rad = 1.0 / kDegPerRad;
  return (Eigen::AngleAxisd(yaw_deg * to_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch_deg * to_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_deg * to_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d ExtrinsicXyzDegreesFromRotation(const Eigen::Matrix3d& R) {
  // R = Rz(c) Ry(b) Rx(a): R(2,0) = -sin b, R(2,1) = sin a cos b, R(2,2) = cos a cos b, R(1,0) = sin c cos b,
  // R(0,0) = cos c cos b.
  const double sin_b = std::clamp(-R(2, 0), -1.0, 1.0);
  const double b = std::asin(sin_b);
  double a = 0.0;
  double c = 0.0;
  if (std::abs(sin_b) < kGimbalLockSin) {
    a = std::atan2(R(2, 1), R(2, 2));
    c = std::atan2(R(1, 0), R(0, 0));
  } else {
    // cos b = 0 and a = 0: R = Rz(c) Ry(b), so R(0,1) = -sin c and R(1,1) = cos c.
    c = std::atan2(-R(0, 1), R(1, 1));
  }
  return Eigen::Vector3d(a, b, c) * kDegPerRad;
}

bool IsRotation(const Eigen::Matrix3d& m, double tolerance) {
  return m.allFinite() && (m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= tolerance &&
         m.determinant() > 0.0;
}

}  // namespace tb::dex
