#include "retarget/nodes/rotations.h"

#include <cmath>
#include <cstddef>
#include <numbers>
#include <string_view>

#include "retarget/core/error.h"

namespace tb::retarget {

Eigen::Quaterniond QuaternionFromMatrix(const Eigen::Matrix3d& m) {
  const double trace = m(0, 0) + m(1, 1) + m(2, 2);
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double w = 0.0;
  if (trace > 0.0) {
    const double s = 2.0 * std::sqrt(1.0 + trace);  // s = 4w
    w = 0.25 * s;
    x = (m(2, 1) - m(1, 2)) / s;
    y = (m(0, 2) - m(2, 0)) / s;
    z = (m(1, 0) - m(0, 1)) / s;
  } else if (m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + m(0, 0) - m(1, 1) - m(2, 2));  // s = 4x
    w = (m(2, 1) - m(1, 2)) / s;
    x = 0.25 * s;
    y = (m(0, 1) + m(1, 0)) / s;
    z = (m(0, 2) + m(2, 0)) / s;
  } else if (m(1, 1) > m(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + m(1, 1) - m(0, 0) - m(2, 2));  // s = 4y
    w = (m(0, 2) - m(2, 0)) / s;
    x = (m(0, 1) + m(1, 0)) / s;
    y = 0.25 * s;
    z = (m(1, 2) + m(2, 1)) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + m(2, 2) - m(0, 0) - m(1, 1));  // s = 4z
    w = (m(1, 0) - m(0, 1)) / s;
    x = (m(0, 2) + m(2, 0)) / s;
    y = (m(1, 2) + m(2, 1)) / s;
    z = 0.25 * s;
  }
  Eigen::Quaterniond q(w, x, y, z);
  q.normalize();
  return q;
}

Eigen::Quaterniond ElementaryZ(double angle) {
  return Eigen::Quaterniond(std::cos(0.5 * angle), 0.0, 0.0, std::sin(0.5 * angle));
}

Eigen::Quaterniond ElementaryX(double angle) {
  return Eigen::Quaterniond(std::cos(0.5 * angle), std::sin(0.5 * angle), 0.0, 0.0);
}

Eigen::Quaterniond QuaternionFromIntrinsicXyzDegrees(double roll_deg, double pitch_deg, double yaw_deg) {
  constexpr double kRadPerDeg = std::numbers::pi / 180.0;
  const double half_roll = 0.5 * roll_deg * kRadPerDeg;
  const double half_pitch = 0.5 * pitch_deg * kRadPerDeg;
  const double half_yaw = 0.5 * yaw_deg * kRadPerDeg;
  const Eigen::Quaterniond qx(std::cos(half_roll), std::sin(half_roll), 0.0, 0.0);
  const Eigen::Quaterniond qy(std::cos(half_pitch), 0.0, std::sin(half_pitch), 0.0);
  const Eigen::Quaterniond qz(std::cos(half_yaw), 0.0, 0.0, std::sin(half_yaw));
  return qx * qy * qz;  // intrinsic: each later axis is the rotated frame's, so it composes on the right
}

double IntrinsicZyxYaw(const Eigen::Quaterniond& rotation) {
  const Eigen::Matrix3d m = rotation.normalized().toRotationMatrix();
  // R = Rz(yaw) Ry(pitch) Rx(roll): m(2,0) = -sin(pitch). scipy 1.10 treats |pitch| within ~1e-7 rad of 90 deg as
  // gimbal lock (its eps); there cos(pitch) ~ 0 and the heading is read from the rows that do not vanish.
  constexpr double kGimbalLockCos = 1e-7;
  const double cos_pitch = std::hypot(m(0, 0), m(1, 0));
  if (cos_pitch > kGimbalLockCos) return std::atan2(m(1, 0), m(0, 0));
  return std::atan2(-m(0, 1), m(1, 1));
}

Eigen::Vector3d RotationVector(const Eigen::Quaterniond& rotation) {
  Eigen::Quaterniond q = rotation;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // the shorter arc: angle in [0, pi]
  const double sin_half = q.vec().norm();
  const double angle = 2.0 * std::atan2(sin_half, q.w());
  // Near zero angle/sin(angle/2) -> 2 (its series: 2 + angle^2 / 12); scipy switches to the series below 1e-3 rad.
  constexpr double kSmallAngle = 1e-3;
  const double scale = angle < kSmallAngle ? 2.0 + angle * angle / 12.0 : angle / sin_half;
  return scale * q.vec();
}

Eigen::Quaterniond Slerp(const Eigen::Quaterniond& from, const Eigen::Quaterniond& to, double t) {
  const Eigen::Vector3d delta = RotationVector(from.conjugate() * to);
  const double angle = t * delta.norm();
  Eigen::Quaterniond step = Eigen::Quaterniond::Identity();
  if (angle > 0.0) step = Eigen::Quaterniond(Eigen::AngleAxisd(angle, (t * delta) / angle));
  return from * step;
}

std::optional<Eigen::Quaterniond> ReadQuaternion(std::span<const float> xyzw) {
  const Eigen::Quaterniond q(static_cast<double>(xyzw[3]), static_cast<double>(xyzw[0]),
                             static_cast<double>(xyzw[1]), static_cast<double>(xyzw[2]));
  const double norm = q.norm();
  if (!std::isfinite(norm) || norm < kMinQuaternionNorm) return std::nullopt;
  return Eigen::Quaterniond(q.coeffs() / norm);
}

void WriteQuaternion(const Eigen::Quaterniond& rotation, std::span<float> xyzw) {
  xyzw[0] = static_cast<float>(rotation.x());
  xyzw[1] = static_cast<float>(rotation.y());
  xyzw[2] = static_cast<float>(rotation.z());
  xyzw[3] = static_cast<float>(rotation.w());
}

namespace {

constexpr std::size_t kTransformElements = 16;
template <typename Scalar>
using RowMajorTransform = Eigen::Matrix<Scalar, 4, 4, Eigen::RowMajor>;

void CheckTransformSize(std::size_t size, std::string_view who) {
  TB_THROW_UNLESS(size == kTransformElements, who, "(): a row-major 4x4 transform has ", kTransformElements,
                  " elements, got ", size);
}

}  // namespace

Eigen::Matrix4d ReadTransform(std::span<const float> row_major) {
  CheckTransformSize(row_major.size(), "ReadTransform");
  return Eigen::Map<const RowMajorTransform<float>>(row_major.data()).cast<double>();
}

Eigen::Matrix4d ReadTransform(std::span<const double> row_major) {
  CheckTransformSize(row_major.size(), "ReadTransform");
  return Eigen::Map<const RowMajorTransform<double>>(row_major.data());
}

void WriteTransform(const Eigen::Matrix4d& transform, std::span<float> row_major) {
  CheckTransformSize(row_major.size(), "WriteTransform");
  Eigen::Map<RowMajorTransform<float>>(row_major.data()) = transform.cast<float>();
}

void WritePose(const Eigen::Vector3d& position, const Eigen::Quaterniond& rotation, std::span<float> pose) {
  for (std::size_t i = 0; i < 3; ++i) pose[i] = static_cast<float>(position[static_cast<Eigen::Index>(i)]);
  WriteQuaternion(rotation, pose.subspan(3, 4));
}

Eigen::Vector3d ReadVector3(std::span<const float> xyz) {
  return {static_cast<double>(xyz[0]), static_cast<double>(xyz[1]), static_cast<double>(xyz[2])};
}

bool AllFinite(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace tb::retarget
