// Proves that forward kinematics and the queries a per-frame node uses do not allocate once Data exists.
//
// The allocation counter of tests/support counts both ways to the heap: operator new (std containers) and malloc
// (which Eigen calls directly for dynamic matrices).

#include <atomic>
#include <cmath>
#include <cstddef>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "retarget/kinematics/forward_kinematics.h"
#include "retarget/kinematics/model.h"
#include "tests/support/counting_allocator.h"

namespace tb::kin {
namespace {

using tb::testing::CountAllocations;

TEST(KinematicsAllocationTest, CountersSeeEigenAndStdAllocations) {
  // The counters must be able to fail.
  EXPECT_GE(CountAllocations([] {
              Eigen::VectorXd v = Eigen::VectorXd::Ones(100);
              asm volatile("" : : "r"(v.data()) : "memory");
            }),
            1);
  EXPECT_GE(CountAllocations([] {
              std::string s(100, 'x');
              asm volatile("" : : "r"(s.data()) : "memory");
            }),
            1);
}

constexpr int kFrames = 1000;

TEST(KinematicsAllocationTest, ForwardKinematicsPoseAndJacobianDoNotAllocate) {
  for (const char* file : {"/tests/data/so101_new_calib.urdf", "/tests/data/branched_mixed.urdf"}) {
    SCOPED_TRACE(file);
    const Model model = Model::FromUrdfFile(std::string(TB_SOURCE_DIR) + file);
    Data data(model);
    const auto nq = static_cast<Eigen::Index>(model.num_joints());
    Eigen::VectorXd q = Eigen::VectorXd::Zero(nq);
    Eigen::MatrixXd J(6, nq);
    const LinkIndex last{model.num_links() - 1};
    double checksum = 0.0;
    const long allocations = CountAllocations([&] {
      for (int f = 0; f < kFrames; ++f) {
        q.setConstant(1e-3 * f);
        ForwardKinematics(model, data, q);
        const Pose pose = LinkPose(model, data, last);
        LinkJacobian(model, data, last, J);
        checksum += pose[0] + LinkTransform(model, data, last).translation().z() + J(0, 0);
      }
    });
    EXPECT_EQ(allocations, 0);
    EXPECT_TRUE(std::isfinite(checksum));
  }
}

}  // namespace
}  // namespace tb::kin
