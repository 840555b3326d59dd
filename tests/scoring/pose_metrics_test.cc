// End-effector position (mm) and geodesic orientation (deg) errors.

#include "sim/scoring/pose_metrics.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"

namespace tb::scoring {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kTolMm = 1e-9;
constexpr double kTolDeg = 1e-9;

Pose MakePose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

Eigen::Quaterniond AxisAngle(double angle_deg, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * std::numbers::pi / 180.0, axis.normalized()));
}

TEST(PoseMetricsTest, PositionErrorInMm) {
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  EXPECT_NEAR(PositionErrorMm(MakePose({0.1, 0.2, 0.3}, q), MakePose({0.103, 0.204, 0.3}, q)), 5.0, kTolMm);
}

TEST(PoseMetricsTest, GeodesicIsSignAgnostic) {
  const Eigen::Quaterniond q = AxisAngle(37.0, {0.3, -1.0, 0.4});
  Eigen::Quaterniond minus_q = q;
  minus_q.coeffs() *= -1.0;
  EXPECT_NEAR(OrientationErrorDeg(MakePose({0, 0, 0}, q), MakePose({0, 0, 0}, minus_q)), 0.0, kTolDeg);
}

TEST(PoseMetricsTest, GeodesicOfAKnownRotationIsItsAngle) {
  const Eigen::Quaterniond base = AxisAngle(50.0, {1.0, 2.0, 3.0});
  for (double angle : {0.01, 1.0, 30.0, 90.0, 179.0, 180.0}) {
    const Eigen::Quaterniond rotated = base * AxisAngle(angle, {-0.5, 0.2, 1.0});
    EXPECT_NEAR(OrientationErrorDeg(MakePose({0, 0, 0}, base), MakePose({0, 0, 0}, rotated)), angle, 1e-8)
        << angle << " deg";
  }
  // Past 180 deg the short way round is shorter: 200 deg about an axis is 160 deg about the opposite one.
  const Eigen::Quaterniond past = base * AxisAngle(200.0, {0.0, 0.0, 1.0});
  EXPECT_NEAR(OrientationErrorDeg(MakePose({0, 0, 0}, base), MakePose({0, 0, 0}, past)), 160.0, 1e-8);
}

TEST(PoseMetricsTest, QuaternionsAreNormalised) {
  const Eigen::Quaterniond q = AxisAngle(20.0, {0.0, 1.0, 0.0});
  Eigen::Quaterniond scaled = q;
  scaled.coeffs() *= 3.0;
  EXPECT_NEAR(OrientationErrorDeg(MakePose({0, 0, 0}, q), MakePose({0, 0, 0}, scaled)), 0.0, kTolDeg);
}

TEST(PoseMetricsTest, SeriesStatistics) {
  // A constant 2 mm, 5 deg offset gives 2 mm and 5 deg for every statistic.
  std::vector<Pose> target;
  std::vector<Pose> achieved;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d p(0.2 + 0.001 * k, -0.1, 0.15);
    const Eigen::Quaterniond q = AxisAngle(2.0 * k, {0.0, 0.0, 1.0});
    target.push_back(MakePose(p, q));
    achieved.push_back(MakePose(p + Eigen::Vector3d(0.0, 0.0, 0.002), q * AxisAngle(5.0, {1.0, 0.0, 0.0})));
  }
  const PoseErrorStats stats = ComputePoseErrors(target, achieved);
  EXPECT_EQ(stats.position_mm.num_samples, 50u);
  EXPECT_NEAR(stats.position_mm.rmse, 2.0, 1e-9);
  EXPECT_NEAR(stats.position_mm.max_abs, 2.0, 1e-9);
  EXPECT_NEAR(stats.orientation_deg.mae, 5.0, 1e-9);
  EXPECT_NEAR(stats.orientation_deg.p95_abs, 5.0, 1e-9);
}

TEST(PoseMetricsTest, RejectsBadInput) {
  const Pose identity = {0, 0, 0, 0, 0, 0, 1};
  const Pose zero_quaternion = {0, 0, 0, 0, 0, 0, 0};
  Pose with_nan = identity;
  with_nan[1] = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Pose> one = {identity};
  const std::vector<Pose> two = {identity, identity};
  const std::vector<Pose> bad = {identity, with_nan};
  EXPECT_THAT([&] { OrientationErrorDeg(identity, zero_quaternion); },
              ThrowsMessage<Error>(HasSubstr("the achieved quaternion [qx, qy, qz, qw] = [0, 0, 0, 0] has norm 0")));
  EXPECT_THAT([&] { ComputePoseErrors(one, two); },
              ThrowsMessage<Error>(HasSubstr("ComputePoseErrors(): target has 1 samples but achieved has 2")));
  EXPECT_THAT([&] { ComputePoseErrors({}, {}); },
              ThrowsMessage<Error>(HasSubstr("ComputePoseErrors(): target is empty")));
  EXPECT_THAT([&] { ComputePoseErrors(two, bad); },
              ThrowsMessage<Error>(HasSubstr("pose 1 element 1 is not finite")));
}

}  // namespace
}  // namespace tb::scoring
